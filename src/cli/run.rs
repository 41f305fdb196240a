//! `delta-twin run SCENARIO`: headless runs of every controller the scenario
//! compares, a comparison table (or JSON), and an optional CSV time series.

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use serde::Serialize;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use super::print_json;
use crate::error::{Error, Result};
use crate::metrics::{self, RunMetrics};
use crate::model::DeltaModel;
use crate::plant::MechanismPlant;
use crate::scenario::config::same_file;
use crate::scenario::{ControllerKind, Scenario};
use crate::sim::{self, closed_loop, Fanout, Frame, Observer};
use crate::telemetry::rerun_sink::{self, RerunObserver, RerunTarget};

/// The scenario `cargo run --release` runs.
pub const DEFAULT_SCENARIO: &str = "scenarios/paper_step.toml";

#[derive(Debug, Serialize)]
pub struct ControllerResult {
    pub controller: &'static str,
    #[serde(flatten)]
    pub metrics: RunMetrics,
    pub aborted: Option<String>,
    pub physics_steps: u64,
    pub wall_s: f64,
    pub physics_wall_s: f64,
}

#[derive(Debug, Serialize)]
pub struct RunReport {
    pub scenario: String,
    pub file: String,
    pub duration_s: f64,
    pub results: Vec<ControllerResult>,
    /// Simulated seconds of all controllers per wall-clock second (they run in parallel).
    pub real_time_factor: f64,
    pub max_closure_error_mm: f64,
}

impl RunReport {
    /// Err (a run-time failure) when a controller's run stopped early, with its diagnosis.
    pub fn check_complete(&self) -> Result<()> {
        match self.results.iter().find(|r| r.aborted.is_some()) {
            Some(r) => Err(Error::Runtime(format!("{}: {}", r.controller, r.aborted.as_deref().unwrap_or_default()))),
            None => Ok(()),
        }
    }
}

/// Records every frame and ticks a progress bar.
struct Recorder {
    frames: Vec<Frame>,
    bar: Option<ProgressBar>,
}

impl Observer for Recorder {
    fn observe(&mut self, _: &DeltaModel, _: &MechanismPlant, frame: &Frame) {
        self.frames.push(*frame);
        if let Some(b) = &self.bar {
            if self.frames.len() % 50 == 0 {
                b.set_position((frame.t * 1000.0) as u64);
            }
        }
    }
}

pub struct Runs {
    pub scenario: Scenario,
    pub model: DeltaModel,
    pub report: RunReport,
    pub frames: Vec<(&'static str, Vec<Frame>)>,
}

/// Loads, checks and runs a scenario; the frames are kept for outputs.
pub fn execute(path: &Path, progress: bool) -> Result<Runs> {
    execute_scenario(Scenario::load(path)?, progress, None)
}

/// Runs an already loaded (and possibly edited) scenario.
pub fn execute_scenario(mut scenario: Scenario, progress: bool, rerun_target: Option<&RerunTarget>) -> Result<Runs> {
    scenario.validate()?;
    let path = scenario.source.clone();
    let path = path.as_path();
    let model = DeltaModel::load(&scenario.model_path())?;
    scenario.trajectory.set_tool_offset(model.geometry.tool_offset(&model.mechanism));
    closed_loop::check_reachability(&model, &scenario)?;
    let target = rerun_target.cloned().or_else(|| scenario.outputs.rerun.clone().map(RerunTarget::Save));
    let names: Vec<&str> = scenario.compare.iter().map(|k| k.name()).collect();
    let recording = match &target {
        Some(t) => Some(rerun_sink::open(t, &scenario.display_name(), &names)?),
        None => None,
    };
    if let (Some(rec), Some(lamp)) = (&recording, &scenario.lamp) {
        rerun_sink::log_lamp(rec, &model, lamp)?;
    }
    // the controllers' runs are independent: one thread each (the machine has 2 cores)
    let bars = progress.then(MultiProgress::new);
    let started = std::time::Instant::now();
    let outcomes: Vec<Result<(ControllerResult, Vec<Frame>)>> = std::thread::scope(|threads| {
        let running: Vec<_> = scenario
            .compare
            .iter()
            .map(|&kind| {
                let bar = bars.as_ref().map(|m| m.add(progress_bar(kind.name(), scenario.duration_s)));
                let (model, scenario, recording) = (&model, &scenario, recording.as_ref());
                threads.spawn(move || run_controller(model, scenario, kind, bar, recording))
            })
            .collect();
        running.into_iter().map(|t| t.join().unwrap_or_else(|_| Err(Error::Runtime("a controller's run panicked".into())))).collect()
    });
    let mut results = Vec::new();
    let mut frames_out = Vec::new();
    let elapsed_s = started.elapsed().as_secs_f64();
    let (mut sim_s, mut closure) = (0.0, 0.0f64);
    for outcome in outcomes {
        let (result, frames) = outcome?;
        sim_s += frames.last().map_or(0.0, |f| f.t);
        closure = closure.max(result.metrics.max_closure_error_mm);
        frames_out.push((result.controller, frames));
        results.push(result);
    }
    if let (Some(rec), Some(t)) = (recording, &target) {
        rerun_sink::finish(rec, t)?;
    }
    let report = RunReport {
        scenario: scenario.display_name(),
        file: path.display().to_string(),
        duration_s: scenario.duration_s,
        results,
        real_time_factor: if elapsed_s > 0.0 { sim_s / elapsed_s } else { 0.0 },
        max_closure_error_mm: closure,
    };
    Ok(Runs { scenario, model, report, frames: frames_out })
}

fn progress_bar(name: &str, duration_s: f64) -> ProgressBar {
    let b = ProgressBar::new((duration_s * 1000.0) as u64);
    b.set_style(ProgressStyle::with_template("{prefix:>10} [{bar:40}] {pos}/{len} ms sim ({elapsed})").unwrap().progress_chars("=> "));
    b.set_prefix(name.to_string());
    b
}

/// One controller's closed-loop run, recorded (and streamed to rerun when asked), with its metrics.
fn run_controller(
    model: &DeltaModel,
    scenario: &Scenario,
    kind: ControllerKind,
    bar: Option<ProgressBar>,
    recording: Option<&rerun::RecordingStream>,
) -> Result<(ControllerResult, Vec<Frame>)> {
    let mut rec = Recorder { frames: Vec::new(), bar };
    let mut live = recording.map(|r| RerunObserver::new(r, kind.name(), scenario.control.rate_hz, scenario.outputs.rerun_rate_hz));
    let outcome = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut rec];
        if let Some(l) = live.as_mut() {
            observers.push(l);
        }
        sim::run(model, scenario, kind, &mut Fanout(observers))?
    };
    if let Some(l) = live.as_mut() {
        l.flush();
        if let Some(e) = l.error() {
            return Err(Error::Runtime(format!("rerun logging failed: {e}")));
        }
    }
    if let Some(b) = &rec.bar {
        b.finish_and_clear();
    }
    let m = metrics::compute(scenario, &rec.frames);
    let result = ControllerResult {
        controller: kind.name(),
        metrics: m,
        aborted: outcome.aborted,
        physics_steps: outcome.physics_steps,
        wall_s: outcome.wall_s,
        physics_wall_s: outcome.physics_wall_s,
    };
    Ok((result, rec.frames))
}

pub fn run(scenario: Option<PathBuf>, json: bool, csv: Option<PathBuf>, rerun_target: Option<RerunTarget>) -> Result<()> {
    let path = scenario.unwrap_or_else(default_scenario);
    let outputs = [("--csv", csv.as_ref()), ("--rerun", match &rerun_target { Some(RerunTarget::Save(p)) => Some(p), _ => None })];
    for (flag, out) in outputs {
        if let Some(o) = out.filter(|o| same_file(o, &path)) {
            return Err(Error::Input(format!("{flag} {}: the output would overwrite the scenario file", o.display())));
        }
    }
    let progress = !json && std::io::stderr().is_terminal();
    let runs = execute_scenario(Scenario::load(&path)?, progress, rerun_target.as_ref())?;
    if let Some(c) = csv.as_ref().or(runs.scenario.outputs.csv.as_ref()) {
        let every = ((1.0 / runs.scenario.outputs.csv_rate_hz) / runs.scenario.control_dt()).round().max(1.0) as usize;
        let series: Vec<(&str, &[Frame])> = runs.frames.iter().map(|(n, f)| (*n, f.as_slice())).collect();
        crate::telemetry::csv::write(c, &series, every)?;
        if !json {
            println!("wrote {}", c.display());
        }
    }
    if json {
        print_json(&runs.report);
    } else {
        print_table(&runs.report);
        let saved = match &rerun_target {
            Some(RerunTarget::Save(p)) => Some(p.clone()),
            _ => runs.scenario.outputs.rerun.clone(),
        };
        if let Some(p) = saved {
            println!("recording: {}   open it with `rerun {}` ({})", p.display(), p.display(), rerun_sink::VIEWER_INSTALL_HINT);
        }
    }
    runs.report.check_complete()
}

pub fn default_scenario() -> PathBuf {
    let local = PathBuf::from(DEFAULT_SCENARIO);
    if local.exists() { local } else { Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_SCENARIO) }
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| if x.abs() >= 100.0 { format!("{x:.1}") } else { format!("{x:.4}") })
}

pub fn print_table(r: &RunReport) {
    println!("scenario {} ({}), {} s simulated per controller", r.scenario, r.file, r.duration_s);
    let names: Vec<&str> = r.results.iter().map(|c| c.controller).collect();
    print!("{:<28}", "metric (work frame)");
    names.iter().for_each(|n| print!("{n:>14}"));
    println!();
    type Getter = fn(&metrics::AxisMetrics) -> Option<f64>;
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
            let vals: Vec<Option<f64>> = r.results.iter().map(|c| get(&c.metrics.axes[axis])).collect();
            if vals.iter().all(|v| v.is_none()) {
                continue;
            }
            print!("{:<28}", format!("{axis}.{label}"));
            vals.iter().for_each(|v| print!("{:>14}", fmt(*v)));
            println!();
        }
    }
    for (label, get) in [
        ("peak_current_a", (|j: &metrics::JointMetrics| j.peak_current_a) as fn(&metrics::JointMetrics) -> f64),
        ("peak_torque_nm", |j| j.peak_torque_nm),
        ("saturation_time_s", |j| j.saturation_time_s),
    ] {
        print!("{:<28}", format!("joints.max_{label}"));
        r.results.iter().for_each(|c| print!("{:>14}", fmt(Some(c.metrics.joints.iter().map(get).fold(0.0, f64::max)))));
        println!();
    }
    print!("{:<28}", "max_closure_error_mm");
    r.results.iter().for_each(|c| print!("{:>14}", fmt(Some(c.metrics.max_closure_error_mm))));
    println!();
    if r.results.iter().any(|c| c.metrics.min_clearance_mm.is_some()) {
        print!("{:<28}", "min_clearance_mm");
        r.results.iter().for_each(|c| print!("{:>14}", fmt(c.metrics.min_clearance_mm)));
        println!();
    }
    println!("real-time factor {:.1} (simulated seconds of all controllers per wall-clock second)", r.real_time_factor);
}
