//! `delta-twin calibrate FILE`: the file's `[calibration]` campaign on its true machine
//! (`[plant]`), the identification, and its files: `calibration.toml` (the identified
//! errors, which a scenario loads with `model_calibration`), `report.md`, `error_map.png/svg`,
//! `singular_values.png/svg`. The work is in `study/calibration.rs`.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::cli::print_json;
use crate::outputs::atomic::write_bytes;
use delta_twin_core::config::{ModelCalibration, ScenarioFile};
use delta_twin_core::study::calibration::{calibrate, over_plants, CalibrationReport, StudySummary};
use delta_twin_core::study::summary::Stats;
use delta_twin_core::{Error, Result};

#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// Scenario file with a [calibration] table; its [plant] is the machine as built.
    pub file: PathBuf,
    /// Output folder (default: out/calibrate/<scenario name>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// A study: the campaign on N plants drawn from [uncertainty] instead of [plant] alone,
    /// with [calibration.study] (pose counts, tracker noises, experiments) on each.
    #[arg(long, value_name = "N")]
    pub plants: Option<usize>,
    /// Parallel plants (default: the available cores). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: CalibrateArgs) -> Result<()> {
    let file = ScenarioFile::load_with(&args.file, crate::cli::registry())?;
    let mut s = file.scenario.clone();
    let model = delta_twin_core::sim::prepare(&mut s).map_err(|e| file.located(e))?;
    let Some(c) = s.calibration.clone() else {
        return Err(file.bad("calibration".into(), "`calibrate` needs a [calibration] table (docs/calibration.md)".into()));
    };
    let started = std::time::Instant::now();
    if let Some(n) = args.plants {
        return study(&args, &file, &s, &model, &c, n, started);
    }
    let report = calibrate(&s, &model, &c, &|k, r| file.bad(k, r), crate::interrupt::token()).map_err(|e| match e {
        Error::Cancelled(what) => Error::Cancelled(format!("{what}; nothing identified, no file written")),
        e => file.located(e),
    })?;
    let out = args.out.unwrap_or_else(|| PathBuf::from("out/calibrate").join(s.display_name()));
    std::fs::create_dir_all(&out).map_err(|e| Error::Write { file: out.clone(), reason: e.to_string() })?;
    let header = format!(
        "# Identified by `delta-twin calibrate {}`. A scenario loads it as its controller's model with\n\
         # model_calibration = \"<this file>\" (the true plant stays the scenario's [plant]).\n",
        args.file.display()
    );
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    let calibration = ModelCalibration::of(&report.calibrated, s.sensors.encoder_location);
    write_bytes(&out.join("calibration.toml"), calibration.to_toml(&header).as_bytes())?;
    write_bytes(&out.join("report.md"), markdown(&report, &args.file.display().to_string()).as_bytes())?;
    crate::plots::calibration::error_map(&out, &report.validation)?;
    crate::plots::calibration::singular_values(&out, &report.identifiability.singular_values)?;
    if args.json {
        print_json(&serde_json::json!({ "calibration": report, "out": out, "wall_s": started.elapsed().as_secs_f64() }));
    } else {
        print!("{}", summary(&report));
        println!("wrote calibration.toml, report.md and figures in {} ({:.1} s)", out.display(), started.elapsed().as_secs_f64());
    }
    Ok(())
}

fn summary(r: &CalibrationReport) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "calibrate: {} poses, {} validation poses, tracker σ {} mm", r.poses, r.validation_poses, r.tracker_noise_mm);
    let id = &r.identifiability;
    let _ = writeln!(
        s,
        "  identifiable: {} of {} parameters, condition number {:.1}",
        id.kept.len(),
        id.kept.len() + id.merged.len(),
        id.condition_number
    );
    for (p, into) in &id.merged {
        let parts: Vec<String> = into.iter().map(|(n, c)| format!("{c:+.3} {n}")).collect();
        let _ = writeln!(
            s,
            "    fixed at nominal: {p} (merges into {})",
            if parts.is_empty() { "nothing measured".into() } else { parts.join(", ") }
        );
    }
    let _ = writeln!(s, "  position error on the validation poses (mm):   mean     RMS     max");
    for (name, a) in [("nominal model", &r.before), ("calibrated model", &r.after)] {
        let _ = writeln!(s, "    {name:<42} {:>7.4} {:>7.4} {:>7.4}", a.mean_mm, a.rms_mm, a.max_mm);
    }
    let _ = writeln!(
        s,
        "  fit residual RMS {:.4} mm, {} evaluations ({})",
        r.identification.residual_rms_mm, r.identification.evaluations, r.identification.termination
    );
    for w in &r.warnings {
        let _ = writeln!(s, "  warning: {w}");
    }
    s
}

fn markdown(r: &CalibrationReport, file: &str) -> String {
    let mut s = format!("# Calibration of `{file}`\n\n```\n{}```\n\n", summary(r));
    s.push_str(
        "The truth is the simulated machine's. A parameter that another merges into identifies both: it is judged \
         against its own truth plus the merged one's (the identified quantity's truth).\n\n",
    );
    s.push_str("| parameter | identified | standard error | own truth | identified quantity's truth | (identified − identified quantity's truth) / se |\n|---|---|---|---|---|---|\n");
    for p in &r.identification.identified {
        let _ = writeln!(
            s,
            "| {} | {:.5} | {:.5} | {:.5} | {:.5} | {:+.2} |",
            p.name,
            p.value,
            p.standard_error,
            p.truth,
            p.identified_truth,
            (p.value - p.identified_truth) / p.standard_error
        );
    }
    s.push_str("\n![error map](error_map.png)\n\n![singular values](singular_values.png)\n");
    s
}

/// `--plants N`: the campaign on N drawn plants; `plants.json` and a summary.
fn study(
    args: &CalibrateArgs,
    file: &ScenarioFile,
    s: &delta_twin_core::config::Scenario,
    model: &delta_twin_core::DeltaModel,
    c: &delta_twin_core::config::CalibrationSection,
    n: usize,
    started: std::time::Instant,
) -> Result<()> {
    if n == 0 {
        return Err(Error::Input("--plants must be at least 1".into()));
    }
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let bad = |k: String, r: String| file.bad(k, r);
    let outcome = over_plants(s, model, c, n, jobs, &bad, crate::interrupt::token()).map_err(|e| file.located(e))?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out/calibrate").join(format!("{}_plants", s.display_name())));
    std::fs::create_dir_all(&out).map_err(|e| Error::Write { file: out.clone(), reason: e.to_string() })?;
    // plants.json says itself when an interrupt left plants out; each file is written whole
    write_bytes(&out.join("plants.json"), (serde_json::to_string_pretty(&outcome).unwrap_or_default() + "\n").as_bytes())?;
    let summary = StudySummary::of(&outcome.plants);
    if !outcome.plants.is_empty() {
        crate::plots::calibration::study(&out, &summary)?;
    }
    let partial = if outcome.partial { format!(" (PARTIAL: {} of {n} plants, interrupted)", outcome.plants.len()) } else { String::new() };
    if args.json {
        print_json(
            &serde_json::json!({ "study": summary, "partial": outcome.partial, "out": out, "wall_s": started.elapsed().as_secs_f64() }),
        );
    } else {
        print!("{}", study_text(&summary));
        println!("wrote plants.json and study.png/svg in {}{partial} ({:.1} s)", out.display(), started.elapsed().as_secs_f64());
    }
    match outcome.partial {
        true => Err(Error::Cancelled(format!(
            "calibrate --plants {n}; the {} finished plants are written, marked partial",
            outcome.plants.len()
        ))),
        false => Ok(()),
    }
}

fn study_text(s: &StudySummary) -> String {
    let mut t = String::new();
    let row = |t: &mut String, name: &str, v: &Option<Stats>| {
        let _ = match v {
            Some(v) => writeln!(t, "  {name:<44} {:>8.4} {:>8.4} {:>8.4}", v.p50, v.p95, v.max),
            None => writeln!(t, "  {name:<44} {:>8} {:>8} {:>8}", "-", "-", "-"),
        };
    };
    let _ = writeln!(t, "calibrate over {} plants ({} failed), validation RMS (mm):   p50      p95      max", s.plants, s.failed);
    row(&mut t, "nominal model", &s.before_rms_mm);
    row(&mut t, "calibrated model", &s.after_rms_mm);
    let _ = writeln!(t, "  {} plants within 0.05 mm RMS after", s.after_within_0_05_mm);
    if !s.by_poses.is_empty() {
        let _ = writeln!(t, "calibrated, by the number of poses (same campaigns):");
        for (n, v) in &s.by_poses {
            row(&mut t, &format!("{n} poses"), v);
        }
    }
    if !s.by_tracker_noise_mm.is_empty() {
        let _ = writeln!(t, "calibrated, by the tracker's noise (1σ per axis):");
        for (n, v) in &s.by_tracker_noise_mm {
            row(&mut t, &format!("{:.3} mm", n), v);
        }
    }
    if !s.experiments.is_empty() {
        let _ = writeln!(t, "experiments on the physics platform (mm), nominal -> calibrated controller model:");
        for e in &s.experiments {
            let failed = if e.failed_runs > 0 { format!(" ({} failed runs)", e.failed_runs) } else { String::new() };
            let rows = [
                ("|SSE|", &e.nominal_sse_mm, &e.calibrated_sse_mm),
                ("|end error|", &e.nominal_end_error_mm, &e.calibrated_end_error_mm),
                ("tracking RMS", &e.nominal_tracking_rms_mm, &e.calibrated_tracking_rms_mm),
            ];
            for (what, n, k) in rows {
                if let (Some(n), Some(k)) = (n, k) {
                    let _ = writeln!(
                        t,
                        "  {:<18} {:<11} {what:<12} p50 {:.4} -> {:.4}, p95 {:.4} -> {:.4}, max {:.4} -> {:.4}{failed}",
                        e.experiment, e.controller, n.p50, k.p50, n.p95, k.p95, n.max, k.max
                    );
                }
            }
        }
    }
    t
}
