//! `delta-twin tune FILE --controller pid|fuzzy_pid`: CMA-ES on the file's `[tuning]`
//! cost with a fixed budget; the finalists re-run at the scenarios' own physics; the
//! files of `study/tune_outputs.rs`. The work is in `study/`; this reads and prints.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;

use crate::cli::print_json;
use crate::outputs::tune_files;
use delta_twin_core::config::same_file;
use delta_twin_core::study::comparison::{self as outputs, Row, TuneReport};
use delta_twin_core::study::tune::{self, Finalist, Tuning};
use delta_twin_core::{Error, Result};

#[derive(Debug, clap::Args)]
pub struct TuneArgs {
    /// Scenario file with a [tuning] table.
    pub file: PathBuf,
    /// The controller to tune: a name in the file's `compare` (pid, fuzzy_pid,
    /// computed_torque, adrc, or a `[controller.NAME]` table with a `kind`).
    #[arg(long, value_name = "NAME")]
    pub controller: String,
    /// Evaluations of the cost (whole CMA-ES generations, at most this many).
    #[arg(long, default_value_t = 200)]
    pub budget: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Parallel evaluations (default: the available cores). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Judge every candidate on M plants drawn from [uncertainty] (the same M for all).
    #[arg(long, value_name = "M")]
    pub robust: Option<usize>,
    /// Output folder (default: out/tune/<controller>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Search on this engine (e.g. the analytic surrogate); the finalists are re-run on the
    /// scenarios' own engine and physics, and both costs reported.
    #[arg(long, value_name = "rapier|analytic", value_parser = crate::cli::by_name::<delta_twin_core::plant::Engine>)]
    pub engine: Option<delta_twin_core::plant::Engine>,
    #[arg(long)]
    pub json: bool,
}

/// Plants of the robustness study behind the comparison table's pass rates.
const ROBUST_TABLE_SAMPLES: usize = 40;

pub fn run(args: TuneArgs) -> Result<()> {
    if args.budget == 0 {
        return Err(Error::Input("--budget must be at least 1 evaluation".into()));
    }
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let mut t = Tuning::load_with(&args.file, &args.controller, args.robust, args.seed, crate::cli::registry())?;
    tune::check_budget(args.budget, t.space.params.len())?;
    t.search_engine = args.engine;
    t.cancel = crate::interrupt::token().clone();
    let out = args.out.unwrap_or_else(|| PathBuf::from("out/tune").join(&args.controller));
    std::fs::create_dir_all(&out).map_err(|e| Error::Write { file: out.clone(), reason: e.to_string() })?;
    let start = t.space.unit_of(&t.base);
    let started = std::time::Instant::now();
    let bar = (!args.json && std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::new(args.budget as u64);
        b.set_style(
            ProgressStyle::with_template("tune [{bar:40}] {pos}/{len} evaluations ({elapsed}, ETA {eta}) best {msg}")
                .unwrap()
                .progress_chars("=> "),
        );
        b
    });
    // the file's own values, evaluated first: the search must beat them to replace them
    let start_point = t.start(true);
    let mut best = start_point.search_cost;
    if let Some(b) = &bar {
        b.set_message(format!("{best:.4} (the start)"));
    }
    let cost = |u: &[f64]| t.cost(&t.space.values(u), true);
    let history = tune::optimize(&start, args.budget, args.seed, jobs, &t.cancel, &cost, |generation| {
        best = generation.iter().map(|e| e.cost).fold(best, f64::min);
        if let Some(b) = &bar {
            b.inc(generation.len() as u64);
            b.set_message(format!("{best:.4}"));
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if history.is_empty() {
        // optimize refuses a budget below one generation, so only an interrupt leaves none
        return Err(Error::Cancelled("the tune, before its first generation finished; nothing written".into()));
    }
    // after an interrupt the runs would stop at once: keep the search's ranking as it is
    let interrupted = t.cancel.is_cancelled();
    let finalists = tune::finalists(&t, &history, if interrupted { 1 } else { t.table.finalists }, !interrupted);
    let best = tune::best_of(&finalists, &start_point);
    let (refused, first_refusal) = tune::refusals(&t, &history);
    let first_refusal = first_refusal.map(|(k, r)| format!("{k}: {r}"));
    if let Some(first) = &first_refusal {
        eprintln!(
            "warning: {refused} of {} candidates were refused by the kind's own check and charged the failure penalty \
             without running (the first: {first}); narrow [tuning.{}] to the values the kind takes",
            history.len(),
            args.controller
        );
    }
    if best.index.is_none() {
        eprintln!(
            "warning: no candidate of {} beat the file's own values (cost {:.6}): best.toml keeps them; \
             a larger --budget or other [tuning.{}] bounds may find better",
            history.len(),
            start_point.final_cost,
            args.controller
        );
    }
    let search_s = started.elapsed().as_secs_f64();
    let mut files = Vec::new();
    tune_files::write(&out, "history.csv", &outputs::history_csv(&t, &history), &mut files)?;
    let header = format!(
        "# {} tuned by `delta-twin tune {} --controller {} --budget {} --seed {}{}`:\n# cost {:.6} at the scenarios' own physics ({:.6} on the search physics), {} evaluations.\n",
        args.controller,
        args.file.display(),
        args.controller,
        args.budget,
        args.seed,
        args.robust.map_or(String::new(), |m| format!(" --robust {m}")),
        best.final_cost,
        best.search_cost,
        history.len()
    );
    let best_toml = format!("{header}{}", t.tuned_document(&best.values)?);
    tune_files::write(&out, "best.toml", &best_toml, &mut files)?;
    let best_metrics = t.tuned_metrics(&best_toml, &out.join("best.toml"))?;
    tune_files::convergence_plot(&out, &t, &history)?;
    files.extend(["convergence.png", "convergence.svg"].map(|f| out.join(f)));

    if interrupted {
        if !args.json {
            println!("interrupted: {} evaluations kept in {} (best.toml at the search cost; no comparison)", history.len(), out.display());
        }
        return Err(Error::Cancelled("the tune; the evaluations so far are written".into()));
    }
    // the shipped K0 and every tuned controller found beside this one, on the paper's experiments
    // the robustness study's pass rate over 40 of its plants (not the tune's M)
    let robust = args.robust.map(|_| (ROBUST_TABLE_SAMPLES, args.seed));
    // this tune's own best.toml wherever --out put it, beside the other kinds tuned next to it
    let mut tuned = out.parent().map(|root| outputs::tuned_in(root, crate::cli::registry())).unwrap_or_default();
    tuned.retain(|(name, dir)| *name != args.controller && !same_file(dir, &out));
    tuned.push((args.controller.clone(), out.clone()));
    let rows: Vec<Row> =
        outputs::shipped_and_tuned(&crate::cli::scenarios_dir(), &tuned, robust, &|k| format!("{k} (tuned)"), crate::cli::registry())?;
    tune_files::write(&out, "comparison.md", &outputs::comparison_markdown(&rows, args.budget), &mut files)?;
    let report = TuneReport {
        controller: &args.controller,
        evaluations: history.len(),
        budget: args.budget,
        seed: args.seed,
        robust_plants: t.plants.len(),
        parameters: t.space.declared_names(),
        best_values: t.space.declared(&best.values),
        best_search_cost: best.search_cost,
        best_final_cost: best.final_cost,
        start_values: t.space.declared(&start_point.values),
        start_cost: start_point.final_cost.min(f64::MAX),
        best_is_start: best.index.is_none(),
        refused_candidates: refused,
        first_refusal,
        finalists: finalists.iter().map(|f| Finalist { values: t.space.declared(&f.values), ..f.clone() }).collect(),
        comparison: &rows,
        best_metrics,
        files,
    };
    tune_files::write(&out, "tune.json", &(serde_json::to_string_pretty(&report).unwrap_or_default() + "\n"), &mut Vec::new())?;
    if args.json {
        print_json(&serde_json::json!({ "tune": report, "search_wall_s": search_s, "wall_s": started.elapsed().as_secs_f64() }));
    } else {
        println!("tune {}: {} evaluations in {:.1} s ({} jobs)", report.controller, report.evaluations, search_s, jobs);
        for (p, v) in report.parameters.iter().zip(&report.best_values) {
            println!("  {p:<22} {v:.6}");
        }
        println!("  cost {:.6} at the scenarios' physics, {:.6} on the search physics", best.final_cost, best.search_cost);
        println!(
            "  the start (the file's own values): cost {:.6}{}",
            start_point.final_cost,
            if best.index.is_none() { ", kept" } else { "" }
        );
        print!("{}", outputs::comparison_markdown(&rows, args.budget));
        println!("wrote {} ({}s)", out.display(), started.elapsed().as_secs());
    }
    Ok(())
}
