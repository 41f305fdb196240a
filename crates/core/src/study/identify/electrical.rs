//! The windings: V = R i + L di/dt + K_e N ω per arm, sampled exactly. With the
//! voltage held over a sample of length h and the back-EMF ramping with the motor's
//! speed (`winding.rs`), V = R (i₊ − a i)/(1 − a) + K_e N ω_eff with a = e^(−hR/L):
//! linear in R and K_e once a is known. a is taken at the catalogue's R and L, then
//! at the estimate until the two agree (`identification.rs`). In SI the torque
//! constant is K_e itself, so this stage gives the torque constant from the voltages
//! alone, apart from every mass and friction the mechanical stage then fits.

use super::least_squares::{block_of, solve, Fit, Rows};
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
    let mut samples: Vec<([f64; 2], f64, usize)> = (0..m.samples)
        .filter(|&k| {
            e.raw_voltage[k].abs() < SUPPLY_SHARE * a.drive.supply_voltage_v && e.raw_current[k].abs() < PEAK_SHARE * a.drive.peak_current_a
        })
        .map(|k| ([e.driven_current[k], a.gearhead.ratio * e.speed[k]], e.voltage[k], block_of(k, m.dt_s)))
        .collect();
    let solve_on = |samples: &[([f64; 2], f64, usize)]| {
        let mut rows = Rows::new(2);
        for (x, y, block) in samples {
            rows.push_at(*block, x, *y);
        }
        solve(&rows)
    };
    let mut fit = solve_on(&samples)?;
    for _ in 0..TRIM_ROUNDS {
        let residual = |(x, y, _): &([f64; 2], f64, usize)| y - fit.params[0] * x[0] - fit.params[1] * x[1];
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
    compensate_noisy_current(&mut fit, &samples);
    Some(fit)
}

/// The driven current is a column of the regression and carries the drive's current
/// noise, which least squares reads as a weaker resistance (errors in variables: the
/// estimate is attenuated by the noise's share of the column's variance). The bias is
/// taken out by bias-compensated least squares, (XᵀX − n σ² e₁e₁ᵀ) p = Xᵀy (T.
/// Söderström, "Errors-in-variables methods in system identification", Automatica 43(6),
/// 2007), with the column's noise σ² read off the fit's own residual, which that noise
/// makes (σ² = s²/R², repeated at the compensated R). The voltage, the controller's
/// command, and the speed, from the encoder, are taken as exact. The standard errors
/// stay the least squares'.
fn compensate_noisy_current(fit: &mut Fit, samples: &[([f64; 2], f64, usize)]) {
    let n = samples.len() as f64;
    let (mut xx, mut xy) = ([[0.0; 2]; 2], [0.0; 2]);
    for (x, y, _) in samples {
        for i in 0..2 {
            xy[i] += x[i] * y;
            for j in 0..2 {
                xx[i][j] += x[i] * x[j];
            }
        }
    }
    let mut p = [fit.params[0], fit.params[1]];
    for _ in 0..3 {
        let s2 = samples.iter().map(|(x, y, _)| (y - p[0] * x[0] - p[1] * x[1]).powi(2)).sum::<f64>() / n;
        let noise = s2 / (p[0] * p[0]);
        let a = [[xx[0][0] - n * noise, xx[0][1]], [xx[1][0], xx[1][1]]];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        if !(det.is_finite() && det > 0.0) {
            return;
        }
        p = [(a[1][1] * xy[0] - a[0][1] * xy[1]) / det, (a[0][0] * xy[1] - a[1][0] * xy[0]) / det];
    }
    fit.params[0] = p[0];
    fit.params[1] = p[1];
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A winding R = 0.35 Ω, K_e N = 2.7 V s/rad, its current column noisy (σ 0.5 A on a
    /// ±5 A uniform signal, 3 % of its variance): least squares reads R 3 % low, the
    /// compensated fit within 0.5 %.
    #[test]
    fn the_current_columns_noise_is_compensated() {
        let mut state = 7u64;
        let mut uniform = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut samples = Vec::new();
        for _ in 0..20_000 {
            let (current, speed) = (10.0 * uniform() - 5.0, 4.0 * uniform() - 2.0);
            let noise = 0.5 * (-2.0 * uniform().max(1e-300).ln()).sqrt() * (std::f64::consts::TAU * uniform()).cos();
            samples.push(([current + noise, speed], 0.35 * current + 2.7 * speed, 0));
        }
        let mut rows = Rows::new(2);
        for (x, y, _) in &samples {
            rows.push(x, *y);
        }
        let mut fit = solve(&rows).unwrap();
        assert!(fit.params[0] < 0.35 * 0.98, "least squares: {}", fit.params[0]);
        compensate_noisy_current(&mut fit, &samples);
        assert!((fit.params[0] / 0.35 - 1.0).abs() < 0.005, "compensated: {}", fit.params[0]);
        assert!((fit.params[1] / 2.7 - 1.0).abs() < 0.005, "compensated: {}", fit.params[1]);
    }
}
