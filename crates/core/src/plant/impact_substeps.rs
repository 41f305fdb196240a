//! rapier's substeps raised in the physics steps where an arm's torque changes fast: the
//! impacts of a gear's play. Under the multirate coupling (`plant/drivetrain.rs`) the
//! contact itself is resolved in 50 µs sub-steps, and what is left unconverged is
//! rapier's own substep: an impact's torque step, taken in 4 substeps of 0.25 ms, sets
//! the other arms moving through the platform wrong by a fifth in the paper step's y
//! overshoot, and 16 substeps (62.5 µs) are within 2 % of a 0.05 ms step. Those steps
//! are a few per cent of a move (the impacts of the saturated paper step: 185 of
//! 3000), so solving only them finely buys the fine answer at a fraction of its price.
//! This is step-size control by an event indicator rather than an error estimate (E.
//! Hairer, S. P. Nørsett and G. Wanner, "Solving Ordinary Differential Equations I",
//! II.4): rapier gives no error estimate, and the torque's rate of change is what its
//! substeps must follow. The trigger and its threshold are measured
//! (docs/drivetrain.md, "Convergence").

use super::physics::PhysicsConfig;

/// Which rapier substep count each physics step takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactSubsteps {
    /// The configured substeps, for the steps without an impact.
    pub base: usize,
    /// The substeps of a step whose torque changed fast (never fewer than `base`).
    pub impact: usize,
    /// The change of an arm's torque from one step to the next, per second, above which
    /// a step counts as an impact (N m/s).
    pub torque_rate_nm_per_s: f64,
}

impl ImpactSubsteps {
    /// The schedule of `physics`, or None where every step takes the same substeps:
    /// without a compliant gear, under the held coupling (whose torque held over the
    /// step moves away from the converged answer as the substeps grow), or where the
    /// impact substeps add none.
    pub fn of(physics: &PhysicsConfig, compliant: bool) -> Option<Self> {
        let schedule = ImpactSubsteps {
            base: physics.substeps,
            impact: physics.impact_substeps.max(physics.substeps),
            torque_rate_nm_per_s: physics.impact_torque_rate_nm_per_s,
        };
        let multirate = physics.gear_coupling.sub_steps(physics.dt_s, physics.contact_step_s) > 1;
        (compliant && multirate && schedule.impact > schedule.base).then_some(schedule)
    }

    /// The substeps of a physics step of `dt_s` whose arm torques are `tau`, after a
    /// step that took `last`.
    pub fn for_step(&self, last: [f64; 3], tau: [f64; 3], dt_s: f64) -> usize {
        let jump = (0..3).map(|i| (tau[i] - last[i]).abs()).fold(0.0, f64::max);
        if jump > self.torque_rate_nm_per_s * dt_s {
            self.impact
        } else {
            self.base
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::GearCoupling;

    #[test]
    fn only_a_fast_change_of_torque_takes_the_impact_substeps() {
        let physics = PhysicsConfig { gear_coupling: GearCoupling::Multirate, ..PhysicsConfig::default() };
        let s = ImpactSubsteps::of(&physics, true).unwrap();
        assert_eq!((s.base, s.impact), (4, 16));
        let limit = s.torque_rate_nm_per_s * 1e-3;
        assert_eq!(s.for_step([1.0, 2.0, 3.0], [1.0, 2.0 - 0.99 * limit, 3.0], 1e-3), 4);
        assert_eq!(s.for_step([1.0, 2.0, 3.0], [1.0, 2.0, 3.0 + 1.01 * limit], 1e-3), 16);
    }

    #[test]
    fn a_rigid_gear_the_held_coupling_or_no_extra_substeps_keep_one_count() {
        let multirate = PhysicsConfig { gear_coupling: GearCoupling::Multirate, ..PhysicsConfig::default() };
        assert!(ImpactSubsteps::of(&multirate, false).is_none());
        assert!(ImpactSubsteps::of(&PhysicsConfig { gear_coupling: GearCoupling::Held, ..multirate.clone() }, true).is_none());
        assert!(ImpactSubsteps::of(&PhysicsConfig { impact_substeps: 4, ..multirate.clone() }, true).is_none());
        // more substeps than the impact count: every step takes them
        assert!(ImpactSubsteps::of(&PhysicsConfig { substeps: 32, ..multirate }, true).is_none());
    }
}
