//! `tune`: one controller's free parameters optimized by CMA-ES (the `cmaes` crate) on
//! the cost of `[tuning]`, with a fixed budget of evaluations, so that PID and fuzzy
//! PID can be compared each at its best. A candidate's cost sums over the tuning
//! scenarios; with `robust` plants it is their mean (or CVaR) over plants drawn once
//! from `[uncertainty]` and shared by every candidate (common random numbers). The
//! search may run on a cheaper solver setting; the best few candidates are then re-run
//! at the scenarios' own physics, and both costs are reported. Everything follows from
//! the seed: the candidates of one generation run in parallel and are recorded in a
//! fixed order, so neither the thread count nor the timing changes the history.

use rand::Rng;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::cost;
use super::sampling::{self, Method, Sampler};
use super::tune_space::Space;
use super::uncertainty;
use crate::config::Scenario;
use crate::config::ScenarioFile;
use crate::config::TuningSection;
use crate::error::{Error, Result};
use crate::model::DeltaModel;
use crate::sim::{prepare, CancelToken, Runner};

/// One evaluation of the search.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Evaluation {
    pub index: usize,
    pub generation: usize,
    pub unit: Vec<f64>,
    pub cost: f64,
}

/// One CMA-ES generation's size for `dim` parameters (Hansen's default 4 + ⌊3 ln n⌋,
/// made even so that two cores stay equally busy), or an error naming the smallest
/// budget when `budget` cannot pay for one generation.
pub fn check_budget(budget: usize, dim: usize) -> Result<usize> {
    let lambda = (4 + (3.0 * (dim as f64).ln()).floor() as usize).max(4);
    let lambda = lambda + lambda % 2;
    match budget < lambda {
        true => Err(Error::Input(format!(
            "a budget of {budget} evaluations is below one CMA-ES generation ({lambda} candidates for {dim} parameters): \
             the smallest budget is {lambda}"
        ))),
        false => Ok(lambda),
    }
}

/// Minimizes `f` over the unit cube with CMA-ES from `start`, using at most `budget`
/// evaluations in whole generations, on `jobs` threads. Points outside the cube are
/// evaluated at their clamp and pay a quadratic penalty, which keeps the search inside.
/// A cancellation stops the search after the running generation.
pub fn optimize(
    start: &[f64],
    budget: usize,
    seed: u64,
    jobs: usize,
    cancel: &CancelToken,
    f: &(dyn Fn(&[f64]) -> f64 + Sync),
    mut each_generation: impl FnMut(&[Evaluation]),
) -> Result<Vec<Evaluation>> {
    let log: Mutex<Vec<(Vec<f64>, f64)>> = Mutex::new(Vec::new());
    let objective = |x: &cmaes::DVector<f64>| -> f64 {
        let u: Vec<f64> = x.iter().copied().collect();
        let clamped: Vec<f64> = u.iter().map(|v| v.clamp(0.0, 1.0)).collect();
        let outside: f64 = u.iter().zip(&clamped).map(|(a, b)| (a - b).powi(2)).sum();
        let c = f(&clamped) * (1.0 + outside) + 1e3 * outside;
        log.lock().expect("no evaluation panics while holding the log").push((u, c));
        c
    };
    let lambda = check_budget(budget, start.len())?;
    let mut state = cmaes::CMAESOptions::new(start.to_vec(), 0.25)
        .population_size(lambda)
        .seed(seed)
        .max_function_evals(usize::MAX)
        .max_generations(usize::MAX)
        .tol_fun(1e-12)
        .build(objective)
        .map_err(|e| Error::Input(format!("the optimizer refused its options: {e:?}")))?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs.max(1)).build().map_err(|e| Error::Runtime(e.to_string()))?;
    let mut history = Vec::new();
    let mut generation = 0;
    while history.len() + lambda <= budget && !cancel.is_cancelled() {
        let done = pool.install(|| state.next_parallel());
        // the generation's candidates in a fixed order, whatever the threads did
        let mut batch = std::mem::take(&mut *log.lock().expect("no evaluation panicked"));
        batch.sort_by(|a, b| a.0.iter().zip(&b.0).map(|(x, y)| x.total_cmp(y)).find(|o| o.is_ne()).unwrap_or(std::cmp::Ordering::Equal));
        let first = history.len();
        history.extend(batch.into_iter().enumerate().map(|(k, (unit, cost))| Evaluation { index: first + k, generation, unit, cost }));
        each_generation(&history[first..]);
        generation += 1;
        if done.is_some() {
            break;
        }
    }
    Ok(history)
}

/// What a tune is asked to do.
pub struct Tuning {
    /// The controller being tuned: its name in `compare`.
    pub controller: String,
    pub space: Space,
    pub table: TuningSection,
    pub model: DeltaModel,
    /// The tune file's own scenario: the starting point, and what `best.toml` copies.
    pub base: Scenario,
    pub file: ScenarioFile,
    /// The scenarios whose costs add, each running `kind` alone.
    pub scenarios: Vec<Scenario>,
    /// The plants every candidate runs on: (plant deviations over each scenario's, noise seed).
    pub plants: Vec<(Vec<f64>, Option<u64>)>,
    pub dimensions: Vec<uncertainty::Dimension>,
    /// The search's engine, when it is not the scenarios' own (the finalists always are).
    pub search_engine: Option<crate::plant::Engine>,
    /// Stops the runs (and the search) once cancelled.
    pub cancel: CancelToken,
}

impl Tuning {
    /// The tune of `controller` that `path`'s `[tuning]` describes, with the built-in kinds.
    pub fn load(path: &Path, controller: &str, robust: Option<usize>, seed: u64) -> Result<Self> {
        Self::load_with(path, controller, robust, seed, &crate::control::Registry::builtin())
    }

    /// The same, with `registry`'s kinds (yours among them).
    pub fn load_with(path: &Path, controller: &str, robust: Option<usize>, seed: u64, registry: &crate::control::Registry) -> Result<Self> {
        let file = ScenarioFile::load_with(path, registry)?;
        let base = file.scenario.clone();
        let bad = |key: String, reason: String| file.bad(key, reason);
        let table =
            base.tuning.clone().ok_or_else(|| bad("tuning".into(), "`tune` needs a [tuning] table (see README, \"Tuning\")".into()))?;
        let space = Space::new(controller, &base, table.controllers.get(controller)).map_err(|(k, r)| match k.as_str() {
            // the name came from the command line, not from the file's `compare`
            "compare" => Error::Input(format!("--controller {controller}: {r}")),
            k if k.starts_with("controller.") => bad(k.to_string(), r),
            k => bad(format!("tuning.{k}"), r),
        })?;
        if table.finalists == 0 {
            return Err(bad("tuning.finalists".into(), "must be at least 1".into()));
        }
        if let Some(sp) = &table.search_physics {
            let mut p = base.physics.clone();
            sp.apply(&mut p);
            p.validate().map_err(|(k, r)| bad(format!("tuning.search_physics.{k}"), r))?;
        }
        let c = &table.cost;
        for (k, v) in [
            ("itae_weight", c.itae_weight),
            ("overshoot_weight", c.overshoot_weight),
            ("saturation_weight", c.saturation_weight),
            ("current_weight", c.current_weight),
            ("recovery_limit_s", c.recovery_limit_s),
            ("recovery_weight", c.recovery_weight),
            ("chatter_weight", c.chatter_weight),
            ("failure_penalty", c.failure_penalty),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(bad(format!("tuning.cost.{k}"), format!("{v} must be a finite number >= 0")));
            }
        }
        let model = base.load_model()?;
        let files: Vec<PathBuf> = if table.scenarios.is_empty() {
            vec![path.to_path_buf()]
        } else {
            table.scenarios.iter().map(|p| path.parent().unwrap_or(Path::new(".")).join(p)).collect()
        };
        let mut scenarios = Vec::new();
        for f in &files {
            let mut s = Scenario::load_with(f, registry)?;
            prepare(&mut s)?;
            s.compare = vec![controller.to_string()];
            scenarios.push(s);
        }
        let dimensions = match (robust, &base.uncertainty) {
            (None, _) => Vec::new(),
            (Some(0), _) => return Err(Error::Input("--robust must be at least 1 plant".into())),
            (Some(_), Some(u)) if !u.is_empty() => uncertainty::dimensions(u).map_err(|(k, r)| bad(format!("uncertainty.{k}"), r))?,
            (Some(_), _) => {
                return Err(bad("uncertainty".into(), "--robust draws its plants from [uncertainty], which this file lacks".into()))
            }
        };
        let plants = match robust {
            None => vec![(Vec::new(), None)],
            Some(m) => {
                let sampler = Sampler::new(Method::Lhs, seed, m, dimensions.len());
                (0..m)
                    .map(|i| {
                        let values =
                            sampler.unit(i, dimensions.len()).iter().zip(&dimensions).map(|(u, d)| d.distribution.quantile(*u)).collect();
                        (values, Some(sampling::stream(seed, sampling::NOISE_SEED, i as u64, 0).next_u64()))
                    })
                    .collect()
            }
        };
        let tuning = Tuning {
            controller: controller.to_string(),
            space,
            table,
            model,
            base,
            file,
            scenarios,
            plants,
            dimensions,
            search_engine: None,
            cancel: CancelToken::default(),
        };
        // the file's own values, written back where the kind's tunables say they live, must
        // pass the kind's check: where they do not, a tunable names a key the kind does not
        // take, and every candidate would be refused
        if let Some((key, reason)) = tuning.refusal(&tuning.space.own_values(&tuning.base)) {
            return Err(tuning.file.bad(
                key,
                format!(
                    "the tune writes its parameters here, and the kind refuses even the file's own values: {reason} \
                     (each `Tunable::key` of the kind must name a key its table takes)"
                ),
            ));
        }
        Ok(tuning)
    }

    /// A scenario with the candidate's values, on plant `p`, at the search or own physics.
    pub fn candidate(&self, s: &Scenario, values: &[f64], plant: &(Vec<f64>, Option<u64>), search: bool) -> Scenario {
        let mut s = s.clone();
        self.space.apply(&mut s, values);
        if !plant.0.is_empty() {
            s.plant = uncertainty::apply(&s.plant, &self.dimensions, &plant.0);
        }
        if let Some(seed) = plant.1 {
            s.sensors.seed = seed;
        }
        if let (true, Some(sp)) = (search, &self.table.search_physics) {
            sp.apply(&mut s.physics);
        }
        if let (true, Some(e)) = (search, self.search_engine) {
            s.physics.engine = e;
        }
        s
    }

    /// The cost of one set of values: summed over the scenarios, robust over the plants.
    pub fn cost(&self, values: &[f64], search: bool) -> f64 {
        self.scenarios
            .iter()
            .map(|s| {
                let per_plant: Vec<f64> = self.plants.iter().map(|p| self.run_cost(&self.candidate(s, values, p, search))).collect();
                cost::robust(&per_plant, self.table.robust_measure)
            })
            .sum()
    }

    fn run_cost(&self, s: &Scenario) -> f64 {
        match Runner::new(&self.model, s).cancelled_by(&self.cancel).run_controller(&self.controller, Vec::new()) {
            Ok(r) if r.aborted.is_none() => cost::run_cost(&self.table.cost, &self.model, s, Some(&r.metrics)),
            _ => cost::run_cost(&self.table.cost, &self.model, s, None),
        }
    }

    /// Why the controller's kind refuses these values (its `check`: ranges and the
    /// constraints between parameters), as (key, reason); None when it takes them. A
    /// refused candidate is charged the failure penalty without running.
    pub fn refusal(&self, values: &[f64]) -> Option<(String, String)> {
        let mut s = self.base.clone();
        self.space.apply(&mut s, values);
        s.registry.check(&self.controller, &s.controller).err()
    }

    /// The start: the tune file's own values, evaluated on the search physics and (when
    /// `rerun` and the search ran elsewhere) at the scenarios' own, so that the tune can
    /// tell whether its search found anything better.
    pub fn start(&self, rerun: bool) -> Finalist {
        let values = self.space.own_values(&self.base);
        let search_cost = self.cost(&values, true);
        let own_physics = self.table.search_physics.is_some() || self.search_engine.is_some();
        let final_cost = if rerun && own_physics { self.cost(&values, false) } else { search_cost };
        Finalist { index: None, values, search_cost, final_cost }
    }

    /// The tune file with the tuned values written in, running the tuned controller
    /// alone: a plain scenario (`best.toml`) that `run` replays.
    pub fn tuned_document(&self, values: &[f64]) -> Result<String> {
        let mut s = self.base.clone();
        self.space.apply(&mut s, values);
        self.file.variant(&s.model_path(), |doc| {
            let controller = toml::Table::try_from(&s.controller).map_err(|e| Error::Runtime(e.to_string()))?;
            doc.insert("controller".into(), toml::Value::Table(controller));
            doc.insert("compare".into(), toml::Value::Array(vec![self.controller.clone().into()]));
            Ok(())
        })
    }

    /// The metrics `best.toml` (`tuned_document`, written at `path`) replays to: its own
    /// scenario at its own physics, on the nominal plant.
    pub fn tuned_metrics(&self, document: &str, path: &Path) -> Result<Option<crate::sim::metrics::RunMetrics>> {
        let mut s = Scenario::parse_with(document, path, &self.base.registry)?;
        let model = prepare(&mut s)?;
        let r = Runner::new(&model, &s).cancelled_by(&self.cancel).run_controller(&self.controller, Vec::new())?;
        Ok(r.aborted.is_none().then_some(r.metrics))
    }
}

/// A finalist: its search cost and its cost at the scenarios' own physics.
#[derive(Debug, Clone, Serialize)]
pub struct Finalist {
    /// Its evaluation in the history; None for the start (the file's own values).
    pub index: Option<usize>,
    pub values: Vec<f64>,
    pub search_cost: f64,
    pub final_cost: f64,
}

/// The best `n` distinct evaluations, re-run at the scenarios' own physics (when
/// `rerun`) and ranked there, best first. The tune's answer is the first of these or
/// the start, whichever costs less (`best_of`).
pub fn finalists(t: &Tuning, history: &[Evaluation], n: usize, rerun: bool) -> Vec<Finalist> {
    let mut order: Vec<&Evaluation> = history.iter().collect();
    order.sort_by(|a, b| a.cost.total_cmp(&b.cost).then(a.index.cmp(&b.index)));
    let mut picked: Vec<&Evaluation> = Vec::new();
    for e in order {
        let values = t.space.values(&e.unit);
        if !picked.iter().any(|p| t.space.values(&p.unit) == values) {
            picked.push(e);
        }
        if picked.len() == n {
            break;
        }
    }
    let mut out: Vec<Finalist> = picked
        .iter()
        .map(|e| {
            let values = t.space.values(&e.unit);
            let own_physics = t.table.search_physics.is_some() || t.search_engine.is_some();
            let final_cost = if rerun && own_physics { t.cost(&values, false) } else { e.cost };
            Finalist { index: Some(e.index), values, search_cost: e.cost, final_cost }
        })
        .collect();
    out.sort_by(|a, b| a.final_cost.total_cmp(&b.final_cost).then(a.index.cmp(&b.index)));
    out
}

/// The tune's answer: the best finalist, or the start where no finalist beats it (a
/// search never hands back values worse than those it started from).
pub fn best_of<'a>(finalists: &'a [Finalist], start: &'a Finalist) -> &'a Finalist {
    match finalists.first() {
        Some(f) if f.final_cost < start.final_cost => f,
        _ => start,
    }
}

/// The candidates of `history` that the controller's kind refused: how many, and the
/// first refusal's (key, reason).
pub fn refusals(t: &Tuning, history: &[Evaluation]) -> (usize, Option<(String, String)>) {
    let mut refused = history.iter().filter_map(|e| t.refusal(&t.space.values(&e.unit)));
    let first = refused.next();
    (first.is_some() as usize + refused.count(), first)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cma_es_finds_the_minimum_of_a_shifted_bowl_inside_the_cube() {
        let target = [0.3, 0.7, 0.55];
        let bowl = |u: &[f64]| u.iter().zip(target).map(|(a, b)| (a - b).powi(2) * 10.0).sum::<f64>() + 1.0;
        let h = optimize(&[0.9, 0.1, 0.5], 400, 3, 2, &CancelToken::default(), &bowl, |_| ()).unwrap();
        assert!(h.len() <= 400 && h.len() > 300);
        let best = h.iter().min_by(|a, b| a.cost.total_cmp(&b.cost)).unwrap();
        for (u, t) in best.unit.iter().zip(target) {
            assert!((u - t).abs() < 1e-3, "{:?} vs {target:?}", best.unit);
        }
        // and the same seed on one thread records the same evaluations
        assert_eq!(optimize(&[0.9, 0.1, 0.5], 400, 3, 1, &CancelToken::default(), &bowl, |_| ()).unwrap(), h);
    }

    #[test]
    fn the_answer_is_never_worse_than_the_start() {
        let f = |index, final_cost| Finalist { index, values: vec![], search_cost: final_cost, final_cost };
        let start = f(None, 277.0);
        assert_eq!(best_of(&[f(Some(3), 527.0)], &start).index, None);
        assert_eq!(best_of(&[f(Some(3), 200.0)], &start).index, Some(3));
        // a tie keeps the start: the search found nothing better
        assert_eq!(best_of(&[f(Some(3), 277.0)], &start).index, None);
        assert_eq!(best_of(&[], &start).index, None);
    }

    #[test]
    fn a_budget_below_one_generation_is_an_error_not_an_empty_history() {
        let e = optimize(&[0.5, 0.5, 0.5], 7, 1, 1, &CancelToken::default(), &|_| 0.0, |_| ()).unwrap_err();
        assert!(e.to_string().contains("the smallest budget is 8"), "{e}");
        assert_eq!(optimize(&[0.5, 0.5, 0.5], 8, 1, 1, &CancelToken::default(), &|_| 0.0, |_| ()).unwrap().len(), 8);
    }

    #[test]
    fn an_optimum_on_the_boundary_is_reached_from_inside() {
        let edge = |u: &[f64]| u[0] + (u[1] - 0.5).powi(2);
        let h = optimize(&[0.5, 0.5], 600, 1, 1, &CancelToken::default(), &edge, |_| ()).unwrap();
        let best = h.iter().min_by(|a, b| a.cost.total_cmp(&b.cost)).unwrap();
        assert!(best.unit[0].clamp(0.0, 1.0) < 1e-3 && (best.unit[1] - 0.5).abs() < 1e-2, "{:?}", best.unit);
    }
}
