//! The library runner: what every command that runs a scenario shares. `prepare`
//! checks a scenario against its model; a `Runner` runs its controllers on the one
//! closed loop, each with the caller's observers, records the metrics and returns the
//! report. `run`, `sweep`, `tune`, `report`, the tests and a user's program all run
//! scenarios through it, so the prepare-record-finish sequence is written once.
//!
//! ```
//! use delta_twin_core::config::Scenario;
//! use delta_twin_core::sim::{prepare, Runner};
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper_step.toml");
//! let mut scenario = Scenario::load(path.as_ref())?;
//! scenario.duration_s = 0.5;
//! let model = prepare(&mut scenario)?;
//! let report = Runner::new(&model, &scenario).run_all(Vec::new())?;
//! assert_eq!(report.results.len(), 2); // pid and fuzzy_pid, side by side
//! assert!(report.results[0].metrics.physics_axes["z"].iae > 0.0);
//! # Ok::<(), delta_twin_core::Error>(())
//! ```

use serde::Serialize;

use super::cancel::CancelToken;
use super::closed_loop;
use super::frame::{Fanout, Observer};
use super::metrics::{MetricsRecorder, RunMetrics};
use crate::config::Scenario;
use crate::error::{Error, Result};
use crate::model::DeltaModel;
use crate::plant::TruePlant;

/// Validates `scenario`, loads its model, places the trajectory at the model's tool
/// and checks that every reference point is reachable and the `[plant]` possible.
/// Returns the model the runs use.
pub fn prepare(scenario: &mut Scenario) -> Result<DeltaModel> {
    prepare_unlocated(scenario).map_err(|e| scenario.located(e))
}

fn prepare_unlocated(scenario: &mut Scenario) -> Result<DeltaModel> {
    scenario.validate()?;
    let model = scenario.load_model()?;
    scenario.trajectory.set_tool_offset(model.geometry.tool_offset(&model.mechanism));
    check_reachability(&model, scenario)?;
    check_plant(&model, scenario)?;
    Ok(model)
}

/// Checks the `[plant]` deviations (their ranges, then against the model) and the
/// `[sensors]` against the model; names the key. Every run passes it, so a plant a study
/// drew meets the checks a scenario's own does.
pub fn check_plant(model: &DeltaModel, s: &Scenario) -> Result<()> {
    let plant = s.plant.validate().and_then(|()| TruePlant::check(model, &s.plant)).map_err(|(k, r)| (format!("plant.{k}"), r));
    let sensors = || TruePlant::check_sensors(model, &s.sensors).map_err(|(k, r)| (format!("sensors.{k}"), r));
    plant.and_then(|()| sensors()).map_err(|(key, reason)| Error::Scenario { file: s.source.clone(), location: String::new(), key, reason })
}

/// Checks that every reference point of the scenario is reachable; names the first bad one.
pub fn check_reachability(model: &DeltaModel, s: &Scenario) -> Result<()> {
    let kin = &model.kinematics;
    let dt = s.control_dt();
    let n = (s.duration_s / dt).ceil() as usize;
    let mut last: Option<nalgebra::Vector3<f64>> = None;
    for k in 0..=n {
        let t = k as f64 * dt;
        let p = kin.work_to_base(s.trajectory.sample(t).position);
        // a reference that holds still is checked once
        if last == Some(p) {
            continue;
        }
        last = Some(p);
        if let Err(e) = crate::kinematics::check_point(kin, &model.geometry, &p, f64::INFINITY) {
            let w = s.trajectory.sample(t).position * 1e3;
            return Err(Error::Scenario {
                file: s.source.clone(),
                location: String::new(),
                key: "trajectory".into(),
                reason: format!("unreachable at t = {t:.3} s, work-frame point ({:.3}, {:.3}, {:.3}) mm: {e}", w.x, w.y, w.z),
            });
        }
    }
    Ok(())
}

/// One controller's run.
#[derive(Debug, Clone, Serialize)]
pub struct ControllerReport {
    pub controller: String,
    #[serde(flatten)]
    pub metrics: RunMetrics,
    pub aborted: Option<String>,
    pub physics_steps: u64,
    pub wall_s: f64,
    pub physics_wall_s: f64,
    /// The time of the last control sample (s): the duration, or less when stopped early.
    #[serde(skip)]
    pub simulated_s: f64,
    /// True when the run stopped because it was cancelled.
    #[serde(skip)]
    pub cancelled: bool,
}

/// Every controller of a scenario, as `run` prints it.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioReport {
    pub scenario: String,
    pub file: String,
    pub duration_s: f64,
    pub results: Vec<ControllerReport>,
    /// Simulated seconds of all controllers per wall-clock second (they run in parallel).
    pub real_time_factor: f64,
    /// None when every run was on the analytic surrogate.
    pub max_closure_error_mm: Option<f64>,
    /// Set when the closure residual went past `[outputs] accuracy_target_mm`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accuracy_warning: Option<AccuracyWarning>,
}

/// A run less accurate than the physics is validated to: the closure residual past the
/// target, and an estimate of a solver setting that meets it (`PhysicsConfig::suggested_for`:
/// unchecked, and said so in the message).
/// Apart from the watchdog (`max_closure_mm`), which stops a run.
#[derive(Debug, Clone, Serialize)]
pub struct AccuracyWarning {
    pub closure_mm: f64,
    pub target_mm: f64,
    pub substeps: usize,
    pub pgs_iterations: usize,
    pub suggested_substeps: usize,
    pub suggested_pgs_iterations: usize,
    pub text: String,
}

impl AccuracyWarning {
    /// The warning for a run of `s` whose closure residual reached `closure_mm`; None
    /// within the target.
    pub fn of(s: &Scenario, closure_mm: f64) -> Option<Self> {
        let target_mm = s.outputs.accuracy_target_mm;
        if !(closure_mm > target_mm) {
            return None;
        }
        let p = &s.physics;
        let better = p.suggested_for(closure_mm, target_mm);
        let text = format!(
            "{}: the loop-closure residual reached {closure_mm:.4} mm, past the {target_mm} mm accuracy target, at {} substeps x {} PGS iterations; [physics] substeps = {}, pgs_iterations = {} is an estimate of a setting that meets it (the residual taken to fall as the substeps squared; run it to check, or let `delta-twin model new` search the setting for a model)",
            s.display_name(),
            p.substeps,
            p.pgs_iterations,
            better.substeps,
            better.pgs_iterations
        );
        Some(AccuracyWarning {
            closure_mm,
            target_mm,
            substeps: p.substeps,
            pgs_iterations: p.pgs_iterations,
            suggested_substeps: better.substeps,
            suggested_pgs_iterations: better.pgs_iterations,
            text,
        })
    }
}

impl ScenarioReport {
    /// Err when a controller's run stopped early, with its diagnosis: `Cancelled` when
    /// the caller asked for the stop, a run-time failure otherwise.
    pub fn check_complete(&self) -> Result<()> {
        match self.results.iter().find(|r| r.aborted.is_some()) {
            Some(r) => {
                let what = format!("{}: {}", r.controller, r.aborted.as_deref().unwrap_or_default());
                Err(if r.cancelled { Error::Cancelled(what) } else { Error::Runtime(what) })
            }
            None => Ok(()),
        }
    }
}

/// Observers of one controller's run, fed every control sample besides its metrics.
pub type Observers<'o> = Vec<&'o mut (dyn Observer + Send)>;

/// Runs a prepared scenario's controllers (see `prepare`).
pub struct Runner<'a> {
    model: &'a DeltaModel,
    scenario: &'a Scenario,
    cancel: CancelToken,
}

impl<'a> Runner<'a> {
    pub fn new(model: &'a DeltaModel, scenario: &'a Scenario) -> Self {
        Runner { model, scenario, cancel: CancelToken::default() }
    }

    /// Stops the runs at the next control sample once `token` is cancelled.
    pub fn cancelled_by(mut self, token: &CancelToken) -> Self {
        self.cancel = token.clone();
        self
    }

    /// One controller's closed-loop run, its metrics recorded and `observers` fed. A run
    /// stopped early (the watchdog, the lamp, a cancellation) is a report with `aborted`.
    pub fn run_controller(&self, name: &str, observers: Observers<'_>) -> Result<ControllerReport> {
        self.run_unlocated(name, observers).map_err(|e| self.scenario.located(e))
    }

    fn run_unlocated(&self, name: &str, observers: Observers<'_>) -> Result<ControllerReport> {
        let mut metrics = MetricsRecorder::new(self.scenario).rated(self.model);
        let outcome = {
            let mut all: Vec<&mut dyn Observer> = vec![&mut metrics];
            all.extend(observers.into_iter().map(|o| o as &mut dyn Observer));
            closed_loop::run(self.model, self.scenario, name, &mut Fanout(all), &self.cancel)?
        };
        Ok(ControllerReport {
            controller: outcome.controller,
            metrics: metrics.finish(),
            aborted: outcome.aborted,
            physics_steps: outcome.physics_steps,
            wall_s: outcome.wall_s,
            physics_wall_s: outcome.physics_wall_s,
            simulated_s: outcome.simulated_s,
            cancelled: outcome.cancelled,
        })
    }

    /// Every controller of `compare`, one thread each (the runs are independent, so
    /// their results do not depend on it); `observers[k]` watch the k-th (missing sets
    /// are empty).
    pub fn run_all(&self, observers: Vec<Observers<'_>>) -> Result<ScenarioReport> {
        let started = std::time::Instant::now();
        let mut sets = observers.into_iter();
        let outcomes: Vec<Result<ControllerReport>> = std::thread::scope(|threads| {
            let running: Vec<_> = self
                .scenario
                .compare
                .iter()
                .map(|name| {
                    let set = sets.next().unwrap_or_default();
                    threads.spawn(move || self.run_controller(name, set))
                })
                .collect();
            running.into_iter().map(|t| t.join().unwrap_or_else(|_| Err(Error::Runtime("a controller's run panicked".into())))).collect()
        });
        let elapsed_s = started.elapsed().as_secs_f64();
        let results = outcomes.into_iter().collect::<Result<Vec<_>>>()?;
        let simulated_s: f64 = results.iter().map(|r| r.simulated_s).sum();
        let max_closure_error_mm = results.iter().filter_map(|r| r.metrics.max_closure_error_mm).reduce(f64::max);
        Ok(ScenarioReport {
            scenario: self.scenario.display_name(),
            file: self.scenario.source.display().to_string(),
            duration_s: self.scenario.duration_s,
            results,
            real_time_factor: if elapsed_s > 0.0 { simulated_s / elapsed_s } else { 0.0 },
            accuracy_warning: max_closure_error_mm.and_then(|c| AccuracyWarning::of(self.scenario, c)),
            max_closure_error_mm,
        })
    }
}
