//! The examples of controllers written outside the library build with the tests and
//! run: `custom_controller.rs` (the paper's step and a small sweep), `custom_cli.rs`
//! (the whole command line with its kind) and `dual_encoder_controller.rs` (both
//! encoders and the drive's report).

use std::path::PathBuf;
use std::process::Command;

/// An example's binary: cargo builds the package's examples beside its binaries for `cargo test`.
fn example(name: &str) -> PathBuf {
    let bin = std::path::Path::new(env!("CARGO_BIN_EXE_delta-twin")).parent().unwrap().join("examples").join(name);
    assert!(bin.is_file(), "{} was not built", bin.display());
    bin
}

/// Runs an example that prints a step's metrics; its output, once the step settled on every axis.
fn settled_output(name: &str) -> String {
    let out = Command::new(example(name)).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "{text}\n{}", String::from_utf8_lossy(&out.stderr));
    let settled = text.lines().filter(|l| l.contains(": settling ") && !l.contains("settling never")).count();
    assert_eq!(settled, 3, "{text}");
    text
}

#[test]
fn a_controller_written_outside_the_crate_runs_the_step_and_a_sweep() {
    // its step settles on every axis, from a law the library does not have
    let text = settled_output("custom_controller");
    assert!(text.contains("pd_gravity on 8 plants of robustness_disturbance.toml"), "{text}");
    assert_eq!(text.lines().filter(|l| l.starts_with("  plant ")).count(), 8, "{text}");
}

/// `examples/custom_cli.rs`: the whole command line with a kind the project does not
/// ship. Its `--help` lists the kind, and `run`, `sweep` and `tune` load scenarios that
/// name it.
#[test]
fn your_own_command_line_runs_sweeps_and_tunes_your_kind() {
    let bin = example("custom_cli");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let cli = |args: &[&str]| {
        let o = Command::new(&bin).args(args).current_dir(root).output().unwrap();
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    assert!(cli(&["--help"]).contains("pd_gravity"));
    // a shipped file, its controllers replaced by the user's kind
    let with_pd_gravity = |name: &str, extra: &str| {
        let text = std::fs::read_to_string(root.join("scenarios").join(name)).unwrap();
        let mut doc: toml::Table = text.parse().unwrap();
        doc.insert("model".into(), root.join("models/delta.urdf").to_string_lossy().to_string().into());
        doc.insert("compare".into(), toml::Value::Array(vec!["pd_gravity".into()]));
        doc.insert("duration_s".into(), 1.0.into());
        let gains: toml::Table = "kp_nm_per_rad = 100.0\nkd_nm_s_per_rad = 6.0".parse().unwrap();
        doc.entry("controller")
            .or_insert_with(|| toml::Table::new().into())
            .as_table_mut()
            .unwrap()
            .insert("pd_gravity".into(), gains.into());
        let path = dir.path().join(name);
        std::fs::write(&path, format!("{}\n{extra}", toml::to_string(&doc).unwrap())).unwrap();
        path
    };
    let step = with_pd_gravity("paper_step.toml", "[tuning]\nsearch_physics = { substeps = 2, pgs_iterations = 1 }\n");
    let run: serde_json::Value = serde_json::from_str(&cli(&["run", step.to_str().unwrap(), "--json"])).unwrap();
    assert_eq!(run["results"][0]["controller"], "pd_gravity");
    assert!(run["results"][0]["physics_axes"]["x"]["rise_time_s"].as_f64().is_some(), "{run}");

    let study = with_pd_gravity("robustness_disturbance.toml", "");
    let out = dir.path().join("sweep");
    cli(&["sweep", study.to_str().unwrap(), "--samples", "4", "--jobs", "2", "--out", out.to_str().unwrap(), "--json"]);
    let samples = std::fs::read_to_string(out.join("samples.csv")).unwrap();
    assert_eq!(samples.lines().filter(|l| l.split(',').nth(1) == Some("pd_gravity")).count(), 4, "{samples}");

    let tuned = dir.path().join("tune");
    let tune: serde_json::Value = serde_json::from_str(&cli(&[
        "tune",
        step.to_str().unwrap(),
        "--controller",
        "pd_gravity",
        "--budget",
        "12",
        "--out",
        tuned.to_str().unwrap(),
        "--json",
    ]))
    .unwrap();
    assert_eq!(tune["tune"]["evaluations"], 12, "{tune}");
    let best = std::fs::read_to_string(tuned.join("best.toml")).unwrap();
    assert!(best.contains("[controller.pd_gravity]") && best.contains("kp_nm_per_rad"), "{best}");
}

/// `examples/dual_encoder_controller.rs`: a controller of its own that reads both
/// encoders and the drive's current, run through the library on the paper's step.
#[test]
fn a_controller_outside_the_crate_reads_both_encoders_and_the_drive() {
    let text = settled_output("dual_encoder_controller");
    // the two encoders sit on either side of the 1° play: their readings part by more than half of it
    let play: f64 = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("largest motor-minus-arm reading: "))
        .unwrap()
        .trim_end_matches(" deg")
        .parse()
        .unwrap();
    assert!(play > 0.5, "{text}");
    assert!(text.contains("drive current read as logged: true"), "{text}");
    let limited: usize = text.lines().find_map(|l| l.split("samples at a limit: ").nth(1)).unwrap().trim().parse().unwrap();
    assert!(limited > 0, "the saturated step reaches the drive's limit: {text}");
}
