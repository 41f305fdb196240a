//! The command line: arguments and the dispatch to one command each. The work is done
//! by the library (`delta-twin-core`); each command wires its inputs to it and prints.

use clap::{CommandFactory, FromArgMatches, Subcommand};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::bench::BenchCommand;
use crate::commands::{calibrate, export, fuzzy, identify, kin, model, replay, report, run, serve, sweep, tune, validate};
use crate::recording::RerunTarget;
use delta_twin_core::control::Registry;
use delta_twin_core::plant::{Engine, Formulation, GearCoupling, PhysicsConfig};
use delta_twin_core::{DeltaModel, Error, Result};

#[derive(Debug, clap::Parser)]
#[command(name = "delta-twin", version, about = "Physics digital twin of a Delta cleaning robot (rapier + DC motors + fuzzy PID)")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Analytic kinematics of the model (positions in mm, angles in degrees).
    Kin {
        #[command(subcommand)]
        op: kin::KinOp,
    },
    /// Run a scenario headlessly with every controller it compares.
    Run(run::RunArgs),
    /// The twin of one machine: design an excitation experiment, identify `[plant]` from its logs.
    Identify(identify::IdentifyArgs),
    /// Replay a machine's log on the twin (the digital shadow): where the two part.
    Replay(replay::ReplayArgs),
    /// Serve the twin as a machine: OPC UA (OPC 40010-1, PLCopen group blocks), in real
    /// time or in lockstep (docs/commissioning.md).
    Serve(serve::ServeArgs),
    /// Run the paper's three experiments; write figures and report.md.
    Report {
        /// Output folder (default: out/report).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        studies: crate::commands::results::StudyArgs,
    },
    /// Speed and memory of the twin: `bench` (speed: the paper step, rerun off and on,
    /// beside the baseline plant), `bench memory`, `bench sweep`, `bench tune`, `bench fmu`.
    #[command(args_conflicts_with_subcommands = true)]
    Bench {
        #[command(subcommand)]
        mode: Option<BenchCommand>,
        #[command(flatten)]
        speed: crate::bench::SpeedArgs,
    },
    /// Monte Carlo robustness study: draw plants from `[uncertainty]`, judge by `[goals]`.
    Sweep(sweep::SweepArgs),
    /// Tune one controller's parameters (CMA-ES) on a `[tuning]` cost with a fixed budget.
    Tune(tune::TuneArgs),
    /// Identify the machine's geometric errors from a simulated measurement campaign (`[calibration]`).
    Calibrate(calibrate::CalibrateArgs),
    /// Package the twin for other tools: `export fmu` writes an FMI co-simulation FMU.
    Export {
        #[command(subcommand)]
        target: export::ExportTarget,
    },
    /// The fuzzy rule base: evaluate it or draw its control surfaces.
    Fuzzy {
        #[command(subcommand)]
        op: fuzzy::FuzzyOp,
    },
    /// Check the analytic kinematics and statics against the physics.
    Validate {
        #[command(flatten)]
        common: CommonArgs,
        /// Poses per check (at least 50).
        #[arg(long, default_value_t = 56)]
        points: usize,
        /// First search the substeps x PGS grid for the cheapest setting that keeps the
        /// fast move's closure within 10 µm on this model, then validate at it.
        #[arg(long)]
        search: bool,
        #[command(flatten)]
        solver: SolverArgs,
    },
    /// Print the model summary and the home-pose kinematics; `model new DESIGN.toml`
    /// makes a model from a design file.
    #[command(args_conflicts_with_subcommands = true)]
    Model {
        #[command(subcommand)]
        op: Option<ModelOp>,
        #[command(flatten)]
        common: CommonArgs,
    },
}

#[derive(Debug, clap::Subcommand)]
pub enum ModelOp {
    /// A Delta from its design file: the URDF, starter scenarios on the solver setting the
    /// search picks for it, and a sizing report (docs/your-own-delta.md).
    New(crate::commands::model_new::NewArgs),
}

/// A value of a library enum by its scenario-file name (`"analytic"`, `"multibody"`,
/// `"lhs"`, …): one parser for every such flag, from the enums' own serde names.
pub fn by_name<T: serde::de::DeserializeOwned>(text: &str) -> std::result::Result<T, String> {
    T::deserialize(toml::Value::String(text.to_string())).map_err(|e| e.to_string())
}

/// Overrides of the physics solver settings (defaults: `PhysicsConfig::default()`).
#[derive(Debug, clap::Args, Clone)]
pub struct SolverArgs {
    /// Physics time step (s).
    #[arg(long)]
    pub dt_s: Option<f64>,
    /// Solver substeps per step.
    #[arg(long)]
    pub substeps: Option<usize>,
    /// PGS iterations per substep.
    #[arg(long)]
    pub pgs_iterations: Option<usize>,
    /// Tree joints as impulse joints or as a multibody (closures stay impulse joints).
    #[arg(long, value_name = "impulse|multibody", value_parser = by_name::<Formulation>)]
    pub formulation: Option<Formulation>,
    /// Carry links on fixed joints in their parent's body (default true).
    #[arg(long, value_name = "BOOL")]
    pub merge_fixed_links: Option<bool>,
    /// rapier's stabilization iterations per substep (default 0).
    #[arg(long)]
    pub stabilization_iterations: Option<usize>,
    /// Warm-start the joint impulses (default false: inert in rapier 0.36).
    #[arg(long, value_name = "BOOL")]
    pub warmstart: Option<bool>,
    /// The mechanism's simulator: rapier (the truth) or the analytic surrogate.
    #[arg(long, value_name = "rapier|analytic", value_parser = by_name::<Engine>)]
    pub engine: Option<Engine>,
    /// How each gear's contact couples to the mechanism (default multirate).
    #[arg(long, value_name = "multirate|held", value_parser = by_name::<GearCoupling>)]
    pub gear_coupling: Option<GearCoupling>,
    /// rapier's substeps in a step with a gear's impact (default 16).
    #[arg(long)]
    pub impact_substeps: Option<usize>,
}

impl SolverArgs {
    pub fn physics(&self) -> Result<PhysicsConfig> {
        let mut p = PhysicsConfig::default();
        p.dt_s = self.dt_s.unwrap_or(p.dt_s);
        p.substeps = self.substeps.unwrap_or(p.substeps);
        p.pgs_iterations = self.pgs_iterations.unwrap_or(p.pgs_iterations);
        p.formulation = self.formulation.unwrap_or(p.formulation);
        p.merge_fixed_links = self.merge_fixed_links.unwrap_or(p.merge_fixed_links);
        p.stabilization_iterations = self.stabilization_iterations.unwrap_or(p.stabilization_iterations);
        p.warmstart = self.warmstart.unwrap_or(p.warmstart);
        p.engine = self.engine.unwrap_or(p.engine);
        p.gear_coupling = self.gear_coupling.unwrap_or(p.gear_coupling);
        p.impact_substeps = self.impact_substeps.unwrap_or(p.impact_substeps);
        p.validate().map_err(|(k, r)| Error::Input(format!("--{}: {r}", k.replace('_', "-"))))?;
        Ok(p)
    }
}

#[derive(Debug, clap::Args, Clone)]
pub struct CommonArgs {
    /// URDF model file (default: models/delta.urdf).
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

impl CommonArgs {
    pub fn model_path(&self) -> PathBuf {
        self.model.clone().unwrap_or_else(default_model)
    }

    pub fn load_model(&self) -> Result<DeltaModel> {
        DeltaModel::load(&self.model_path())
    }
}

/// A shipped file (a scenario, the model) below the current folder, or below this
/// repository when the binary runs from elsewhere (tests, benches, an installed copy).
pub fn shipped(relative: &str) -> PathBuf {
    let local = PathBuf::from(relative);
    if local.exists() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
    }
}

/// A path as a report names it: relative to the repository when it lies inside it, so
/// that a report says the same on every machine; otherwise as given.
pub fn repo_relative(path: &Path) -> String {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    match (path.canonicalize(), repo.canonicalize()) {
        (Ok(p), Ok(r)) => p.strip_prefix(&r).map_or_else(|_| path.display().to_string(), |rel| rel.display().to_string()),
        _ => path.display().to_string(),
    }
}

/// The scenario `cargo run --release` runs.
pub fn default_scenario() -> PathBuf {
    shipped("scenarios/paper_step.toml")
}

/// The folder of the shipped scenarios.
pub fn scenarios_dir() -> PathBuf {
    shipped("scenarios")
}

pub fn default_model() -> PathBuf {
    shipped(delta_twin_core::DEFAULT_MODEL)
}

/// The controller kinds every command loads scenarios with: set once by `main_with`.
static REGISTRY: OnceLock<Registry> = OnceLock::new();

pub fn set_registry(registry: Registry) {
    // a second call keeps the first: one process, one set of kinds
    let _ = REGISTRY.set(registry);
}

/// The kinds scenarios may name (the built-in ones unless `main_with` was given others).
pub fn registry() -> &'static Registry {
    REGISTRY.get_or_init(Registry::builtin)
}

/// The process's arguments, the help listing the registry's controller kinds.
pub fn parse() -> Cli {
    let kinds: String =
        registry().kinds().iter().filter_map(|k| registry().get(k)).map(|s| format!("\n  {:<16} {}", s.kind, s.summary)).collect();
    let listing = format!("Controller kinds (a `[controller.NAME]` table or `compare` entry names one):{kinds}");
    let command = Cli::command()
        .after_help(listing.clone())
        .mut_subcommand("run", |c| c.after_help(listing.clone()))
        .mut_subcommand("tune", |c| c.after_help(listing.clone()));
    let matches = command.get_matches();
    Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
}

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None => {
            model::run(&CommonArgs { model: None, json: false })?;
            println!();
            let recording = crate::recording::default_recording("paper_step");
            run::run(run::RunArgs::main_job(RerunTarget::Save(recording)))
        }
        Some(Command::Run(args)) => run::run(args),
        Some(Command::Serve(args)) => serve::run(args),
        Some(Command::Replay(args)) => replay::run(args),
        Some(Command::Identify(args)) => identify::run(args),
        Some(Command::Report { out, json, studies }) => report::run(out, json, &studies),
        Some(Command::Bench { mode, speed }) => crate::bench::run(mode, speed),
        Some(Command::Kin { op }) => kin::run(op),
        Some(Command::Sweep(args)) => sweep::run(args),
        Some(Command::Tune(args)) => tune::run(args),
        Some(Command::Calibrate(args)) => calibrate::run(args),
        Some(Command::Fuzzy { op }) => fuzzy::run(op),
        Some(Command::Export { target }) => export::run(target),
        Some(Command::Model { op: Some(ModelOp::New(args)), .. }) => crate::commands::model_new::run(args),
        Some(Command::Model { op: None, common }) => model::run(&common),
        Some(Command::Validate { common, points, search, solver }) => validate::run(&common, points, search, &solver),
    }
}

/// Prints a serializable value as one JSON document.
pub fn print_json<T: serde::Serialize>(value: &T) {
    println!("{}", serde_json::to_string_pretty(value).expect("results serialize"));
}
