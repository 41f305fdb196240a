//! The windings: V = R i + L di/dt + K_e N ω per arm, sampled exactly. With the
//! voltage held over a sample of length h and the back-EMF ramping with the motor's
//! speed (`winding.rs`), V = R (i₊ − a i)/(1 − a) + K_e N ω_eff with a = e^(−hR/L):
//! linear in R and K_e once a is known. a is taken at the catalogue's R and L, then
//! at the estimate until the two agree (`identification.rs`). In SI the torque
//! constant is K_e itself, so this stage gives the torque constant from the voltages
//! alone, apart from every mass and friction the mechanical stage then fits.

use super::least_squares::{solve, Fit, Rows};
use super::measurements::Measurements;
use crate::robot::ActuatorSpec;

/// Samples whose voltage reaches this share of the supply, or whose current reaches
/// this share of the drive's peak, are left out: the drive's limits, not the winding,
/// set them.
const SUPPLY_SHARE: f64 = 0.98;
const PEAK_SHARE: f64 = 0.95;

/// Rows whose residual passes this many robust standard deviations (1.4826 × the
/// median absolute residual) are left out and the fit repeated: a drive that limits its
/// current (its I²t budget spent, on a heavy machine over a long experiment) or a bus
/// below the catalogue's supply applies another voltage than the logged command, and
/// nothing in the log says when. Trimmed least squares (P. J. Rousseeuw and A. M. Leroy,
/// "Robust Regression and Outlier Detection", Wiley 1987) keeps the winding's own rows.
const OUTLIER_SIGMAS: f64 = 6.0;
const TRIM_ROUNDS: usize = 5;

/// Arm i's fit (R in Ω, K_e in V s/rad), or None without voltages.
pub fn fit(m: &Measurements, actuators: &[ActuatorSpec], arm: usize) -> Option<Fit> {
    let a = &actuators[arm];
    let s = &m.arms[arm];
    let e = s.electrical.as_ref()?;
    let mut samples: Vec<([f64; 2], f64)> = (0..m.samples)
        .filter(|&k| {
            e.raw_voltage[k].abs() < SUPPLY_SHARE * a.drive.supply_voltage_v && e.raw_current[k].abs() < PEAK_SHARE * a.drive.peak_current_a
        })
        .map(|k| ([e.driven_current[k], a.gearhead.ratio * e.speed[k]], e.voltage[k]))
        .collect();
    let solve_on = |samples: &[([f64; 2], f64)]| {
        let mut rows = Rows::new(2);
        for (x, y) in samples {
            rows.push(x, *y);
        }
        solve(&rows)
    };
    let mut fit = solve_on(&samples)?;
    for _ in 0..TRIM_ROUNDS {
        let residual = |(x, y): &([f64; 2], f64)| y - fit.params[0] * x[0] - fit.params[1] * x[1];
        let mut abs: Vec<f64> = samples.iter().map(|r| residual(r).abs()).collect();
        abs.sort_by(f64::total_cmp);
        let scale = 1.4826 * abs[abs.len() / 2];
        let before = samples.len();
        samples.retain(|r| residual(r).abs() <= OUTLIER_SIGMAS * scale);
        if samples.len() == before {
            break;
        }
        fit = solve_on(&samples)?;
    }
    Some(fit)
}
