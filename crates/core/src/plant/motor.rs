//! Brushed DC motor, gearhead and current-limited drive for one joint.
//!
//! Armature: V = R·i + L·di/dt + Ke·ω_m, τ_m = Kt·i, ω_m = N·ω_joint.
//! Over one step the back-EMF is held, so the current obeys a linear first-order
//! ODE whose exact solution is used: i(t+dt) = i_ss + (i − i_ss)·exp(−dt·R/L).
//! That is stable for any dt, unlike explicit Euler at dt ≫ L/R (≈ 0.26 ms here).
//! The drive clamps the supply voltage and, like a servo amplifier's current loop,
//! the current: at its peak value until an I²t budget is spent, then at its
//! continuous value. The gearhead multiplies by N·η and caps the output torque.
//! The rotor's reflected inertia (J_m + J_g)·N² is not integrated here: it is part
//! of the plant's rigid-body dynamics (see `ActuatorSpec::reflected_inertia_kg_m2`).

use serde::Serialize;

use crate::robot::ActuatorSpec;

#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct MotorOutput {
    /// Terminal voltage actually applied (after supply and current limiting).
    pub voltage_v: f64,
    pub current_a: f64,
    pub motor_torque_nm: f64,
    /// Torque delivered to the joint after gear, efficiency and the torque cap.
    pub joint_torque_nm: f64,
    pub voltage_saturated: bool,
    pub current_limited: bool,
}

#[derive(Debug, Clone)]
pub struct DcMotor {
    pub spec: ActuatorSpec,
    current_a: f64,
    /// ∫(i² − i_cont²) dt, kept ≥ 0; peak current is allowed while it is below the budget.
    i2t: f64,
}

impl DcMotor {
    pub fn new(spec: &ActuatorSpec) -> Self {
        DcMotor { spec: spec.clone(), current_a: 0.0, i2t: 0.0 }
    }

    pub fn current_a(&self) -> f64 {
        self.current_a
    }

    /// Sets the armature current (e.g. to start a run in steady state).
    pub fn set_current(&mut self, current_a: f64) {
        self.current_a = current_a;
    }

    fn continuous_current(&self) -> f64 {
        self.spec.motor.nominal_current_a.min(self.spec.drive.continuous_current_a)
    }

    /// The current limit the drive enforces now.
    pub fn current_limit_a(&self) -> f64 {
        let d = &self.spec.drive;
        let budget = (d.peak_current_a.powi(2) - self.continuous_current().powi(2)) * d.peak_current_time_s;
        if self.i2t < budget {
            d.peak_current_a
        } else {
            self.continuous_current()
        }
    }

    /// The armature voltage that drives current `i` at joint speed `omega` in steady state.
    pub fn steady_voltage(&self, current_a: f64, joint_speed_rad_s: f64) -> f64 {
        let m = &self.spec.motor;
        m.resistance_ohm * current_a + m.back_emf_v_s_per_rad * self.spec.gearhead.ratio * joint_speed_rad_s
    }

    /// Advances the armature by `dt` under voltage command `voltage_cmd_v` at joint speed `omega`.
    pub fn step(&mut self, voltage_cmd_v: f64, joint_speed_rad_s: f64, dt_s: f64) -> MotorOutput {
        let (m, g, d) = (&self.spec.motor, &self.spec.gearhead, &self.spec.drive);
        let vmax = d.supply_voltage_v;
        let v = voltage_cmd_v.clamp(-vmax, vmax);
        let omega_m = g.ratio * joint_speed_rad_s;
        let emf = m.back_emf_v_s_per_rad * omega_m;
        let i_ss = (v - emf) / m.resistance_ohm;
        let decay = (-dt_s * m.resistance_ohm / m.inductance_h).exp();
        let mut i = i_ss + (self.current_a - i_ss) * decay;
        let limit = self.current_limit_a();
        let current_limited = i.abs() > limit;
        let mut applied = v;
        if current_limited {
            i = i.clamp(-limit, limit);
            // the voltage that yields the clamped current over this step
            applied = (emf + m.resistance_ohm * (i - self.current_a * decay) / (1.0 - decay)).clamp(-vmax, vmax);
        }
        self.conduct(i, dt_s, applied, voltage_cmd_v.abs() > vmax, current_limited)
    }

    /// Advances by `dt` with the drive's current loop holding `current_a` (a drive in
    /// current mode, as a log's currents replay): the current within the drive's limit,
    /// the voltage what it takes at joint speed `omega` in steady state.
    pub fn step_current(&mut self, current_a: f64, joint_speed_rad_s: f64, dt_s: f64) -> MotorOutput {
        let limit = self.current_limit_a();
        let i = current_a.clamp(-limit, limit);
        let vmax = self.spec.drive.supply_voltage_v;
        let v = self.steady_voltage(i, joint_speed_rad_s);
        self.conduct(i, dt_s, v.clamp(-vmax, vmax), v.abs() > vmax, current_a.abs() > limit)
    }

    /// Carries current `i` for `dt`: the I²t budget, and the torque through the gearhead.
    fn conduct(&mut self, i: f64, dt_s: f64, voltage_v: f64, voltage_saturated: bool, current_limited: bool) -> MotorOutput {
        let (m, g) = (&self.spec.motor, &self.spec.gearhead);
        self.current_a = i;
        self.i2t = (self.i2t + (i * i - self.continuous_current().powi(2)) * dt_s).max(0.0);
        let motor_torque = m.torque_constant_nm_per_a * i;
        let joint_torque = (motor_torque * g.ratio * g.efficiency).clamp(-g.intermittent_torque_nm, g.intermittent_torque_nm);
        MotorOutput {
            voltage_v,
            current_a: i,
            motor_torque_nm: motor_torque,
            joint_torque_nm: joint_torque,
            voltage_saturated,
            current_limited,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::*;

    fn spec() -> ActuatorSpec {
        ActuatorSpec {
            transmission: "t".into(),
            joint: "j".into(),
            motor: MotorSpec {
                part: "test".into(),
                resistance_ohm: 0.317,
                inductance_h: 82.3e-6,
                torque_constant_nm_per_a: 0.0302,
                back_emf_v_s_per_rad: 0.0302,
                rotor_inertia_kg_m2: 142e-7,
                nominal_current_a: 5.77,
                no_load_current_a: 0.137,
            },
            gearhead: GearheadSpec {
                part: "g".into(),
                ratio: 1.0,
                efficiency: 1.0,
                inertia_kg_m2: 0.0,
                continuous_torque_nm: 1e9,
                intermittent_torque_nm: 1e9,
                compliance: None,
            },
            drive: DriveSpec {
                part: "d".into(),
                supply_voltage_v: 24.0,
                peak_current_a: 1e6,
                continuous_current_a: 1e6,
                peak_current_time_s: 1.0,
            },
            encoder: None,
            arm_encoder: None,
        }
    }

    #[test]
    fn locked_rotor_current_is_v_over_r_with_the_electrical_time_constant() {
        let mut m = DcMotor::new(&spec());
        let tau_e = 82.3e-6 / 0.317;
        let dt = tau_e / 50.0;
        let mut t = 0.0;
        while t < tau_e - 1e-12 {
            m.step(12.0, 0.0, dt);
            t += dt;
        }
        // after one time constant the current reached 1 − 1/e of V/R
        let i_final = 12.0 / 0.317;
        assert!((m.current_a() / i_final - (1.0 - (-1.0f64).exp())).abs() < 1e-9);
        for _ in 0..5000 {
            m.step(12.0, 0.0, dt);
        }
        assert!((m.current_a() - i_final).abs() < 1e-9);
    }

    #[test]
    fn exact_update_is_stable_at_a_step_much_longer_than_l_over_r() {
        let mut m = DcMotor::new(&spec());
        for _ in 0..100 {
            let o = m.step(24.0, 0.0, 1e-3); // 1 ms ≈ 4 L/R; explicit Euler would diverge
            assert!(o.current_a.is_finite() && o.current_a <= 24.0 / 0.317 + 1e-9);
        }
    }

    /// Rotor alone on the shaft: J ω' = Kt i. No-load speed V/Ke and mechanical time constant R J / (Kt Ke).
    #[test]
    fn no_load_speed_and_mechanical_time_constant() {
        let s = spec();
        let mut m = DcMotor::new(&s);
        let j = s.motor.rotor_inertia_kg_m2;
        let dt = 1e-6;
        let tau_m = s.motor.resistance_ohm * j / (s.motor.torque_constant_nm_per_a * s.motor.back_emf_v_s_per_rad);
        let w_nl = 24.0 / s.motor.back_emf_v_s_per_rad;
        let mut w = 0.0;
        let mut t = 0.0;
        let mut w_at_tau = None;
        while t < 10.0 * tau_m {
            let o = m.step(24.0, w, dt);
            w += o.motor_torque_nm / j * dt;
            t += dt;
            if w_at_tau.is_none() && t >= tau_m {
                w_at_tau = Some(w);
            }
        }
        assert!((w / w_nl - 1.0).abs() < 1e-3, "no-load speed {w} vs {w_nl}");
        // with L ≪ R J/K² the speed rises like 1 − exp(−t/τ_m); L shifts it by about τ_e/τ_m
        let frac = w_at_tau.unwrap() / w_nl;
        assert!((frac - (1.0 - (-1.0f64).exp())).abs() < 0.03, "fraction at tau_m = {frac}");
    }

    #[test]
    fn power_balance_holds_at_every_state() {
        let s = spec();
        let m = &s.motor;
        // V i = R i² + τ ω_m + L i di/dt, with di/dt from the armature equation
        for (v, i, w) in [(24.0, 3.0, 200.0), (-10.0, 5.0, -50.0), (5.0, -2.0, 700.0)] {
            let didt = (v - m.resistance_ohm * i - m.back_emf_v_s_per_rad * w) / m.inductance_h;
            let lhs = v * i;
            let rhs = m.resistance_ohm * i * i + m.torque_constant_nm_per_a * i * w + m.inductance_h * i * didt;
            assert!((lhs - rhs).abs() < 1e-9 * lhs.abs().max(1.0));
        }
        // and over a simulated run the energy books close: ∫V i = ∫R i² + ∫τ ω + ½ L i²
        let mut motor = DcMotor::new(&s);
        let (dt, j) = (1e-6, m.rotor_inertia_kg_m2);
        let (mut w, mut e_in, mut e_r, mut e_mech) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..20_000 {
            let i0 = motor.current_a();
            let o = motor.step(12.0, w, dt);
            let i_mid = 0.5 * (i0 + o.current_a);
            e_in += 12.0 * i_mid * dt;
            e_r += m.resistance_ohm * 0.5 * (i0 * i0 + o.current_a * o.current_a) * dt;
            let w0 = w;
            w += o.motor_torque_nm / j * dt;
            e_mech += m.torque_constant_nm_per_a * i_mid * 0.5 * (w0 + w) * dt;
        }
        let e_l = 0.5 * m.inductance_h * motor.current_a().powi(2);
        let balance = (e_in - e_r - e_mech - e_l) / e_in;
        assert!(balance.abs() < 2e-3, "energy balance off by {balance}");
    }

    #[test]
    fn drive_limits_voltage_and_current_and_folds_back_after_i2t() {
        let mut s = spec();
        s.drive.peak_current_a = 30.0;
        s.drive.continuous_current_a = 10.0;
        s.drive.peak_current_time_s = 0.1;
        let mut m = DcMotor::new(&s);
        let o = m.step(100.0, 0.0, 1e-3);
        assert!(o.voltage_saturated && o.current_limited);
        assert!((o.current_a - 30.0).abs() < 1e-12);
        assert!(o.voltage_v <= 24.0);
        // I²t budget (30² − 5.77²)·0.1 s is spent after about 0.1 s at 30 A
        for _ in 0..120 {
            m.step(24.0, 0.0, 1e-3);
        }
        assert!((m.current_a() - 5.77).abs() < 1e-9, "folded back to continuous, got {}", m.current_a());
    }

    #[test]
    fn gearhead_scales_and_caps_torque() {
        let mut s = spec();
        s.gearhead.ratio = 74.0;
        s.gearhead.efficiency = 0.72;
        s.gearhead.intermittent_torque_nm = 22.5;
        let mut m = DcMotor::new(&s);
        m.set_current(5.0);
        let o = m.step(m.steady_voltage(5.0, 0.0), 0.0, 1e-3);
        assert!((o.joint_torque_nm - 5.0 * 0.0302 * 74.0 * 0.72).abs() < 1e-9);
        m.set_current(40.0);
        let o = m.step(m.steady_voltage(40.0, 0.0), 0.0, 1e-3);
        assert_eq!(o.joint_torque_nm, 22.5);
    }
}
