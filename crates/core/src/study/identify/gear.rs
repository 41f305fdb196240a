//! The gear's play and stiffness from its two ends: with the motor encoder before the
//! play and the arm encoder after it, the twist δ = θ_m − θ_a is measured, and the
//! torque the gear passes is the motor's less what its own rotor takes,
//! τ_c = K_t N η i − J_r θ̈_m. In contact (`plant/drivetrain.rs`)
//! τ_c = k δ − k α sgn(τ_c) + c δ̇, linear in k, kα and c; the backlash is 2α. A motor
//! encoder zeroed at home reads the twist less the twist at home, so the fit carries an
//! intercept for it: τ_c = k δ' + k δ_home − k α sgn(τ_c) + c δ̇'.

use super::least_squares::{solve, Fit, Rows};
use super::measurements::Measurements;

/// Samples that carry at least this torque (N m), and are this long before or after the
/// torque's sign changes (s), are in contact for sure: the filter smears each crossing
/// of the play, a nonlinear event it cannot keep, over a few milliseconds.
pub const CONTACT_NM: f64 = 0.5;
pub const CROSSING_S: f64 = 0.03;

/// Each side of the play must carry at least this many contact samples (half a second
/// at the decimated rate): a gear whose torque never reverses shows no play, only its
/// stiffness.
pub const SIDE_SAMPLES: usize = 50;

/// Arm i's fit [k, kα, c, k δ_home], from the gear torques `tau_c`; Err why not.
pub fn fit(m: &Measurements, arm: usize, tau_c: &[f64]) -> Result<Fit, String> {
    if !m.arm_encoder {
        return Err("the logs carry no arm encoder, so the gear's twist is not measured".into());
    }
    let s = &m.arms[arm];
    let window = (CROSSING_S / m.dt_s).ceil() as usize;
    let mut near = vec![false; m.samples];
    for k in 1..m.samples {
        if tau_c[k].signum() != tau_c[k - 1].signum() {
            near[k.saturating_sub(window)..(k + window).min(m.samples)].iter_mut().for_each(|n| *n = true);
        }
    }
    let mut rows = Rows::new(4);
    let mut negative = 0usize;
    for k in 0..m.samples {
        if tau_c[k].abs() >= CONTACT_NM && !near[k] && !s.capped[k] {
            let twist = s.motor_theta[k] - s.theta[k];
            let twist_rate = s.motor_rate[k] - s.rate[k];
            rows.push(&[twist, -tau_c[k].signum(), twist_rate, 1.0], tau_c[k]);
            negative += usize::from(tau_c[k] < 0.0);
        }
    }
    let fewer = negative.min(rows.len() - negative);
    if fewer < SIDE_SAMPLES {
        return Err(format!(
            "the torque of gear {} stayed on one side of its play ({fewer} contact samples on the other, fewer than {SIDE_SAMPLES}), \
             so its play does not show; design the experiment so that every gear's torque reverses",
            arm + 1
        ));
    }
    solve(&rows).ok_or_else(|| "too few samples in contact".into())
}
