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
//! The motor sides are integrated here, in step with the mechanism ([`transmit`]), in
//! one of two couplings (`[physics] gear_coupling`, [`GearCoupling`]):
//!
//! - **multirate** (the default): the physics step is cut into sub-steps of at most
//!   `[physics] contact_step_s` (default [`DEFAULT_CONTACT_STEP_S`], 20 at 1 ms), in
//!   which the three motor sides, their motors (so the back-EMF follows a bounce) and a
//!   stand-in for the arms advance together by symplectic Euler. The stand-in is the
//!   arms' own dynamics linearized over the step:
//!   the true mechanism's mass matrix at the step's start (Codourey's closed form, which
//!   couples the arms through the platform) and the rest of their acceleration (gravity,
//!   rods, friction, loads) as the last step showed it. The mechanism takes each gear's
//!   mean coupling torque over its step: the impulse the contact passed. This is
//!   multirate integration of a stiff subsystem inside a slow one (C. W. Gear and
//!   D. R. Wells, "Multirate linear multistep methods", BIT 24(4), 1984). With rapier's
//!   substeps raised at the impacts (`plant/impact_substeps.rs`) the paper step at 1 ms
//!   is within 1.1 % of a 0.05 ms step, and `validate`'s locked ring-down within 0.02 %
//!   of √(k/J) (docs/drivetrain.md, "Convergence").
//! - **held**: each physics step takes the arm's angle and rate at its start, holds the
//!   coupling torque over the step on the arm (as every mechanism input is held), and
//!   advances the motor side and its motor by one semi-implicit (symplectic) Euler step.
//!   The ring-down then measures 28.52 Hz against √(k/J)/2π = 28.35 Hz (0.6 %), and
//!   where a saturated move crosses the play fast it is not converged: the paper step
//!   overshoots 12.82 mm at 1 ms against 11.54 mm at 0.05 ms. It is kept to compare with.
//!
//! Held is the multirate loop with one sub-step, so one piece of code serves both. The
//! same block serves rapier and the analytic engine. Real bodies and a limited joint in
//! rapier were the alternative; they would put the stiff contact into the projected
//! Gauss–Seidel solve, whose sag at 4 × 10 iterations is the twin's accuracy limit
//! already (docs/physics.md), and would have no counterpart in the analytic engine.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::robot::GearCompliance;

/// The longest sub-step of the contacts by default (s, `[physics] contact_step_s`). The
/// locked gear rings at 28 Hz and the contact against a free arm at about 50 Hz, so
/// 50 µs resolves either to better than 0.01 % in frequency, at a cost (three joints ×
/// 20 scalar updates a millisecond) that does not show beside the mechanism's step. The
/// motors' windings are advanced in the same sub-steps with the back-EMF of each one's
/// start, which leaves the currents a first-order error: about 0.1 % in a resistance
/// identified from them (docs/twin-your-machine.md), a tenth of that at 5 µs.
pub const DEFAULT_CONTACT_STEP_S: f64 = 5e-5;

/// The arms as the gears see them over one physics step, linearized: their angles and
/// rates at the step's start, the inverse of their mass matrix there, and the
/// acceleration they would have without any gear torque (the rest of their torque:
/// gravity, the rods, friction, the loads).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arms {
    pub theta: [f64; 3],
    pub omega: [f64; 3],
    pub inverse_inertia: Matrix3<f64>,
    pub free_acceleration: [f64; 3],
}

impl Arms {
    /// Arms held still at `theta` (a bench's locked outputs).
    pub fn locked(theta: [f64; 3]) -> Self {
        Arms { theta, omega: [0.0; 3], inverse_inertia: Matrix3::zeros(), free_acceleration: [0.0; 3] }
    }
}

/// How each gear's contact couples to the mechanism over a physics step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GearCoupling {
    /// The gear's torque at the step's start, held over it.
    Held,
    /// The contacts in sub-steps of at most `[physics] contact_step_s`, with the motors and a
    /// linearized stand-in for the arms; the mechanism takes the mean torque.
    #[default]
    Multirate,
}

impl GearCoupling {
    /// The contact's sub-steps in a physics step of `h`, each at most `contact_step_s`.
    pub fn sub_steps(self, h: f64, contact_step_s: f64) -> usize {
        match self {
            GearCoupling::Held => 1,
            GearCoupling::Multirate => ((h / contact_step_s).ceil() as usize).max(1),
        }
    }
}

/// One physics step of `h` of the three gears against `arms`, in `sub_steps`, each gear
/// driven by its motor: `motor(i, speed, hs)` advances motor i by a sub-step `hs` at its
/// speed (at the gear's output) and returns its torque there, so the motor's back-EMF
/// follows the motor side through a bounce. Returns the torque each arm receives over
/// the step: the mean over the sub-steps (a compliant gear's impulse over h).
pub fn transmit(
    drivetrains: &mut [Drivetrain; 3],
    arms: &Arms,
    h: f64,
    sub_steps: usize,
    motor: &mut dyn FnMut(usize, f64, f64) -> f64,
) -> [f64; 3] {
    let n = sub_steps.max(1);
    let hs = h / n as f64;
    let (mut theta, mut omega) = (Vector3::from(arms.theta), Vector3::from(arms.omega));
    let free = Vector3::from(arms.free_acceleration);
    let mut sum = [0.0; 3];
    for _ in 0..n {
        let tau = Vector3::from_fn(|i, _| match &mut drivetrains[i] {
            Drivetrain::Rigid => motor(i, omega[i], hs),
            Drivetrain::Compliant(g) => {
                let motor_nm = motor(i, g.motor_omega(), hs);
                g.advance(motor_nm, theta[i], omega[i], hs)
            }
        });
        omega += hs * (free + arms.inverse_inertia * tau);
        theta += hs * omega;
        for i in 0..3 {
            sum[i] += tau[i];
        }
    }
    // equal sub-steps: the impulse over h is the mean (and one sub-step's torque itself)
    sum.map(|t| t / n as f64)
}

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

    /// One sub-step of `h` with `motor_nm` (the gear output's torque from the motor) on
    /// the motor side and the arm at `arm_theta`, `arm_omega`; returns the coupling torque
    /// on the arm at the sub-step's start.
    fn advance(&mut self, motor_nm: f64, arm_theta: f64, arm_omega: f64, h: f64) -> f64 {
        let tau = self.coupling(self.theta - arm_theta, self.omega - arm_omega);
        self.omega += h * (motor_nm - tau) / self.inertia;
        self.theta += h * self.omega;
        tau
    }

    /// One physics step of `h` against an arm held at `arm_theta` (a bench's locked
    /// output), in `coupling`'s sub-steps at the default contact step; returns the mean
    /// coupling torque.
    pub fn step_locked(&mut self, motor_nm: f64, arm_theta: f64, h: f64, coupling: GearCoupling) -> f64 {
        let mut one = [Drivetrain::Compliant(*self), Drivetrain::Rigid, Drivetrain::Rigid];
        let locked = Arms::locked([arm_theta, 0.0, 0.0]);
        let tau = transmit(&mut one, &locked, h, coupling.sub_steps(h, DEFAULT_CONTACT_STEP_S), &mut |_, _, _| motor_nm)[0];
        if let Drivetrain::Compliant(g) = one[0] {
            *self = g;
        }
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

    const COUPLINGS: [GearCoupling; 2] = [GearCoupling::Held, GearCoupling::Multirate];

    #[test]
    fn a_steady_holding_torque_is_carried_at_the_preloaded_twist_and_reads_true() {
        for coupling in COUPLINGS {
            let mut g = GearTrain::at_rest(gear(), 0.13, 0.07, 2.5);
            for _ in 0..2000 {
                assert!((g.step_locked(2.5, 0.07, 1e-3, coupling) - 2.5).abs() < 1e-9);
            }
            assert!((g.motor_reading() - 0.07).abs() < 1e-12, "zeroed with the play preloaded");
            assert!((g.motor_theta() - 0.07 - (0.5f64.to_radians() + 2.5 / 4125.0)).abs() < 1e-12);
        }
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
        for coupling in COUPLINGS {
            let mut g = GearTrain::at_rest(gear(), 0.13, 0.0, 0.0);
            g.omega = 0.5;
            let mut flights: Vec<f64> = Vec::new();
            let mut in_flight = true;
            for _ in 0..20_000 {
                g.step_locked(0.0, 0.0, 1e-3, coupling);
                let free = g.coupling(g.theta, g.omega) == 0.0 && g.theta.abs() < g.gear.backlash_rad / 2.0;
                if free && !in_flight {
                    flights.push(0.5 * g.inertia * g.omega * g.omega);
                }
                in_flight = free;
            }
            assert!(flights.len() > 5, "{coupling:?}: {} flights", flights.len());
            assert!(flights.windows(2).all(|w| w[1] <= w[0]), "{coupling:?}: {flights:?}");
            assert!(flights[flights.len() - 1] < 0.5 * flights[0], "{coupling:?}: the damper took energy out: {flights:?}");
        }
    }
}
