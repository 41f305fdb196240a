//! The machine a scenario describes: its `[physics]`, `[sensors]`, `[plant]`, payload
//! and watchdog threshold, without the controller, trajectory or outputs. The plant
//! session is built from it, and the FMU carries it as `resources/plant.toml`.

use serde::{Deserialize, Serialize};

use super::config::SensorSection;
use super::plant::PlantSection;
use super::Scenario;
use crate::plant::PhysicsConfig;

/// Keys as in a scenario, but `max_closure_mm` at the top (a scenario's `outputs.max_closure_mm`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSettings {
    /// Payload on the platform centre (kg).
    pub payload_kg: f64,
    /// The watchdog's closure-residual threshold (mm).
    pub max_closure_mm: f64,
    pub physics: PhysicsConfig,
    pub sensors: SensorSection,
    /// How the true machine differs from the model.
    pub plant: PlantSection,
}

impl PlantSettings {
    pub fn of(s: &Scenario) -> Self {
        PlantSettings { physics: s.physics.clone(), sensors: s.sensors.clone(), payload_kg: s.payload_kg, plant: s.plant.clone(), max_closure_mm: s.outputs.max_closure_mm }
    }

    /// The range checks of these keys, for a scenario and for the FMU's baked file and
    /// parameters alike; returns (key, reason).
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |k: &str, r: String| Err((k.to_string(), r));
        if !(self.payload_kg >= 0.0 && self.payload_kg.is_finite()) {
            return bad("payload_kg", format!("{} must be >= 0", self.payload_kg));
        }
        if !(self.max_closure_mm > 0.0 && self.max_closure_mm.is_finite()) {
            return bad("max_closure_mm", format!("{} must be > 0", self.max_closure_mm));
        }
        if !(self.sensors.noise_counts >= 0.0 && self.sensors.noise_counts.is_finite()) {
            return bad("sensors.noise_counts", "must be >= 0".into());
        }
        self.physics.validate().map_err(|(k, r)| (format!("physics.{k}"), r))?;
        self.plant.validate().map_err(|(k, r)| (format!("plant.{k}"), r))
    }
}

