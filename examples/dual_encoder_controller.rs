//! A controller written outside the library that reads what a dual-feedback drive
//! gives it: the arm encoder (after the gear's play) for the position, the motor encoder
//! (before it) for the damping, and the drive's measured current and current-limit flag.
//!
//!   τ = g(θ_arm) + Kp (θ_r − θ_arm) + Ki ∫(θ_r − θ_arm) − Kd θ̇_motor,
//!
//! the integral acting near the target only and held while the drive reports its
//! current limit. Damping on the motor's
//! rate is the classic answer to play (the motor side moves in the play, the arm does
//! not: Nordin and Gutman, Automatica 38(10), 2002). It runs the paper's step with both
//! encoders fitted and prints what it saw.
//!
//!   cargo run --release --example dual_encoder_controller

use std::path::Path;

use delta_twin_core::config::Scenario;
use delta_twin_core::control::{
    BuildContext, ControlInput, ControlOutput, Controller, ControllerConfig, ControllerSpec, Registry, Tunable, VoltageFeedforward,
};
use delta_twin_core::kinematics::DeltaDynamics;
use delta_twin_core::plant::EncoderLocation;
use delta_twin_core::sim::{prepare, Frame, Observer, Runner};

/// The integral acts within this much of the reference (about 1 mm at the platform):
/// a large error is the proportional term's work, and integrating it winds up.
const INTEGRAL_BAND_RAD: f64 = 0.005;

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ArmPidMotorDampingConfig {
    kp_nm_per_rad: f64,
    ki_nm_per_rad_s: f64,
    kd_nm_s_per_rad: f64,
}

struct ArmPidMotorDamping {
    gains: [f64; 3],
    dynamics: DeltaDynamics,
    motors: [VoltageFeedforward; 3],
    last_motor: Option<[f64; 3]>,
    rate: [f64; 3],
    integral: [f64; 3],
    supply_v: f64,
}

impl ControllerConfig for ArmPidMotorDampingConfig {
    const KIND: &'static str = "arm_pid_motor_damping";
    const SUMMARY: &'static str = "PID on the arm encoder, damping on the motor encoder, integral held on the drive's limit";
    const TUNABLES: &'static [Tunable] = &[];
    const ENCODERS: &'static [EncoderLocation] = &[EncoderLocation::Motor, EncoderLocation::Arm];

    fn build(self, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, (String, String)> {
        let acts = &ctx.model.mechanism.actuators;
        Ok(Box::new(ArmPidMotorDamping {
            gains: [self.kp_nm_per_rad, self.ki_nm_per_rad_s, self.kd_nm_s_per_rad],
            dynamics: ctx.model.dynamics_with_rotors(ctx.known_payload_kg),
            motors: [0, 1, 2].map(|i| VoltageFeedforward::new(&acts[i])),
            last_motor: None,
            rate: [0.0; 3],
            integral: [0.0; 3],
            supply_v: ctx.supply_voltage_v(),
        }))
    }
}

impl Controller for ArmPidMotorDamping {
    fn update(&mut self, input: &ControlInput<'_>) -> ControlOutput {
        let [kp, ki, kd] = self.gains;
        let (arm, motor) = (input.encoders.arm.unwrap_or(input.theta_rad), input.encoders.motor.unwrap_or(input.theta_rad));
        let g = self.dynamics.gravity(&arm).unwrap_or([0.0; 3]);
        let mut out = ControlOutput::new([0.0; 3], [false; 3]);
        for i in 0..3 {
            let raw = self.last_motor.map_or(0.0, |p| (motor[i] - p[i]) / input.dt_s);
            self.rate[i] += input.dt_s / (0.002 + input.dt_s) * (raw - self.rate[i]);
            let error = input.reference.theta[i] - arm[i];
            // integrate near the target only, and never against the drive's limit
            if error.abs() < INTEGRAL_BAND_RAD && !input.drive.current_limited[i] {
                self.integral[i] += error * input.dt_s;
            }
            let tau = g[i] + kp * error + ki * self.integral[i] - kd * self.rate[i];
            let wanted = self.motors[i].voltage(tau, self.rate[i]);
            out.voltage[i] = wanted.clamp(-self.supply_v, self.supply_v);
            out.saturated[i] = out.voltage[i] != wanted;
            out.signals[i] = motor[i] - arm[i];
            out.signals[3 + i] = input.drive.current_a[i];
        }
        self.last_motor = Some(motor);
        out
    }

    fn signal_names(&self) -> &'static [&'static str] {
        &["play1_rad", "play2_rad", "play3_rad", "drive_current1_a", "drive_current2_a", "drive_current3_a"]
    }

    fn uses_shared_feedforward(&self) -> bool {
        false
    }
}

/// The frames of the run: what the controller read and what the drive did.
#[derive(Default)]
struct Frames(Vec<Frame>);

impl Observer for Frames {
    fn observe(&mut self, _: &delta_twin_core::DeltaModel, _: &dyn delta_twin_core::plant::DeltaPlant, frame: &Frame) {
        self.0.push(*frame);
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let registry = Registry::builtin().with(ControllerSpec::of::<ArmPidMotorDampingConfig>());
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper_step.toml");
    let mut step = Scenario::load_with(&path, &registry)?;
    step.sensors.encoder_location = EncoderLocation::Arm;
    step.sensors.encoders = vec![EncoderLocation::Motor, EncoderLocation::Arm];
    let gains: toml::Table = toml::from_str("kp_nm_per_rad = 150.0\nki_nm_per_rad_s = 500.0\nkd_nm_s_per_rad = 20.0")?;
    step.controller.insert("arm_pid_motor_damping".into(), gains);
    step.compare = vec!["arm_pid_motor_damping".into()];
    let model = prepare(&mut step)?;
    let mut frames = Frames::default();
    let report = Runner::new(&model, &step).run_controller("arm_pid_motor_damping", vec![&mut frames])?;
    if let Some(why) = &report.aborted {
        return Err(format!("the step stopped early: {why}").into());
    }
    println!("arm_pid_motor_damping on the paper's step, both encoders (physics platform):");
    for (axis, m) in &report.metrics.physics_axes {
        let f = |v: Option<f64>| v.map_or("never".to_string(), |x| format!("{x:.4}"));
        println!(
            "  {axis}: settling {} s, overshoot {} mm, steady-state error {} mm",
            f(m.settling_time_s),
            f(m.overshoot_mm),
            f(m.steady_state_error_mm)
        );
    }
    let play = frames.0.iter().flat_map(|f| f.signals.values[..3].iter().map(|p| p.abs())).fold(0.0, f64::max);
    println!("  largest motor-minus-arm reading: {:.3} deg", play.to_degrees());
    // the drive's report at a sample is the current the frame logs there
    let echoed = frames.0.iter().all(|f| (0..3).all(|i| f.signals.values[3 + i] == f.current[i]));
    let limited = frames.0.iter().filter(|f| f.saturated.iter().any(|s| *s)).count();
    println!("  drive current read as logged: {echoed}; samples at a limit: {limited}");
    Ok(())
}
