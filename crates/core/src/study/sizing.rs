//! A model's sizing report: its workspace, how far it stays from a singularity, and what
//! the paper's step and the cleaning pass need of its drivetrain against the parts'
//! ratings. The needs are measured, not estimated: each starter scenario runs on the
//! analytic engine (the closed-form dynamics, the twin's drive and gear) under its first
//! controller, and the peaks and RMS values are read off the run. A need past a rating
//! is a warning with the figures, never an error: a designer may choose a part that
//! saturates on a step it will never be asked to make.

use serde::Serialize;

use crate::config::Scenario;
use crate::kinematics::check_point;
use crate::model::DeltaModel;
use crate::plant::{DeltaPlant, Engine};
use crate::sim::{Frame, Observer, Runner};

/// The reachable region about the axis, within the shoulders' limits.
#[derive(Debug, Clone, Serialize)]
pub struct Workspace {
    /// Along the axis, the work frame's z from the lowest to the highest reachable (mm).
    pub axis_z_mm: [f64; 2],
    /// The largest circle about the axis at home height whose every point is reachable (mm).
    pub radius_at_home_mm: f64,
    /// The Jacobian's condition number at home, and the largest on that circle: the
    /// distance from a singularity (1 is isotropic; it grows without bound at one).
    pub home_condition: f64,
    pub worst_condition: f64,
}

/// What one scenario needs of arm i's drivetrain.
#[derive(Debug, Clone, Serialize)]
pub struct ArmNeeds {
    pub peak_torque_nm: f64,
    pub rms_torque_nm: f64,
    pub peak_speed_rad_s: f64,
    pub peak_current_a: f64,
    /// Time the drive spent at its current limit (s).
    pub saturation_time_s: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ScenarioNeeds {
    pub scenario: String,
    pub arms: Vec<ArmNeeds>,
    pub stopped: Option<String>,
}

/// The parts' ratings at the output.
#[derive(Debug, Clone, Serialize)]
pub struct Ratings {
    pub intermittent_torque_nm: f64,
    pub continuous_torque_nm: f64,
    /// The lower of the URDF's speed limit and the motor's no-load speed on the supply,
    /// through the gear.
    pub speed_limit_rad_s: f64,
    pub drive_peak_current_a: f64,
    pub continuous_current_a: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Sizing {
    pub workspace: Workspace,
    pub ratings: Ratings,
    pub needs: Vec<ScenarioNeeds>,
    /// Each need past a rating, with the figures.
    pub warnings: Vec<String>,
}

/// The workspace of `model`, scanned at `step_mm`.
pub fn workspace(model: &DeltaModel, step_mm: f64) -> Workspace {
    let (kin, g) = (&model.kinematics, &model.geometry);
    let home = kin.home;
    let reachable = |p: nalgebra::Vector3<f64>| check_point(kin, g, &p, f64::INFINITY).ok();
    let step = step_mm * 1e-3;
    let reach = 2.0 * (g.upper_arm_m + g.forearm_m);
    let walk = |dir: f64| {
        let mut z = 0.0;
        while z < reach && reachable(home + nalgebra::Vector3::new(0.0, 0.0, dir * (z + step))).is_some() {
            z += step;
        }
        dir * z * 1e3
    };
    let axis_z_mm = [walk(-1.0), walk(1.0)];
    let home_condition = reachable(home).map_or(f64::INFINITY, |p| p.condition_number);
    let (mut radius, mut worst) = (0.0, home_condition);
    'grow: loop {
        let r = radius + step;
        let mut ring = home_condition;
        for k in 0..72 {
            let a = k as f64 * std::f64::consts::PI / 36.0;
            match reachable(home + nalgebra::Vector3::new(r * a.cos(), r * a.sin(), 0.0)) {
                Some(p) => ring = ring.max(p.condition_number),
                None => break 'grow,
            }
        }
        (radius, worst) = (r, ring);
        if radius > reach {
            break;
        }
    }
    Workspace { axis_z_mm, radius_at_home_mm: radius * 1e3, home_condition, worst_condition: worst }
}

/// Each arm's peak speed, from its encoder-free arm angle.
struct Speeds {
    last: Option<(f64, [f64; 3])>,
    peak: [f64; 3],
}

impl Observer for Speeds {
    fn observe(&mut self, _model: &DeltaModel, _plant: &dyn DeltaPlant, f: &Frame) {
        if let Some((t, theta)) = self.last {
            let dt = f.t - t;
            if dt > 0.0 {
                for ((peak, now), before) in self.peak.iter_mut().zip(f.arm_theta).zip(theta) {
                    *peak = peak.max(((now - before) / dt).abs());
                }
            }
        }
        self.last = Some((f.t, f.arm_theta));
    }
}

/// What `scenario` needs of `model`'s drivetrain (its first controller, analytic engine).
pub fn needs(model: &DeltaModel, scenario: &Scenario) -> crate::error::Result<ScenarioNeeds> {
    let mut s = scenario.clone();
    s.physics.engine = Engine::Analytic;
    s.compare.truncate(1);
    let mut speeds = Speeds { last: None, peak: [0.0; 3] };
    let r = Runner::new(model, &s).run_controller(s.compare[0].as_str(), vec![&mut speeds])?;
    let arms = r
        .metrics
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| ArmNeeds {
            peak_torque_nm: j.peak_gear_torque_nm,
            rms_torque_nm: j.rms_gear_torque_nm,
            peak_speed_rad_s: speeds.peak[i],
            peak_current_a: j.peak_current_a,
            saturation_time_s: j.saturation_time_s,
        })
        .collect();
    Ok(ScenarioNeeds { scenario: s.display_name(), arms, stopped: r.aborted })
}

/// The sizing of `model` on its starter scenarios `scenarios`.
pub fn size(model: &DeltaModel, scenarios: &[Scenario]) -> crate::error::Result<Sizing> {
    let a = &model.mechanism.actuators[0];
    // the speed at which the back-EMF meets the supply, at the output
    let no_load = a.drive.supply_voltage_v / a.motor.back_emf_v_s_per_rad / a.gearhead.ratio;
    let urdf_limit = match &model.mechanism.joints[model.geometry.arms[0].shoulder_joint].kind {
        crate::robot::JointKind::Revolute { limits, .. } => limits.velocity_rad_s,
        _ => f64::INFINITY,
    };
    let ratings = Ratings {
        intermittent_torque_nm: a.gearhead.intermittent_torque_nm,
        continuous_torque_nm: a.gearhead.continuous_torque_nm,
        speed_limit_rad_s: no_load.min(urdf_limit),
        drive_peak_current_a: a.drive.peak_current_a,
        continuous_current_a: a.motor.nominal_current_a.min(a.drive.continuous_current_a),
    };
    let needs = scenarios.iter().map(|s| needs(model, s)).collect::<crate::error::Result<Vec<_>>>()?;
    let mut warnings = Vec::new();
    for n in &needs {
        if let Some(why) = &n.stopped {
            warnings.push(format!("{}: the run stopped early ({why})", n.scenario));
        }
        for (i, arm) in n.arms.iter().enumerate() {
            let at = format!("{}, arm {}", n.scenario, i + 1);
            if arm.peak_torque_nm > ratings.intermittent_torque_nm {
                warnings.push(format!(
                    "{at}: the gear carries {:.2} N m at its peak, past the gearhead's intermittent {:.2} N m: the drivetrain is too small for it",
                    arm.peak_torque_nm, ratings.intermittent_torque_nm
                ));
            }
            if arm.rms_torque_nm > ratings.continuous_torque_nm {
                warnings.push(format!(
                    "{at}: {:.2} N m RMS, past the gearhead's continuous {:.2} N m",
                    arm.rms_torque_nm, ratings.continuous_torque_nm
                ));
            }
            if arm.peak_speed_rad_s > ratings.speed_limit_rad_s {
                warnings.push(format!(
                    "{at}: {:.2} rad/s at its fastest, past the {:.2} rad/s the motor reaches on the supply through the gear",
                    arm.peak_speed_rad_s, ratings.speed_limit_rad_s
                ));
            }
            if arm.saturation_time_s > 0.0 {
                warnings.push(format!(
                    "{at}: the drive holds its current limit for {:.3} s (peak {:.1} A of {:.1} A): the motor is too small to follow the reference there",
                    arm.saturation_time_s, arm.peak_current_a, ratings.drive_peak_current_a
                ));
            }
        }
    }
    Ok(Sizing { workspace: workspace(model, 2.0), ratings, needs, warnings })
}

/// Arm 1's inertia about its shoulder at home, with the platform's share and the
/// rotor's reflected inertia (kg m²): the diagonal of the closed-form mass matrix.
pub fn joint_inertia_at_home(model: &DeltaModel) -> f64 {
    let d = model.dynamics_with_rotors(0.0);
    let theta = model.kinematics.ik(&model.kinematics.home).unwrap_or([0.0; 3]);
    let (Some(still), Some(pushed)) = (d.inverse(&theta, &[0.0; 3], &[0.0; 3]), d.inverse(&theta, &[0.0; 3], &[1.0, 0.0, 0.0])) else {
        return f64::NAN;
    };
    pushed[0] - still[0]
}

/// The torque at the output per volt at standstill, N η K_t / R (N m/V): what a
/// voltage gain becomes at the arm.
pub fn output_torque_per_volt(model: &DeltaModel) -> f64 {
    let a = &model.mechanism.actuators[0];
    a.joint_torque_per_amp() / a.motor.resistance_ohm
}

/// The reach, upper arm plus forearm, of `model` over `shipped`'s: how far every motion
/// of the shipped machine's scenarios and checks stretches on it.
fn reach_ratio(model: &DeltaModel, shipped: &DeltaModel) -> f64 {
    let reach = |m: &DeltaModel| m.geometry.upper_arm_m + m.geometry.forearm_m;
    reach(model) / reach(shipped)
}

/// How the shipped scenarios scale to `model` from `shipped` (docs in
/// `config::starter_scenarios`).
pub fn starter_scale(model: &DeltaModel, shipped: &DeltaModel) -> crate::config::StarterScale {
    let continuous = |m: &DeltaModel| m.mechanism.actuators[0].gearhead.continuous_torque_nm;
    let stiffness = |m: &DeltaModel| joint_inertia_at_home(m) / output_torque_per_volt(m);
    crate::config::StarterScale {
        length: reach_ratio(model, shipped),
        torque: continuous(model) / continuous(shipped),
        gains: stiffness(model) / stiffness(shipped),
        step: 1.0,
    }
}

/// The share of a design's shoulder speed limit a starter scenario may ask of an arm:
/// the shipped paper step's own (its arms peak at 7.0 rad/s of the URDF's 8.5 on the
/// analytic engine, 82.4 %), so the shipped machine's starters are its own scenarios
/// and another machine's keep the same headroom to its watchdog on rapier.
pub const STARTER_SPEED_SHARE: f64 = 0.83;

/// How much further to cut the starter step for `needs`, run at the present scale: 1
/// when every arm stays within [`STARTER_SPEED_SHARE`] of the limit. A current-limited
/// move's peak speed grows as the root of its distance, so the cut is the square of the
/// speed's excess; a run the watchdog stopped is halved.
pub fn step_cut(needs: &[ScenarioNeeds], ratings: &Ratings) -> f64 {
    let allowed = STARTER_SPEED_SHARE * ratings.speed_limit_rad_s;
    needs
        .iter()
        .map(|n| match &n.stopped {
            Some(_) => 0.5,
            None => {
                let peak = n.arms.iter().map(|a| a.peak_speed_rad_s).fold(0.0, f64::max);
                if peak > allowed {
                    (allowed / peak).powi(2)
                } else {
                    1.0
                }
            }
        })
        .fold(1.0, f64::min)
}

/// How `validate`'s checks scale to `model` from `shipped` (`ValidationScale`).
pub fn validation_scale(model: &DeltaModel, shipped: &DeltaModel) -> crate::study::validation::ValidationScale {
    crate::study::validation::ValidationScale {
        length: reach_ratio(model, shipped),
        gains: joint_inertia_at_home(model) / joint_inertia_at_home(shipped),
        payload: model.mechanism.moving_mass_kg() / shipped.mechanism.moving_mass_kg(),
        motor_side: model.mechanism.actuators[0].reflected_inertia_kg_m2() / shipped.mechanism.actuators[0].reflected_inertia_kg_m2(),
    }
}

/// The shipped machine's model, from its built-in design: the reference the other
/// sizes are scaled from.
pub fn shipped_model() -> crate::error::Result<DeltaModel> {
    use crate::robot::design::{urdf_text, SHIPPED_DESIGN};
    let path = std::path::Path::new("models/delta.design.toml (built in)");
    let shipped = crate::config::DesignFile::from_text(path, SHIPPED_DESIGN)?;
    DeltaModel::from_text(&urdf_text(&shipped.resolved, &shipped.design.description, "the shipped design"), path)
}
