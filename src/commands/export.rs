//! `delta-twin export fmu`: packs the twin as an FMI 2.0 co-simulation FMU: the FMU
//! crate's shared library, the description and resources of `delta_twin_core::fmi`.
//! This reads the scenario, finds the library, writes the archive and prints.

use std::path::PathBuf;

use crate::cli::print_json;
use crate::outputs::fmu_archive as package;
use delta_twin_core::config::Scenario;
use delta_twin_core::{Error, Result};

#[derive(Debug, clap::Subcommand)]
pub enum ExportTarget {
    /// An FMI 2.0 co-simulation FMU (linux64) of the plant: motors, physics, encoders.
    Fmu(FmuArgs),
}

#[derive(Debug, clap::Args)]
pub struct FmuArgs {
    /// Scenario whose model (and its model_calibration, for the FK outputs), [physics], [sensors], [plant] and payload_kg the FMU runs
    /// (default: scenarios/paper_step.toml).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    #[arg(long, value_name = "FILE", default_value = "out/delta_twin.fmu")]
    pub out: PathBuf,
    /// The FMU's shared library (default: libdelta_twin.so beside this binary, built by
    /// `cargo build --release -p delta-twin-fmu`).
    #[arg(long, value_name = "FILE")]
    pub library: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

pub fn run(target: ExportTarget) -> Result<()> {
    let ExportTarget::Fmu(args) = target;
    let path = args.scenario.clone().unwrap_or_else(crate::cli::default_scenario);
    let scenario = Scenario::load_with(&path, crate::cli::registry())?;
    let model = scenario.load_model()?;
    delta_twin_core::sim::check_plant(&model, &scenario)?;
    crate::outputs::atomic::check_destination(&args.out)?;
    let library = match args.library.or_else(package::default_library) {
        Some(l) => l,
        None => return Err(Error::Input("no libdelta_twin.so beside this binary: build the FMU library with `cargo build --release -p delta-twin-fmu`, or pass --library FILE".into())),
    };
    let summary = package::write_fmu(
        &scenario.model_path(),
        scenario.calibration_path().as_deref(),
        &scenario.plant_settings(),
        &library,
        &args.out,
    )?;
    if args.json {
        print_json(&summary);
    } else {
        println!(
            "wrote {} (FMI {} co-simulation, {}, {} variables, physics step {} s, {:.1} MB)",
            summary.fmu.display(),
            summary.fmi_version,
            summary.platform,
            summary.variables,
            summary.physics_dt_s,
            summary.bytes as f64 / 1e6
        );
        println!("plant from {}; check it with `fmpy info {}`", path.display(), summary.fmu.display());
    }
    Ok(())
}
