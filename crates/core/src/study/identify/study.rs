//! `identify study`: identification over plants drawn from a scenario's `[uncertainty]`
//! (the spread it ships, `study::Spread`, as `sweep` draws them: a Latin hypercube and a
//! noise seed per plant), each one's identified values set against its truth. Each plant
//! runs the experiment on the twin, logs it (in memory, through the same writer and
//! reader as a file), and is identified on the nominal model. Plant i follows from
//! (file, seed, N, i) alone, whatever the thread count, and replays as a plain scenario
//! (`identify study --sample i`); a plant that fails is a result with its reason, never
//! an abort.

use rayon::prelude::*;
use serde::Serialize;

use super::identification::{identify, Estimate, ROD_INERTIA_KEY};
use crate::config::Scenario;
use crate::error::{Error, Result};
use crate::machine_log::MachineLog;
use crate::model::DeltaModel;
use crate::plant::{Engine, PlantSection};
use crate::robot::DeltaMassModel;
use crate::sim::{CancelToken, LogRecorder};
use crate::study::sampling::{Method, Sampler};
use crate::study::sweep::Spread;

/// One plant's identification against its truth.
#[derive(Debug, Clone, Serialize)]
pub struct PlantResult {
    pub plant: usize,
    /// The drawn values, in `[uncertainty]`'s dimension order.
    pub values: Vec<f64>,
    /// Each estimate with the plant's true value of its key.
    pub estimates: Vec<(Estimate, f64)>,
    pub error: Option<String>,
}

/// One key and arm over the plants: the errors (identified − true, in the key's unit).
#[derive(Debug, Clone, Serialize)]
pub struct KeyErrors {
    pub key: String,
    pub arm: Option<usize>,
    pub errors: Vec<f64>,
    /// The error over the standard error, per plant.
    pub sigmas: Vec<f64>,
    pub median_abs: f64,
    pub max_abs: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct IdentifyStudy {
    pub dimensions: Vec<String>,
    pub plants: Vec<PlantResult>,
    pub keys: Vec<KeyErrors>,
    pub partial: bool,
}

/// The true value of `key` (arm `arm`, 1-based) in `plant`.
fn truth(plant: &PlantSection, key: &str, arm: Option<usize>) -> f64 {
    let table = match toml::Value::try_from(plant) {
        Ok(toml::Value::Table(t)) => t,
        _ => return f64::NAN,
    };
    match (table.get(key), arm) {
        (Some(toml::Value::Array(v)), Some(a)) => v.get(a - 1).and_then(|x| x.as_float()).unwrap_or(f64::NAN),
        (Some(v), _) => v.as_float().or_else(|| v.as_integer().map(|i| i as f64)).unwrap_or(f64::NAN),
        (None, _) => f64::NAN,
    }
}

fn one_plant(mut one: Scenario, model: &DeltaModel, refine: bool, cancel: &CancelToken) -> Result<Vec<(Estimate, f64)>> {
    one.compare.truncate(1);
    let model_path = one.model_path();
    let mut recorder = LogRecorder::new(model, &one, &model_path.display().to_string(), Vec::new());
    let name = one.compare[0].clone();
    let outcome = crate::sim::run(model, &one, name.as_str(), &mut recorder, cancel)?;
    if let Some(why) = outcome.aborted {
        return Err(Error::Runtime(why));
    }
    let text =
        String::from_utf8(recorder.finish().map_err(|e| Error::Runtime(e.to_string()))?).map_err(|e| Error::Runtime(e.to_string()))?;
    let log = MachineLog::from_text(&one.source.with_extension("log.csv"), &text, &model_path, model)?;
    let logs = [log];
    let mut found = identify(model, one.payload_kg, &logs)?;
    if refine {
        found.refine(model, &one, &logs)?;
    }
    Ok(found
        .estimates
        .into_iter()
        .map(|e| {
            let t = match e.key == ROD_INERTIA_KEY {
                true => rods_missing_inertia(model, &one),
                false => truth(&one.plant, &e.key, e.arm),
            };
            (e, t)
        })
        .collect())
}

/// The rods' rotational inertia the closed form leaves out on `one`'s true plant, per
/// parallelogram (the mean of the arms'): the URDF's on rapier, none on the analytic
/// engine (which is the closed form).
fn rods_missing_inertia(model: &DeltaModel, one: &Scenario) -> f64 {
    if one.physics.engine == Engine::Analytic {
        return 0.0;
    }
    let t = crate::plant::TruePlant::new(model, one.payload_kg, &one.plant);
    DeltaMassModel::rods_missing_inertia_kg_m2(&t.mechanism, &model.geometry).iter().sum::<f64>() / 3.0
}

/// `n` plants of `spread` (seeded by `seed`), on `jobs` threads; `refine`: each
/// identification ends with the output-error refinement, as `identify` does.
pub fn over_plants(spread: &Spread, n: usize, seed: u64, jobs: usize, refine: bool, cancel: &CancelToken) -> Result<IdentifyStudy> {
    let dims = &spread.dimensions;
    let sampler = Sampler::new(Method::Lhs, seed, n, dims.len());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs.max(1)).build().map_err(|e| Error::Runtime(e.to_string()))?;
    let plants: Vec<Option<PlantResult>> = pool.install(|| {
        (0..n)
            .into_par_iter()
            .map(|i| {
                if cancel.is_cancelled() {
                    return None;
                }
                let (one, values) = spread.sample_scenario(seed, &sampler, i);
                Some(match one_plant(one, &spread.model, refine, cancel) {
                    Err(Error::Cancelled(_)) => return None,
                    Ok(estimates) => PlantResult { plant: i, values, estimates, error: None },
                    Err(e) => PlantResult { plant: i, values, estimates: Vec::new(), error: Some(e.to_string()) },
                })
            })
            .collect()
    });
    let partial = plants.iter().any(Option::is_none);
    let plants: Vec<PlantResult> = plants.into_iter().flatten().collect();
    let mut keys: Vec<KeyErrors> = Vec::new();
    for p in &plants {
        for (e, t) in &p.estimates {
            let k = match keys.iter_mut().find(|k| k.key == e.key && k.arm == e.arm) {
                Some(k) => k,
                None => {
                    keys.push(KeyErrors {
                        key: e.key.clone(),
                        arm: e.arm,
                        errors: Vec::new(),
                        sigmas: Vec::new(),
                        median_abs: 0.0,
                        max_abs: 0.0,
                    });
                    keys.last_mut().expect("just pushed")
                }
            };
            k.errors.push(e.value - t);
            k.sigmas.push((e.value - t) / e.std_error);
        }
    }
    for k in &mut keys {
        let mut abs: Vec<f64> = k.errors.iter().map(|e| e.abs()).collect();
        abs.sort_by(f64::total_cmp);
        k.median_abs = abs.get(abs.len() / 2).copied().unwrap_or(f64::NAN);
        k.max_abs = abs.last().copied().unwrap_or(f64::NAN);
    }
    let dimensions = dims.iter().map(|d| d.name.clone()).collect();
    Ok(IdentifyStudy { dimensions, plants, keys, partial })
}
