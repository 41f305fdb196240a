//! `dual_loop`: the servo as a drive with dual feedback builds it. A velocity PI closes
//! on the motor encoder, inside a position loop on the arm encoder, with the reference's
//! velocity and acceleration fed forward:
//!
//!   ω_c = θ̇_r + Kp (θ_r,arm − θ_arm),                    (position loop, arm encoder)
//!   τ   = τ_ff(θ_r, θ̇_r, θ̈_r) + Kv (ω_c − ω_m) + Ki ∫(ω_c − ω_m) dt,   (velocity PI, motor encoder)
//!
//! with τ_ff the nominal inverse dynamics (gravity, the rotors' and the mechanism's
//! inertia, Codourey's model with the known payload) and ω_m the motor encoder's rate
//! at the output. This is the cascade of SINAMICS S120's "direct measuring system"
//! (Siemens, SINAMICS S120 Function Manual Drive Functions, "Direct measuring system
//! for position control"), Beckhoff's dual feedback and Kollmorgen's and Elmo's
//! dual-loop: the velocity loop sees the motor, which the play never hides from it, and
//! the position loop sees the load, which the play hides from the motor encoder.
//!
//! Tuning follows G. Ellis, "Control System Design Guide", 4th ed. (2012), ch. 17: the
//! velocity loop by its bandwidth on the total inertia it drives (Kv = J ω_v, J the
//! nominal M_ii at home with the rotor), its integral zero a few times below
//! (Ki = Kv ω_i), the position loop a few times below the velocity loop (Kp = ω_p, in
//! 1/s). Through the gear's compliance the velocity loop must stay below the two-mass
//! anti-resonance (the catalogue gear's locked 28 Hz), so the defaults put it at 8 Hz.
//!
//! The integral is held while the drive says its current limit acted, or the command was
//! clamped to the supply, and the error would push further into the limit (conditional
//! integration on the drive's real limit: K. J. Åström and T. Hägglund, "Advanced PID
//! Control", ISA 2006, §3.5). The drive's report of the last period is what it uses, as
//! a real drive's status word carries it.

use serde::Deserialize;

use super::controller::{BuildContext, ControlInput, ControlOutput, Controller, RestState};
use super::controller_config::{check_positive, ControllerConfig, Tunable};
use super::VoltageFeedforward;
use crate::kinematics::dynamics::DeltaDynamics;
use crate::plant::EncoderLocation;

/// Every key has its declared default (`TUNABLES`), so `compare = ["dual_loop"]` runs
/// without a table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DualLoopConfig {
    /// The velocity loop's bandwidth ω_v / 2π (Hz).
    #[serde(default = "default::<0>")]
    pub velocity_bandwidth_hz: f64,
    /// The velocity PI's integral zero ω_i / 2π (Hz); 0 for a P velocity loop.
    #[serde(default = "default::<1>")]
    pub velocity_integral_hz: f64,
    /// The position loop's bandwidth ω_p / 2π (Hz).
    #[serde(default = "default::<2>")]
    pub position_bandwidth_hz: f64,
    /// The motor encoder's rate filter time constant (s).
    #[serde(default = "default::<3>")]
    pub rate_filter_s: f64,
}

fn default<const K: usize>() -> f64 {
    TUNABLES[K].default
}

const TUNABLES: [Tunable; 4] = [
    Tunable { name: "velocity_bandwidth_hz", key: "velocity_bandwidth_hz", unit: "Hz", default: 8.0, bounds: [1.0, 40.0], log: true },
    Tunable { name: "velocity_integral_hz", key: "velocity_integral_hz", unit: "Hz", default: 2.0, bounds: [0.1, 10.0], log: true },
    Tunable { name: "position_bandwidth_hz", key: "position_bandwidth_hz", unit: "Hz", default: 2.0, bounds: [0.2, 10.0], log: true },
    Tunable { name: "rate_filter_s", key: "rate_filter_s", unit: "s", default: 0.002, bounds: [0.0002, 0.01], log: true },
];

pub struct DualLoop {
    dynamics: DeltaDynamics,
    voltage: [VoltageFeedforward; 3],
    kv: [f64; 3],
    ki: [f64; 3],
    kp: f64,
    filter_s: f64,
    /// The motor encoder's last reading and its filtered rate.
    last_motor: Option<[f64; 3]>,
    motor_rate: [f64; 3],
    /// ∫(ω_c − ω_m) dt per joint (rad).
    integral: [f64; 3],
    clamped: [bool; 3],
    supply_v: f64,
}

impl ControllerConfig for DualLoopConfig {
    const KIND: &'static str = "dual_loop";
    const SUMMARY: &'static str = "a velocity PI on the motor encoder inside a position loop on the arm encoder, with feedforward";
    const TUNABLES: &'static [Tunable] = &TUNABLES;
    const ENCODERS: &'static [EncoderLocation] = &[EncoderLocation::Motor, EncoderLocation::Arm];

    fn check(&self) -> Result<(), (String, String)> {
        check_positive(
            &[("velocity_bandwidth_hz", self.velocity_bandwidth_hz), ("position_bandwidth_hz", self.position_bandwidth_hz)],
            false,
        )?;
        check_positive(&[("velocity_integral_hz", self.velocity_integral_hz), ("rate_filter_s", self.rate_filter_s)], true)?;
        if self.position_bandwidth_hz >= self.velocity_bandwidth_hz {
            return Err((
                "position_bandwidth_hz".into(),
                format!(
                    "{} Hz must be below velocity_bandwidth_hz ({} Hz): the inner loop is the faster",
                    self.position_bandwidth_hz, self.velocity_bandwidth_hz
                ),
            ));
        }
        if self.velocity_integral_hz >= self.velocity_bandwidth_hz {
            return Err((
                "velocity_integral_hz".into(),
                format!("{} Hz must be below velocity_bandwidth_hz ({} Hz)", self.velocity_integral_hz, self.velocity_bandwidth_hz),
            ));
        }
        Ok(())
    }

    fn build(self, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, (String, String)> {
        ctx.check_bandwidth("velocity_bandwidth_hz", self.velocity_bandwidth_hz, 0.2, "a fifth of")?;
        let (dynamics, mass) = ctx.dynamics_at_home()?;
        let tau = std::f64::consts::TAU;
        let kv = [0, 1, 2].map(|i| mass[(i, i)] * tau * self.velocity_bandwidth_hz);
        Ok(Box::new(DualLoop {
            dynamics,
            voltage: [0, 1, 2].map(|i| VoltageFeedforward::new(&ctx.model.mechanism.actuators[i])),
            ki: kv.map(|k| k * tau * self.velocity_integral_hz),
            kv,
            kp: tau * self.position_bandwidth_hz,
            filter_s: self.rate_filter_s,
            last_motor: None,
            motor_rate: [0.0; 3],
            integral: [0.0; 3],
            clamped: [false; 3],
            supply_v: ctx.supply_voltage_v(),
        }))
    }
}

impl Controller for DualLoop {
    fn update(&mut self, input: &ControlInput<'_>) -> ControlOutput {
        let (Some(motor), Some(arm)) = (input.encoders.motor, input.encoders.arm) else {
            // built only with both fitted: a reading without them is the loop's bug
            return ControlOutput::new([0.0; 3], [true; 3]);
        };
        let alpha = input.dt_s / (self.filter_s + input.dt_s);
        let raw = self.last_motor.map_or([0.0; 3], |p| [0, 1, 2].map(|i| (motor[i] - p[i]) / input.dt_s));
        self.last_motor = Some(motor);
        let r = input.reference;
        let drive = &input.drive;
        let mut velocity_error = [0.0; 3];
        let mut held = [false; 3];
        for i in 0..3 {
            self.motor_rate[i] += alpha * (raw[i] - self.motor_rate[i]);
            let command = r.rate[i] + self.kp * (r.theta[i] - arm[i]);
            velocity_error[i] = command - self.motor_rate[i];
            // the drive's limit, or the supply's, acted in the direction the error pushes: hold
            let limited = drive.current_limited[i] || self.clamped[i];
            held[i] = limited && velocity_error[i] * drive.voltage_v[i] > 0.0;
            if !held[i] {
                self.integral[i] += velocity_error[i] * input.dt_s;
            }
        }
        let feedforward = self.dynamics.inverse(&r.theta, &r.rate, &r.acceleration).unwrap_or([0.0; 3]);
        let tau = [0, 1, 2].map(|i| feedforward[i] + self.kv[i] * velocity_error[i] + self.ki[i] * self.integral[i]);
        let wanted = [0, 1, 2].map(|i| self.voltage[i].voltage(tau[i], self.motor_rate[i]));
        let voltage = wanted.map(|v| v.clamp(-self.supply_v, self.supply_v));
        self.clamped = [0, 1, 2].map(|i| voltage[i] != wanted[i]);
        let mut out = ControlOutput::new(voltage, self.clamped);
        let integral = [0, 1, 2].map(|i| self.ki[i] * self.integral[i]);
        let held = held.map(|h| if h { 1.0 } else { 0.0 });
        for (k, values) in [tau, integral, self.motor_rate, held].iter().enumerate() {
            out.signals[3 * k..3 * k + 3].copy_from_slice(values);
        }
        out
    }

    fn reset(&mut self, _rest: &RestState) {
        self.last_motor = None;
        self.motor_rate = [0.0; 3];
        self.integral = [0.0; 3];
        self.clamped = [false; 3];
    }

    fn signal_names(&self) -> &'static [&'static str] {
        &[
            "tau1_nm",
            "tau2_nm",
            "tau3_nm",
            "integral1_nm",
            "integral2_nm",
            "integral3_nm",
            "motor_rate1_rad_s",
            "motor_rate2_rad_s",
            "motor_rate3_rad_s",
            "integral_held1",
            "integral_held2",
            "integral_held3",
        ]
    }

    /// It carries its own model.
    fn uses_shared_feedforward(&self) -> bool {
        false
    }
}
