//! Disturbances: load torques at the motor's load end (the joint) of chosen arms,
//! external forces on the platform, and the cleaning nozzle's water jet.
//!
//! The jet's reaction on the nozzle is its momentum flux, F = ρ Q v, with the jet
//! speed from Bernoulli, v = √(2 p / ρ): F = Q √(2 ρ p) (an ideal nozzle; a real one's
//! velocity coefficient of 0.95–0.98 lowers it by a few percent). The flow follows the
//! pressure-washer nozzle charts' rule: a size-S tip passes S US gal/min at 4000 psi,
//! and flow goes with √p. A size 4.0 tip at 138 bar (2000 psi) passes 10.7 L/min and
//! pushes back with 29.6 N, upwards: the jet points down at the lamp.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceKind {
    JointTorque,
    PlatformForce,
    NozzleJet,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    Step,
    Pulse,
    Sine,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    pub kind: DisturbanceKind,
    pub shape: Shape,
    pub start_s: f64,
    /// Pulse length (pulse only).
    pub duration_s: Option<f64>,
    /// Sine frequency (sine only).
    pub frequency_hz: Option<f64>,
    /// joint_torque: arms (1-based) and torque about each shoulder, positive = elbow down.
    #[serde(default)]
    pub arms: Vec<usize>,
    #[serde(default)]
    pub torque_nm: f64,
    /// platform_force: base-frame force on the platform.
    #[serde(default, deserialize_with = "crate::fixed_array::exact")]
    pub force_n: [f64; 3],
    /// nozzle_jet: the tip's size on the nozzle charts (US gal/min at 4000 psi).
    pub nozzle_size: Option<f64>,
    /// nozzle_jet: the pump's pressure at the tip (bar).
    pub pressure_bar: Option<f64>,
    /// nozzle_jet: the valve opens only while the reference is over the lamp (within
    /// its radius, in the horizontal plane), as a cleaning pass switches it.
    #[serde(default)]
    pub over_lamp: bool,
}

const WATER_KG_M3: f64 = 998.0;
const GAL_PER_MIN_M3_S: f64 = 3.785_411_784e-3 / 60.0;
const PSI_PA: f64 = 6_894.757;

/// A nozzle's flow (m³/s) at `pressure_pa`, by the charts' rule.
pub fn nozzle_flow_m3_s(size: f64, pressure_pa: f64) -> f64 {
    size * GAL_PER_MIN_M3_S * (pressure_pa / (4000.0 * PSI_PA)).sqrt()
}

/// The jet's reaction (N) at a flow and pressure: Q √(2 ρ p).
pub fn jet_reaction_n(flow_m3_s: f64, pressure_pa: f64) -> f64 {
    flow_m3_s * (2.0 * WATER_KG_M3 * pressure_pa).sqrt()
}

impl DisturbanceSpec {
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |k: &str, r: String| Err((k.to_string(), r));
        if !(self.start_s >= 0.0 && self.start_s.is_finite()) {
            return bad("start_s", format!("{} must be >= 0", self.start_s));
        }
        match self.shape {
            Shape::Pulse if !self.duration_s.is_some_and(|d| d > 0.0 && d.is_finite()) => {
                return bad("duration_s", "a pulse needs duration_s > 0".into())
            }
            Shape::Sine if !self.frequency_hz.is_some_and(|f| f > 0.0 && f.is_finite()) => {
                return bad("frequency_hz", "a sine needs frequency_hz > 0".into())
            }
            _ => {}
        }
        match self.kind {
            DisturbanceKind::JointTorque => {
                if self.arms.is_empty() {
                    return bad("arms", "name at least one arm (1, 2 or 3)".into());
                }
                if let Some(a) = self.arms.iter().find(|a| !(1..=3).contains(*a)) {
                    return bad("arms", format!("arm {a} does not exist (1, 2 or 3)"));
                }
                if !self.torque_nm.is_finite() {
                    return bad("torque_nm", "must be finite".into());
                }
            }
            DisturbanceKind::PlatformForce => {
                if !self.force_n.iter().all(|f| f.is_finite()) {
                    return bad("force_n", "must be finite".into());
                }
            }
            DisturbanceKind::NozzleJet => {
                if !self.nozzle_size.is_some_and(|s| s > 0.0 && s <= 100.0) {
                    return bad("nozzle_size", "a nozzle jet needs the tip's chart size, in (0, 100] (US gal/min at 4000 psi)".into());
                }
                if !self.pressure_bar.is_some_and(|p| p > 0.0 && p <= 1000.0) {
                    return bad("pressure_bar", "a nozzle jet needs the pressure at the tip, in (0, 1000] bar".into());
                }
            }
        }
        Ok(())
    }

    /// The force this disturbance puts on the platform at full strength (N, base axes).
    fn force(&self) -> Vector3<f64> {
        match self.kind {
            DisturbanceKind::JointTorque => Vector3::zeros(),
            DisturbanceKind::PlatformForce => Vector3::from(self.force_n),
            DisturbanceKind::NozzleJet => {
                let p = self.pressure_bar.unwrap_or(0.0) * 1e5;
                Vector3::z() * jet_reaction_n(nozzle_flow_m3_s(self.nozzle_size.unwrap_or(0.0), p), p)
            }
        }
    }

    /// The time profile in [−1, 1].
    pub fn factor(&self, t: f64) -> f64 {
        if t < self.start_s {
            return 0.0;
        }
        match self.shape {
            Shape::Step => 1.0,
            Shape::Pulse => {
                if t < self.start_s + self.duration_s.unwrap_or(0.0) {
                    1.0
                } else {
                    0.0
                }
            }
            Shape::Sine => (std::f64::consts::TAU * self.frequency_hz.unwrap_or(0.0) * (t - self.start_s)).sin(),
        }
    }
}

/// All disturbances at time t, with the reference `over_lamp` or not: shoulder torques
/// (N m) and the platform force (N).
pub fn sample(specs: &[DisturbanceSpec], t: f64, over_lamp: bool) -> ([f64; 3], Vector3<f64>) {
    let mut tau = [0.0; 3];
    let mut force = Vector3::zeros();
    for d in specs {
        let f = if d.over_lamp && !over_lamp { 0.0 } else { d.factor(t) };
        if f == 0.0 {
            continue;
        }
        match d.kind {
            DisturbanceKind::JointTorque => d.arms.iter().for_each(|&a| tau[a - 1] += f * d.torque_nm),
            DisturbanceKind::PlatformForce | DisturbanceKind::NozzleJet => force += d.force() * f,
        }
    }
    (tau, force)
}

/// Time of the first disturbance onset, if any.
pub fn first_onset(specs: &[DisturbanceSpec]) -> Option<f64> {
    specs.iter().map(|d| d.start_s).fold(None, |m: Option<f64>, s| Some(m.map_or(s, |m| m.min(s))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles() {
        let mut d = DisturbanceSpec {
            kind: DisturbanceKind::JointTorque,
            shape: Shape::Pulse,
            start_s: 3.0,
            duration_s: Some(0.1),
            frequency_hz: None,
            arms: vec![1, 3],
            torque_nm: 2.0,
            force_n: [0.0; 3],
            nozzle_size: None,
            pressure_bar: None,
            over_lamp: false,
        };
        assert_eq!(sample(&[d.clone()], 2.99, false).0, [0.0; 3]);
        assert_eq!(sample(&[d.clone()], 3.05, false).0, [2.0, 0.0, 2.0]);
        assert_eq!(sample(&[d.clone()], 3.2, false).0, [0.0; 3]);
        d.shape = Shape::Sine;
        d.frequency_hz = Some(1.0);
        assert!((sample(&[d.clone()], 3.25, false).0[0] - 2.0).abs() < 1e-12);
        d.arms = vec![4];
        assert_eq!(d.validate().unwrap_err().0, "arms");
    }

    /// The charts' worked figure: a size 4.0 tip at 2000 psi passes 2.83 gal/min; its
    /// jet then pushes with Q √(2 ρ p) ≈ 29.6 N, upwards, only while over the lamp.
    #[test]
    fn a_nozzle_jet_pushes_up_with_its_momentum_flux_while_over_the_lamp() {
        let jet = DisturbanceSpec {
            kind: DisturbanceKind::NozzleJet,
            shape: Shape::Step,
            start_s: 0.5,
            duration_s: None,
            frequency_hz: None,
            arms: vec![],
            torque_nm: 0.0,
            force_n: [0.0; 3],
            nozzle_size: Some(4.0),
            pressure_bar: Some(137.895),
            over_lamp: true,
        };
        assert!(jet.validate().is_ok());
        let q = nozzle_flow_m3_s(4.0, 137.895e5);
        assert!((q / GAL_PER_MIN_M3_S - 2.828).abs() < 1e-3, "{} gal/min", q / GAL_PER_MIN_M3_S);
        let (_, f) = sample(std::slice::from_ref(&jet), 1.0, true);
        assert!(f.x == 0.0 && f.y == 0.0 && (f.z - 29.6).abs() < 0.1, "{f:?}");
        assert_eq!(sample(std::slice::from_ref(&jet), 1.0, false).1, Vector3::zeros());
        assert_eq!(sample(std::slice::from_ref(&jet), 0.4, true).1, Vector3::zeros());
        let bad = DisturbanceSpec { pressure_bar: None, ..jet };
        assert_eq!(bad.validate().unwrap_err().0, "pressure_bar");
    }
}
