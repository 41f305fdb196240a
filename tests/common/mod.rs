//! What several test files share: the repository root, and a scenario run through the
//! library's runner.
#![allow(dead_code)]

use std::path::PathBuf;

use delta_twin_core::config::Scenario;
use delta_twin_core::sim::{prepare, Frame, Observers, Runner, ScenarioReport};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A Python with `packages` (pip specs) installed, in a venv of its own under the
/// tests' temporary folder, made once and kept while its packages import.
pub fn python_with(venv_name: &str, packages: &[&str], check_import: &str) -> PathBuf {
    use std::process::Command;
    // the tests of one binary run in parallel: one of them makes the venv, the others wait
    static MAKING: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = MAKING.lock().unwrap_or_else(|e| e.into_inner());
    let venv = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(venv_name);
    let python = venv.join("bin/python");
    let has = |py: &PathBuf| Command::new(py).args(["-c", check_import]).status().is_ok_and(|s| s.success());
    if !has(&python) {
        let made = Command::new("python3").args(["-m", "venv", "--clear"]).arg(&venv).status().expect("python3 runs");
        assert!(made.success(), "python3 -m venv {}", venv.display());
        let pip =
            Command::new(&python).args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check"]).args(packages).status().unwrap();
        assert!(pip.success(), "pip install {packages:?}");
        assert!(has(&python), "{check_import} after pip install {packages:?}");
    }
    python
}

/// Prepares and runs every controller of `s`.
pub fn run(mut s: Scenario) -> ScenarioReport {
    let model = prepare(&mut s).unwrap();
    Runner::new(&model, &s).run_all(Vec::new()).unwrap()
}

/// The same, keeping each controller's frames (in `compare` order).
pub fn run_with_frames(mut s: Scenario) -> (ScenarioReport, Vec<Vec<Frame>>) {
    let model = prepare(&mut s).unwrap();
    let mut frames: Vec<Vec<Frame>> = s.compare.iter().map(|_| Vec::new()).collect();
    let observers: Vec<Observers<'_>> = frames.iter_mut().map(|f| vec![f as &mut (dyn delta_twin_core::sim::Observer + Send)]).collect();
    let report = Runner::new(&model, &s).run_all(observers).unwrap();
    (report, frames)
}

/// Loads and runs a shipped scenario.
pub fn run_file(relative: &str) -> ScenarioReport {
    run(Scenario::load(&root().join(relative)).unwrap())
}

/// The FMU crate's shared library, beside the `delta-twin` binary under test: built
/// here, once per test process, with the profile the tests were built with (the
/// library is its own crate, which `cargo test` does not link).
pub fn fmu_library() -> PathBuf {
    static BUILT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BUILT
        .get_or_init(|| {
            let bin = PathBuf::from(env!("CARGO_BIN_EXE_delta-twin"));
            let dir = bin.parent().unwrap().to_path_buf();
            let mut cargo = std::process::Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
            cargo.args(["build", "--quiet", "-p", "delta-twin-fmu"]).current_dir(root());
            if dir.file_name().is_some_and(|n| n == "release") {
                cargo.arg("--release");
            }
            // the same target folder as the binary under test
            cargo.env("CARGO_TARGET_DIR", dir.parent().unwrap());
            let status = cargo.status().expect("cargo runs");
            assert!(status.success(), "cargo build -p delta-twin-fmu");
            let lib = dir.join("libdelta_twin.so");
            assert!(lib.is_file(), "{} built", lib.display());
            lib
        })
        .clone()
}
