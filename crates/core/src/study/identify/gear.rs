//! The gear's play and stiffness from its two ends: with the motor encoder before the
//! play and the arm encoder after it, the twist δ = θ_m − θ_a is measured, and the
//! torque the gear passes is the motor's less what its own rotor takes,
//! τ_c = K_t N η i − J_r θ̈_m. In contact (`plant/drivetrain.rs`)
//! τ_c = k δ − k α sgn(τ_c) + c δ̇, linear in k, kα and c; the backlash is 2α. A motor
//! encoder zeroed at home reads the twist less the twist at home, so the fit carries an
//! intercept for it: τ_c = k δ' + k δ_home − k α sgn(τ_c) + c δ̇'.

use super::least_squares::{block_of, solve, Fit, Rows};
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
///
/// Which samples are in contact, and on which side, is first read from the torque, then
/// (from that fit's play and homing twist) from the twist itself, twice. The torque
/// carries the drive's current noise, and choosing rows by the noisy target biases least
/// squares (a torque just above the threshold is more often noise up than down); the
/// twist comes from the encoders, whose noise is a hundredth of it.
pub fn fit(m: &Measurements, arm: usize, tau_c: &[f64]) -> Result<Fit, String> {
    if !m.arm_encoder {
        return Err("the logs carry no arm encoder, so the gear's twist is not measured".into());
    }
    let s = &m.arms[arm];
    let twist: Vec<f64> = (0..m.samples).map(|k| s.motor_theta[k] - s.theta[k]).collect();
    let sign: Vec<f64> = tau_c.iter().map(|t| t.signum()).collect();
    let contact: Vec<bool> = tau_c.iter().map(|t| t.abs() >= CONTACT_NM).collect();
    let mut fit = fit_on(m, arm, tau_c, &twist, &sign, &contact)?;
    for _ in 0..2 {
        let (k, half, home) = (fit.params[0], fit.params[1] / fit.params[0], fit.params[3] / fit.params[0]);
        if !(k > 0.0 && half >= 0.0) {
            break;
        }
        let sign: Vec<f64> = twist.iter().map(|d| (d + home).signum()).collect();
        let contact: Vec<bool> = twist.iter().map(|d| (d + home).abs() - half >= CONTACT_NM / k).collect();
        fit = fit_on(m, arm, tau_c, &twist, &sign, &contact)?;
    }
    Ok(fit)
}

/// The fit on the samples surely in `contact`, at least [`CROSSING_S`] from a change of
/// the side (`sign`) they press on or of their contact (a crossing of the play, or a
/// bounce off its end: events the filter smears).
fn fit_on(m: &Measurements, arm: usize, tau_c: &[f64], twist: &[f64], sign: &[f64], contact: &[bool]) -> Result<Fit, String> {
    let s = &m.arms[arm];
    let window = (CROSSING_S / m.dt_s).ceil() as usize;
    let mut near = vec![false; m.samples];
    for k in 1..m.samples {
        if sign[k] != sign[k - 1] || contact[k] != contact[k - 1] {
            near[k.saturating_sub(window)..(k + window).min(m.samples)].iter_mut().for_each(|n| *n = true);
        }
    }
    let mut rows = Rows::new(4);
    let mut negative = 0usize;
    for k in 0..m.samples {
        if contact[k] && !near[k] && !s.capped[k] {
            let twist_rate = s.motor_rate[k] - s.rate[k];
            rows.push_at(block_of(k, m.dt_s), &[twist[k], -sign[k], twist_rate, 1.0], tau_c[k]);
            negative += usize::from(sign[k] < 0.0);
        }
    }
    let fewer = negative.min(rows.len() - negative);
    if fewer < SIDE_SAMPLES {
        return Err(format!(
            "the torque of gear {} stayed on one side of its play ({fewer} contact samples on the other, fewer than {SIDE_SAMPLES}), \
             so its play does not show. Design the experiment so that every gear's torque reverses: the design \
             reverses each gear with the heaviest machine it is told of, so add the heaviest payload the machine may carry \
             to the base scenario before `identify design`, as `[uncertainty] unknown_payload_kg = {{ uniform = [0, M] }}` \
             (M in kg)",
            arm + 1
        ));
    }
    solve(&rows).ok_or_else(|| "too few samples in contact".into())
}
