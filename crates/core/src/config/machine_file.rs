//! An identified machine (`identify --out machine.toml`): the `[plant]` keys the logs
//! identified, with their standard errors. A scenario takes it as its true plant with
//! `machine = "machine.toml"` (relative to the scenario): the twin becomes that machine.
//! A key the scenario's own `[plant]` also sets is refused, naming it, rather than one
//! silently winning.
//!
//! ```toml
//! [plant]                        # [plant]'s keys and units
//! upper_arm_mass_scale = [1.08, 0.93, 1.02]
//! unknown_payload_kg = 0.41
//! [standard_errors]              # the same keys: one standard error each
//! upper_arm_mass_scale = [0.004, 0.004, 0.005]
//! unknown_payload_kg = 0.006
//! [held_nominal]                 # what the logs could not pin, at its nominal value
//! "gear_stiffness_scale[2]" = "the torque of gear 2 stayed on one side of its play …"
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::toml_error;
use crate::error::{Error, Result};
use crate::plant::PlantSection;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MachineFile {
    /// The identified keys, as `[plant]` writes them.
    pub plant: toml::Table,
    #[serde(default)]
    pub standard_errors: toml::Table,
    /// The keys the logs could not pin, held at their nominal value (`key` or `key[arm]`,
    /// with the reason): the machine runs them as drawn.
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub held_nominal: toml::Table,
}

impl MachineFile {
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::read_text(path)?;
        let m: MachineFile = toml::from_str(&text).map_err(|e| toml_error(path, &text, e))?;
        let plant = m.plant_section().map_err(|reason| Error::Scenario {
            file: path.into(),
            location: String::new(),
            key: "plant".into(),
            reason,
        })?;
        plant.validate().map_err(|(k, reason)| Error::Scenario {
            file: path.into(),
            location: String::new(),
            key: format!("plant.{k}"),
            reason,
        })?;
        Ok(m)
    }

    /// The `[plant]` the file describes (its keys, the rest nominal).
    pub fn plant_section(&self) -> std::result::Result<PlantSection, String> {
        PlantSection::deserialize(toml::Value::Table(self.plant.clone())).map_err(|e| e.to_string())
    }

    /// `scenario`'s `[plant]` with this machine's keys; Err (key, reason) for a key both set.
    pub fn merged_into(&self, scenario: &PlantSection) -> std::result::Result<PlantSection, (String, String)> {
        let mut table = match toml::Value::try_from(scenario) {
            Ok(toml::Value::Table(t)) => t,
            _ => return Err(("plant".into(), "cannot be merged".into())),
        };
        let defaults = match toml::Value::try_from(PlantSection::default()) {
            Ok(toml::Value::Table(t)) => t,
            _ => return Err(("plant".into(), "cannot be merged".into())),
        };
        for (k, v) in &self.plant {
            if table.get(k) != defaults.get(k) && table.get(k) != Some(v) {
                return Err((format!("plant.{k}"), "is set both here and in the machine file (`machine`); keep one".into()));
            }
            table.insert(k.clone(), v.clone());
        }
        PlantSection::deserialize(toml::Value::Table(table)).map_err(|e| ("machine".into(), e.to_string()))
    }

    pub fn to_toml(&self, header: &str) -> String {
        format!("{header}{}", toml::to_string(self).expect("a machine file serializes"))
    }
}
