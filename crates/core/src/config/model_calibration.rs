//! A calibration file: the geometric errors and homing offsets `calibrate` identified,
//! which a scenario (`model_calibration = "…"`) or an FMU loads as its controller's
//! model. The machine itself is untouched: the true plant is still the URDF with the
//! scenario's `[plant]`; only IK, FK, the Jacobian and the dynamics on the controller's
//! side become the calibrated machine's.
//!
//! ```toml
//! encoder_location = "arm"      # the encoders the offsets were identified on
//! [identified]                  # [plant]'s keys, mm and degrees
//! rod_a_length_error_mm = [0.21, -0.05, 0.12]
//! encoder_offset_counts = [3.9, -1.2, 0.4]
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::toml_error;
use super::CALIBRATION_KEYS;
use crate::error::{Error, Result};
use crate::model::DeltaModel;
use crate::plant::{EncoderLocation, PlantSection};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelCalibration {
    /// Where the encoders sat when the offsets were identified (in their counts).
    pub encoder_location: EncoderLocation,
    /// The identified values, under `[plant]`'s key names; only the keys `calibrate`
    /// identifies may appear.
    pub identified: PlantSection,
}

impl ModelCalibration {
    /// The identified values of `plant` (its calibration keys only).
    pub fn of(plant: &PlantSection, encoder_location: EncoderLocation) -> Self {
        let mut identified = PlantSection::default();
        for key in CALIBRATION_KEYS {
            *identified.calibration_value_mut(key).expect("a calibration key") = plant.calibration_value(key).expect("a calibration key");
        }
        ModelCalibration { encoder_location, identified }
    }

    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::read_text(path)?;
        let c: ModelCalibration = toml::from_str(&text).map_err(|e| toml_error(path, &text, e))?;
        let bad = |key: String, reason: String| Error::Scenario { file: path.into(), location: String::new(), key, reason };
        c.identified.validate().map_err(|(k, r)| bad(format!("identified.{k}"), r))?;
        if c != ModelCalibration::of(&c.identified, c.encoder_location) {
            return Err(bad(
                "identified".into(),
                format!("holds a key calibrate does not identify; a calibration has only {}", CALIBRATION_KEYS.join(", ")),
            ));
        }
        Ok(c)
    }

    /// The file's text after `header`: the identified keys only (mm, degrees, counts).
    pub fn to_toml(&self, header: &str) -> String {
        let mut identified = toml::Table::new();
        for key in CALIBRATION_KEYS {
            let v = self.identified.calibration_value(key).expect("a calibration key");
            identified.insert(key.into(), toml::Value::try_from(v).expect("a per-arm value serializes"));
        }
        let mut doc = toml::Table::new();
        doc.insert("encoder_location".into(), toml::Value::try_from(self.encoder_location).expect("a location serializes"));
        doc.insert("identified".into(), toml::Value::Table(identified));
        format!("{header}{}", toml::to_string(&doc).expect("a calibration serializes"))
    }

    /// `model` with this calibration on the controller's side, for encoders at
    /// `location`; Err (key, reason) when they are not the ones it was identified on,
    /// or the identified errors leave no assembly.
    pub fn apply(&self, model: &DeltaModel, location: EncoderLocation) -> std::result::Result<DeltaModel, (String, String)> {
        if location != self.encoder_location {
            return Err((
                "encoder_location".into(),
                format!(
                    "the offsets were identified on {:?} encoders, but the scenario reads {:?} encoders",
                    self.encoder_location, location
                ),
            ));
        }
        let per_count = location.rad_per_count(&model.mechanism.actuators);
        let offsets = [0, 1, 2].map(|i| self.identified.encoder_offset_counts.arm(i) * per_count[i]);
        model.calibrated(&self.identified.geometric_errors(), offsets).map_err(|(k, r)| (format!("identified.{k}"), r))
    }
}
