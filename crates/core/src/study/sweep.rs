//! `sweep`: N plants drawn from `[uncertainty]`, every controller of `compare` run on
//! each (the same plant and the same noise seed: common random numbers), every run
//! judged against `[goals]`. Samples run in parallel on a rayon pool; each sample's
//! draws and results depend only on (file, seed, N, index), never on the thread count
//! or the shard. A run that fails (watchdog, lamp contact, bad input) is a failed
//! sample with its reason, never an abort.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::goals::{self, Check};
use super::sampling::{Method, Sampler};
pub use super::spread::Spread;
use crate::config::Scenario;
use crate::control::Registry;
use crate::error::{Error, Result};
use crate::sim::metrics::MetricsRecorder;
use crate::sim::{CancelToken, Runner};

/// A study: a spread of plants (`Spread`) and the goal checks its runs are judged by.
pub struct Study {
    pub spread: Spread,
    pub checks: Vec<Check>,
}

impl Study {
    pub fn load(path: &Path) -> Result<Self> {
        Self::load_with(path, &Registry::builtin())
    }

    /// With the controller kinds of `registry` (yours beside the built-in ones).
    pub fn load_with(path: &Path, registry: &Registry) -> Result<Self> {
        let spread = Spread::load_with(path, registry)?;
        let (scenario, file) = (&spread.scenario, &spread.file);
        let columns: Vec<String> = goals::flatten(&MetricsRecorder::new(scenario).finish()).into_keys().collect();
        let checks = match &scenario.goals {
            Some(g) if !g.is_empty() => goals::checks(g, &columns).map_err(|(k, r)| file.bad(format!("goals.{k}"), r))?,
            _ => return Err(file.bad("goals".into(), "a study needs at least one goal to judge the runs by".into())),
        };
        Ok(Study { spread, checks })
    }
}

/// One controller's run on one sample.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RunRecord {
    pub controller: String,
    /// Every metric column (`goals::flatten`); null where it does not apply.
    pub metrics: BTreeMap<String, Option<f64>>,
    /// Per goal check, its violation ratio (≤ 1 passes; null = infinite, e.g. never recovered).
    pub violations: Vec<Option<f64>>,
    pub pass: bool,
    /// Why the run did not finish (watchdog, lamp contact, bad input), if it did not.
    pub failure: Option<String>,
    /// Timing, kept out of samples.csv and summary.json (it varies between machines).
    pub wall_s: f64,
    pub physics_wall_s: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SampleRecord {
    pub sample: usize,
    /// The drawn values, one per dimension.
    pub values: Vec<f64>,
    pub noise_seed: u64,
    pub runs: Vec<RunRecord>,
}

/// Which samples a process runs: all, or shard K of N (samples i with i mod N = K).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// `K/N`, or `auto` from a batch engine's task variables: Slurm job arrays
    /// (SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN of SLURM_ARRAY_TASK_COUNT) or a
    /// Kubernetes Indexed Job (JOB_COMPLETION_INDEX of JOB_COMPLETIONS, which the
    /// manifest sets beside `completions`).
    pub fn parse(text: &str, env: impl Fn(&str) -> Option<String>) -> std::result::Result<Shard, String> {
        let num = |name: &str| -> std::result::Result<Option<usize>, String> {
            env(name).map(|v| v.trim().parse::<usize>().map_err(|_| format!("{name}={v} is not a whole number"))).transpose()
        };
        let (index, count) = if text == "auto" {
            if let (Some(id), Some(n)) = (num("SLURM_ARRAY_TASK_ID")?, num("SLURM_ARRAY_TASK_COUNT")?) {
                let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
                (id.checked_sub(min).ok_or("SLURM_ARRAY_TASK_ID is below SLURM_ARRAY_TASK_MIN")?, n)
            } else if let (Some(k), Some(n)) = (num("JOB_COMPLETION_INDEX")?, num("JOB_COMPLETIONS")?) {
                (k, n)
            } else {
                return Err(
                    "`auto` needs SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT, or JOB_COMPLETION_INDEX and JOB_COMPLETIONS".into()
                );
            }
        } else {
            let (k, n) = text.split_once('/').ok_or("expected K/N (e.g. 0/4) or auto")?;
            (
                k.trim().parse().map_err(|_| format!("`{k}` is not a whole number"))?,
                n.trim().parse().map_err(|_| format!("`{n}` is not a whole number"))?,
            )
        };
        if count == 0 || index >= count {
            return Err(format!("shard {index} of {count}: need 0 <= K < N"));
        }
        Ok(Shard { index, count })
    }

    pub fn samples(&self, n: usize) -> impl Iterator<Item = usize> + '_ {
        (self.index..n).step_by(self.count)
    }
}

/// What a sweep was asked to do; shards and merges must agree on it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SweepSpec {
    pub file: PathBuf,
    pub seed: u64,
    pub samples: usize,
    pub method: Method,
}

/// The finished samples in index order, and whether any were cut off by an interrupt.
pub struct SweepOutcome {
    pub records: Vec<SampleRecord>,
    pub partial: bool,
}

/// One controller's run on one sample, judged; None when it was cancelled (a run the
/// caller stopped is not a result).
fn run_one(study: &Study, scenario: &Scenario, kind: &str, cancel: &CancelToken) -> Option<RunRecord> {
    let (metrics, failure, wall_s, physics_wall_s) =
        match Runner::new(&study.spread.model, scenario).cancelled_by(cancel).run_controller(kind, Vec::new()) {
            Ok(r) if r.cancelled => return None,
            Ok(r) => (r.metrics, r.aborted, r.wall_s, r.physics_wall_s),
            Err(e) => (MetricsRecorder::new(scenario).finish(), Some(e.to_string()), 0.0, 0.0),
        };
    let metrics = goals::flatten(&metrics);
    let violations: Vec<Option<f64>> = study
        .checks
        .iter()
        .map(|c| Some(goals::violation(&c.goal, metrics.get(&c.column).copied().flatten())).filter(|v| v.is_finite()))
        .collect();
    let pass = failure.is_none() && violations.iter().all(|v| v.is_some_and(|v| v <= 1.0));
    Some(RunRecord { controller: kind.to_string(), metrics, violations, pass, failure, wall_s, physics_wall_s })
}

/// Runs this shard's samples on `jobs` threads, calling `on_sample` as each finishes
/// (a progress bar). A cancellation stops new runs; the samples already finished are
/// returned, marked partial.
pub fn run(
    study: &Study,
    spec: &SweepSpec,
    shard: Shard,
    jobs: usize,
    cancel: &CancelToken,
    on_sample: &(dyn Fn() + Sync),
) -> Result<SweepOutcome> {
    let sampler = Sampler::new(spec.method, spec.seed, spec.samples, study.spread.dimensions.len());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs.max(1)).build().map_err(|e| Error::Runtime(e.to_string()))?;
    let indices: Vec<usize> = shard.samples(spec.samples).collect();
    let finished: Vec<Option<SampleRecord>> = pool.install(|| {
        indices
            .par_iter()
            .map(|&i| {
                let (scenario, values) = study.spread.sample_scenario(spec.seed, &sampler, i);
                let mut runs = Vec::new();
                for kind in &study.spread.scenario.compare {
                    if cancel.is_cancelled() {
                        return None;
                    }
                    runs.push(run_one(study, &scenario, kind, cancel)?);
                }
                on_sample();
                Some(SampleRecord { sample: i, values, noise_seed: scenario.sensors.seed, runs })
            })
            .collect()
    });
    let partial = finished.iter().any(Option::is_none);
    Ok(SweepOutcome { records: finished.into_iter().flatten().collect(), partial })
}

/// The shard file of shard K of N in `dir`.
pub fn shard_path(dir: &Path, shard: Shard) -> PathBuf {
    dir.join(format!("shard_{}_of_{}.jsonl", shard.index, shard.count))
}

/// A shard file's text: the spec on the first line, then one sample per line.
pub fn shard_text(spec: &SweepSpec, outcome: &SweepOutcome) -> Result<String> {
    let mut text = serde_json::to_string(&serde_json::json!({ "spec": spec, "partial": outcome.partial }))
        .map_err(|e| Error::Runtime(e.to_string()))?;
    text.push('\n');
    for r in &outcome.records {
        text.push_str(&serde_json::to_string(r).map_err(|e| Error::Runtime(e.to_string()))?);
        text.push('\n');
    }
    Ok(text)
}

/// Reads every shard file in `dir`; they must share one spec and cover every sample once.
pub fn read_shards(dir: &Path) -> Result<(SweepSpec, SweepOutcome)> {
    let bad = |file: &Path, reason: String| Error::Scenario { file: file.into(), location: String::new(), key: "<shard>".into(), reason };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::Read { file: dir.into(), reason: e.to_string() })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("shard_") && n.ends_with(".jsonl")))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(Error::Input(format!("{}: no shard_*.jsonl files to merge", dir.display())));
    }
    let (mut spec, mut records, mut partial) = (None::<SweepSpec>, Vec::new(), false);
    for f in &files {
        let text = std::fs::read_to_string(f).map_err(|e| Error::Read { file: f.clone(), reason: e.to_string() })?;
        let mut lines = text.lines().enumerate();
        let (_, head) = lines.next().ok_or_else(|| bad(f, "empty shard file".into()))?;
        let head: serde_json::Value = serde_json::from_str(head).map_err(|e| bad(f, format!("line 1: {e}")))?;
        let this: SweepSpec = serde_json::from_value(head["spec"].clone()).map_err(|e| bad(f, format!("line 1: {e}")))?;
        partial |= head["partial"].as_bool().unwrap_or(false);
        match &spec {
            Some(s) if *s != this => {
                return Err(bad(f, format!("belongs to another sweep ({:?}, seed {}, {} samples)", this.file, this.seed, this.samples)))
            }
            _ => spec = Some(this),
        }
        for (n, line) in lines {
            records.push(serde_json::from_str::<SampleRecord>(line).map_err(|e| bad(f, format!("line {}: {e}", n + 1)))?);
        }
    }
    let spec = spec.expect("at least one file");
    records.sort_by_key(|r| r.sample);
    if let Some(w) = records.windows(2).find(|w| w[0].sample == w[1].sample) {
        return Err(Error::Input(format!("{}: sample {} appears in two shard files", dir.display(), w[0].sample)));
    }
    partial |= records.len() < spec.samples;
    Ok((spec, SweepOutcome { records, partial }))
}
