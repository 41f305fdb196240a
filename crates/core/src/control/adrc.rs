//! `adrc`: linear active disturbance rejection control per joint (Z. Gao, "Scaling and
//! bandwidth-parameterization based controller tuning", American Control Conference,
//! 2003; after J. Han's ADRC). Each joint is taken as θ̈ = b0 u + f, where f lumps
//! everything else (gravity, the coupling, friction, the load, the drivetrain) and a
//! third-order extended state observer estimates (θ, θ̇, f). The law cancels f and
//! puts a PD on the estimated state:
//!
//!   u = (Kp (θ_r − z1) + Kd (θ̇_r − z2) + θ̈_r − z3) / b0,   Kp = ω_c², Kd = 2 ω_c,
//!
//! with the observer's three poles at ω_o. It is discretized as the current discrete
//! ESO of R. Miklosovic, A. Radke, Z. Gao, "Discrete implementation and generalization
//! of the extended state observer", ACC 2006: the exact zero-order-hold model of the
//! integrator chain, corrected by the sample of the same instant with gains placing the
//! triple pole at β = e^(−ω_o h). The observer runs on the voltage actually applied
//! (after the supply's clamp), so saturation does not wind it up.
//!
//! b0 = (Kt N η / R) / M_ii(θ_home): the nominal stall torque per volt over each
//! joint's nominal inertia at home (`b0_scale` scales it). The observer starts at rest
//! with f holding the arm (z3 = −b0 V_hold), so the start is bumpless.

use serde::Deserialize;

use super::controller::{BuildContext, ControlInput, ControlOutput, Controller, RestState};
use super::controller_config::{check_positive, ControllerConfig, Tunable};

/// Every key has its declared default (`TUNABLES`), so `compare = ["adrc"]` runs
/// without a table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdrcConfig {
    /// ω_c / 2π (Hz): the closed loop's bandwidth.
    #[serde(default = "default::<0>")]
    pub controller_bandwidth_hz: f64,
    /// ω_o / 2π (Hz): the observer's; above the controller's (3–10 ×, Gao 2003).
    #[serde(default = "default::<1>")]
    pub observer_bandwidth_hz: f64,
    /// A factor on the nominal b0.
    #[serde(default = "default::<2>")]
    pub b0_scale: f64,
}

fn default<const K: usize>() -> f64 {
    TUNABLES[K].default
}

/// One joint's observer and law.
#[derive(Debug, Clone)]
struct Channel {
    b0: f64,
    /// z1 ≈ θ, z2 ≈ θ̇, z3 ≈ f.
    z: [f64; 3],
    /// The last applied voltage (the observer's input over the last period).
    u: f64,
    primed: bool,
}

pub struct Adrc {
    channels: [Channel; 3],
    kp: f64,
    kd: f64,
    /// The current observer's gains.
    l: [f64; 3],
    h: f64,
    /// The torque one volt makes at stall (N m/V), per joint: f in torque is z3 k / b0.
    torque_per_volt: [f64; 3],
    supply_v: f64,
}

const TUNABLES: [Tunable; 3] = [
    Tunable { name: "controller_bandwidth_hz", key: "controller_bandwidth_hz", unit: "Hz", default: 8.0, bounds: [1.0, 40.0], log: true },
    Tunable { name: "observer_bandwidth_hz", key: "observer_bandwidth_hz", unit: "Hz", default: 40.0, bounds: [5.0, 150.0], log: true },
    Tunable { name: "b0_scale", key: "b0_scale", unit: "", default: 1.0, bounds: [0.5, 2.0], log: true },
];

impl ControllerConfig for AdrcConfig {
    const KIND: &'static str = "adrc";
    const SUMMARY: &'static str = "linear ADRC per joint: a third-order extended state observer and a PD on its estimate (Gao 2003)";
    const TUNABLES: &'static [Tunable] = &TUNABLES;

    fn check(&self) -> Result<(), (String, String)> {
        check_positive(
            &[
                ("controller_bandwidth_hz", self.controller_bandwidth_hz),
                ("observer_bandwidth_hz", self.observer_bandwidth_hz),
                ("b0_scale", self.b0_scale),
            ],
            false,
        )?;
        if self.controller_bandwidth_hz >= self.observer_bandwidth_hz {
            return Err((
                "controller_bandwidth_hz".into(),
                format!(
                    "{} Hz must be below observer_bandwidth_hz ({} Hz): the observer must be the faster",
                    self.controller_bandwidth_hz, self.observer_bandwidth_hz
                ),
            ));
        }
        Ok(())
    }

    fn build(self, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, (String, String)> {
        let h = ctx.dt_s;
        ctx.check_bandwidth("observer_bandwidth_hz", self.observer_bandwidth_hz, 0.5, "half")?;
        let m = ctx.model;
        let (_, mass) = ctx.dynamics_at_home()?;
        let torque_per_volt = [0, 1, 2].map(|i| {
            let a = &m.mechanism.actuators[i];
            a.joint_torque_per_amp() / a.motor.resistance_ohm
        });
        let channels =
            [0, 1, 2].map(|i| Channel { b0: self.b0_scale * torque_per_volt[i] / mass[(i, i)], z: [0.0; 3], u: 0.0, primed: false });
        let (wc, wo) = (std::f64::consts::TAU * self.controller_bandwidth_hz, std::f64::consts::TAU * self.observer_bandwidth_hz);
        let beta = (-wo * h).exp();
        let l = [1.0 - beta.powi(3), 1.5 * (1.0 - beta).powi(2) * (1.0 + beta) / h, (1.0 - beta).powi(3) / (h * h)];
        Ok(Box::new(Adrc { channels, kp: wc * wc, kd: 2.0 * wc, l, h, torque_per_volt, supply_v: ctx.supply_voltage_v() }))
    }
}

impl Channel {
    /// The observer's prediction over the last period, then its correction by `y`.
    fn observe(&mut self, y: f64, l: &[f64; 3], h: f64) {
        let [z1, z2, z3] = self.z;
        let bu = self.b0 * self.u;
        let predicted = [z1 + h * z2 + 0.5 * h * h * (z3 + bu), z2 + h * (z3 + bu), z3];
        let e = y - predicted[0];
        self.z = [predicted[0] + l[0] * e, predicted[1] + l[1] * e, predicted[2] + l[2] * e];
    }
}

impl Controller for Adrc {
    fn update(&mut self, input: &ControlInput<'_>) -> ControlOutput {
        let r = input.reference;
        let mut out = ControlOutput::new([0.0; 3], [false; 3]);
        for (i, c) in self.channels.iter_mut().enumerate() {
            if c.primed {
                c.observe(input.theta_rad[i], &self.l, self.h);
            } else {
                c.z[0] = input.theta_rad[i];
                c.primed = true;
            }
            let [z1, z2, z3] = c.z;
            let wanted = (self.kp * (r.theta[i] - z1) + self.kd * (r.rate[i] - z2) + r.acceleration[i] - z3) / c.b0;
            c.u = wanted.clamp(-self.supply_v, self.supply_v);
            out.voltage[i] = c.u;
            out.saturated[i] = c.u != wanted;
            // the total disturbance as the torque the observer believes acts on the joint
            // (f times the nominal inertia b0 stands for; positive elbow down)
            out.signals[i] = z3 * self.torque_per_volt[i] / c.b0;
        }
        out
    }

    /// At rest at home: θ read, no rate, and f the load the holding voltage carries.
    fn reset(&mut self, rest: &RestState) {
        for (i, c) in self.channels.iter_mut().enumerate() {
            c.z = [rest.theta_rad[i], 0.0, -c.b0 * rest.holding_voltage_v[i]];
            c.u = rest.holding_voltage_v[i];
            c.primed = true;
        }
    }

    fn signal_names(&self) -> &'static [&'static str] {
        &["eso_disturbance1_nm", "eso_disturbance2_nm", "eso_disturbance3_nm"]
    }

    /// Its observer takes gravity as part of f.
    fn uses_shared_feedforward(&self) -> bool {
        false
    }
}
