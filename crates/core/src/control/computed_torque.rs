//! `computed_torque`: the joint-space computed-torque law, the classic model-based
//! baseline for geared parallel robots (e.g. Spong, Hutchinson, Vidyasagar, "Robot
//! Modeling and Control", 2006, ch. 8.3):
//!
//!   τ = M(θ)(θ̈_r + Kd ė + Kp e) + c(θ, θ̇) + g(θ) − τ_f(θ̇_r),   e = θ_r − θ,
//!
//! on the nominal closed-form dynamics (Codourey's model, as `feedforward = "dynamics"`)
//! with the known payload, and the nominal friction. The outer PD puts every joint's
//! error on s² + 2ζω_c s + ω_c² = 0: Kp = ω_c², Kd = 2ζω_c. θ̇ is the reading's backward
//! difference through a first-order filter. Torque becomes voltage through the nominal
//! motor (V = R τ/(Kt N η) + Ke N θ̇), clamped to the supply. `model = "none"` keeps the
//! PD on the nominal inertia at home alone (no coupling, no gravity): the yardstick of
//! what the model buys.
//!
//! A model is never exact, and a PD leaves a constant load as a constant error
//! (τ_L / (M ω_c²)). `integral_hz` adds the usual integral action of computed torque
//! with integral (Spong et al., §8.3.1): Ki = ω_i Kp on ∫e, a PI zero at ω_i below ω_c,
//! 0 for the pure PD. The integral holds while the command is clamped (conditional
//! integration), so the drive's limits do not wind it up.

use serde::Deserialize;

use super::controller::{BuildContext, ControlInput, ControlOutput, Controller};
use super::controller_config::{check_positive, ControllerConfig, Tunable};
use super::VoltageFeedforward;
use crate::kinematics::dynamics::DeltaDynamics;
use crate::robot::JointFriction;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum InnerModel {
    #[default]
    Dynamics,
    None,
}

/// Every key has its declared default (`TUNABLES`), so `compare = ["computed_torque"]`
/// runs without a table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComputedTorqueConfig {
    /// The error dynamics' natural frequency ω_c / 2π (Hz).
    #[serde(default = "default::<0>")]
    pub bandwidth_hz: f64,
    /// Their damping ratio ζ.
    #[serde(default = "default::<1>")]
    pub damping: f64,
    /// The rate estimate's filter time constant (s).
    #[serde(default = "default::<2>")]
    pub rate_filter_s: f64,
    /// ω_i / 2π (Hz): the integral action's corner; 0 for the pure PD.
    #[serde(default = "default::<3>")]
    pub integral_hz: f64,
    #[serde(default)]
    pub model: InnerModel,
}

fn default<const K: usize>() -> f64 {
    TUNABLES[K].default
}

pub struct ComputedTorque {
    dynamics: DeltaDynamics,
    /// M(θ_home)'s diagonal, for `model = "none"`.
    home_inertia: [f64; 3],
    friction: [JointFriction; 3],
    voltage: [VoltageFeedforward; 3],
    kp: f64,
    kd: f64,
    ki: f64,
    model: InnerModel,
    filter_s: f64,
    rate: [f64; 3],
    /// ∫e dt per joint (rad s).
    integral: [f64; 3],
    /// Whether each joint's last command was clamped.
    clamped: [bool; 3],
    supply_v: f64,
}

const TUNABLES: [Tunable; 4] = [
    Tunable { name: "bandwidth_hz", key: "bandwidth_hz", unit: "Hz", default: 6.0, bounds: [1.0, 60.0], log: true },
    Tunable { name: "damping", key: "damping", unit: "", default: 1.0, bounds: [0.4, 2.0], log: false },
    Tunable { name: "rate_filter_s", key: "rate_filter_s", unit: "s", default: 0.002, bounds: [0.0002, 0.01], log: true },
    Tunable { name: "integral_hz", key: "integral_hz", unit: "Hz", default: 1.0, bounds: [0.1, 20.0], log: true },
];

impl ControllerConfig for ComputedTorqueConfig {
    const KIND: &'static str = "computed_torque";
    const SUMMARY: &'static str = "inverse dynamics of the nominal model plus a PD set by a closed-loop bandwidth and damping";
    const TUNABLES: &'static [Tunable] = &TUNABLES;

    fn check(&self) -> Result<(), (String, String)> {
        check_positive(&[("bandwidth_hz", self.bandwidth_hz), ("damping", self.damping)], false)?;
        check_positive(&[("rate_filter_s", self.rate_filter_s), ("integral_hz", self.integral_hz)], true)?;
        if self.integral_hz >= self.bandwidth_hz {
            return Err(("integral_hz".into(), format!("{} Hz must be below bandwidth_hz ({} Hz)", self.integral_hz, self.bandwidth_hz)));
        }
        Ok(())
    }

    fn build(self, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, (String, String)> {
        ctx.check_bandwidth("bandwidth_hz", self.bandwidth_hz, 0.2, "a fifth of")?;
        let m = ctx.model;
        let (dynamics, mass) = ctx.dynamics_at_home()?;
        let w = std::f64::consts::TAU * self.bandwidth_hz;
        Ok(Box::new(ComputedTorque {
            home_inertia: [mass[(0, 0)], mass[(1, 1)], mass[(2, 2)]],
            friction: [0, 1, 2].map(|i| m.mechanism.joint_friction(m.geometry.arms[i].shoulder_joint)),
            voltage: [0, 1, 2].map(|i| VoltageFeedforward::new(&m.mechanism.actuators[i])),
            dynamics,
            kp: w * w,
            kd: 2.0 * self.damping * w,
            ki: std::f64::consts::TAU * self.integral_hz * w * w,
            model: self.model,
            filter_s: self.rate_filter_s,
            rate: [0.0; 3],
            integral: [0.0; 3],
            clamped: [false; 3],
            supply_v: ctx.supply_voltage_v(),
        }))
    }
}

impl Controller for ComputedTorque {
    fn update(&mut self, input: &ControlInput<'_>) -> ControlOutput {
        let alpha = input.dt_s / (self.filter_s + input.dt_s);
        for i in 0..3 {
            self.rate[i] += alpha * (input.theta_rate_rad_s[i] - self.rate[i]);
        }
        let (r, theta) = (input.reference, input.theta_rad);
        for i in (0..3).filter(|&i| !self.clamped[i]) {
            self.integral[i] += (r.theta[i] - theta[i]) * input.dt_s;
        }
        let command = [0, 1, 2].map(|i| {
            r.acceleration[i] + self.kd * (r.rate[i] - self.rate[i]) + self.kp * (r.theta[i] - theta[i]) + self.ki * self.integral[i]
        });
        let tau = match self.model {
            InnerModel::Dynamics => {
                let t = self.dynamics.inverse(&theta, &self.rate, &command).unwrap_or([0.0; 3]);
                [0, 1, 2].map(|i| t[i] - self.friction[i].torque_nm(r.rate[i]))
            }
            InnerModel::None => [0, 1, 2].map(|i| self.home_inertia[i] * command[i]),
        };
        let wanted = [0, 1, 2].map(|i| self.voltage[i].voltage(tau[i], self.rate[i]));
        let voltage = wanted.map(|v| v.clamp(-self.supply_v, self.supply_v));
        self.clamped = [0, 1, 2].map(|i| voltage[i] != wanted[i]);
        let mut out = ControlOutput::new(voltage, self.clamped);
        out.signals[..3].copy_from_slice(&tau);
        out
    }

    fn reset(&mut self, _rest: &super::controller::RestState) {
        self.rate = [0.0; 3];
        self.integral = [0.0; 3];
        self.clamped = [false; 3];
    }

    fn signal_names(&self) -> &'static [&'static str] {
        &["tau1_nm", "tau2_nm", "tau3_nm"]
    }

    /// It carries its own model.
    fn uses_shared_feedforward(&self) -> bool {
        false
    }
}
