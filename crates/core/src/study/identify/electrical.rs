//! The windings: V = R i + L di/dt + K_e N ω per arm, sampled exactly. With the
//! voltage held over a sample of length h and the back-EMF held, the current ends at
//! i₊ = i_ss + (i − i_ss) a with a = e^(−hR/L) and i_ss = (V − K_e N ω)/R, so
//! V = R (i₊ − a i)/(1 − a) + K_e N ω: linear in R and K_e once a is known. a is taken
//! at the catalogue's R and L and refined once at the estimate. In SI the torque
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

/// Arm i's fit (R in Ω, K_e in V s/rad), or None without voltages.
pub fn fit(m: &Measurements, actuators: &[ActuatorSpec], arm: usize) -> Option<Fit> {
    let a = &actuators[arm];
    let s = &m.arms[arm];
    let e = s.electrical.as_ref()?;
    let mut rows = Rows::new(2);
    for k in 0..m.samples {
        let saturated = e.raw_voltage[k].abs() >= SUPPLY_SHARE * a.drive.supply_voltage_v
            || e.raw_current[k].abs() >= PEAK_SHARE * a.drive.peak_current_a;
        if !saturated {
            rows.push(&[e.driven_current[k], a.gearhead.ratio * e.speed[k]], e.voltage[k]);
        }
    }
    solve(&rows)
}
