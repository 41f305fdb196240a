//! `delta-twin report`: the paper's three experiments with both controllers,
//! figures like the paper's Fig. 5–8, and report.md beside the paper's numbers.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::run::{execute_scenario, RunOptions, Runs};
use crate::cli::print_json;
use crate::cli::{default_scenario, scenarios_dir};
use crate::outputs::atomic::write_bytes;
use crate::plots::report::{path_3d, time_series, Panel, Series, FUZZY, LITERAL, PID, REFERENCE};
use delta_twin_core::config::Scenario;
use delta_twin_core::sim::metrics::AxisMetrics;
use delta_twin_core::sim::Frame;
use delta_twin_core::{Error, Result};

const AXES: [&str; 3] = ["x", "y", "z"];

fn scenario_file(name: &str) -> PathBuf {
    default_scenario().with_file_name(name)
}

fn load(name: &str) -> Result<Scenario> {
    Scenario::load_with(&scenario_file(name), crate::cli::registry())
}

fn frames<'a>(runs: &'a Runs, controller: &str) -> &'a [Frame] {
    runs.frames(controller)
}

fn metrics<'a>(runs: &'a Runs, controller: &str, axis: &str) -> &'a AxisMetrics {
    &runs.report.results.iter().find(|r| r.controller == controller).expect("controller ran").metrics.axes[axis]
}

/// One line per controller for axis `a`, plus the reference; `value` picks what to plot.
fn series(
    sets: &[(&str, &[Frame], plotters::style::RGBColor)],
    a: usize,
    value: fn(&Frame, usize) -> f64,
    with_reference: bool,
) -> Vec<Series> {
    let mut out: Vec<Series> = sets
        .iter()
        .map(|(name, f, color)| Series {
            name: name.to_string(),
            color: *color,
            dashed: false,
            points: f.iter().map(|f| (f.t, value(f, a))).collect(),
        })
        .collect();
    // the reference last, dashed, so it stays visible on top
    if let (true, Some((_, f, _))) = (with_reference, sets.first()) {
        out.push(Series {
            name: "reference".into(),
            color: REFERENCE,
            dashed: true,
            points: f.iter().map(|f| (f.t, f.reference[a] * 1e3)).collect(),
        });
    }
    out
}

fn position(f: &Frame, a: usize) -> f64 {
    f.fk_position[a] * 1e3
}

fn error(f: &Frame, a: usize) -> f64 {
    (f.reference[a] - f.fk_position[a]) * 1e3
}

fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |x| format!("{x:.digits$}"))
}

pub fn run(out: Option<PathBuf>, json: bool, studies: &super::results::StudyArgs) -> Result<()> {
    let dir = out.unwrap_or_else(|| PathBuf::from("out/report"));
    std::fs::create_dir_all(&dir).map_err(|e| Error::Write { file: dir.clone(), reason: e.to_string() })?;
    // the figures need every frame; the paper's experiments are 3-10 s long
    let keep = RunOptions { keep_frames: true, ..Default::default() };
    // the paper's literal ±0.01 outputs on the same plant and K0, as a finding
    let mut literal = load("paper_step.toml")?;
    literal.controller.entry("fuzzy".into()).or_default().insert("output_scale".into(), toml::Value::try_from([1.0; 3]).expect("numbers"));
    literal.compare = vec!["fuzzy_pid".into()];
    let experiments = [
        ("step", load("paper_step.toml")?),
        ("step_literal", literal),
        ("disturbance", load("paper_disturbance.toml")?),
        ("sine", load("paper_sine.toml")?),
    ];
    let mut done: Vec<(&str, Runs)> = Vec::new();
    for (name, scenario) in experiments {
        let runs = execute_scenario(scenario, &keep)?;
        match runs.report.check_complete() {
            Ok(()) => done.push((name, runs)),
            // an interrupt keeps what is finished, labelled as partial
            Err(e @ Error::Cancelled(_)) => return write_partial(&dir, &done, name, json).and(Err(e)),
            // figures of a run the watchdog stopped would misstate the experiment
            Err(e) => return Err(e),
        }
    }
    let mut done = done.into_iter().map(|(_, r)| r);
    let (step, literal, dist, sine) = (done.next().unwrap(), done.next().unwrap(), done.next().unwrap(), done.next().unwrap());

    let step_sets = [
        ("pid", frames(&step, "pid"), PID),
        ("fuzzy_pid (tuned)", frames(&step, "fuzzy_pid"), FUZZY),
        ("fuzzy_pid (paper's ±0.01)", frames(&literal, "fuzzy_pid"), LITERAL),
    ];
    let panels: Vec<Panel> = (0..3)
        .map(|a| Panel {
            title: format!("{} position (FK of encoders)", AXES[a]),
            y_label: format!("{} (mm)", AXES[a]),
            series: series(&step_sets, a, position, true),
        })
        .collect();
    time_series(
        &dir,
        "fig5_step",
        "Step to (200, 150, -100) mm: PID vs fuzzy adaptive PID (cf. Fig. 5)",
        &panels,
        (0.0, step.scenario.duration_s.min(0.6)),
    )?;

    let onset = dist.scenario.disturbances.first().map_or(3.0, |d| d.start_s);
    let dist_sets = [("pid", frames(&dist, "pid"), PID), ("fuzzy_pid", frames(&dist, "fuzzy_pid"), FUZZY)];
    let panels: Vec<Panel> = (0..3)
        .map(|a| Panel {
            title: format!("{} tracking error after the load step", AXES[a]),
            y_label: "error (mm)".into(),
            series: series(&dist_sets, a, error, false),
        })
        .collect();
    time_series(
        &dir,
        "fig6_disturbance",
        &format!("Load torque on every motor at t = {onset} s (cf. Fig. 6)"),
        &panels,
        (onset - 0.2, dist.scenario.duration_s),
    )?;

    let sine_sets = [("pid", frames(&sine, "pid"), PID), ("fuzzy_pid", frames(&sine, "fuzzy_pid"), FUZZY)];
    let panels = vec![
        Panel { title: "x position".into(), y_label: "x (mm)".into(), series: series(&sine_sets, 0, position, true) },
        Panel { title: "x tracking error".into(), y_label: "error (mm)".into(), series: series(&sine_sets, 0, error, false) },
    ];
    time_series(
        &dir,
        "fig7_sine",
        "Sine tracking, x = y = 2 sin(2π·0.3 t) mm, z = 1 mm/s·t (cf. Fig. 7)",
        &panels,
        (0.0, sine.scenario.duration_s),
    )?;
    let path = |f: &[Frame], pick: fn(&Frame) -> [f64; 3]| {
        f.iter()
            .map(|f| {
                let p = pick(f);
                (p[0] * 1e3, p[1] * 1e3, p[2] * 1e3)
            })
            .collect::<Vec<_>>()
    };
    let sine_pid = frames(&sine, "pid");
    path_3d(
        &dir,
        "fig8_path3d",
        "3D path, sine experiment (cf. Fig. 8), mm",
        &[
            ("reference".into(), REFERENCE, path(sine_pid, |f| f.reference)),
            ("pid".into(), PID, path(sine_pid, |f| f.fk_position)),
            ("fuzzy_pid".into(), FUZZY, path(frames(&sine, "fuzzy_pid"), |f| f.fk_position)),
        ],
    )?;

    // the studies first: the tuned section reads the tunes they ran
    let (study_sections, tuned) = match studies.studies {
        true => super::results::run(&dir, studies)?,
        false => (String::new(), PathBuf::from("out/tune")),
    };
    let drivetrain = super::report_drivetrain::section(&dir)?;
    let md = report_markdown(&step, &literal, &dist, &sine) + &drivetrain + &tuned_section(&tuned)? + &study_sections;
    let md_path = dir.join("report.md");
    write_bytes(&md_path, md.as_bytes())?;
    let files = ["fig5_step", "fig6_disturbance", "fig7_sine", "fig8_path3d", "jet_reversal"];
    if json {
        print_json(&serde_json::json!({
            "out": dir,
            "report": md_path,
            "figures": files.iter().flat_map(|f| [format!("{f}.png"), format!("{f}.svg")]).collect::<Vec<_>>(),
            "step": step.report, "step_literal": literal.report, "disturbance": dist.report, "sine": sine.report,
        }));
    } else {
        println!("wrote {} and {} figures (PNG + SVG) in {}", md_path.display(), files.len(), dir.display());
    }
    Ok(())
}

/// "Tuned at equal budget": the shipped K0 beside each controller that `tune` left in
/// `tuned/<controller>/best.toml` (the default output of `tune`).
fn tuned_section(tuned: &std::path::Path) -> Result<String> {
    use delta_twin_core::study::comparison::{comparison_markdown, shipped_and_tuned, tuned_in};
    let found = tuned_in(tuned, crate::cli::registry());
    let mut s = String::from("\n## Tuned at equal budget\n\n");
    if found.is_empty() {
        let _ = writeln!(s, "No tuned controllers in `{}`: run `delta-twin tune scenarios/tune_paper.toml --controller pid` and `--controller fuzzy_pid` (same cost, same budget) to add them here.", tuned.display());
        return Ok(s);
    }
    let budget = |k: &str| -> Option<u64> {
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(tuned.join(k).join("tune.json")).ok()?).ok()?;
        v["budget"].as_u64()
    };
    let label = |k: &str| format!("{k} (tuned, {} evaluations)", budget(k).map_or("?".into(), |b| b.to_string()));
    let rows = shipped_and_tuned(&scenarios_dir(), &found, None, &label, crate::cli::registry())?;
    let table = comparison_markdown(&rows, found.iter().filter_map(|(k, _)| budget(k)).max().unwrap_or(0) as usize);
    // the table's own title is this section's
    s.push_str(table.split_once("\n\n").map_or(table.as_str(), |(_, rest)| rest));
    Ok(s)
}

fn report_markdown(step: &Runs, literal: &Runs, dist: &Runs, sine: &Runs) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# delta-twin report: the paper's three experiments on the physics twin\n");
    let _ = writeln!(
        s,
        "Model `{}`; scenarios `paper_step`, `paper_disturbance`, `paper_sine` (K0 shared by both controllers). \
The paper's figures are read from its section 5 text; the twin's are measured on FK of the encoder angles (work frame).\n",
        crate::cli::repo_relative(&step.scenario.model_path())
    );
    let _ = writeln!(s, "## Step to (200, 150, −100) mm (Fig. 5)\n");
    let _ = writeln!(s, "| axis | paper PID: settles / SSE | paper fuzzy: settles / SSE | twin PID: settling s / overshoot % / SSE mm | twin fuzzy: settling s / overshoot % / SSE mm | twin fuzzy, paper's literal ±0.01 |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    let paper = [("≈2.5 s / 2 mm", "≈1 s / 0, no overshoot"), ("≈2.5 s / 1 mm", "≈1 s / 0"), ("≈2.7 s / 1 mm", "≈0.8 s / 0")];
    for (k, a) in AXES.iter().enumerate() {
        let row =
            |m: &AxisMetrics| format!("{} / {} / {}", fmt(m.settling_time_s, 3), fmt(m.overshoot_pct, 2), fmt(m.steady_state_error_mm, 4));
        let _ = writeln!(
            s,
            "| {a} | {} | {} | {} | {} | {} |",
            paper[k].0,
            paper[k].1,
            row(metrics(step, "pid", a)),
            row(metrics(step, "fuzzy_pid", a)),
            row(metrics(literal, "fuzzy_pid", a))
        );
    }
    let _ = writeln!(
        s,
        "\nFinding: with the paper's literal output universe (ΔK ∈ [−0.01, 0.01]) on gains of order 10–100 V/rad, the fuzzy \
PID is the PID to within a fraction of a percent (last column against the PID column). The tuned configuration keeps the paper's rule base \
and scales ΔKi to reach 1500 V/(rad s) near zero error (`output_scale` in the scenario).\n"
    );
    let _ = writeln!(s, "## Load disturbance at t = 3 s (Fig. 6)\n");
    let _ = writeln!(s, "| axis | paper PID: recovery / overshoot | paper fuzzy: recovery / overshoot | twin PID: recovery s / peak deviation mm | twin fuzzy: recovery s / peak deviation mm |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    let paper = [("0.4 s / 5 mm", "0.25 s / 2 mm"), ("0.4 s / 5 mm", "0.25 s / 2 mm"), ("0.4 s / 8 mm", "0.25 s / 5 mm")];
    for (k, a) in AXES.iter().enumerate() {
        let row = |m: &AxisMetrics| {
            format!(
                "{} / {}",
                m.recovery_time_s.map_or("never (no integral action in K0)".into(), |v| format!("{v:.3}")),
                fmt(m.peak_deviation_mm, 3)
            )
        };
        let _ = writeln!(
            s,
            "| {a} | {} | {} | {} | {} |",
            paper[k].0,
            paper[k].1,
            row(metrics(dist, "pid", a)),
            row(metrics(dist, "fuzzy_pid", a))
        );
    }
    let band = dist.scenario.outputs.recovery_band_mm;
    let _ = writeln!(
        s,
        "\nRecovery: from the onset until the tracking error is back within ±{band} mm of its pre-disturbance value for good.\n"
    );
    let _ = writeln!(s, "## Sine tracking (Fig. 7–8)\n");
    let _ = writeln!(s, "| axis | paper PID | paper fuzzy | twin PID: RMS / max error mm | twin fuzzy: RMS / max error mm |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for a in AXES {
        let row = |m: &AxisMetrics| format!("{} / {}", fmt(m.rms_error_mm, 4), fmt(m.max_error_mm, 4));
        let _ = writeln!(s, "| {a} | 0.2 mm | ≈0 | {} | {} |", row(metrics(sine, "pid", a)), row(metrics(sine, "fuzzy_pid", a)));
    }
    let _ = writeln!(s, "\nFigures: `fig5_step`, `fig6_disturbance`, `fig7_sine`, `fig8_path3d` (.png and .svg).");
    s
}

/// After an interrupt: `report.md` holds the finished experiments' results, marked partial.
fn write_partial(dir: &std::path::Path, done: &[(&str, Runs)], stopped: &str, json: bool) -> Result<()> {
    let mut md =
        format!("# delta-twin report (PARTIAL: interrupted by the user during `{stopped}`)\n\nFinished experiments only; no figures.\n");
    for (name, runs) in done {
        let _ = writeln!(md, "\n## {name}\n\n```json\n{}\n```", serde_json::to_string_pretty(&runs.report).unwrap_or_default());
    }
    let md_path = dir.join("report.md");
    write_bytes(&md_path, md.as_bytes())?;
    if json {
        let finished: serde_json::Map<String, serde_json::Value> =
            done.iter().map(|(n, r)| (n.to_string(), serde_json::to_value(&r.report).unwrap_or_default())).collect();
        print_json(&serde_json::json!({ "partial": true, "interrupted_during": stopped, "report": md_path, "finished": finished }));
    } else {
        println!("interrupted during {stopped}: wrote the partial {}", md_path.display());
    }
    Ok(())
}
