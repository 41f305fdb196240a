//! Command-line interface: argument parsing and printing. The work is done by the
//! library modules; each command here only wires inputs to them and prints.

pub mod bench;
pub mod bench_fmu;
pub mod bench_memory;
pub mod bench_studies;
pub mod export;
pub mod fuzzy;
pub mod kin;
pub mod report;
pub mod run;
pub mod summary;
pub mod sweep;
pub mod tune;
pub mod validate;

use clap::{Parser, Subcommand};
use std::path::PathBuf;

use crate::error::Result;
use crate::telemetry::rerun_sink::RerunTarget;

#[derive(Debug, Parser)]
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
    Run {
        /// Scenario file (default: scenarios/paper_step.toml).
        scenario: Option<PathBuf>,
        #[arg(long)]
        json: bool,
        /// Write the time series as CSV.
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
        /// Save a Rerun recording (.rrd).
        #[arg(long, value_name = "FILE.rrd", conflicts_with_all = ["spawn", "connect"])]
        rerun: Option<PathBuf>,
        /// Stream to a Rerun viewer started from PATH.
        #[arg(long, conflicts_with = "connect")]
        spawn: bool,
        /// Stream to a running Rerun viewer (default URL if none given).
        #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "")]
        connect: Option<String>,
    },
    /// Run the paper's three experiments; write figures and report.md.
    Report {
        /// Output folder (default: out/report).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// Speed of the twin: the paper step with fuzzy PID, rerun off and on, beside the
    /// baseline plant; or, with --memory, the peak memory of a long run.
    Bench {
        /// Runs of each; the fastest counts.
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Measure the peak RSS of a long cleaning run (no outputs, then CSV) instead.
        #[arg(long)]
        memory: bool,
        /// Simulated seconds of the --memory run.
        #[arg(long, default_value_t = 3600.0)]
        memory_duration_s: f64,
        /// Measure a sweep's throughput on one job and on every core, and a large sweep's peak RSS, instead.
        #[arg(long, conflicts_with = "memory")]
        sweep: bool,
        /// Samples of the --sweep throughput runs.
        #[arg(long, default_value_t = 16)]
        sweep_samples: usize,
        /// Samples of the --sweep memory run.
        #[arg(long, default_value_t = 200)]
        sweep_large_samples: usize,
        /// Time the shipped tune of each controller instead (target: 90 s each at budget 200).
        #[arg(long, conflicts_with_all = ["memory", "sweep"])]
        tune: bool,
        /// Evaluations of the --tune runs.
        #[arg(long, default_value_t = 200)]
        tune_budget: usize,
        /// Measure the FMU layer instead: the plant session stepped directly and through the C API.
        #[arg(long, conflicts_with_all = ["memory", "sweep", "tune"])]
        fmu: bool,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        solver: SolverArgs,
    },
    /// Monte Carlo robustness study: draw plants from `[uncertainty]`, judge by `[goals]`.
    Sweep(sweep::SweepArgs),
    /// Tune one controller's parameters (CMA-ES) on a `[tuning]` cost with a fixed budget.
    Tune(tune::TuneArgs),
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
        #[command(flatten)]
        solver: SolverArgs,
    },
    /// Print the model summary and the home-pose kinematics.
    Model {
        #[command(flatten)]
        common: CommonArgs,
    },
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
    #[arg(long, value_enum)]
    pub formulation: Option<crate::plant::Formulation>,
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
    #[arg(long, value_enum)]
    pub engine: Option<crate::plant::Engine>,
}

impl SolverArgs {
    pub fn physics(&self) -> Result<crate::plant::PhysicsConfig> {
        let mut p = crate::plant::PhysicsConfig::default();
        p.dt_s = self.dt_s.unwrap_or(p.dt_s);
        p.substeps = self.substeps.unwrap_or(p.substeps);
        p.pgs_iterations = self.pgs_iterations.unwrap_or(p.pgs_iterations);
        p.formulation = self.formulation.unwrap_or(p.formulation);
        p.merge_fixed_links = self.merge_fixed_links.unwrap_or(p.merge_fixed_links);
        p.stabilization_iterations = self.stabilization_iterations.unwrap_or(p.stabilization_iterations);
        p.warmstart = self.warmstart.unwrap_or(p.warmstart);
        p.engine = self.engine.unwrap_or(p.engine);
        p.validate().map_err(|(k, r)| crate::error::Error::Input(format!("--{}: {r}", k.replace('_', "-"))))?;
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
        self.model.clone().unwrap_or_else(crate::model::DeltaModel::default_path)
    }

    pub fn load_model(&self) -> Result<crate::model::DeltaModel> {
        crate::model::DeltaModel::load(&self.model_path())
    }
}

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None => {
            summary::run(&CommonArgs { model: None, json: false })?;
            println!();
            let recording = crate::telemetry::rerun_sink::default_recording("paper_step");
            run::run(None, false, None, Some(RerunTarget::Save(recording)))
        }
        Some(Command::Run { scenario, json, csv, rerun, spawn, connect }) => {
            let target = match (rerun, spawn, connect) {
                (Some(p), _, _) => Some(RerunTarget::Save(p)),
                (None, true, _) => Some(RerunTarget::Spawn),
                (None, false, Some(url)) => Some(RerunTarget::Connect(Some(url).filter(|u| !u.is_empty()))),
                (None, false, None) => None,
            };
            run::run(scenario, json, csv, target)
        }
        Some(Command::Report { out, json }) => report::run(out, json),
        Some(Command::Bench { memory: true, memory_duration_s, json, .. }) => bench::run_memory(memory_duration_s, json),
        Some(Command::Bench { sweep: true, sweep_samples, sweep_large_samples, json, .. }) => bench::run_sweep(sweep_samples, sweep_large_samples, json),
        Some(Command::Bench { tune: true, tune_budget, json, .. }) => bench::run_tune(tune_budget, json),
        Some(Command::Bench { fmu: true, repeats, json, .. }) => bench::run_fmu(repeats, json),
        Some(Command::Bench { repeats, json, solver, .. }) => bench::run(repeats, json, &solver),
        Some(Command::Kin { op }) => kin::run(op),
        Some(Command::Sweep(args)) => sweep::run(args),
        Some(Command::Tune(args)) => tune::run(args),
        Some(Command::Fuzzy { op }) => fuzzy::run(op),
        Some(Command::Export { target }) => export::run(target),
        Some(Command::Model { common }) => summary::run(&common),
        Some(Command::Validate { common, points, solver }) => validate::run(&common, points, &solver),
    }
}

/// Prints a serializable value as one JSON document.
pub fn print_json<T: serde::Serialize>(value: &T) {
    println!("{}", serde_json::to_string_pretty(value).expect("results serialize"));
}
