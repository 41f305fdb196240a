//! `delta-twin run SCENARIO`: headless runs of every controller the scenario
//! compares, a comparison table (or JSON), an optional CSV time series and an optional
//! Rerun recording. The runs are the library's `Runner`; this adds the outputs.

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use crate::cli::{default_scenario, print_json};
use crate::outputs::csv::CsvRows;
use crate::outputs::machine_log::{self, MachineLogRows};
use crate::recording::{self, RerunObserver, RerunTarget};
use delta_twin_core::config::{same_file, Scenario};
use delta_twin_core::plant::DeltaPlant;
use delta_twin_core::sim::metrics::{AxisMetrics, JointMetrics};
use delta_twin_core::sim::{prepare, Frame, Observer, Observers, Runner, ScenarioReport};
use delta_twin_core::{DeltaModel, Error, Result};

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario file (default: scenarios/paper_step.toml).
    pub scenario: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
    /// Write the time series as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write each controller's run as a machine log (docs/twin-your-machine.md), which
    /// `replay` and `identify` read; several controllers get FILE-<kind>.csv.
    #[arg(long, value_name = "FILE.csv")]
    pub log: Option<PathBuf>,
    #[command(flatten)]
    pub recording: RerunArgs,
}

/// Where a Rerun recording goes: `run`'s and `serve`'s flags.
#[derive(Debug, Default, clap::Args)]
pub struct RerunArgs {
    /// Save a Rerun recording (.rrd).
    #[arg(long, value_name = "FILE.rrd", conflicts_with_all = ["spawn", "connect"])]
    pub rerun: Option<PathBuf>,
    /// Stream to a Rerun viewer started from PATH.
    #[arg(long, conflicts_with = "connect")]
    pub spawn: bool,
    /// Stream to a running Rerun viewer (default URL if none given).
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "")]
    pub connect: Option<String>,
}

impl RerunArgs {
    pub fn target(&self) -> Option<RerunTarget> {
        match (&self.rerun, self.spawn, &self.connect) {
            (Some(p), _, _) => Some(RerunTarget::Save(p.clone())),
            (None, true, _) => Some(RerunTarget::Spawn),
            (None, false, Some(url)) => Some(RerunTarget::Connect(Some(url.clone()).filter(|u| !u.is_empty()))),
            (None, false, None) => None,
        }
    }
}

impl RunArgs {
    /// What `cargo run --release` runs: the paper step, recorded to `target`.
    pub fn main_job(target: RerunTarget) -> Self {
        let RerunTarget::Save(path) = target else { unreachable!("the main job saves its recording") };
        RunArgs { scenario: None, json: false, csv: None, log: None, recording: RerunArgs { rerun: Some(path), ..RerunArgs::default() } }
    }

    fn rerun_target(&self) -> Option<RerunTarget> {
        self.recording.target()
    }
}

/// Ticks a progress bar with the simulated time.
struct Progress {
    bar: ProgressBar,
    count: usize,
}

impl Observer for Progress {
    fn observe(&mut self, _: &DeltaModel, _: &dyn DeltaPlant, frame: &Frame) {
        self.count += 1;
        if self.count.is_multiple_of(50) {
            self.bar.set_position((frame.t * 1000.0) as u64);
        }
    }
}

/// What a run writes besides its report.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub progress: bool,
    /// Overrides the scenario's `outputs.rerun`.
    pub rerun: Option<RerunTarget>,
    /// The CSV to write (the caller resolves it against `outputs.csv`).
    pub csv: Option<PathBuf>,
    /// Keep every frame in memory (for figures); off, memory stays flat.
    pub keep_frames: bool,
    /// The machine log to write (`run --log`).
    pub log: Option<PathBuf>,
}

/// A scenario's runs: the report, and each controller's frames if they were kept.
pub struct Runs {
    pub scenario: Scenario,
    pub report: ScenarioReport,
    /// Per controller, in `compare` order; empty unless `RunOptions::keep_frames`.
    pub frames: Vec<(String, Vec<Frame>)>,
}

impl Runs {
    pub fn frames(&self, controller: &str) -> &[Frame] {
        self.frames.iter().find(|(n, _)| *n == controller).map(|(_, f)| f.as_slice()).unwrap_or(&[])
    }
}

/// One controller's observers besides its metrics: what `options` asks for.
struct Outputs {
    frames: Vec<Frame>,
    csv: Option<CsvRows>,
    log: Option<MachineLogRows>,
    progress: Option<Progress>,
    live: Option<RerunObserver>,
}

impl Outputs {
    fn observers(&mut self, keep_frames: bool) -> Observers<'_> {
        let mut all: Observers<'_> = Vec::new();
        if keep_frames {
            all.push(&mut self.frames);
        }
        if let Some(c) = self.csv.as_mut() {
            all.push(c);
        }
        if let Some(l) = self.log.as_mut() {
            all.push(l);
        }
        if let Some(p) = self.progress.as_mut() {
            all.push(p);
        }
        if let Some(l) = self.live.as_mut() {
            all.push(l);
        }
        all
    }
}

/// Prepares and runs an already loaded (and possibly edited) scenario with `options`'
/// outputs. A run stopped early (the watchdog, the lamp, the user) still finishes its
/// outputs and reports; the caller decides with `ScenarioReport::check_complete`.
pub fn execute_scenario(mut scenario: Scenario, options: &RunOptions) -> Result<Runs> {
    let model = prepare(&mut scenario)?;
    let target = options.rerun.clone().or_else(|| scenario.outputs.rerun.clone().map(RerunTarget::Save));
    let names: Vec<&str> = scenario.compare.iter().map(|k| k.as_str()).collect();
    let rec = match &target {
        Some(t) => Some(recording::open(t, &scenario.display_name(), &names)?),
        None => None,
    };
    if let (Some(rec), Some(lamp)) = (&rec, &scenario.lamp) {
        recording::log_lamp(rec, &model, lamp)?;
    }
    let csv_every = ((1.0 / scenario.outputs.csv_rate_hz) / scenario.control_dt()).round().max(1.0) as usize;
    let bars = options.progress.then(MultiProgress::new);
    let mut outputs = Vec::new();
    for kind in &scenario.compare {
        let o = &scenario.outputs;
        outputs.push(Outputs {
            frames: Vec::new(),
            csv: options.csv.as_ref().map(|_| CsvRows::new(kind.as_str(), csv_every)).transpose()?,
            log: options.log.as_ref().map(|_| MachineLogRows::new(&model, &scenario)).transpose()?,
            progress: bars.as_ref().map(|m| Progress { bar: m.add(progress_bar(kind.as_str(), scenario.duration_s)), count: 0 }),
            live: rec
                .as_ref()
                .map(|r| RerunObserver::new(r, kind.as_str(), scenario.control.rate_hz, o.rerun_rate_hz, o.rerun_signals_rate_hz)),
        });
    }
    let report = Runner::new(&model, &scenario)
        .cancelled_by(crate::interrupt::token())
        .run_all(outputs.iter_mut().map(|o| o.observers(options.keep_frames)).collect())?;
    let mut frames = Vec::new();
    let mut csv_parts = Vec::new();
    for (kind, mut o) in scenario.compare.iter().zip(outputs) {
        if let Some(l) = o.live.as_mut() {
            l.flush();
            if let Some(e) = l.error() {
                return Err(Error::Runtime(format!("rerun logging failed: {e}")));
            }
        }
        if let Some(p) = &o.progress {
            p.bar.finish_and_clear();
        }
        frames.push((kind.clone(), o.frames));
        csv_parts.extend(o.csv);
        if let (Some(rows), Some(dest)) = (o.log, &options.log) {
            rows.finish(&machine_log::path_for(dest, kind.as_str(), scenario.compare.len()))?;
        }
    }
    if let (Some(rec), Some(t)) = (rec, &target) {
        recording::finish(rec, t)?;
    }
    if let Some(c) = &options.csv {
        crate::outputs::csv::assemble(c, csv_parts)?;
    }
    Ok(Runs { scenario, report, frames })
}

fn progress_bar(name: &str, duration_s: f64) -> ProgressBar {
    let b = ProgressBar::new((duration_s * 1000.0) as u64);
    b.set_style(ProgressStyle::with_template("{prefix:>10} [{bar:40}] {pos}/{len} ms sim ({elapsed})").unwrap().progress_chars("=> "));
    b.set_prefix(name.to_string());
    b
}

/// Refuses an output path that would overwrite the scenario or that is a folder.
fn check_output(flag: &str, out: &Path, scenario: &Path) -> Result<()> {
    if same_file(out, scenario) {
        return Err(Error::Input(format!("{flag} {}: the output would overwrite the scenario file", out.display())));
    }
    if out.is_dir() {
        return Err(Error::Input(format!("{flag} {}: is a directory; give a file path to write", out.display())));
    }
    Ok(())
}

pub fn run(args: RunArgs) -> Result<()> {
    let path = args.scenario.clone().unwrap_or_else(default_scenario);
    let target = args.rerun_target();
    if let Some(c) = &args.csv {
        check_output("--csv", c, &path)?;
    }
    if let Some(l) = &args.log {
        check_output("--log", l, &path)?;
    }
    if let Some(RerunTarget::Save(p)) = &target {
        check_output("--rerun", p, &path)?;
    }
    let progress = !args.json && std::io::stderr().is_terminal();
    let scenario = Scenario::load_with(&path, crate::cli::registry())?;
    let csv = args.csv.clone().or_else(|| scenario.outputs.csv.clone());
    let options = RunOptions { progress, rerun: target.clone(), csv: csv.clone(), keep_frames: false, log: args.log.clone() };
    let runs = execute_scenario(scenario, &options)?;
    if let Some(w) = &runs.report.accuracy_warning {
        eprintln!("warning: {}", w.text);
    }
    if let (Some(c), false) = (&csv, args.json) {
        println!("wrote {}", c.display());
    }
    if let (Some(l), false) = (&args.log, args.json) {
        for kind in &runs.scenario.compare {
            println!("wrote {}", machine_log::path_for(l, kind.as_str(), runs.scenario.compare.len()).display());
        }
    }
    if args.json {
        print_json(&runs.report);
    } else {
        print_table(&runs.report);
        let saved = match &target {
            Some(RerunTarget::Save(p)) => Some(p.clone()),
            _ => runs.scenario.outputs.rerun.clone(),
        };
        if let Some(p) = saved {
            println!("recording: {}   open it with `rerun {}` ({})", p.display(), p.display(), recording::VIEWER_INSTALL_HINT);
        }
    }
    runs.report.check_complete()
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| if x.abs() >= 100.0 { format!("{x:.1}") } else { format!("{x:.4}") })
}

pub fn print_table(r: &ScenarioReport) {
    // a run stopped early (an interrupt, the watchdog) says where: its metrics cover that much
    let stopped: Vec<String> = r
        .results
        .iter()
        .filter(|c| c.aborted.is_some())
        .map(|c| format!("{} stopped at t = {:.3} s", c.controller, c.simulated_s))
        .collect();
    match stopped.is_empty() {
        true => println!("scenario {} ({}), {} s simulated per controller", r.scenario, r.file, r.duration_s),
        false => println!(
            "scenario {} ({}), {} s asked per controller; {}: each column covers the time it simulated",
            r.scenario,
            r.file,
            r.duration_s,
            stopped.join(", ")
        ),
    }
    let names: Vec<&str> = r.results.iter().map(|c| c.controller.as_str()).collect();
    print!("{:<40}", "metric (work frame)");
    names.iter().for_each(|n| print!("{n:>14}"));
    println!();
    type Getter = fn(&AxisMetrics) -> Option<f64>;
    let rows: [(&str, Getter); 11] = [
        ("rise_time_s", |m| m.rise_time_s),
        ("settling_time_s", |m| m.settling_time_s),
        ("overshoot_pct", |m| m.overshoot_pct),
        ("overshoot_mm", |m| m.overshoot_mm),
        ("steady_state_error_mm", |m| m.steady_state_error_mm),
        ("iae_mm_s", |m| Some(m.iae)),
        ("rms_error_mm", |m| m.rms_error_mm),
        ("max_error_mm", |m| m.max_error_mm),
        ("physics_rms_error_mm", |m| m.physics_rms_error_mm),
        ("recovery_time_s", |m| m.recovery_time_s),
        ("peak_deviation_mm", |m| m.peak_deviation_mm),
    ];
    for axis in ["x", "y", "z"] {
        for (label, get) in rows {
            let metrics: Vec<&AxisMetrics> = r.results.iter().map(|c| &c.metrics.axes[axis]).collect();
            if metrics.iter().all(|m| get(m).is_none() && !m.is_never(label)) {
                continue;
            }
            print!("{:<40}", format!("{axis}.{label}"));
            // "never": it applies and was not reached; "-": it does not apply
            metrics.iter().for_each(|m| print!("{:>14}", if m.is_never(label) { "never".into() } else { fmt(get(m)) }));
            println!();
        }
    }
    type JointGetter = fn(&JointMetrics) -> f64;
    let joints: [(&str, JointGetter); 5] = [
        ("peak_current_a", |j| j.peak_current_a),
        ("peak_torque_nm", |j| j.peak_torque_nm),
        ("saturation_time_s", |j| j.saturation_time_s),
        ("peak_gear_torque_nm", |j| j.peak_gear_torque_nm),
        ("gear_peak_over_intermittent", |j| j.gear_peak_over_intermittent.unwrap_or(f64::NAN)),
    ];
    for (label, get) in joints {
        print!("{:<40}", format!("joints.max_{label}"));
        r.results.iter().for_each(|c| print!("{:>14}", fmt(Some(c.metrics.joints.iter().map(get).fold(0.0, f64::max)))));
        println!();
    }
    print!("{:<40}", "max_closure_error_mm");
    r.results.iter().for_each(|c| print!("{:>14}", fmt(c.metrics.max_closure_error_mm)));
    println!();
    if r.results.iter().any(|c| c.metrics.min_clearance_mm.is_some()) {
        print!("{:<40}", "min_clearance_mm");
        r.results.iter().for_each(|c| print!("{:>14}", fmt(c.metrics.min_clearance_mm)));
        println!();
    }
    println!("real-time factor {:.1} (simulated seconds of all controllers per wall-clock second)", r.real_time_factor);
}
