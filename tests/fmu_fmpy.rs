//! The FMU under FMPy, as a user's Python would drive it. The first test to need it
//! makes a virtual environment in the target's scratch folder and installs FMPy from
//! PyPI (pinned); later runs reuse it. The FMU is written by `delta-twin export fmu`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const FMPY: &str = "fmpy==0.3.32";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_delta-twin")
}

/// The venv's python, with FMPy installed.
fn python() -> &'static Path {
    static PYTHON: OnceLock<PathBuf> = OnceLock::new();
    PYTHON.get_or_init(|| {
        let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fmpy-venv");
        let python = venv.join("bin/python");
        let has = |py: &Path| Command::new(py).args(["-c", &format!("import fmpy, sys; sys.exit(fmpy.__version__ != '{}')", &FMPY[6..])]).status().is_ok_and(|s| s.success());
        if !has(&python) {
            let made = Command::new("python3").args(["-m", "venv", "--clear"]).arg(&venv).status().expect("python3 runs");
            assert!(made.success(), "python3 -m venv {}", venv.display());
            let pip = Command::new(&python).args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check", FMPY]).status().unwrap();
            assert!(pip.success(), "pip install {FMPY}");
        }
        python
    })
}

fn run_json(cmd: &mut Command) -> serde_json::Value {
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{cmd:?}\nstdout: {}\nstderr: {}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)))
}

/// `export fmu` of `scenario` into `dir`.
fn export(dir: &Path, scenario: &Path) -> PathBuf {
    let fmu = dir.join("delta_twin.fmu");
    let summary = run_json(Command::new(bin()).args(["export", "fmu", "--json", "--scenario"]).arg(scenario).arg("--out").arg(&fmu));
    assert_eq!(summary["fmi_version"], "2.0");
    fmu
}

fn paper_step() -> PathBuf {
    root().join("scenarios/paper_step.toml")
}

#[test]
fn fmpy_validates_the_fmu() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = export(dir.path(), &paper_step());
    let out = Command::new(python().with_file_name("fmpy")).arg("validate").arg(&fmu).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && text.contains("No problems found"), "{text}");
}

#[test]
fn an_open_loop_replay_of_a_runs_voltages_reproduces_its_angles() {
    let dir = tempfile::tempdir().unwrap();
    // the paper step with a CSV row at every control sample (1 kHz)
    let text = std::fs::read_to_string(paper_step()).unwrap().replace("csv_rate_hz = 200", "csv_rate_hz = 1000");
    let scenario = dir.path().join("replay.toml");
    std::fs::write(&scenario, format!("model = {:?}\n{text}", root().join("models/delta.urdf"))).unwrap();
    let csv = dir.path().join("run.csv");
    run_json(Command::new(bin()).arg("run").arg(&scenario).arg("--json").arg("--csv").arg(&csv));
    let fmu = export(dir.path(), &scenario);
    for controller in ["pid", "fuzzy_pid"] {
        let r = run_json(Command::new(python()).arg(root().join("tests/fmu/replay.py")).arg(&csv).arg(&fmu).arg(controller));
        assert_eq!(r["samples"], 3001, "{r}");
        assert!(r["range_deg"].as_f64().unwrap() > 30.0, "the arms moved: {r}");
        // the CSV's angles have 6 decimals: 5e-7 deg is its rounding alone
        assert!(r["max_error_deg"].as_f64().unwrap() <= 1e-6, "{controller}: {r}");
    }
}

#[test]
fn the_fmpy_pid_example_settles_at_the_paper_step_target() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = export(dir.path(), &paper_step());
    let r = run_json(Command::new(python()).arg(root().join("scenarios/fmu/pid_step.py")).arg(&fmu).args(["--delta-twin", bin(), "--json"]));
    assert_eq!(r["target_mm"], serde_json::json!([200.0, 150.0, -100.0]));
    assert!(r["max_error_last_0_5_s_mm"].as_f64().unwrap() <= 0.1, "{r}");
}

#[test]
fn two_instances_run_side_by_side_without_interfering() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = export(dir.path(), &paper_step());
    let r = run_json(Command::new(python()).arg(root().join("tests/fmu/two_instances.py")).arg(&fmu));
    assert_eq!(r["a_equals_alone"], true, "{r}");
    assert_eq!(r["a_differs_from_b"], true, "{r}");
    assert!(r["a_moved_mm"].as_f64().unwrap() > 10.0 && r["b_moved_mm"].as_f64().unwrap() > 10.0, "{r}");
    assert_eq!(r["reset_is_home"], true, "{r}");
}
