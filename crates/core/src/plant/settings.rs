//! The machine a scenario describes: its `[physics]`, `[sensors]`, `[plant]`, payload
//! and watchdog threshold, without the controller, trajectory or outputs. The plant
//! session is built from it, and the FMU carries it as `resources/plant.toml`.

use serde::{Deserialize, Serialize};

use super::deviations::PlantSection;
use super::physics::PhysicsConfig;

/// `[sensors]`: what the encoders add to the true angles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSettings {
    /// Quantize joint angles to the model's encoder resolution.
    pub encoder: bool,
    /// Gaussian noise on each joint angle, in encoder counts (1 sigma).
    pub noise_counts: f64,
    /// A whole number, or a hex string "0x…" for seeds of 2^63 and above (`plant::seed`).
    #[serde(with = "super::seed")]
    pub seed: u64,
    /// Where the encoders the position loop reads sit: on the motor shaft, before the
    /// gear's play (the HEDL 5540 of the URDF), or on the arm, after it (the URDF's
    /// `<arm_encoder>`).
    pub encoder_location: EncoderLocation,
    /// Every encoder fitted, `encoder_location`'s among them (`["motor", "arm"]`: dual
    /// feedback). Empty: that one alone.
    pub encoders: Vec<EncoderLocation>,
    /// Gaussian noise on the currents the drives report (A, 1 sigma): what a drive's
    /// current measurement adds (its own stream of the seed). The motors carry the true current.
    #[serde(skip_serializing_if = "is_zero")]
    pub current_noise_a: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The encoders of `a` and then those of `b` it lacks.
pub fn encoder_union(a: &[EncoderLocation], b: &[EncoderLocation]) -> Vec<EncoderLocation> {
    let mut all = a.to_vec();
    all.extend(b.iter().filter(|e| !a.contains(e)));
    all
}

impl SensorSettings {
    /// The fitted encoders, the one the position loop reads first.
    pub fn fitted(&self) -> Vec<EncoderLocation> {
        let mut fitted = vec![self.encoder_location];
        fitted.extend(self.encoders.iter().filter(|l| **l != self.encoder_location));
        fitted
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum EncoderLocation {
    #[default]
    Motor,
    Arm,
}

impl EncoderLocation {
    /// The arm angle (rad) one count of these encoders stands for, per actuator: the
    /// motor's encoder through its gear, or the arm's own. Infinite where the URDF has
    /// no such encoder.
    pub fn rad_per_count(self, actuators: &[crate::robot::ActuatorSpec]) -> [f64; 3] {
        [0, 1, 2].map(|i| {
            let a = &actuators[i];
            let counts = match (self, &a.encoder, &a.arm_encoder) {
                (EncoderLocation::Motor, Some(e), _) => e.counts_per_motor_rev as f64 * a.gearhead.ratio,
                (EncoderLocation::Arm, _, Some(e)) => e.counts_per_rev as f64,
                _ => f64::INFINITY,
            };
            std::f64::consts::TAU / counts
        })
    }
}

impl Default for SensorSettings {
    fn default() -> Self {
        SensorSettings {
            encoder: true,
            noise_counts: 0.0,
            seed: 1,
            encoder_location: EncoderLocation::Motor,
            encoders: Vec::new(),
            current_noise_a: 0.0,
        }
    }
}

/// Keys as in a scenario, but `max_closure_mm` at the top (a scenario's `outputs.max_closure_mm`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSettings {
    /// Payload on the platform centre (kg).
    pub payload_kg: f64,
    /// The watchdog's closure-residual threshold (mm).
    pub max_closure_mm: f64,
    pub physics: PhysicsConfig,
    pub sensors: SensorSettings,
    /// How the true machine differs from the model.
    pub plant: PlantSection,
}

impl PlantSettings {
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
        let fitted = &self.sensors.encoders;
        if !fitted.is_empty() && !fitted.contains(&self.sensors.encoder_location) {
            return bad(
                "sensors.encoders",
                format!(
                    "{fitted:?} does not fit the {:?} encoder that encoder_location says the position loop reads",
                    self.sensors.encoder_location
                ),
            );
        }
        if fitted.iter().enumerate().any(|(i, l)| fitted[..i].contains(l)) {
            return bad("sensors.encoders", format!("{fitted:?} names an encoder twice"));
        }
        self.physics.validate().map_err(|(k, r)| (format!("physics.{k}"), r))?;
        self.plant.validate().map_err(|(k, r)| (format!("plant.{k}"), r))
    }
}
