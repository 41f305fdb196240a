//! A move's path limits (SI), as MC_MoveLinearAbsolute's Velocity, Acceleration and Jerk.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MoveLimits {
    pub velocity_m_s: f64,
    pub acceleration_m_s2: f64,
    pub jerk_m_s3: f64,
}

impl MoveLimits {
    /// From the user-facing units (mm/s, mm/s², mm/s³); Err names the bad one.
    pub fn from_mm(velocity: f64, acceleration: f64, jerk: f64) -> Result<MoveLimits, (String, String)> {
        for (key, v) in [("velocity_mm_per_s", velocity), ("acceleration_mm_per_s2", acceleration), ("jerk_mm_per_s3", jerk)] {
            if !(v > 0.0) || !v.is_finite() {
                return Err((key.to_string(), format!("must be finite and > 0, got {v}")));
            }
        }
        Ok(MoveLimits { velocity_m_s: velocity * 1e-3, acceleration_m_s2: acceleration * 1e-3, jerk_m_s3: jerk * 1e-3 })
    }
}
