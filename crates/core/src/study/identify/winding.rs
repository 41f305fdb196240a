//! What the current does inside one sample. A drive holds its voltage V over the
//! sample of length h while the motor accelerates, so the back-EMF ramps with the
//! motor speed; over the sample the winding obeys
//!
//!   L di/dt = V − R i − K_e N (ω₀ + s t),   s = (ω₁ − ω₀)/h,
//!
//! whose exact solution, with τ = L/R, a = e^(−h/τ), A = (V − K_e N ω₀)/R and
//! B = K_e N s/R, is i(t) = A − B (t − τ) + (i₀ − A − B τ) e^(−t/τ). Two things follow:
//!
//! - **The voltage equation** stays linear in R and K_e:
//!   V = R (i₁ − a i₀)/(1 − a) + K_e N ω_eff,  ω_eff = ω₀ + s (h/(1 − a) − τ),
//!   the speed at the point of the sample the current's lag weights (about three
//!   quarters through it at the shipped winding).
//! - **The torque over the sample** is the current's mean, not its value at either end:
//!   ī = A − B (h/2 − τ) + (i₀ − A − B τ)(1 − a) τ/h, with A from the two samples.
//!
//! Reading the current at the sample's end instead (or a held back-EMF) puts a torque
//! proportional to the acceleration into every equation downstream: on the shipped
//! winding (τ a quarter of a sample) the gear's torque came out 3.6 % of the rotor's
//! inertial torque off, and the upper arms' masses 2 % high on a nominal machine. This is
//! the exact discretization of a linear system under a held input with a ramping
//! disturbance (K. J. Åström and B. Wittenmark, "Computer-Controlled Systems", 3rd ed.,
//! 1997, ch. 2, with the first-order hold of the back-EMF).

/// One arm's winding as the identification assumes it (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Winding {
    /// The sample's length (s).
    pub h: f64,
    pub resistance_ohm: f64,
    pub inductance_h: f64,
    /// K_e N: the back-EMF per rad/s of the gear's output (V s/rad).
    pub back_emf_v_s_per_rad: f64,
}

impl Winding {
    fn tau(&self) -> f64 {
        self.inductance_h / self.resistance_ohm
    }

    /// e^(−h R/L): what is left of a current step after one sample.
    pub fn decay(&self) -> f64 {
        (-self.h / self.tau()).exp()
    }

    /// The current the held voltage drives, in the voltage equation's R term:
    /// (i₁ − a i₀)/(1 − a).
    pub fn driven_current(&self, i0: f64, i1: f64) -> f64 {
        let a = self.decay();
        (i1 - a * i0) / (1.0 - a)
    }

    /// The output speed the back-EMF term of the voltage equation takes, from the speeds
    /// at the sample's start and end (rad/s).
    pub fn effective_speed(&self, omega0: f64, omega1: f64) -> f64 {
        let a = self.decay();
        omega0 + (omega1 - omega0) / self.h * (self.h / (1.0 - a) - self.tau())
    }

    /// The mean current over the sample from its ends `i0`, `i1` and the output speeds
    /// at its ends (A).
    pub fn mean_current(&self, i0: f64, i1: f64, omega0: f64, omega1: f64) -> f64 {
        let (h, tau, a) = (self.h, self.tau(), self.decay());
        let b = self.back_emf_v_s_per_rad * (omega1 - omega0) / h / self.resistance_ohm;
        let steady = (i1 - a * i0 + b * (h - tau + a * tau)) / (1.0 - a);
        steady - b * (h / 2.0 - tau) + (i0 - steady - b * tau) * (1.0 - a) * tau / h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped winding (maxon RE 40 with the 91:1 gearhead) at 1 kHz.
    fn winding() -> Winding {
        Winding { h: 1e-3, resistance_ohm: 0.317, inductance_h: 82.3e-6, back_emf_v_s_per_rad: 0.0302 * 91.0 }
    }

    /// The winding integrated finely under a held voltage and a speed ramp: the mean and
    /// the end current, and the voltage equation's two sides.
    #[test]
    fn the_formulas_match_a_fine_integration_of_the_winding() {
        let w = winding();
        let (v, i0, omega0, omega1) = (6.0, -2.0, 1.5, 1.9);
        let n = 200_000;
        let dt = w.h / n as f64;
        let (mut i, mut sum) = (i0, 0.0);
        for k in 0..n {
            // midpoint rule on the exact-in-step linear ODE
            let t = (k as f64 + 0.5) * dt;
            let emf = w.back_emf_v_s_per_rad * (omega0 + (omega1 - omega0) * t / w.h);
            let di = (v - w.resistance_ohm * i - emf) / w.inductance_h;
            let mid = i + 0.5 * dt * di;
            let di_mid = (v - w.resistance_ohm * mid - emf) / w.inductance_h;
            sum += dt * mid;
            i += dt * di_mid;
        }
        let (mean, i1) = (sum / w.h, i);
        assert!((w.mean_current(i0, i1, omega0, omega1) - mean).abs() < 1e-6 * mean.abs().max(1.0), "{mean}");
        let rhs = w.resistance_ohm * w.driven_current(i0, i1) + w.back_emf_v_s_per_rad * w.effective_speed(omega0, omega1);
        assert!((rhs - v).abs() < 1e-6, "{rhs} against {v}");
        // a held back-EMF (the speed at the end) misses by the ramp's share
        let held = w.resistance_ohm * w.driven_current(i0, i1) + w.back_emf_v_s_per_rad * omega1;
        assert!((held - v).abs() > 0.1, "{held}");
    }
}
