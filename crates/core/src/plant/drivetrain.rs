//! The gear between each motor and its arm. A rigid gear (a URDF without gear data, or
//! the ideal drivetrain setting) passes the motor's torque straight to the shoulder and
//! carries the rotor's reflected inertia on the arm. A compliant one is built as it is:
//! the motor side (rotor and gear stages, (J_m + J_g)·N², output-referred) is its own
//! degree of freedom, coupled to the arm through the gear's play (a dead zone as wide
//! as the backlash) in series with the gear's torsional spring and damper:
//!
//!   δ = θ_m − θ_a,  α = backlash / 2,
//!   τ_c = max(0, k (δ − α) + c δ̇)  for δ > α,   min(0, k (δ + α) + c δ̇)  for δ < −α,
//!   τ_c = 0 in the play.
//!
//! This is the "physical" dead-zone model of M. Nordin and P.-O. Gutman, "Controlling
//! mechanical systems with backlash—a survey", Automatica 38(10), 2002: the contact can
//! push but never pull, so it gains no energy and does not stick at the play's ends.
//!
//! The motor side is integrated here, in step with the mechanism: each physics step
//! takes the arm's angle and rate at its start, holds the coupling torque over the step
//! on the arm (as every mechanism input is held), and advances the motor side by the
//! semi-implicit (symplectic) Euler step: at the default 1 ms and the locked gear's
//! 178 rad/s, `validate`'s ring-down measures 28.52 Hz against √(k/J)/2π = 28.35 Hz, a
//! 0.6 % frequency error (the undamped step's own is (ωh)²/24 = 0.13 %; the damper,
//! taken at the step's start, adds the rest). The same block serves rapier and the analytic
//! engine. Real bodies and a limited joint in rapier were the alternative; they would
//! put the stiff contact into the projected Gauss–Seidel solve, whose sag at 4 × 8
//! iterations is the twin's accuracy limit already (docs/physics.md), and would have
//! no counterpart in the analytic engine.

use crate::robot::GearCompliance;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drivetrain {
    Rigid,
    Compliant(GearTrain),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearTrain {
    gear: GearCompliance,
    /// The motor side's inertia at the output (kg m²).
    inertia: f64,
    /// The motor side's angle and rate, at the output (θ convention).
    theta: f64,
    omega: f64,
    /// The twist δ at rest at home, the play taken up by the holding torque: the motor
    /// encoder is zeroed there (homing under gravity), so a steady preload reads true.
    home_twist: f64,
}

impl GearTrain {
    /// At rest, the arm at `arm_theta` and carried by `holding_nm` through the gear.
    pub fn at_rest(gear: GearCompliance, inertia: f64, arm_theta: f64, holding_nm: f64) -> Self {
        let half = gear.backlash_rad / 2.0;
        let twist = if holding_nm == 0.0 { 0.0 } else { half * holding_nm.signum() + holding_nm / gear.stiffness_nm_per_rad };
        GearTrain { gear, inertia, theta: arm_theta + twist, omega: 0.0, home_twist: twist }
    }

    /// The same gear with its motor side turned `twist_rad` further, at rest: a pluck.
    pub fn plucked(mut self, twist_rad: f64) -> Self {
        self.theta += twist_rad;
        self.omega = 0.0;
        self
    }

    /// The torque the gear passes to the arm at twist `delta` and twist rate `rate`.
    pub fn coupling(&self, delta: f64, rate: f64) -> f64 {
        let half = self.gear.backlash_rad / 2.0;
        let (k, c) = (self.gear.stiffness_nm_per_rad, self.gear.damping_nm_s_per_rad);
        if delta > half {
            (k * (delta - half) + c * rate).max(0.0)
        } else if delta < -half {
            (k * (delta + half) + c * rate).min(0.0)
        } else {
            0.0
        }
    }

    /// One physics step of `h` with `motor_nm` (the gear output's torque from the motor)
    /// on the motor side and the arm at `arm_theta`, `arm_omega`; returns the coupling
    /// torque on the arm over the step.
    pub fn step(&mut self, motor_nm: f64, arm_theta: f64, arm_omega: f64, h: f64) -> f64 {
        let tau = self.coupling(self.theta - arm_theta, self.omega - arm_omega);
        self.omega += h * (motor_nm - tau) / self.inertia;
        self.theta += h * self.omega;
        tau
    }

    pub fn motor_theta(&self) -> f64 {
        self.theta
    }

    pub fn motor_omega(&self) -> f64 {
        self.omega
    }

    /// What a motor-side encoder zeroed at home reads (rad, θ convention).
    pub fn motor_reading(&self) -> f64 {
        self.theta - self.home_twist
    }

    pub fn gear(&self) -> &GearCompliance {
        &self.gear
    }

    pub fn inertia(&self) -> f64 {
        self.inertia
    }
}

impl Drivetrain {
    /// The motor's speed at the output, from the arm's (the motor's back-EMF follows it).
    pub fn motor_omega(&self, arm_omega: f64) -> f64 {
        match self {
            Drivetrain::Rigid => arm_omega,
            Drivetrain::Compliant(g) => g.motor_omega(),
        }
    }

    /// The motor side's angle (rad, θ convention).
    pub fn motor_theta(&self, arm_theta: f64) -> f64 {
        match self {
            Drivetrain::Rigid => arm_theta,
            Drivetrain::Compliant(g) => g.motor_theta(),
        }
    }

    /// What the motor-side encoder sees (before its quantization and noise).
    pub fn motor_reading(&self, arm_theta: f64) -> f64 {
        match self {
            Drivetrain::Rigid => arm_theta,
            Drivetrain::Compliant(g) => g.motor_reading(),
        }
    }

    /// One physics step: the torque the arm receives over it.
    pub fn transmit(&mut self, motor_nm: f64, arm_theta: f64, arm_omega: f64, h: f64) -> f64 {
        match self {
            Drivetrain::Rigid => motor_nm,
            Drivetrain::Compliant(g) => g.step(motor_nm, arm_theta, arm_omega, h),
        }
    }

    pub fn is_rigid(&self) -> bool {
        matches!(self, Drivetrain::Rigid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gear() -> GearCompliance {
        GearCompliance { backlash_rad: 1f64.to_radians(), stiffness_nm_per_rad: 4125.0, damping_nm_s_per_rad: 2.3 }
    }

    #[test]
    fn a_steady_holding_torque_is_carried_at_the_preloaded_twist_and_reads_true() {
        let mut g = GearTrain::at_rest(gear(), 0.13, 0.07, 2.5);
        for _ in 0..2000 {
            assert!((g.step(2.5, 0.07, 0.0, 1e-3) - 2.5).abs() < 1e-9);
        }
        assert!((g.motor_reading() - 0.07).abs() < 1e-12, "zeroed with the play preloaded");
        assert!((g.motor_theta() - 0.07 - (0.5f64.to_radians() + 2.5 / 4125.0)).abs() < 1e-12);
    }

    #[test]
    fn the_play_passes_no_torque_and_the_contact_never_pulls() {
        let g = GearTrain::at_rest(gear(), 0.13, 0.0, 0.0);
        let half = 0.5f64.to_radians();
        assert_eq!(g.coupling(0.0, 5.0), 0.0);
        assert_eq!(g.coupling(0.99 * half, 5.0), 0.0);
        assert!(g.coupling(half + 1e-3, 0.0) > 0.0);
        // leaving the contact fast: the damper would pull, the contact does not
        assert_eq!(g.coupling(half + 1e-5, -10.0), 0.0);
        assert_eq!(g.coupling(-half - 1e-5, 10.0), 0.0);
    }

    /// A free motor side bouncing between the play's ends against a locked arm: in
    /// each free flight its energy is all kinetic and exact, and from one flight to the
    /// next it never grows; the damper takes some at every contact.
    #[test]
    fn bouncing_in_the_play_never_gains_energy() {
        let mut g = GearTrain::at_rest(gear(), 0.13, 0.0, 0.0);
        g.omega = 0.5;
        let mut flights: Vec<f64> = Vec::new();
        let mut in_flight = true;
        for _ in 0..20_000 {
            g.step(0.0, 0.0, 0.0, 1e-3);
            let free = g.coupling(g.theta, g.omega) == 0.0 && g.theta.abs() < g.gear.backlash_rad / 2.0;
            if free && !in_flight {
                flights.push(0.5 * g.inertia * g.omega * g.omega);
            }
            in_flight = free;
        }
        assert!(flights.len() > 5, "{} flights", flights.len());
        assert!(flights.windows(2).all(|w| w[1] <= w[0]), "{flights:?}");
        assert!(flights[flights.len() - 1] < 0.5 * flights[0], "the damper took energy out: {flights:?}");
    }
}
