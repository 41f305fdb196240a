//! The inset runway light being cleaned: real geometry for parry3d distance queries.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LampSpec {
    /// Centre of the lamp's top face, work frame (mm).
    #[serde(deserialize_with = "crate::fixed_array::exact")]
    pub centre_mm: [f64; 3],
    /// Radius of the lamp's top (an 8-inch inset light is about 101.6 mm).
    pub radius_mm: f64,
    /// Height of the lamp body modelled below its top face (mm).
    pub height_mm: f64,
}

impl LampSpec {
    pub fn validate(&self) -> Result<(), (String, String)> {
        if !self.centre_mm.iter().all(|v| v.is_finite()) {
            return Err(("centre_mm".into(), "must be finite".into()));
        }
        if !(self.radius_mm > 0.0 && self.radius_mm.is_finite()) {
            return Err(("radius_mm".into(), format!("{} must be > 0", self.radius_mm)));
        }
        if !(self.height_mm > 0.0 && self.height_mm.is_finite()) {
            return Err(("height_mm".into(), format!("{} must be > 0", self.height_mm)));
        }
        Ok(())
    }

    /// Whether a work-frame point (m) lies over the lamp's top, within its radius in
    /// the horizontal plane.
    pub fn is_below(&self, work_m: &Vector3<f64>) -> bool {
        let (dx, dy) = (work_m.x * 1e3 - self.centre_mm[0], work_m.y * 1e3 - self.centre_mm[1]);
        dx.hypot(dy) <= self.radius_mm
    }
}
