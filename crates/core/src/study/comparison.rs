//! What a tune reports, as data: the history (`history.csv`), the tune's summary
//! (`tune.json`), and the comparison of the shipped K0 and the tuned controllers on the
//! paper's three experiments on the physics, with the robustness study's pass rates
//! when the tune was robust (`comparison.md`). The command writes the files.

use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::tune::{Evaluation, Finalist, Tuning};
use crate::config::Scenario;
use crate::control::Registry;
use crate::error::{Error, Result};
use crate::model::DeltaModel;
use crate::sim::metrics::RunMetrics;
use crate::sim::{prepare, CancelToken, Runner};

pub fn history_csv(t: &Tuning, history: &[Evaluation]) -> String {
    let mut s = String::from("evaluation,generation");
    t.space.declared_names().iter().for_each(|name| s.push_str(&format!(",{name}")));
    s.push_str(",cost\n");
    for e in history {
        let _ = write!(s, "{},{}", e.index, e.generation);
        t.space.declared(&t.space.values(&e.unit)).iter().for_each(|v| s.push_str(&format!(",{v}")));
        let _ = writeln!(s, ",{}", e.cost);
    }
    s
}

/// One configuration's figures on the paper's experiments (physics, mm and s).
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub label: String,
    pub step_settling_s: Option<f64>,
    pub step_overshoot_pct: Option<f64>,
    pub disturbance_recovery_s: Option<f64>,
    pub disturbance_peak_mm: Option<f64>,
    pub sine_rms_mm: Option<f64>,
    pub robust_pass_rate: Option<f64>,
}

fn metrics(model: &DeltaModel, s: &Scenario, kind: &str) -> Option<RunMetrics> {
    match Runner::new(model, s).run_controller(kind, Vec::new()) {
        Ok(r) if r.aborted.is_none() => Some(r.metrics),
        _ => None,
    }
}

/// The worst axis of a figure (the largest value), None if any axis lacks it.
fn worst(m: &Option<RunMetrics>, get: fn(&crate::sim::metrics::AxisMetrics) -> Option<f64>) -> Option<f64> {
    let m = m.as_ref()?;
    m.physics_axes.values().map(get).try_fold(f64::MIN, |acc, v| v.map(|v| acc.max(v)))
}

/// Runs a configuration (the shipped files' controller sections overlaid with `tuned`)
/// on the paper's three experiments, the files found in `scenarios`.
pub fn row(
    scenarios: &Path,
    label: &str,
    kind: &str,
    overlay: Option<&toml::Table>,
    robust: Option<(usize, u64)>,
    registry: &Registry,
) -> Result<Row> {
    let dir = scenarios;
    let load = |name: &str| -> Result<Scenario> {
        let path = dir.join(name);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::Read { file: path.clone(), reason: e.to_string() })?;
        let mut doc: toml::Table = toml::from_str(&text).map_err(|e| crate::config::toml_error(&path, &text, e))?;
        if let Some(o) = overlay {
            merge(&mut doc, o);
        }
        let mut s = Scenario::parse_with(&toml::to_string(&doc).map_err(|e| Error::Runtime(e.to_string()))?, &path, registry)?;
        s.compare = vec![kind.to_string()];
        // a kind that reads more encoders than the paper's machine fits gets them fitted
        if let Ok((spec, _)) = registry.resolve(kind, &s.controller) {
            s.sensors.encoders = crate::plant::encoder_union(&s.sensors.fitted(), spec.encoders);
        }
        Ok(s)
    };
    let prepared = |name: &str| -> Result<(DeltaModel, Scenario)> {
        let mut s = load(name)?;
        Ok((prepare(&mut s)?, s))
    };
    let (step, dist, sine) = (prepared("paper_step.toml")?, prepared("paper_disturbance.toml")?, prepared("paper_sine.toml")?);
    let (ms, md, mn) = (metrics(&step.0, &step.1, kind), metrics(&dist.0, &dist.1, kind), metrics(&sine.0, &sine.1, kind));
    let robust_pass_rate = match robust {
        Some((n, seed)) => {
            let mut study = super::sweep::Study::load(&dir.join("robustness_disturbance.toml"))?;
            if let Some(o) = overlay {
                if let Some(toml::Value::Table(c)) = o.get("controller") {
                    for (name, value) in c {
                        if let toml::Value::Table(t) = value {
                            merge(study.spread.scenario.controller.entry(name.clone()).or_default(), t);
                        }
                    }
                }
            }
            study.spread.scenario.compare = vec![kind.to_string()];
            let spec = super::sweep::SweepSpec {
                file: dir.join("robustness_disturbance.toml"),
                seed,
                samples: n,
                method: super::sampling::Method::Lhs,
            };
            let out = super::sweep::run(
                &study,
                &spec,
                super::sweep::Shard::ALL,
                std::thread::available_parallelism().map_or(1, |n| n.get()),
                &CancelToken::default(),
                &|| (),
            )?;
            Some(out.records.iter().filter(|r| r.runs[0].pass).count() as f64 / out.records.len().max(1) as f64)
        }
        None => None,
    };
    Ok(Row {
        label: label.to_string(),
        step_settling_s: worst(&ms, |a| a.settling_time_s),
        step_overshoot_pct: worst(&ms, |a| a.overshoot_pct),
        disturbance_recovery_s: worst(&md, |a| a.recovery_time_s),
        disturbance_peak_mm: worst(&md, |a| a.peak_deviation_mm),
        sine_rms_mm: worst(&mn, |a| a.rms_error_mm),
        robust_pass_rate,
    })
}

/// Overlays `over` onto `doc`, table by table.
fn merge(doc: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (doc.get_mut(k), v) {
            (Some(toml::Value::Table(d)), toml::Value::Table(o)) => merge(d, o),
            _ => {
                doc.insert(k.clone(), v.clone());
            }
        }
    }
}

pub fn comparison_markdown(rows: &[Row], budget: usize) -> String {
    let f = |v: Option<f64>, d: usize| v.map_or("never".to_string(), |x| format!("{x:.d$}"));
    let mut s = format!("# Tuned at equal budget ({budget} evaluations each)\n\nWorst axis on the physics platform; the paper's three experiments at the scenarios' own physics.\n\n");
    let robust = rows.iter().any(|r| r.robust_pass_rate.is_some());
    let _ = writeln!(
        s,
        "| controller | step settling (s) | step overshoot (%) | disturbance recovery (s) | disturbance peak (mm) | sine RMS (mm) |{}",
        if robust { " robustness study pass rate |" } else { "" }
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|{}", if robust { "---|" } else { "" });
    for r in rows {
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            r.label,
            f(r.step_settling_s, 3),
            f(r.step_overshoot_pct, 2),
            f(r.disturbance_recovery_s, 3),
            f(r.disturbance_peak_mm, 3),
            f(r.sine_rms_mm, 4)
        );
        if robust {
            let _ = write!(s, " {} |", r.robust_pass_rate.map_or("–".into(), |p| format!("{:.1} %", 100.0 * p)));
        }
        s.push('\n');
    }
    s
}

/// The tuned controller sections of a finished tune in `dir` (its best.toml's
/// `[controller]`), if there is one, as an overlay for other scenarios.
pub fn read_best(dir: &Path) -> Option<toml::Table> {
    let doc: toml::Table = toml::from_str(&std::fs::read_to_string(dir.join("best.toml")).ok()?).ok()?;
    let controller = doc.get("controller")?.clone();
    Some(toml::Table::from_iter([("controller".to_string(), controller)]))
}

/// The tunes `tune` left beside each other, as (kind, folder): each of `registry`'s
/// kinds whose `root/<kind>/best.toml` exists (the default output of `tune`).
pub fn tuned_in(root: &Path, registry: &Registry) -> Vec<(String, PathBuf)> {
    let kinds = registry.kinds();
    kinds.iter().map(|k| (k.to_string(), root.join(k))).filter(|(_, dir)| read_best(dir).is_some()).collect()
}

/// The shipped configuration of every built-in kind, then each tuned controller of
/// `tuned` (name, folder holding its best.toml; labelled by `tuned_label`), on the
/// paper's experiments; `registry` holds the tuned kinds.
pub fn shipped_and_tuned(
    scenarios: &Path,
    tuned: &[(String, PathBuf)],
    robust: Option<(usize, u64)>,
    tuned_label: &dyn Fn(&str) -> String,
    registry: &Registry,
) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    // the built-in kinds that run on the paper's machine as shipped (a dual-loop servo
    // needs encoders it does not fit)
    let fitted = Scenario::load_with(&scenarios.join("paper_step.toml"), registry)?.sensors.fitted();
    for kind in Registry::builtin().kinds_for(&fitted) {
        rows.push(row(scenarios, &format!("{kind} (shipped)"), kind, None, robust, registry)?);
    }
    for (name, dir) in tuned {
        if let Some(best) = read_best(dir) {
            rows.push(row(scenarios, &tuned_label(name), name, Some(&best), robust, registry)?);
        }
    }
    Ok(rows)
}

#[derive(Debug, Serialize)]
pub struct TuneReport<'a> {
    pub controller: &'a str,
    pub evaluations: usize,
    pub budget: usize,
    pub seed: u64,
    pub robust_plants: usize,
    /// The parameters in the kind's declared order; `best_values` and each finalist's
    /// `values` follow it.
    pub parameters: Vec<&'a str>,
    pub best_values: Vec<f64>,
    /// The answer's cost on the search physics and on the scenarios' own.
    pub best_search_cost: f64,
    pub best_final_cost: f64,
    /// The tune file's own values (the kind's declared order) and their cost at the
    /// scenarios' own physics: the answer is never worse.
    pub start_values: Vec<f64>,
    pub start_cost: f64,
    /// No candidate beat the start: `best.toml` keeps the file's own values.
    pub best_is_start: bool,
    /// Candidates the kind's `check` refused (charged the failure penalty without running),
    /// and the first refusal, `key: reason`.
    pub refused_candidates: usize,
    pub first_refusal: Option<String>,
    pub finalists: Vec<Finalist>,
    pub comparison: &'a [Row],
    /// What `best.toml` replays to with `run` (None when its run stopped early).
    pub best_metrics: Option<RunMetrics>,
    pub files: Vec<PathBuf>,
}
