//! What `identify` refuses or holds rather than write a machine that misleads: a log
//! that cannot pin the keys, a log of another experiment, a held-out log replayed under
//! the wrong scenario. The shipped experiment on the analytic engine (4 s a run).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_delta-twin"))
}

fn dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("identify_faults");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The shipped experiment on the analytic engine at the default winding sub-step, both
/// encoders logged, its model found from anywhere, with `edit` applied to its text.
fn experiment(name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(common::root().join("scenarios/identify/excitation.toml")).unwrap();
    let model = common::root().join("models/delta.urdf");
    let text = text.replacen("model = \"../../models/delta.urdf\"", &format!("model = {:?}", model.display().to_string()), 1).replacen(
        "contact_step_s = 5e-6\n",
        "engine = \"analytic\"\n",
        1,
    );
    assert!(text.contains("engine = \"analytic\"") && text.contains("encoders = [\"motor\", \"arm\"]"));
    let path = dir().join(format!("{name}.toml"));
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// `scenario` run and logged next to it.
fn logged(scenario: &Path) -> PathBuf {
    let log = scenario.with_extension("csv");
    let out = bin().arg("run").arg(scenario).arg("--log").arg(&log).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    log
}

/// The experiment as shipped, and its log (made once for every test here).
fn shipped() -> &'static (PathBuf, PathBuf) {
    static SHIPPED: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    SHIPPED.get_or_init(|| {
        let s = experiment("shipped", |t| t);
        let log = logged(&s);
        (s, log)
    })
}

fn identify(log: &Path, scenario: &Path, out: &str, more: &[&std::ffi::OsStr]) -> Output {
    bin()
        .arg("identify")
        .arg(log)
        .arg("--scenario")
        .arg(scenario)
        .arg("--out")
        .arg(dir().join(out))
        .args(more)
        .arg("--json")
        .output()
        .unwrap()
}

#[test]
fn a_log_with_motor_encoders_only_is_refused_on_a_compliant_gear() {
    let s = experiment("motor_only", |t| t.replacen("encoders = [\"motor\", \"arm\"]", "encoders = [\"motor\"]", 1));
    let log = logged(&s);
    let out = identify(&log, &s, "motor_only_machine.toml", &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("motor_only.csv") && err.contains("column `arm_counts_1`") && err.contains("compliance"), "{err}");
    assert!(err.contains("encoders = [\"motor\", \"arm\"]"), "the fix, in TOML: {err}");
    assert!(!dir().join("motor_only_machine.toml").exists(), "no machine file is written");
}

#[test]
fn a_log_of_another_experiment_is_refused_naming_both_files_and_the_first_sample() {
    let (shipped, _) = shipped();
    let other = experiment("other_experiment", |t| t.replacen("sine_mm = [[-148.90863558915666", "sine_mm = [[-140.0", 1));
    let log = logged(&other);
    let out = identify(&log, shipped, "other_machine.toml", &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("other_experiment.csv") && err.contains("shipped.toml"), "both files: {err}");
    assert!(err.contains("row ") && err.contains("(t = ") && err.contains("column `reference_"), "the first sample that differs: {err}");
}

/// The held-out run carries a 0.3 kg payload the experiment does not: validated under
/// its own scenario the (here exact) nominal twin follows it to the bit; under the
/// experiment's, both twins miss by the payload, and the output says which was used.
#[test]
fn the_held_out_log_is_replayed_under_the_scenario_it_was_recorded_under() {
    let (shipped, log) = shipped();
    let held = experiment("held_out", |t| t.replacen("payload_kg = 0.0\n", "payload_kg = 0.3\n", 1));
    let held_log = logged(&held);
    let validated = |more: &[&std::ffi::OsStr], out: &str| {
        let o = identify(log, shipped, out, &[&["--validate".as_ref(), held_log.as_os_str()], more].concat());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        (report["validation"].clone(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (own, _) = validated(&["--validate-scenario".as_ref(), held.as_os_str()], "held_own.toml");
    assert!(own["scenario"].as_str().unwrap().ends_with("held_out.toml"), "{own}");
    let nominal_own = own["nominal_rms_deg"].as_f64().unwrap();
    assert_eq!(nominal_own, 0.0, "the nominal twin is the machine: {own}");

    let (theirs, note) = validated(&[], "held_theirs.toml");
    assert!(theirs["scenario"].as_str().unwrap().ends_with("shipped.toml"), "{theirs}");
    assert!(note.contains("under the experiment's scenario") && note.contains("--validate-scenario"), "{note}");
    assert!(theirs["nominal_rms_deg"].as_f64().unwrap() > 0.01, "the payload's miss: {theirs}");
}

/// Without voltages the torque constant is not identified, and every key scaled by it
/// (masses, payload, friction, gear stiffness) is held at nominal and marked so in the
/// machine file; what the currents pin alone (backlash, Stribeck) is kept.
#[test]
fn a_log_without_voltages_holds_what_it_cannot_pin_and_says_so_in_the_machine_file() {
    let (shipped, log) = shipped();
    let text = std::fs::read_to_string(log).unwrap();
    let mut keep: Option<Vec<bool>> = None;
    let mut cut = String::new();
    for line in text.lines() {
        if line.starts_with('#') {
            cut += line;
        } else {
            let fields: Vec<&str> = line.split(',').collect();
            let keep = keep.get_or_insert_with(|| fields.iter().map(|f| !f.starts_with("voltage_v_")).collect());
            cut += &fields.iter().zip(keep.iter()).filter(|(_, k)| **k).map(|(f, _)| *f).collect::<Vec<_>>().join(",");
        }
        cut.push('\n');
    }
    let no_voltage = dir().join("no_voltage.csv");
    std::fs::write(&no_voltage, cut).unwrap();
    let out = identify(&no_voltage, shipped, "no_voltage_machine.toml", &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let estimates = report["identification"]["estimates"].as_array().unwrap();
    let held = |key: &str| estimates.iter().filter(|e| e["key"] == key).all(|e| e["kept"] == false && e["held"].is_string());
    for key in ["upper_arm_mass_scale", "unknown_payload_kg", "coulomb_friction_scale", "viscous_damping_scale", "gear_stiffness_scale"] {
        assert!(held(key), "{key} is held: {estimates:#?}");
    }
    assert!(estimates.iter().any(|e| e["key"] == "backlash_scale" && e["kept"] == true), "the backlash needs no voltage");
    let machine: toml::Table = toml::from_str(&std::fs::read_to_string(dir().join("no_voltage_machine.toml")).unwrap()).unwrap();
    let plant = machine["plant"].as_table().unwrap();
    assert!(!plant.contains_key("upper_arm_mass_scale"), "a held key is not written as identified: {plant:?}");
    let marked = machine["held_nominal"].as_table().unwrap();
    assert!(
        marked.contains_key("upper_arm_mass_scale[2]") && marked["unknown_payload_kg"].as_str().unwrap().contains("no voltages"),
        "{marked:?}"
    );
}

/// A log the twin wrote on rapier carries the solver's own dissipation, which reads as
/// viscous damping: the output says so, with its measured size; on the analytic engine
/// it says nothing of it.
#[test]
fn a_log_the_twin_wrote_on_rapier_reports_the_viscous_bias_it_carries() {
    let on_rapier = experiment("on_rapier", |t| t.replacen("engine = \"analytic\"\n", "", 1));
    let log = logged(&on_rapier);
    let out = identify(&log, &on_rapier, "on_rapier_machine.toml", &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let biases = report["known_biases"].as_array().unwrap();
    assert_eq!(biases.len(), 1, "{biases:?}");
    assert_eq!(biases[0]["key"], "viscous_damping_scale");
    assert!(biases[0]["high_pct"].as_f64().unwrap() >= 30.0, "{biases:?}");
    let text = bin()
        .arg("identify")
        .arg(&log)
        .arg("--scenario")
        .arg(&on_rapier)
        .arg("--out")
        .arg(dir().join("on_rapier_text.toml"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&text.stdout).contains("note: on a log the twin wrote on rapier, viscous_damping_scale reads"));
    let (shipped, log) = shipped();
    let analytic: serde_json::Value = serde_json::from_slice(&identify(log, shipped, "analytic_machine.toml", &[]).stdout).unwrap();
    assert_eq!(analytic["known_biases"].as_array().map(Vec::len), Some(0));
}
