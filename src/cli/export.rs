//! `delta-twin export fmu`: packs the twin as an FMI 2.0 co-simulation FMU. The work
//! is in `fmu/`; this reads the scenario, finds the library and prints.

use std::path::PathBuf;

use super::print_json;
use crate::error::{Error, Result};
use crate::fmu::package;
use crate::scenario::Scenario;
use crate::sim::PlantSettings;

#[derive(Debug, clap::Subcommand)]
pub enum ExportTarget {
    /// An FMI 2.0 co-simulation FMU (linux64) of the plant: motors, physics, encoders.
    Fmu(FmuArgs),
}

#[derive(Debug, clap::Args)]
pub struct FmuArgs {
    /// Scenario whose model, [physics], [sensors], [plant] and payload_kg the FMU runs
    /// (default: scenarios/paper_step.toml).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    #[arg(long, value_name = "FILE", default_value = "out/delta_twin.fmu")]
    pub out: PathBuf,
    /// The FMU's shared library (default: libdelta_twin.so beside this binary, built by
    /// the same `cargo build --release`).
    #[arg(long, value_name = "FILE")]
    pub library: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

pub fn run(target: ExportTarget) -> Result<()> {
    let ExportTarget::Fmu(args) = target;
    let path = args.scenario.clone().unwrap_or_else(super::run::default_scenario);
    let scenario = Scenario::load(&path)?;
    let model = crate::model::DeltaModel::load(&scenario.model_path())?;
    crate::sim::closed_loop::check_plant(&model, &scenario)?;
    let library = match args.library.or_else(package::default_library) {
        Some(l) => l,
        None => return Err(Error::Input("no libdelta_twin.so beside this binary: build it with `cargo build --release`, or pass --library FILE".into())),
    };
    let summary = package::write_fmu(&scenario.model_path(), &PlantSettings::of(&scenario), &library, &args.out)?;
    if args.json {
        print_json(&summary);
    } else {
        println!("wrote {} (FMI {} co-simulation, {}, {} variables, physics step {} s, {:.1} MB)", summary.fmu.display(), summary.fmi_version, summary.platform, summary.variables, summary.physics_dt_s, summary.bytes as f64 / 1e6);
        println!("plant from {}; check it with `fmpy info {}`", path.display(), summary.fmu.display());
    }
    Ok(())
}
