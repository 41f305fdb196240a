//! Backlash compensation for a loop on the motor encoder alone: the reference it tracks
//! there, shifted by the twist the nominal gear needs to carry the feedforward torque,
//!
//!   θ_r,motor = θ_r + α·tanh(τ_ff / τ_band) + τ_ff / k − δ_home,
//!
//! half the play (α) on the flank the torque presses, the gear spring's τ/k, less the
//! twist the motor encoder was zeroed with at home (the holding torque's, by the same
//! law). This is the backlash inverse of M. Nordin and P.-O. Gutman, "Controlling
//! mechanical systems with backlash—a survey", Automatica 38(10), 2002, §4, with the
//! flank guessed from the sign of the model's torque. The guess is the method's known
//! weakness: in a fast deceleration the motor side's own inertia (0.130 kg m² at the
//! output on the GP 42 C) carries it across the play before the model's torque changes
//! sign, and the compensation then pushes the wrong way. `tanh` over τ_band (about the
//! shoulder's breakaway torque) keeps a torque passing zero from stepping the reference.
//! With an arm encoder, or with both, the loop sees the arm and needs none of this.

use super::controller::NominalGear;

#[derive(Debug, Clone)]
pub struct BacklashCompensation {
    gears: [Option<NominalGear>; 3],
    band_nm: f64,
    home_twist: [f64; 3],
}

impl BacklashCompensation {
    /// For `gears` (the nominal ones), the flank switched over `band_nm`, the encoders
    /// zeroed under `holding_nm` (the model's holding torque at home).
    pub fn new(gears: [Option<NominalGear>; 3], band_nm: f64, holding_nm: [f64; 3]) -> Self {
        let mut c = BacklashCompensation { gears, band_nm, home_twist: [0.0; 3] };
        c.home_twist = [0, 1, 2].map(|i| c.twist(i, holding_nm[i]));
        c
    }

    /// The gear's twist (rad) carrying `torque_nm` on joint `i`, by the nominal gear.
    fn twist(&self, i: usize, torque_nm: f64) -> f64 {
        self.gears[i].map_or(0.0, |g| g.backlash_rad / 2.0 * (torque_nm / self.band_nm).tanh() + torque_nm / g.stiffness_nm_per_rad)
    }

    /// The motor encoder's reference for joint angles `theta_rad` carried by `torque_nm`.
    pub fn motor_reference(&self, theta_rad: [f64; 3], torque_nm: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|i| theta_rad[i] + self.twist(i, torque_nm[i]) - self.home_twist[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gear() -> Option<NominalGear> {
        Some(NominalGear {
            backlash_rad: 1f64.to_radians(),
            stiffness_nm_per_rad: 4125.0,
            damping_nm_s_per_rad: 2.3,
            motor_side_inertia_kg_m2: 0.13,
        })
    }

    #[test]
    fn at_the_homing_torque_it_shifts_nothing_and_across_the_play_it_shifts_the_whole_play() {
        let c = BacklashCompensation::new([gear(); 3], 0.25, [-2.5; 3]);
        assert_eq!(c.motor_reference([0.1; 3], [-2.5; 3]), [0.1; 3]);
        // from the flank it was homed on to the other, by the play and the spring's change
        let shifted = c.motor_reference([0.1; 3], [2.5; 3])[0] - 0.1;
        let expected = 1f64.to_radians() * (2.5f64 / 0.25).tanh() + 5.0 / 4125.0;
        assert!((shifted - expected).abs() < 1e-12, "{shifted} vs {expected}");
        // a rigid gear needs none
        let rigid = BacklashCompensation::new([None; 3], 0.25, [-2.5; 3]);
        assert_eq!(rigid.motor_reference([0.1; 3], [2.5; 3]), [0.1; 3]);
    }
}
