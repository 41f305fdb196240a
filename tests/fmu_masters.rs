//! The FMU under external masters, as `delta-twin export fmu` writes it: FMPy, as a
//! user's Python would drive it (the first test to need it makes a virtual environment
//! in the target's scratch folder and installs FMPy from PyPI, pinned; later runs reuse
//! it), and a C program that loads the library with dlopen.

mod common;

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
        common::python_with("fmpy-venv", &[FMPY], &format!("import fmpy, sys; sys.exit(fmpy.__version__ != '{}')", &FMPY[6..]))
    })
}

fn run_json(cmd: &mut Command) -> serde_json::Value {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{cmd:?}\nstdout: {}\nstderr: {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)))
}

/// `export fmu` of `scenario` into `dir`.
fn export(dir: &Path, scenario: &Path) -> PathBuf {
    let fmu = dir.join("delta_twin.fmu");
    let summary = run_json(
        Command::new(bin())
            .args(["export", "fmu", "--json", "--scenario"])
            .arg(scenario)
            .arg("--out")
            .arg(&fmu)
            .arg("--library")
            .arg(common::fmu_library()),
    );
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
    // FMI 2.0's archive layout (section 2.3)
    let archive = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    let names: Vec<String> = archive.file_names().map(|n| n.unwrap().to_string()).collect();
    for entry in ["modelDescription.xml", "binaries/linux64/delta_twin.so", "resources/delta.urdf", "resources/plant.toml"] {
        assert!(names.iter().any(|n| n == entry), "{entry}: {names:?}");
    }
    let out = Command::new(python().with_file_name("fmpy")).arg("validate").arg(&fmu).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && text.contains("No problems found"), "{text}");
}

/// Runs `scenario_text` (the paper step with a CSV row at every control sample) and
/// replays each controller's voltage commands into the FMU exported from the same file.
fn replay(scenario_text: &str) {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("replay.toml");
    std::fs::write(
        &scenario,
        format!("model = {:?}\n{}", root().join("models/delta.urdf"), scenario_text.replace("csv_rate_hz = 200", "csv_rate_hz = 1000")),
    )
    .unwrap();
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
fn an_open_loop_replay_of_a_runs_voltages_reproduces_its_angles() {
    replay(&std::fs::read_to_string(paper_step()).unwrap());
}

#[test]
fn the_fmu_carries_the_scenarios_true_plant() {
    // a warm, loaded, mis-homed machine: resources/plant.toml must bring all of it along
    let deviated = "\n[plant]\nunknown_payload_kg = 0.5\nunknown_payload_offset_mm = [20.0, 0.0, 0.0]\nwinding_resistance_scale = 1.2\n\
upper_arm_mass_scale = [1.1, 1.0, 0.9]\nencoder_offset_counts = [3.0, -2.0, 0.0]\nsupply_voltage_v = 21.0\n";
    replay(&(std::fs::read_to_string(paper_step()).unwrap() + deviated));
}

/// The FMPy example's PID on the motor encoders reaches the target as FK sees it while
/// the platform stops short by the gear's unseen twist and play; on the arm encoders
/// the platform itself settles at the target.
#[test]
fn the_fmpy_pid_example_settles_at_the_paper_step_target() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = export(dir.path(), &paper_step());
    let example = |extra: &[&str]| {
        run_json(
            Command::new(python())
                .arg(root().join("scenarios/fmu/pid_step.py"))
                .arg(&fmu)
                .args(["--delta-twin", bin(), "--json"])
                .args(extra),
        )
    };
    let motor = example(&[]);
    assert_eq!(motor["target_mm"], serde_json::json!([200.0, 150.0, -100.0]));
    let (physics, seen) = (motor["max_error_last_0_5_s_mm"].as_f64().unwrap(), motor["max_fk_error_last_0_5_s_mm"].as_f64().unwrap());
    assert!(seen <= 0.05 && physics > 2.0 * seen, "motor encoders: {motor}");
    let arm = example(&["--arm-encoders"]);
    assert!(arm["max_error_last_0_5_s_mm"].as_f64().unwrap() <= 0.1, "arm encoders: {arm}");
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

#[test]
fn a_c_master_loading_the_library_gets_the_sessions_own_results() {
    use delta_twin_core::fmi::{guid, Var};
    use delta_twin_core::plant::{Drive, PlantInputs, PlantSession};
    let dir = tempfile::tempdir().unwrap();
    let fmu = export(dir.path(), &paper_step());
    let unzipped = dir.path().join("unzipped");
    zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap().extract(&unzipped).unwrap();
    let master = dir.path().join("master");
    let cc = Command::new("cc").arg("-O1").arg("-o").arg(&master).arg(root().join("tests/fmu/master.c")).arg("-ldl").status().unwrap();
    assert!(cc.success(), "cc tests/fmu/master.c");
    let outputs = [Var::X, Var::Y, Var::Z, Var::Theta1, Var::Theta2, Var::Theta3];
    let vr = |v: Var| (v as usize).to_string();
    let r = run_json(
        Command::new(&master)
            .arg(&unzipped)
            .arg(guid())
            .arg("1000")
            .args([Var::Voltage1, Var::Voltage2, Var::Voltage3].map(vr))
            .args(outputs.map(vr)),
    );
    assert_eq!(r["bad_step_status"], 3, "{r}");
    assert!(r["bad_step_message"].as_str().unwrap().contains("not a positive whole multiple"), "{r}");
    // the same second, in-process on the stepping API
    let model = delta_twin_core::DeltaModel::load(&root().join("models/delta.urdf")).unwrap();
    let scenario = delta_twin_core::config::Scenario::load(&paper_step()).unwrap();
    let mut session = PlantSession::new(&model, &scenario.plant_settings());
    let inputs = PlantInputs { drive: Drive::Voltage([2.0, -1.0, 0.5]), ..PlantInputs::default() };
    (0..1000).for_each(|_| session.step(&inputs, 1e-3).unwrap());
    let o = session.outputs();
    let expected: Vec<f64> = o.platform_m.iter().map(|m| m * 1e3).chain(o.theta_encoder_rad.iter().map(|t| t.to_degrees())).collect();
    let got: Vec<f64> = r["state"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(got, expected, "C master vs the session, after 1 s");
}
