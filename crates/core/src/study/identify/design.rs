//! `identify design`: the excitation experiment's coefficients (`signals::ExcitationSpec`)
//! chosen by CMA-ES to make the mechanical regressor well conditioned, as Swevers et al.
//! 1997 do: the objective is the condition number of the regressor of `rigid_body.rs`
//! (columns scaled to unit norm), over one period of the series at the designed rates.
//! A candidate that leaves the workspace, passes the share of the joints' speed limit or
//! of the drives' peak torque that [`DesignLimits`] allows (the mechanism's torque and,
//! on a compliant gear, the rotor's own, `rigid_body::ColumnDynamics::drive_torques`),
//! or leaves a gear's torque on one side of its play (on the nominal machine, and with
//! the most unknown payload the scenario may carry), is refused by a penalty.

use serde::Serialize;

use super::least_squares::condition;
use super::measurements::{ArmSignals, Measurements};
use super::rigid_body;
use crate::config::Scenario;
use crate::error::{Error, Result};
use crate::model::DeltaModel;
use crate::robot::JointKind;
use crate::signals::{ExcitationSpec, JointReference, JointTargets, TrajectorySpec};

/// What the experiment may ask of the machine.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DesignLimits {
    /// Of each joint's URDF speed limit.
    pub speed_share: f64,
    /// Of each drive's peak joint torque (the current limit through the gear, or the
    /// gearhead's intermittent rating, whichever is lower).
    pub torque_share: f64,
    /// Kept from the URDF's joint limits (rad).
    pub joint_margin_rad: f64,
    /// The most unknown payload the machine may carry (kg): every gear's torque must
    /// still reverse with it on the platform, or a heavy machine's play never shows.
    pub unknown_payload_kg: f64,
}

impl Default for DesignLimits {
    fn default() -> Self {
        // half the speed and 70 % of the torque leave the loop room to track
        DesignLimits { speed_share: 0.5, torque_share: 0.7, joint_margin_rad: 0.05, unknown_payload_kg: 0.0 }
    }
}

/// The most a draw of `d` gives: its upper bound, or an unclipped normal's 99.9 % point.
fn most_of(d: &crate::study::distribution::Distribution) -> f64 {
    let top = d.range().1;
    if top.is_finite() {
        top
    } else {
        d.quantile(0.999)
    }
}

impl DesignLimits {
    /// The defaults, with the most unknown payload `scenario` may put on the machine: its
    /// `[plant]` one, or the top of its `[uncertainty]` range. On the shipped spread (0 to
    /// 1 kg) a design that reversed every gear on the nominal machine left gear 2's
    /// torque on one side of its play on 14 plants of 20.
    pub fn for_scenario(scenario: &Scenario) -> Self {
        let spread = scenario
            .uncertainty
            .as_ref()
            .and_then(|u| crate::study::uncertainty::dimensions(u).ok())
            .and_then(|dims| dims.iter().find(|d| d.key == "unknown_payload_kg").map(|d| most_of(&d.distribution)));
        let most = spread.unwrap_or(0.0).max(scenario.plant.unknown_payload_kg);
        DesignLimits { unknown_payload_kg: most.max(0.0), ..DesignLimits::default() }
    }
}

/// Of the series, the least share each gear's torque must spend on either side of its
/// play (on the nominal model's inverse dynamics): the backlash shows only in crossings.
const MIN_REVERSED_SHARE: f64 = 0.15;

#[derive(Debug, Clone, Serialize)]
pub struct Design {
    pub spec: ExcitationSpec,
    /// The regressor's condition number, and the same of the start (all harmonics equal).
    pub condition: f64,
    pub start_condition: f64,
    /// The peak joint speed (rad/s) and drive torque (N m, the rotors' included) of the
    /// series.
    pub peak_rate_rad_s: f64,
    pub peak_torque_nm: f64,
    pub evaluations: usize,
}

/// Whole periods of the series. The shoulders' friction is a few per cent of the
/// drives' current noise (1 % of full scale, 0.6 N m at the arm, against a Coulomb level
/// of 0.15 N m), so its standard errors fall only as the square root of the periods:
/// on the hidden machine of `tests/identify.rs` the Coulomb levels' go from 5–9 % of
/// their value at 4 periods to 2–3 % at 32, and the viscous dampings' from 23–43 % to
/// 8–16 % (docs/twin-your-machine.md). At 32 (a 64 s series) every Coulomb and static
/// level there comes back within 10 %.
pub const PERIODS: u32 = 32;

/// The sweeps' stroke from home (mm) and peak speeds (mm/s): on the shipped model about
/// 0.07, 0.14 and 0.28 rad/s at the shoulders, 3.5 to 14 Stribeck velocities, where the
/// friction is the Coulomb level with little viscous share. On the hidden machine of
/// `tests/identify.rs` they halve the Coulomb and static levels' standard errors and cut
/// the viscous dampings' by a third (docs/twin-your-machine.md), for 76.5 s more.
const SWEEP_MM: f64 = 40.0;
const SWEEP_SPEEDS_MM_S: [f64; 3] = [25.0, 50.0, 100.0];

/// The slow sweeps' peak speeds (mm/s): about 0.022, 0.034 and 0.045 rad/s at the
/// shoulders, 1.1 to 2.2 Stribeck velocities, where the Stribeck dip is all the friction
/// shows of itself beyond the Coulomb level. Each round takes 257 s.
const SLOW_SWEEP_SPEEDS_MM_S: [f64; 3] = [8.0, 12.0, 16.0];

/// How long the experiment is: the series' periods and the rounds of slow sweeps.
/// The standard errors fall as the square root of each: the viscous dampings' with the
/// periods, the Stribeck velocities' with the slow sweeps (docs/twin-your-machine.md,
/// "How long").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ExperimentLength {
    pub periods: u32,
    pub slow_sweeps: u32,
}

impl Default for ExperimentLength {
    fn default() -> Self {
        ExperimentLength { periods: PERIODS, slow_sweeps: 0 }
    }
}

/// The series' shape: harmonics, base frequency, periods; its reversals and sweeps.
pub fn base_spec(harmonics: usize, length: ExperimentLength) -> ExcitationSpec {
    let slow = (0..length.slow_sweeps).flat_map(|_| SLOW_SWEEP_SPEEDS_MM_S);
    ExcitationSpec {
        base_frequency_hz: 0.5,
        periods: length.periods,
        sine_mm: vec![[0.0; 3]; harmonics],
        cosine_mm: vec![[0.0; 3]; harmonics],
        fade_s: 0.5,
        reversal_mm: 10.0,
        reversal_speed_mm_s: 5.0,
        dwell_s: 0.5,
        sweep_mm: SWEEP_MM,
        sweep_speeds_mm_s: SWEEP_SPEEDS_MM_S.into_iter().chain(slow).collect(),
    }
}

/// Coefficients from the optimizer's unit vector (mm, each harmonic's share falling as 1/l).
fn with_coefficients(base: &ExcitationSpec, x: &[f64]) -> ExcitationSpec {
    let mut spec = base.clone();
    let h = spec.sine_mm.len();
    for l in 0..h {
        let scale = 60.0 / (l + 1) as f64;
        for a in 0..3 {
            spec.sine_mm[l][a] = scale * x[l * 6 + a];
            spec.cosine_mm[l][a] = scale * x[l * 6 + 3 + a];
        }
    }
    spec
}

/// How far past `limits` the joints are at reference sample `j` with torques `tau`
/// (0 within them): each excess as a share of its limit, the joint ranges' ten times.
fn excess_at(model: &DeltaModel, limits: &DesignLimits, j: &JointTargets, tau: &[f64; 3]) -> f64 {
    let mut excess = 0.0;
    for (i, torque) in tau.iter().enumerate() {
        let joint = &model.mechanism.joints[model.geometry.arms[i].shoulder_joint];
        let JointKind::Revolute { limits: l, .. } = &joint.kind else { continue };
        let torque_limit = limits.torque_share * model.mechanism.actuators[i].peak_joint_torque_nm();
        let speed_limit = limits.speed_share * l.velocity_rad_s;
        excess += (j.rate[i].abs() / speed_limit - 1.0).max(0.0) + (torque.abs() / torque_limit - 1.0).max(0.0);
        excess += ((l.lower_rad + limits.joint_margin_rad - j.theta[i]).max(0.0)
            + (j.theta[i] - l.upper_rad + limits.joint_margin_rad).max(0.0))
            * 10.0;
    }
    excess
}

/// The strokes after the series (the same for every candidate), checked against
/// `limits` every 10 ms: the reason they pass them, or None.
fn strokes_past_limits(
    model: &DeltaModel,
    columns: &rigid_body::ColumnDynamics,
    limits: &DesignLimits,
    spec: &ExcitationSpec,
) -> Option<String> {
    let traj = TrajectorySpec::Excitation(spec.clone());
    let mut reference = JointReference::new(&model.kinematics);
    let steps = ((spec.duration_s() - spec.series_s()) / 0.01).ceil() as usize;
    (0..=steps).find_map(|k| {
        let t = spec.series_s() + 0.01 * k as f64;
        let passed = match reference.at(&traj, t) {
            Err(e) => Some(e.to_string()),
            Ok(j) => match columns.nominal_torques(&j.theta, &j.rate, &j.acceleration) {
                None => Some("the closed form has no solution there".into()),
                Some(gear) => (excess_at(model, limits, &j, &columns.drive_torques(&gear, &j.acceleration)) > 0.0)
                    .then(|| "past the speed, torque or joint limits".into()),
            },
        };
        passed.map(|why| format!("the reversals and sweeps at t = {t:.2} s: {why}"))
    })
}

/// What one candidate costs: its condition number, or a penalty past the limits; with
/// the peak rate and torque.
fn evaluate(model: &DeltaModel, columns: &rigid_body::ColumnDynamics, limits: &DesignLimits, spec: &ExcitationSpec) -> (f64, f64, f64) {
    let period = 1.0 / spec.base_frequency_hz;
    let traj = TrajectorySpec::Excitation(spec.clone());
    let mut reference = JointReference::new(&model.kinematics);
    let mut arms: [ArmSignals; 3] = Default::default();
    let (mut peak_rate, mut peak_torque, mut excess) = (0.0f64, 0.0f64, 0.0f64);
    let (mut negative, mut negative_heavy) = ([0usize; 3], [0usize; 3]);
    let n = 200;
    for k in 0..n {
        // the second period: past the fade-in, all harmonics at full amplitude
        let t = spec.fade_s.max(period) + period * k as f64 / n as f64;
        let Ok(j) = reference.at(&traj, t) else { return (1e12, 0.0, 0.0) };
        let Some(gear) = columns.nominal_torques(&j.theta, &j.rate, &j.acceleration) else { return (1e12, 0.0, 0.0) };
        let Some(heavy) = columns.with_payload(&gear, &j.theta, &j.rate, &j.acceleration, limits.unknown_payload_kg) else {
            return (1e12, 0.0, 0.0);
        };
        let tau = columns.drive_torques(&gear, &j.acceleration);
        excess += excess_at(model, limits, &j, &tau);
        for i in 0..3 {
            negative[i] += usize::from(gear[i] < 0.0);
            negative_heavy[i] += usize::from(heavy[i] < 0.0);
            peak_rate = peak_rate.max(j.rate[i].abs());
            peak_torque = peak_torque.max(tau[i].abs());
            arms[i].theta.push(j.theta[i]);
            arms[i].rate.push(j.rate[i]);
            arms[i].acceleration.push(j.acceleration[i]);
            arms[i].capped.push(false);
        }
    }
    // every gear's torque must reverse for its play to show, the heaviest machine's too:
    // each gear is held to the lesser of its two shares
    let reversed = |n_neg: usize| {
        let share = n_neg as f64 / n as f64;
        share.min(1.0 - share)
    };
    for (a, b) in negative.into_iter().zip(negative_heavy) {
        excess += (MIN_REVERSED_SHARE - reversed(a).min(reversed(b))).max(0.0) * 10.0;
    }
    let m = Measurements { arms, arm_encoder: false, samples: n, dt_s: period / n as f64 };
    let zeros = vec![[0.0; 3]; n];
    let rows = rigid_body::rows(&m, columns, &zeros);
    let friction = [0, 1, 2].map(|i| model.mechanism.joint_friction(model.geometry.arms[i].shoulder_joint));
    let stribeck = [0, 1, 2].map(|i| friction[i].stribeck.map_or(0.02, |s| s.velocity_rad_s));
    let c = condition(&rigid_body::regression(&rows, stribeck));
    let cost = if excess > 0.0 { 1e6 * (1.0 + excess) } else { c.min(1e9) };
    (cost, peak_rate, peak_torque)
}

/// The experiment for `model` with `harmonics` harmonics, searched with `budget`
/// evaluations from `seed`. The search conditions one period, so `length` changes the
/// experiment's length and not its coefficients.
pub fn design(
    model: &DeltaModel,
    payload_kg: f64,
    harmonics: usize,
    length: ExperimentLength,
    limits: &DesignLimits,
    budget: usize,
    seed: u64,
) -> Result<Design> {
    let base = base_spec(harmonics, length);
    if let Err((key, why)) = base.validate() {
        return Err(Error::Input(format!("the experiment's {key}: {why}")));
    }
    let dim = 6 * harmonics;
    let start = vec![0.3; dim];
    // the regressor's dynamics, built once for every candidate
    let columns = rigid_body::ColumnDynamics::of(model, payload_kg);
    if let Some(why) = strokes_past_limits(model, &columns, limits, &base) {
        return Err(Error::Runtime(format!("the experiment's strokes leave the machine's limits: {why}")));
    }
    let start_condition = evaluate(model, &columns, limits, &with_coefficients(&base, &start)).0;
    let objective = |x: &cmaes::DVector<f64>| -> f64 {
        let x: Vec<f64> = x.iter().copied().collect();
        evaluate(model, &columns, limits, &with_coefficients(&base, &x)).0
    };
    let mut state = cmaes::CMAESOptions::new(start, 0.3)
        .seed(seed)
        .max_function_evals(budget)
        .build(objective)
        .map_err(|e| Error::Input(format!("the optimizer refused its options: {e:?}")))?;
    let result = state.run();
    let best = result.overall_best.ok_or_else(|| Error::Runtime("the excitation search found no candidate".into()))?;
    let x: Vec<f64> = best.point.iter().copied().collect();
    let spec = with_coefficients(&base, &x);
    let (condition, peak_rate_rad_s, peak_torque_nm) = evaluate(model, &columns, limits, &spec);
    if condition >= 1e6 {
        return Err(Error::Runtime(format!(
            "no excitation within the limits was found in {budget} evaluations (best cost {condition:.3e}); raise the budget or the limits"
        )));
    }
    Ok(Design { spec, condition, start_condition, peak_rate_rad_s, peak_torque_nm, evaluations: budget })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped(path: &str) -> std::path::PathBuf {
        std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join(path)
    }

    /// The gears must reverse with the most payload the scenario's spread puts on the
    /// platform: the robustness spread's 1 kg, none where the scenario has no spread.
    #[test]
    fn the_heaviest_machine_is_the_spreads() {
        let spread = Scenario::load(&shipped("scenarios/robustness_disturbance.toml")).unwrap();
        assert_eq!(DesignLimits::for_scenario(&spread).unknown_payload_kg, 1.0);
        let plain = Scenario::load(&shipped("scenarios/paper_step.toml")).unwrap();
        assert_eq!(DesignLimits::for_scenario(&plain).unknown_payload_kg, 0.0);
        // an unclipped normal has no top: its 99.9 % point stands for it
        let normal = crate::study::distribution::Distribution::Normal { mean: 0.5, sd: 0.1, clip: None };
        assert!((most_of(&normal) - (0.5 + 3.090 * 0.1)).abs() < 1e-3, "{}", most_of(&normal));
    }

    /// A period adds 2 s and a round of slow sweeps 257.25 s (three speeds' strokes of
    /// 480 mm at 1.875 × their mean speed, nine dwells); the searched series is the same.
    #[test]
    fn the_length_adds_periods_and_slow_rounds() {
        let short = base_spec(5, ExperimentLength::default());
        let long = base_spec(5, ExperimentLength { periods: 400, slow_sweeps: 8 });
        assert!((short.duration_s() - 190.0).abs() < 1e-9, "{}", short.duration_s());
        assert!((long.duration_s() - (190.0 + 368.0 * 2.0 + 8.0 * 257.25)).abs() < 1e-9, "{}", long.duration_s());
        assert_eq!(long.sweep_speeds_mm_s[..3], SWEEP_SPEEDS_MM_S);
        assert_eq!(long.sweep_speeds_mm_s[3..6], SLOW_SWEEP_SPEEDS_MM_S);
        assert_eq!(long.sweep_speeds_mm_s.len(), 3 + 8 * 3);
    }

    /// On the shipped compliant drivetrain the rotors are the motors' side, not the arms':
    /// the torque a drive delivers is the gear's plus its rotor's inertial torque, which
    /// the design holds to the limits (it had seen only the gear's, and on the hidden
    /// machine the shipped experiment drove arms 2 and 3 to 17 A, past the gearhead's cap).
    #[test]
    fn the_drives_pay_for_their_rotors() {
        let model = DeltaModel::load(&shipped("models/delta.urdf")).unwrap();
        let columns = rigid_body::ColumnDynamics::of(&model, 0.0);
        let rotor = model.mechanism.actuators[0].reflected_inertia_kg_m2();
        assert!(rotor > 0.1, "the shipped rotor reflects {rotor} kg m²");
        let (theta, rate, acc) = ([0.3, 0.4, 0.5], [1.0, -2.0, 0.5], [20.0, -10.0, 40.0]);
        let gear = columns.nominal_torques(&theta, &rate, &acc).unwrap();
        let drive = columns.drive_torques(&gear, &acc);
        for i in 0..3 {
            let r = model.mechanism.actuators[i].reflected_inertia_kg_m2();
            assert!((drive[i] - gear[i] - r * acc[i]).abs() < 1e-12, "arm {i}: {} against {}", drive[i], gear[i] + r * acc[i]);
        }
    }
}
