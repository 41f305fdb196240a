//! `report --studies`: everything the docs quote, measured in one sitting: validation,
//! speed, memory, the shipped robustness studies (the four controllers' too) and a tune
//! of every built-in controller on `tune_paper.toml`. Each is this binary run
//! as a child process with `--json` (so its own progress, parallelism and Ctrl-C
//! handling apply, and its files land beside the report); this gathers their figures
//! into report.md's later sections.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::cli::scenarios_dir;
use delta_twin_core::{Error, Result};

/// How much the studies measure.
#[derive(Debug, Clone, clap::Args)]
pub struct StudyArgs {
    /// Also run validation, bench, the shipped robustness studies and the tunes.
    #[arg(long)]
    pub studies: bool,
    /// Plants per robustness study.
    #[arg(long, default_value_t = 200)]
    pub samples: usize,
    /// Evaluations per tune.
    #[arg(long, default_value_t = 200)]
    pub budget: usize,
    /// Simulated seconds of the memory bench's long run.
    #[arg(long, default_value_t = 600.0)]
    pub memory_duration_s: f64,
}

/// Runs this binary with `args` and parses its JSON; a child stopped by the user stops
/// the report too.
fn child(args: &[String]) -> Result<serde_json::Value> {
    let exe = std::env::current_exe().map_err(|e| Error::Runtime(e.to_string()))?;
    let out = Command::new(exe).args(args).stderr(std::process::Stdio::inherit()).output().map_err(|e| Error::Runtime(e.to_string()))?;
    match out.status.code() {
        Some(0) => {}
        Some(130) | Some(143) => return Err(Error::Cancelled(format!("`delta-twin {}`", args.join(" ")))),
        code => return Err(Error::Runtime(format!("`delta-twin {}` exited with {code:?}", args.join(" ")))),
    }
    serde_json::from_slice(&out.stdout).map_err(|e| Error::Runtime(format!("`delta-twin {}` printed no JSON: {e}", args.join(" "))))
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

fn num(v: &serde_json::Value, digits: usize) -> String {
    v.as_f64().map_or("–".into(), |x| format!("{x:.digits$}"))
}

fn validation() -> Result<String> {
    let v = child(&args(&["validate", "--json"]))?;
    let mut s = String::from("## Validation: the analytic model against the physics, and the drivetrain's benches\n\n`delta-twin validate`\n\n| check | measured | target | |\n|---|---|---|---|\n");
    if let Some(checks) = v["checks"].as_object() {
        for (name, c) in checks {
            let pass = if c["pass"].as_bool() == Some(true) { "pass" } else { "**FAIL**" };
            let target = match c["within_rel"].as_f64() {
                Some(r) => format!("{} ± {} %", num(&c["target"], 6), 100.0 * r),
                None => format!("≤ {}", c["target"]),
            };
            let _ = writeln!(s, "| {name} | {} | {target} | {pass} |", num(&c["value"], 6));
        }
    }
    let d = &v["dynamics"];
    if d.is_object() {
        let _ = writeln!(
            s,
            "\nDynamics: inverse dynamics {} % RMS of the servo's torque (target ≤ 5 %); the same torques open loop into the physics {} mm off after 0.2 s; mass matrix condition {}–{} over the workspace.",
            num(&serde_json::json!(d["inverse_rms_rel_error"].as_f64().map(|x| 100.0 * x)), 2),
            num(&d["open_loop_error_mm_at_0_2_s"], 2),
            num(&d["mass_matrix_condition_min"], 2),
            num(&d["mass_matrix_condition_max"], 2)
        );
    }
    Ok(s)
}

fn speed(memory_s: f64) -> Result<String> {
    let mut s = String::from("\n## Speed and memory\n\nThis machine, one sitting. `delta-twin bench` (the paper step, fuzzy PID, best of 3):\n\n| engine | real-time factor | with Rerun | steps/s | outside the physics | max closure (mm) | baseline plant, same run |\n|---|---|---|---|---|---|---|\n");
    for engine in ["rapier", "analytic"] {
        let b = child(&args(&["bench", "--repeats", "3", "--engine", engine, "--json"]))?;
        let _ = writeln!(
            s,
            "| {engine} | {} | {} | {} | {} % | {} | RTF {} |",
            num(&b["real_time_factor"], 1),
            num(&b["real_time_factor_rerun"], 1),
            num(&b["steps_per_second"], 0),
            num(&serde_json::json!(b["non_physics_share"].as_f64().map(|x| 100.0 * x)), 1),
            num(&b["max_closure_error_mm"], 4),
            num(&b["baseline"]["real_time_factor"], 1)
        );
    }
    let d = format!("{memory_s}");
    let m = child(&args(&["bench", "memory", "--duration-s", &d, "--json"]))?;
    let _ = writeln!(s, "\n`delta-twin bench memory --duration-s {d}` (a spiral cleaning pass, both controllers, each setting a child process):\n\n| setting | simulated | peak RSS | recording |\n|---|---|---|---|");
    for r in m["memory"].as_array().into_iter().flatten() {
        let rec = r["output_mb_per_simulated_s"]
            .as_f64()
            .map_or("–".into(), |mb| format!("{mb:.3} MB per simulated s ({:.1} MB per minute)", 60.0 * mb));
        let _ = writeln!(
            s,
            "| {} | {} s | {} MB | {rec} |",
            r["setting"].as_str().unwrap_or("?"),
            num(&r["simulated_s"], 0),
            num(&r["peak_rss_mb"], 1)
        );
    }
    Ok(s)
}

/// The "Pass rates" section of a sweep's report.md.
fn pass_rates(report: &Path) -> String {
    let text = std::fs::read_to_string(report).unwrap_or_default();
    let section = text.split("## Pass rates").nth(1).unwrap_or_default();
    section.split("\n## ").next().unwrap_or_default().trim().to_string()
}

fn robustness(out: &Path, samples: usize) -> Result<String> {
    let n = samples.to_string();
    let mut s = format!("\n## Robustness studies\n\n{n} plants each (Latin hypercube, seed 1); goals judged on the physics platform.\n");
    for name in ["robustness_disturbance", "robustness_step", "controllers_disturbance"] {
        let file = scenarios_dir().join(format!("{name}.toml"));
        let dir = out.join("studies").join(name);
        let (f, d) = (file.display().to_string(), dir.display().to_string());
        child(&args(&["sweep", &f, "--samples", &n, "--seed", "1", "--out", &d, "--json"]))?;
        let _ = writeln!(
            s,
            "\n### `{name}`\n\nFull study: [`studies/{name}/report.md`](studies/{name}/report.md).\n\n{}",
            pass_rates(&dir.join("report.md"))
        );
    }
    Ok(s)
}

fn tunes(out: &Path, budget: usize) -> Result<PathBuf> {
    let path = scenarios_dir().join("tune_paper.toml");
    let fitted = delta_twin_core::config::Scenario::load_with(&path, crate::cli::registry())?.sensors.fitted();
    let file = path.display().to_string();
    let b = budget.to_string();
    // every built-in kind that runs on the file's machine (a dual-loop servo needs both encoders)
    for controller in delta_twin_core::control::Registry::builtin().kinds_for(&fitted) {
        let dir = out.join("tune").join(controller).display().to_string();
        child(&args(&["tune", &file, "--controller", controller, "--budget", &b, "--out", &dir, "--json"]))?;
    }
    Ok(out.join("tune"))
}

/// The studies' sections, and the folder of the tunes they ran (for the tuned section).
pub fn run(out: &Path, a: &StudyArgs) -> Result<(String, PathBuf)> {
    let tuned = tunes(out, a.budget)?;
    let mut s = validation()?;
    s.push_str(&speed(a.memory_duration_s)?);
    s.push_str(&robustness(out, a.samples)?);
    Ok((s, tuned))
}
