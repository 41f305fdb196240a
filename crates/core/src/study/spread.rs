//! A spread of plants: a scenario's `[uncertainty]` as dimensions, checked corner to
//! corner against the model, and plant i as a scenario (its drawn `[plant]` and noise
//! seed) or a plain scenario file that replays it. `sweep` and `identify study` draw
//! from it alike.

use rand::Rng;
use std::path::Path;

use super::sampling::{self, Sampler};
use super::uncertainty::{self, Dimension};
use crate::config::{Scenario, ScenarioFile};
use crate::control::Registry;
use crate::error::{Error, Result};
use crate::model::DeltaModel;
use crate::plant::TruePlant;
use crate::sim::prepare;

/// A spread of plants: the scenario as its file says, and the dimensions its
/// `[uncertainty]` draws, every corner of which the model accepts.
pub struct Spread {
    pub scenario: Scenario,
    /// The scenario file, for located errors and for writing samples back as plain scenarios.
    pub file: ScenarioFile,
    pub model: DeltaModel,
    pub dimensions: Vec<Dimension>,
}

impl Spread {
    pub fn load(path: &Path) -> Result<Self> {
        Self::load_with(path, &Registry::builtin())
    }

    /// With the controller kinds of `registry` (yours beside the built-in ones).
    pub fn load_with(path: &Path, registry: &Registry) -> Result<Self> {
        let file = ScenarioFile::load_with(path, registry)?;
        let mut scenario = file.scenario.clone();
        let model = prepare(&mut scenario).map_err(|e| file.located(e))?;
        let bad = |key: String, reason: String| file.bad(key, reason);
        let dimensions = match &scenario.uncertainty {
            Some(u) if !u.is_empty() => uncertainty::dimensions(u).map_err(|(k, r)| bad(format!("uncertainty.{k}"), r))?,
            _ => return Err(bad("uncertainty".into(), "a study needs at least one key to draw (see README, \"Studies\")".into())),
        };
        // the whole drawn range must be a plant the model accepts: both corners of the
        // box (an unclipped tail far out on it, where the key takes any value)
        for corner in [0, 1] {
            let values: Vec<f64> = dimensions
                .iter()
                .map(|d| uncertainty::support_probe(if corner == 0 { d.distribution.range().0 } else { d.distribution.range().1 }))
                .collect();
            let plant = uncertainty::apply(&scenario.plant, &dimensions, &values);
            plant
                .validate()
                .and_then(|()| TruePlant::check(&model, &plant))
                .map_err(|(k, r)| bad(format!("uncertainty.{k}"), format!("the drawn range reaches an impossible plant: {r}")))?;
        }
        Ok(Spread { scenario, file, model, dimensions })
    }

    /// The scenario that sample i runs: the drawn `[plant]` and the sample's noise seed.
    pub fn sample_scenario(&self, seed: u64, sampler: &Sampler, i: usize) -> (Scenario, Vec<f64>) {
        let values = uncertainty::draw(&self.dimensions, &sampler.unit(i, self.dimensions.len()));
        let mut s = self.scenario.clone();
        s.plant = uncertainty::apply(&self.scenario.plant, &self.dimensions, &values);
        s.sensors.seed = sampling::stream(seed, sampling::NOISE_SEED, i as u64, 0).next_u64();
        (s, values)
    }

    /// Sample i as a plain scenario file: `[plant]` set to its draws, its noise seed,
    /// no `[uncertainty]`, and the model by absolute path so it runs from anywhere.
    pub fn sample_document(&self, sample: &Scenario) -> Result<String> {
        self.file.variant(&sample.model_path(), |doc| {
            doc.remove("uncertainty");
            let plant = toml::Table::try_from(&sample.plant).map_err(|e| Error::Runtime(e.to_string()))?;
            doc.insert("plant".into(), toml::Value::Table(plant));
            let sensors = doc.entry("sensors").or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let toml::Value::Table(t) = sensors {
                t.insert("seed".into(), crate::plant::seed::to_toml(sample.sensors.seed));
            }
            // a sweep run on another engine (`--engine`) replays on that engine
            if sample.physics.engine != self.file.scenario.physics.engine {
                let engine = toml::Value::try_from(sample.physics.engine).map_err(|e| Error::Runtime(e.to_string()))?;
                if let toml::Value::Table(t) = doc.entry("physics").or_insert_with(|| toml::Value::Table(toml::Table::new())) {
                    t.insert("engine".into(), engine);
                }
            }
            Ok(())
        })
    }
}
