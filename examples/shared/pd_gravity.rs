//! A controller the library does not contain, written against its public API: PD plus
//! gravity compensation (Takegaki & Arimoto, "A new feedback method for dynamic control
//! of manipulators", J. Dyn. Sys. Meas. Control 103, 1981), in joint torque,
//!
//!   τ = g(θ) + Kp (θ_r − θ) + Kd (θ̇_r − θ̇_f),
//!
//! turned into volts by the nominal motor. Shared by `custom_controller.rs` (the library
//! API) and `custom_cli.rs` (the whole command line).

use delta_twin_core::control::{BuildContext, ControlInput, ControlOutput, Controller, ControllerConfig, Tunable, VoltageFeedforward};
use delta_twin_core::kinematics::DeltaDynamics;

/// `[controller.pd_gravity]`: the gains in joint torque.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdGravityConfig {
    kp_nm_per_rad: f64,
    kd_nm_s_per_rad: f64,
}

pub struct PdGravity {
    gains: (f64, f64),
    dynamics: DeltaDynamics,
    motors: [VoltageFeedforward; 3],
    rate: [f64; 3],
    supply_v: f64,
}

impl ControllerConfig for PdGravityConfig {
    const KIND: &'static str = "pd_gravity";
    const SUMMARY: &'static str = "PD on the joint error plus the nominal gravity torque";
    const TUNABLES: &'static [Tunable] = &[
        Tunable { name: "kp", key: "kp_nm_per_rad", unit: "N m/rad", default: 100.0, bounds: [10.0, 1000.0], log: true },
        Tunable { name: "kd", key: "kd_nm_s_per_rad", unit: "N m s/rad", default: 6.0, bounds: [0.5, 30.0], log: true },
    ];

    fn check(&self) -> Result<(), (String, String)> {
        match (self.kp_nm_per_rad > 0.0, self.kd_nm_s_per_rad >= 0.0) {
            (false, _) => Err(("kp_nm_per_rad".into(), "must be > 0".into())),
            (_, false) => Err(("kd_nm_s_per_rad".into(), "must be >= 0".into())),
            _ => Ok(()),
        }
    }

    fn build(self, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, (String, String)> {
        let acts = &ctx.model.mechanism.actuators;
        Ok(Box::new(PdGravity {
            gains: (self.kp_nm_per_rad, self.kd_nm_s_per_rad),
            dynamics: ctx.model.dynamics_with_rotors(ctx.known_payload_kg),
            motors: [0, 1, 2].map(|i| VoltageFeedforward::new(&acts[i])),
            rate: [0.0; 3],
            supply_v: ctx.supply_voltage_v(),
        }))
    }
}

impl Controller for PdGravity {
    fn update(&mut self, input: &ControlInput<'_>) -> ControlOutput {
        let (kp, kd) = self.gains;
        let g = self.dynamics.gravity(&input.theta_rad).unwrap_or([0.0; 3]);
        let mut out = ControlOutput::new([0.0; 3], [false; 3]);
        for (i, gravity) in g.into_iter().enumerate() {
            // the reading's rate through a 2 ms first-order filter
            self.rate[i] += input.dt_s / (0.002 + input.dt_s) * (input.theta_rate_rad_s[i] - self.rate[i]);
            let r = input.reference;
            let tau = gravity + kp * (r.theta[i] - input.theta_rad[i]) + kd * (r.rate[i] - self.rate[i]);
            let wanted = self.motors[i].voltage(tau, self.rate[i]);
            out.voltage[i] = wanted.clamp(-self.supply_v, self.supply_v);
            out.saturated[i] = out.voltage[i] != wanted;
        }
        out
    }

    /// It compensates gravity itself.
    fn uses_shared_feedforward(&self) -> bool {
        false
    }
}
