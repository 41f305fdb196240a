//! `delta-twin sweep FILE`: a Monte Carlo robustness study over the plant spread of the
//! file's `[uncertainty]`, judged by its `[goals]`; `sweep merge DIR` joins shard files.
//! The study is the library's (`study::sweep`); this reads arguments, draws the
//! progress bar, writes the files and prints.

use serde::Serialize;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use crate::cli::print_json;
use crate::outputs::sweep_files as outputs;
use delta_twin_core::study::sampling::Method;
use delta_twin_core::study::summary::Summary;
use delta_twin_core::study::sweep::{self, Shard, Study, SweepOutcome, SweepSpec};
use delta_twin_core::{Error, Result};
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// Scenario file with `[uncertainty]` and `[goals]`.
    pub file: Option<PathBuf>,
    /// Number of plants to draw.
    #[arg(long, default_value_t = 40)]
    pub samples: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Parallel runs (default: the available cores). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Latin hypercube (default) or plain random draws.
    #[arg(long, value_name = "lhs|random", value_parser = crate::cli::by_name::<Method>, default_value = "lhs")]
    pub method: Method,
    /// Output folder (default: out/sweep/<scenario name>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run only shard K of N (K/N, or `auto` from SLURM_ARRAY_TASK_ID / JOB_COMPLETION_INDEX)
    /// and write shard_K_of_N.jsonl; `sweep merge DIR` makes the study's files from them.
    #[arg(long, value_name = "K/N|auto")]
    pub shard: Option<String>,
    /// Run the samples on the analytic surrogate instead of the file's engine (for search).
    #[arg(long, value_name = "rapier|analytic", value_parser = crate::cli::by_name::<delta_twin_core::plant::Engine>)]
    pub engine: Option<delta_twin_core::plant::Engine>,
    /// Write sample I as a plain scenario (sample_I.toml in the output folder) and stop.
    #[arg(long, value_name = "I")]
    pub sample: Option<usize>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Subcommand)]
pub enum SweepCommand {
    /// Combine the shard files in DIR into samples.csv, summary.json, report.md and figures.
    Merge {
        dir: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

/// What `sweep --json` prints: the per-controller figures, where the files are, and timing.
#[derive(Debug, Serialize)]
struct Printed<'a> {
    scenario: &'a str,
    out: &'a Path,
    partial: bool,
    finished_samples: usize,
    controllers: serde_json::Value,
    files: Vec<String>,
    timing: Option<Timing>,
}

#[derive(Debug, Serialize)]
struct Timing {
    jobs: usize,
    wall_s: f64,
    samples_per_s: f64,
    /// Simulated seconds of all runs per wall second.
    real_time_factor: f64,
    /// Mean share of a run's wall time spent outside the physics step.
    non_physics_share: f64,
}

fn timing(outcome: &SweepOutcome, jobs: usize, wall_s: f64, duration_s: f64) -> Timing {
    let runs: Vec<_> = outcome.records.iter().flat_map(|s| &s.runs).filter(|r| r.wall_s > 0.0).collect();
    let share = runs.iter().map(|r| 1.0 - r.physics_wall_s / r.wall_s).sum::<f64>() / runs.len().max(1) as f64;
    Timing {
        jobs,
        wall_s,
        samples_per_s: outcome.records.len() as f64 / wall_s,
        real_time_factor: runs.len() as f64 * duration_s / wall_s,
        non_physics_share: share,
    }
}

fn print(summary: &Summary, out: &Path, files: &[PathBuf], timing: Option<Timing>, json: bool) {
    if json {
        let controllers = serde_json::to_value(
            summary
                .controllers
                .iter()
                .map(|(n, c)| {
                    (
                        n.clone(),
                        serde_json::json!({
                            "runs": c.runs, "failed_runs": c.failed_runs, "pass_rate": c.pass_rate, "goal_pass_rates": c.goal_pass_rates,
                            "worst_sample": c.worst_sample, "worst_violation": c.worst_violation,
                        }),
                    )
                })
                .collect::<serde_json::Map<_, _>>(),
        )
        .unwrap_or_default();
        let files = files.iter().map(|f| f.display().to_string()).collect();
        print_json(&Printed {
            scenario: &summary.scenario,
            out,
            partial: summary.partial,
            finished_samples: summary.finished_samples,
            controllers,
            files,
            timing,
        });
        return;
    }
    println!(
        "sweep {}: {} of {} samples{}",
        summary.scenario,
        summary.finished_samples,
        summary.spec.samples,
        if summary.partial { " (PARTIAL)" } else { "" }
    );
    for (name, c) in &summary.controllers {
        println!(
            "  {name:<10} pass rate {:>6.1} %   failed runs {}   worst sample {}",
            100.0 * c.pass_rate,
            c.failed_runs,
            c.worst_sample.map_or("-".into(), |w| w.to_string())
        );
        for (goal, rate) in &c.goal_pass_rates {
            println!("      {goal:<48} {:>6.1} %", 100.0 * rate);
        }
    }
    if let Some(t) = timing {
        println!(
            "  {:.2} samples/s on {} jobs, real-time factor {:.1}, {:.1} % outside the physics",
            t.samples_per_s,
            t.jobs,
            t.real_time_factor,
            100.0 * t.non_physics_share
        );
    }
    println!("wrote {} files in {}", files.len(), out.display());
}

fn interrupted(partial: bool) -> Result<()> {
    match partial && crate::interrupt::token().is_cancelled() {
        true => Err(Error::Cancelled("the sweep; the finished samples are written, marked partial".into())),
        false => Ok(()),
    }
}

pub fn run(args: SweepArgs) -> Result<()> {
    if let Some(SweepCommand::Merge { dir, json }) = args.command {
        let (spec, outcome) = sweep::read_shards(&dir)?;
        let study = Study::load_with(&spec.file, crate::cli::registry())?;
        let written = outputs::write_all(&study, &spec, &outcome, &dir)?;
        print(&written.summary, &dir, &written.files, None, json);
        return Ok(());
    }
    let file = args.file.ok_or_else(|| Error::Input("sweep needs a scenario FILE (or `sweep merge DIR`)".into()))?;
    if args.samples == 0 {
        return Err(Error::Input("--samples must be at least 1".into()));
    }
    let mut study = Study::load_with(&file, crate::cli::registry())?;
    if let Some(e) = args.engine {
        study.spread.scenario.physics.engine = e;
    }
    let spec = SweepSpec { file: file.canonicalize().unwrap_or(file.clone()), seed: args.seed, samples: args.samples, method: args.method };
    let out = args.out.unwrap_or_else(|| PathBuf::from("out/sweep").join(study.spread.scenario.display_name()));
    if let Some(i) = args.sample {
        let p = out.join(format!("sample_{i}.toml"));
        outputs::write_sample(&study, &spec, i, &p)?;
        if args.json {
            print_json(&serde_json::json!({ "sample": i, "scenario": p }));
        } else {
            println!("wrote {}   replay it with `delta-twin run {}`", p.display(), p.display());
        }
        return Ok(());
    }
    let shard = match &args.shard {
        Some(text) => Shard::parse(text, |k| std::env::var(k).ok()).map_err(|e| Error::Input(format!("--shard {text}: {e}")))?,
        None => Shard::ALL,
    };
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        return Err(Error::Input("--jobs must be at least 1".into()));
    }
    let progress = !args.json && std::io::stderr().is_terminal();
    let bar = progress.then(|| {
        let b = ProgressBar::new(shard.samples(spec.samples).count() as u64);
        b.set_style(
            ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} samples ({elapsed}, ETA {eta})").unwrap().progress_chars("=> "),
        );
        b
    });
    let started = std::time::Instant::now();
    let outcome = sweep::run(&study, &spec, shard, jobs, crate::interrupt::token(), &|| {
        if let Some(b) = &bar {
            b.inc(1);
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let t = timing(&outcome, jobs, started.elapsed().as_secs_f64(), study.spread.scenario.duration_s);
    if shard != Shard::ALL {
        let p = sweep::shard_path(&out, shard);
        crate::outputs::atomic::write_bytes(&p, sweep::shard_text(&spec, &outcome)?.as_bytes())?;
        if args.json {
            print_json(
                &serde_json::json!({ "shard": shard, "samples": outcome.records.len(), "partial": outcome.partial, "file": p, "timing": t }),
            );
        } else {
            println!(
                "shard {}/{}: {} samples in {}   (then `delta-twin sweep merge {}`)",
                shard.index,
                shard.count,
                outcome.records.len(),
                p.display(),
                out.display()
            );
        }
        return interrupted(outcome.partial);
    }
    let mut written = outputs::write_all(&study, &spec, &outcome, &out)?;
    // timing varies between machines, so it stays out of summary.json
    let timing_path = out.join("timing.json");
    crate::outputs::atomic::write_bytes(&timing_path, (serde_json::to_string_pretty(&t).unwrap_or_default() + "\n").as_bytes())?;
    written.files.push(timing_path);
    print(&written.summary, &out, &written.files, Some(t), args.json);
    interrupted(outcome.partial)
}
