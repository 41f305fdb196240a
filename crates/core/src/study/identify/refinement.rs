//! The output-error refinement of what the least squares leave biased: the nonlinear
//! keys (each gear's play and stiffness, each shoulder's Stribeck velocity) and the
//! friction levels tied to them, by Levenberg–Marquardt on simulations of the logged
//! experiment. The least squares see the machine through filtered, differentiated
//! encoders and LuGre's steady sliding curve; a simulation sees it whole: the bristles'
//! presliding, the play's crossings and the gear's ring, as the machine ran them. This is
//! the output-error step of the robot-identification literature (M. Gautier, A. Janot
//! and P.-O. Vandanjon, "A new closed-loop output error method for parameter
//! identification of robot dynamics", IEEE T-CST 21(2), 2013): the logged references
//! drive the scenario's controller on the candidate plant (`sim::replay`, closed loop,
//! free run), and the candidate is judged on every logged output at once, the
//! encoders and the drive's current, each in units of its own noise.
//!
//! The analytic engine is the simulator (the 190 s experiment in about a second); when the
//! scenario's engine is rapier, rapier checks the winner, and the least squares' values
//! stay if the refined ones do not follow the log more closely there.
//!
//! The parameters are the keys' logarithms, so a scale stays positive; the Jacobian is
//! by forward differences, its columns in parallel (rayon), which on two cores halves
//! the refinement's time.

use rayon::prelude::*;
use serde::Serialize;

use crate::config::Scenario;
use crate::error::{Error, Result};
use crate::machine_log::MachineLog;
use crate::model::DeltaModel;
use crate::plant::{EncoderLocation, Engine, PerArm, PlantSection};
use crate::sim::{replay, Fanout, ReplayDrive, ReplayReport};

/// The refined keys: the mechanism's and the gears' (the windings' are exact in the
/// least squares, and the sliding friction the simulations feel is as tied to the masses
/// and the damping as to the Stribeck curve, so all are refined together).
pub const REFINED_KEYS: [&str; 8] = [
    "upper_arm_mass_scale",
    "unknown_payload_kg",
    "viscous_damping_scale",
    "coulomb_friction_scale",
    "static_friction_scale",
    "stribeck_velocity_scale",
    "backlash_scale",
    "gear_stiffness_scale",
];

fn per_arm<'a>(plant: &'a mut PlantSection, key: &str) -> Option<&'a mut PerArm> {
    Some(match key {
        "upper_arm_mass_scale" => &mut plant.upper_arm_mass_scale,
        "viscous_damping_scale" => &mut plant.viscous_damping_scale,
        "coulomb_friction_scale" => &mut plant.coulomb_friction_scale,
        "static_friction_scale" => &mut plant.static_friction_scale,
        "stribeck_velocity_scale" => &mut plant.stribeck_velocity_scale,
        "backlash_scale" => &mut plant.backlash_scale,
        "gear_stiffness_scale" => &mut plant.gear_stiffness_scale,
        _ => return None,
    })
}

/// A refined key's value in `plant` (arm 0-based; the payload is machine-wide).
pub(super) fn value_of(plant: &PlantSection, key: &str, arm: usize) -> f64 {
    let mut p = plant.clone();
    per_arm(&mut p, key).map_or(plant.unknown_payload_kg, |k| k.arm(arm))
}

pub(super) fn set_value(plant: &mut PlantSection, key: &str, arm: usize, v: f64) {
    match per_arm(plant, key) {
        Some(k) => k.set_arm(arm, v),
        None => plant.unknown_payload_kg = v,
    }
}

/// One parameter of the search: a scale's logarithm, or the payload's change (kg).
#[derive(Debug, Clone, Copy)]
pub struct Parameter {
    pub key: &'static str,
    /// 0-based; 0 for the payload.
    pub arm: usize,
}

impl Parameter {
    fn additive(&self) -> bool {
        self.key == "unknown_payload_kg"
    }

    fn apply(&self, start: f64, x: f64) -> f64 {
        if self.additive() {
            start + x
        } else {
            start * x.exp()
        }
    }
}

/// One refined value.
#[derive(Debug, Clone, Serialize)]
pub struct Refined {
    pub key: String,
    /// 1-based; None for the payload.
    pub arm: Option<usize>,
    /// The least squares' value, where the refinement started.
    pub start: f64,
    pub value: f64,
    pub std_error: f64,
}

/// The cost of a plant on the logs: the RMS of the outputs' differences, each in units
/// of its noise (1 is a plant the log cannot tell from the machine).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct RapierCheck {
    pub start_cost: f64,
    pub refined_cost: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Refinement {
    pub refined: Vec<Refined>,
    /// The cost at the least squares' values and at the refined ones (analytic engine).
    pub start_cost: f64,
    pub cost: f64,
    /// Simulations of the logs, and why the search stopped.
    pub simulations: usize,
    pub termination: String,
    /// When the scenario runs on rapier: both costs there, and whether the refined values
    /// were kept (only if they follow the log more closely on rapier too).
    pub rapier: Option<RapierCheck>,
    pub kept: bool,
    /// The noise each output's differences are counted in: (output, unit, noise).
    pub noise: Vec<(String, f64)>,
}

/// Every `STRIDE`-th logged sample enters the cost: at 1 kHz, the identification's
/// decimated rate (`measurements.rs`), so that neighbouring differences are not one
/// error counted ten times.
const STRIDE: usize = 10;

/// The standard errors' time blocks (s). A free run's differences are not white: they
/// drift with what the candidate still gets wrong, over the loop's settling and longer,
/// so σ² (JᵀJ)⁻¹ counts one error many times over (on the hidden machine it gave
/// 0.01 % for a viscous damping 26 % off). The covariance is instead the cluster-robust
/// sandwich (JᵀJ)⁻¹ (Σ_b s_b s_bᵀ) (JᵀJ)⁻¹, s_b = Σ over block b of Jᵀr, every output of a
/// log in one block of this length: K.-Y. Liang and S. L. Zeger, "Longitudinal data
/// analysis using generalized linear models", Biometrika 73(1), 1986, with blocks in
/// time as in the batch means of time-series analysis (`least_squares.rs`, whose
/// blocks are half as long: a free run drifts longer than a regression's residual).
/// White differences give back σ² (JᵀJ)⁻¹.
const BLOCK_S: f64 = 2.0;

/// The forward difference's step in a key's logarithm (0.5 %): past the encoders'
/// quantization, well inside the keys' spread.
const STEP: f64 = 5e-3;

/// The search stops after this many cost evaluations per parameter and one
/// (levenberg-marquardt's patience); the Jacobians' simulations come on top.
const PATIENCE: usize = 3;

/// The logs, the scenario that replays them, and each output's noise: what one cost
/// evaluation needs. Shared across the Jacobian's threads.
struct Simulator<'a> {
    model: &'a DeltaModel,
    scenario: Scenario,
    logs: &'a [MachineLog],
    start: PlantSection,
    parameters: Vec<Parameter>,
    /// Per replay parting, its noise (the parting's unit).
    noise: Vec<f64>,
}

impl Simulator<'_> {
    fn plant(&self, x: &[f64]) -> PlantSection {
        let mut p = self.start.clone();
        for (q, &xi) in self.parameters.iter().zip(x) {
            let v = q.apply(value_of(&self.start, q.key, q.arm), xi);
            set_value(&mut p, q.key, q.arm, v);
        }
        p
    }

    /// The candidate `x`'s replays of the logs; None if it does not run them through
    /// (its watchdog).
    fn replays(&self, x: &[f64], engine: Engine) -> Option<Vec<ReplayReport>> {
        let mut s = self.scenario.clone();
        s.plant = self.plant(x);
        s.physics.engine = engine;
        self.logs
            .iter()
            .map(|log| replay(self.model, &s, log, ReplayDrive::Reference, &mut Fanout(Vec::new())).ok().filter(|r| r.stopped.is_none()))
            .collect()
    }

    /// The differences over noise of every compared output, log after log.
    fn weighed(&self, replays: &[ReplayReport]) -> Vec<f64> {
        self.blocked(replays).map(|(_, v)| v).collect()
    }

    /// The same differences, each with its time block (`BLOCK_S`), numbered across logs.
    fn blocked<'r>(&'r self, replays: &'r [ReplayReport]) -> impl Iterator<Item = (usize, f64)> + 'r {
        let per_block = ((BLOCK_S * self.scenario.control.rate_hz / STRIDE as f64).round() as usize).max(1);
        let mut first = 0;
        replays.iter().flat_map(move |r| {
            let base = first;
            first += r.samples.div_ceil(STRIDE).div_ceil(per_block) + 1;
            r.traces.iter().zip(&self.noise).flat_map(move |(trace, sigma)| {
                trace
                    .iter()
                    .step_by(STRIDE)
                    .enumerate()
                    .flat_map(move |(k, sample)| (0..3).map(move |i| (base + k / per_block, (sample.twin[i] - sample.logged[i]) / sigma)))
            })
        })
    }

    fn residuals(&self, x: &[f64], engine: Engine) -> Option<Vec<f64>> {
        self.replays(x, engine).map(|r| self.weighed(&r))
    }
}

/// The cluster-robust covariance of a least-squares solution with Jacobian `j` and
/// residuals `r`, row k in block `blocks[k]`: (JᵀJ)⁻¹ (Σ_b s_b s_bᵀ) (JᵀJ)⁻¹ · B/(B − 1)
/// (`least_squares::block_scatter`); None if JᵀJ is singular or there is one block.
fn block_sandwich(j: &nalgebra::DMatrix<f64>, r: &[f64], blocks: &[usize]) -> Option<nalgebra::DMatrix<f64>> {
    let meat = super::least_squares::block_scatter(j, r, blocks)?;
    let bread = (j.transpose() * j).try_inverse()?;
    Some(&bread * meat * &bread)
}

fn cost(r: &[f64]) -> f64 {
    (r.iter().map(|v| v * v).sum::<f64>() / r.len().max(1) as f64).sqrt()
}

/// The refinement's problem: the weighed differences, and a Jacobian by forward
/// differences whose columns run in parallel.
struct Refining<'a, 'b> {
    simulator: &'a Simulator<'b>,
    simulations: std::sync::atomic::AtomicUsize,
}

impl crate::study::levenberg::Residuals for Refining<'_, '_> {
    fn residuals(&self, x: &[f64]) -> Option<Vec<f64>> {
        self.simulations.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.simulator.residuals(x, Engine::Analytic)
    }

    fn jacobian(&self, x: &[f64], base: &[f64]) -> Option<nalgebra::DMatrix<f64>> {
        let simulator = self.simulator;
        let columns: Option<Vec<Vec<f64>>> = (0..x.len())
            .into_par_iter()
            .map(|j| {
                let mut moved = x.to_vec();
                moved[j] += STEP;
                let r = simulator.residuals(&moved, Engine::Analytic)?;
                (r.len() == base.len()).then(|| r.iter().zip(base).map(|(a, b)| (a - b) / STEP).collect())
            })
            .collect();
        self.simulations.fetch_add(x.len(), std::sync::atomic::Ordering::Relaxed);
        Some(nalgebra::DMatrix::from_iterator(base.len(), x.len(), columns?.into_iter().flatten()))
    }
}

/// Refines `parameters` of `start` (the least squares' plant) on `logs` replayed through
/// `scenario` (its model `model`). Returns the plant to keep and the report.
pub fn refine(
    model: &DeltaModel,
    scenario: &Scenario,
    logs: &[MachineLog],
    start: &PlantSection,
    parameters: Vec<Parameter>,
) -> Result<(PlantSection, Refinement)> {
    let mut s = scenario.clone();
    // the twin's outputs noiseless: the log carries the machine's noise once
    s.sensors.current_noise_a = 0.0;
    s.sensors.noise_counts = 0.0;
    let mut start = start.clone();
    start.encoder_noise_counts = 0.0;
    if parameters.is_empty() {
        return Err(Error::Runtime("the least squares estimated none of the keys the refinement refines".into()));
    }
    let mut simulator = Simulator { model, scenario: s, logs, start: start.clone(), parameters, noise: Vec::new() };
    let zero = vec![0.0; simulator.parameters.len()];
    let first = simulator
        .replays(&zero, Engine::Analytic)
        .ok_or_else(|| Error::Runtime("the least squares' machine does not run the logged experiment through".into()))?;
    let noise = output_noise(model, &first[0], &logs[0]);
    simulator.noise = noise.iter().map(|(_, n)| *n).collect();
    let r0 = simulator.weighed(&first);
    let refining = Refining { simulator: &simulator, simulations: std::sync::atomic::AtomicUsize::new(1) };
    let lm = levenberg_marquardt::LevenbergMarquardt::new().with_patience(PATIENCE).with_ftol(1e-6).with_xtol(1e-7);
    let found = crate::study::levenberg::minimize(&refining, zero.clone(), Some(r0.clone()), lm);
    let x = found.x.clone();
    let r = found.residuals.clone().unwrap_or_else(|| r0.clone());
    let (start_cost, end_cost) = (cost(&r0), cost(&r));
    // standard errors: the block sandwich at the solution (`BLOCK_S`); every replay of
    // the logs has the first one's samples, so its blocks serve
    use crate::study::levenberg::Residuals;
    let blocks: Vec<usize> = simulator.blocked(&first).map(|(b, _)| b).collect();
    let errors = refining
        .jacobian(&x, &r)
        .filter(|_| blocks.len() == r.len())
        .and_then(|j| block_sandwich(&j, &r, &blocks))
        .map(|c| (0..x.len()).map(|k| c[(k, k)].sqrt()).collect::<Vec<_>>())
        .unwrap_or_else(|| vec![f64::NAN; x.len()]);
    let mut simulations = refining.simulations.load(std::sync::atomic::Ordering::Relaxed);
    let report_termination = found.termination;
    let better = end_cost < start_cost;
    let rapier = match scenario.physics.engine {
        Engine::Rapier if better => {
            simulations += 2;
            let on = |x: &[f64]| simulator.residuals(x, Engine::Rapier).map_or(f64::INFINITY, |r| cost(&r));
            Some(RapierCheck { start_cost: on(&zero), refined_cost: on(&x) })
        }
        _ => None,
    };
    let kept = better && rapier.is_none_or(|c| c.refined_cost < c.start_cost);
    let refined_plant = simulator.plant(&x);
    let refined = simulator
        .parameters
        .iter()
        .enumerate()
        .map(|(k, q)| {
            let (a, b) = (value_of(&start, q.key, q.arm), value_of(&refined_plant, q.key, q.arm));
            // a scale's error is its logarithm's times the value (the delta method)
            let std_error = if q.additive() { errors[k] } else { b * errors[k] };
            Refined { key: q.key.into(), arm: (!q.additive()).then_some(q.arm + 1), start: a, value: b, std_error }
        })
        .collect();
    let out = if kept { refined_plant } else { start.clone() };
    Ok((out, Refinement { refined, start_cost, cost: end_cost, simulations, termination: report_termination, rapier, kept, noise }))
}

/// Each output's noise, per parting of the replay `probe`: an encoder's quantization (its
/// count over √12), a current's measured scatter about its 40 Hz low-pass (what no
/// drivetrain of the twin's bandwidth makes), at least a milliampere.
fn output_noise(model: &DeltaModel, probe: &ReplayReport, log: &MachineLog) -> Vec<(String, f64)> {
    let actuators = &model.mechanism.actuators;
    probe
        .partings
        .iter()
        .map(|p| {
            let n = if p.quantity.starts_with("current") {
                current_scatter(log).max(1e-3)
            } else {
                let location = if p.quantity.starts_with("motor") { EncoderLocation::Motor } else { EncoderLocation::Arm };
                location.rad_per_count(actuators).iter().cloned().fold(0.0, f64::max).to_degrees() / 12f64.sqrt()
            };
            (p.quantity.clone(), n)
        })
        .collect()
}

/// The RMS of the logged current less its zero-phase 40 Hz low-pass, over the axes.
fn current_scatter(log: &MachineLog) -> f64 {
    let Some(c) = &log.current_a else { return 0.0 };
    let filter = super::filter::ZeroPhaseLowPass::new(40.0f64.min(log.header.sample_rate_hz / 5.0), log.header.sample_rate_hz);
    let mut sum = 0.0;
    for i in 0..3 {
        let raw: Vec<f64> = c.iter().map(|s| s[i]).collect();
        let smooth = filter.apply(&raw);
        sum += raw.iter().zip(&smooth).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / raw.len().max(1) as f64;
    }
    (sum / 3.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mean of n differences (J a column of ones): white differences give the
    /// textbook σ²/n; the same differences in runs of m equal ones carry n/m errors, not n.
    #[test]
    fn a_run_of_equal_differences_counts_once() {
        let n = 600;
        let j = nalgebra::DMatrix::from_element(n, 1, 1.0);
        let white: Vec<f64> = (0..n).map(|k| if k % 2 == 0 { 1.0 } else { -1.0 }).collect();
        let each: Vec<usize> = (0..n).collect();
        let textbook = 1.0 / n as f64;
        let v = block_sandwich(&j, &white, &each).unwrap()[(0, 0)];
        assert!((v / textbook - 1.0).abs() < 0.01, "{v} against {textbook}");
        let m = 20;
        let runs: Vec<f64> = (0..n).map(|k| if (k / m) % 2 == 0 { 1.0 } else { -1.0 }).collect();
        let blocks: Vec<usize> = (0..n).map(|k| k / m).collect();
        let v = block_sandwich(&j, &runs, &blocks).unwrap()[(0, 0)];
        assert!((v / (m as f64 * textbook) - 1.0).abs() < 0.05, "{v} against {}", m as f64 * textbook);
        // blocks shorter than the runs see only part of them
        let short: Vec<usize> = (0..n).map(|k| 2 * k / m).collect();
        let part = block_sandwich(&j, &runs, &short).unwrap()[(0, 0)];
        assert!((part / v - 0.5).abs() < 0.05, "{part} against {v}");
        assert!(block_sandwich(&j, &white, &vec![0; n]).is_none(), "one block says nothing");
    }
}
