//! Scenario files and the closed loop: parsing and its errors, reachability, the
//! paper's goal figures, the cleaning pass, task-space mode, outputs.

mod common;

use delta_twin_core::config::Scenario;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scenario(name: &str) -> PathBuf {
    root().join("scenarios").join(name)
}

/// A scenario text with one line replaced (or appended), written to a temp file.
fn variant(base: &str, from: &str, to: &str) -> (tempfile::TempDir, PathBuf) {
    let text = std::fs::read_to_string(scenario(base)).unwrap();
    let text = if from.is_empty() {
        format!("{text}\n{to}\n")
    } else {
        assert!(text.contains(from), "{from}");
        text.replacen(from, to, 1)
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

fn axis<'a>(r: &'a delta_twin_core::sim::ScenarioReport, controller: &str, a: &str) -> &'a delta_twin_core::sim::metrics::AxisMetrics {
    &r.results.iter().find(|c| c.controller == controller).unwrap().metrics.axes[a]
}

#[test]
fn shipped_scenarios_parse() {
    for name in ["paper_step.toml", "paper_disturbance.toml", "paper_sine.toml", "cleaning_pass.toml"] {
        let s = Scenario::load(&scenario(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s.compare.len(), 2, "{name} compares pid and fuzzy_pid");
    }
}

/// A shipped scenario on the ideal drivetrain (rigid, play-free, no stiction).
fn on_ideal_drivetrain(name: &str) -> Scenario {
    let mut s = Scenario::load(&scenario(name)).unwrap();
    s.plant.drivetrain = delta_twin_core::plant::DrivetrainModel::Ideal;
    s
}

/// The paper's claims, as the twin measured them before the drivetrain: they hold on
/// the ideal drivetrain (docs/drivetrain.md has what the catalogue one does to them).
#[test]
fn paper_step_goal_figures_on_the_ideal_drivetrain() {
    let r = common::run(on_ideal_drivetrain("paper_step.toml"));
    for a in ["x", "y", "z"] {
        let (f, p) = (axis(&r, "fuzzy_pid", a), axis(&r, "pid", a));
        let ts = f.settling_time_s.unwrap();
        assert!(ts <= 1.0, "{a}: settling {ts}");
        assert!(ts <= p.settling_time_s.unwrap(), "{a}: fuzzy settles no slower than PID");
        assert!(f.overshoot_pct.unwrap() <= 2.0, "{a}: overshoot {:?}", f.overshoot_pct);
        assert!(f.steady_state_error_mm.unwrap().abs() <= 0.1, "{a}: sse {:?}", f.steady_state_error_mm);
    }
    assert!(r.max_closure_error_mm.unwrap() < 0.05);
}

#[test]
fn paper_disturbance_goal_figures_on_the_ideal_drivetrain() {
    let r = common::run(on_ideal_drivetrain("paper_disturbance.toml"));
    for a in ["x", "y", "z"] {
        let (f, p) = (axis(&r, "fuzzy_pid", a), axis(&r, "pid", a));
        assert!(f.recovery_time_s.unwrap() <= 0.25, "{a}: recovery {:?}", f.recovery_time_s);
        assert!(f.peak_deviation_mm.unwrap() <= p.peak_deviation_mm.unwrap(), "{a}: peak deviation");
    }
}

#[test]
fn paper_sine_goal_figures_on_the_ideal_drivetrain() {
    let r = common::run(on_ideal_drivetrain("paper_sine.toml"));
    for a in ["x", "y", "z"] {
        let f = axis(&r, "fuzzy_pid", a);
        assert!(f.rms_error_mm.unwrap() <= 0.02, "{a}: rms {:?}", f.rms_error_mm);
        assert!(f.settling_time_s.is_none() && f.overshoot_pct.is_none(), "step metrics do not apply");
    }
}

/// On the catalogue drivetrain the step's stop crosses the play: the overshoot-free
/// stop of the paper's claim is gone for both controllers, on the physics platform.
#[test]
fn on_the_catalogue_drivetrain_the_step_overshoots_across_the_play() {
    let r = common::run(Scenario::load(&scenario("paper_step.toml")).unwrap());
    for c in ["pid", "fuzzy_pid"] {
        let x = &r.results.iter().find(|x| x.controller == c).unwrap().metrics.physics_axes["x"];
        assert!(x.overshoot_mm.unwrap() > 2.0, "{c}: x overshoot {:?} mm", x.overshoot_mm);
    }
}

/// ... and on the sine the fuzzy PID's scheduled integral action, which fights the
/// shoulders' stiction, tracks far better than the PID, where on the ideal drivetrain
/// the two are alike.
#[test]
fn on_the_catalogue_drivetrain_the_fuzzy_pids_sine_advantage_grows() {
    let rms = |r: &delta_twin_core::sim::ScenarioReport, c: &str| -> f64 {
        let m = &r.results.iter().find(|x| x.controller == c).unwrap().metrics;
        m.physics_axes.values().map(|a| a.rms_error_mm.unwrap()).fold(0.0, f64::max)
    };
    let (ideal, catalogue) =
        (common::run(on_ideal_drivetrain("paper_sine.toml")), common::run(Scenario::load(&scenario("paper_sine.toml")).unwrap()));
    let (ratio_ideal, ratio_catalogue) =
        (rms(&ideal, "pid") / rms(&ideal, "fuzzy_pid"), rms(&catalogue, "pid") / rms(&catalogue, "fuzzy_pid"));
    assert!(
        ratio_catalogue > 2.0 * ratio_ideal,
        "PID/fuzzy RMS ratio {ratio_catalogue} on the catalogue drivetrain vs {ratio_ideal} ideal"
    );
}

#[test]
fn cleaning_pass_reports_clearance_and_contact_aborts() {
    let r = common::run(Scenario::load(&scenario("cleaning_pass.toml")).unwrap());
    for c in &r.results {
        let clearance = c.metrics.min_clearance_mm.unwrap();
        assert!((clearance - 20.0).abs() < 1.0, "{}: min clearance {clearance}", c.controller);
        assert!(c.aborted.is_none());
    }
    // raise the lamp's real top by 30 mm: the nozzle, planned for the old height, hits it
    let (_d, path) = variant("cleaning_pass.toml", "centre_mm = [60.0, -40.0, -250.0]", "centre_mm = [60.0, -40.0, -220.0]");
    let r = common::run(Scenario::load(&path).unwrap());
    let msg = r.results[0].aborted.as_deref().expect("contact aborts");
    assert!(msg.contains("nozzle touched the lamp at t ="), "{msg}");
}

#[test]
fn unknown_keys_and_bad_values_name_the_key() {
    let cases = [
        ("duration_s = 3.0", "duration_s = 3.0\ndurashun = 2", "durashun"),
        ("kp = 80.0", "kp = 80.0\nkq = 1.0", "kq"),
        ("duration_s = 3.0", "duration_s = -1.0", "duration_s"),
        ("dt_s = 0.001", "dt_s = 0.0", "physics.dt_s"),
        ("rate_hz = 1000", "rate_hz = 2000", "control.rate_hz"),
        ("kp = 80.0", "kp = nan", "controller.pid.kp"),
        ("kp = 80.0", "kp = \"fast\"", "kp"),
    ];
    for (from, to, key) in cases {
        let (_d, path) = variant("paper_step.toml", from, to);
        let e = Scenario::load(&path).expect_err(to);
        let msg = e.to_string();
        assert_eq!(e.exit_code(), 2);
        assert!(msg.contains(key) && msg.contains("s.toml"), "{to}: {msg}");
    }
}

#[test]
fn an_unreachable_trajectory_is_reported_before_the_run_with_exit_2() {
    let (_d, path) = variant("paper_step.toml", "target_mm = [200.0, 150.0, -100.0]", "target_mm = [200.0, 150.0, -900.0]");
    let out = Command::new(env!("CARGO_BIN_EXE_delta-twin")).args(["run", path.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unreachable at t = 0.000 s") && err.contains("(200.000, 150.000, -900.000) mm") && err.contains("arm"), "{err}");
}

#[test]
fn task_space_mode_reaches_the_step_target() {
    let (_d, path) = variant("paper_step.toml", "mode = \"joint\"", "mode = \"task_space\"");
    // Cartesian gains: N/m, N/(m s), N s/m
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("kp = 80.0", "kp = 6000.0")
        .replace("ki = 0.0", "ki = 20000.0")
        .replace("kd = 1.5", "kd = 150.0")
        .replace("ke = 50.0", "ke = 20.0");
    std::fs::write(&path, text).unwrap();
    let r = common::run(Scenario::load(&path).unwrap());
    for c in &r.results {
        assert!(c.aborted.is_none());
        for a in ["x", "y", "z"] {
            let sse = c.metrics.axes[a].steady_state_error_mm.unwrap();
            assert!(sse.abs() < 0.5, "{} {a}: sse {sse}", c.controller);
        }
    }
}

#[test]
fn csv_and_json_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_delta-twin"))
        .args(["run", scenario("paper_step.toml").to_str().unwrap(), "--json", "--csv", csv.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["scenario"], "paper_step");
    assert_eq!(v["results"][0]["controller"], "pid");
    assert_eq!(v["results"][1]["controller"], "fuzzy_pid");
    assert!(v["results"][1]["axes"]["x"]["settling_time_s"].is_number());
    assert!(v["results"][1]["axes"]["x"]["rms_error_mm"].is_null(), "metrics that do not apply are null");
    assert_eq!(v["results"][0]["joints"].as_array().unwrap().len(), 3);
    assert!(v["real_time_factor"].as_f64().unwrap() > 0.0 && v["max_closure_error_mm"].is_number());
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("controller,t_s,ref_x_mm"));
    let rows: Vec<&str> = lines.collect();
    // 3 s at 200 Hz, two controllers
    assert_eq!(rows.len(), 2 * 601);
    assert_eq!(rows[0].split(',').count(), header.split(',').count());
}

#[test]
fn runs_are_deterministic() {
    let (_, a) = common::run_with_frames(Scenario::load(&scenario("paper_step.toml")).unwrap());
    let (_, b) = common::run_with_frames(Scenario::load(&scenario("paper_step.toml")).unwrap());
    for (fa, fb) in a.iter().zip(&b) {
        assert_eq!(fa.len(), fb.len());
        for (x, y) in fa.iter().zip(fb) {
            assert_eq!(x.fk_position, y.fk_position);
            assert_eq!(x.physics_position, y.physics_position);
            assert_eq!(x.voltage, y.voltage);
        }
    }
}

#[test]
fn the_model_path_is_relative_to_the_scenario() {
    let s = Scenario::load(&scenario("paper_step.toml")).unwrap();
    assert!(s.model_path().ends_with("models/delta.urdf"));
    assert!(Path::new(&s.model_path()).exists());
}

#[test]
fn the_watchdog_stops_a_joint_faster_than_its_urdf_limit() {
    let model = root().join("tests/fixtures/model/slow_shoulders.urdf");
    let (_d, path) =
        variant("paper_step.toml", "compare = [\"pid\", \"fuzzy_pid\"]", &format!("compare = [\"pid\"]\nmodel = \"{}\"", model.display()));
    let out = Command::new(env!("CARGO_BIN_EXE_delta-twin"))
        .args(["run", path.to_str().unwrap(), "--csv", _d.path().join("partial.csv").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("watchdog at t =") && err.contains("speed") && err.contains("exceeds its limit 1.000 rad/s"), "{err}");
    // the partial time series is written whole
    let csv = std::fs::read_to_string(_d.path().join("partial.csv")).unwrap();
    assert!(csv.lines().count() > 2 && csv.ends_with('\n'));
}

/// A null metric says why: `never` lists the ones that apply and were not reached (the
/// PID, with no integral, never recovers from the load); every other null does not
/// apply (the sine has no step and no load).
#[test]
fn a_null_metric_says_whether_it_was_never_reached_or_does_not_apply() {
    let disturbance = common::run_file("scenarios/paper_disturbance.toml");
    let z = |c: usize| &disturbance.results[c].metrics.physics_axes["z"];
    assert_eq!(disturbance.results[0].controller, "pid");
    assert!(z(0).recovery_time_s.is_none() && z(0).is_never("recovery_time_s"), "{:?}", z(0).never);
    assert!(z(1).recovery_time_s.is_some() && z(1).never.is_empty(), "{:?}", z(1).never);
    let sine = common::run_file("scenarios/paper_sine.toml");
    for c in &sine.results {
        let a = &c.metrics.physics_axes["x"];
        assert!(a.recovery_time_s.is_none() && a.settling_time_s.is_none() && a.never.is_empty(), "{}: {:?}", c.controller, a.never);
    }
    let json = serde_json::to_value(&disturbance.results[0].metrics).unwrap();
    assert_eq!(json["physics_axes"]["z"]["never"], serde_json::json!(["recovery_time_s"]));
    assert!(serde_json::to_value(&sine.results[0].metrics).unwrap()["physics_axes"]["x"].get("never").is_none(), "left out when empty");
    // a sweep's columns are the same for every run: no `never` column, FK's physics RMS
    // always there, the physics axes' duplicate of rms_error_mm never
    for m in [&disturbance.results[0].metrics, &sine.results[0].metrics] {
        let columns = delta_twin_core::study::goals::flatten(m);
        assert!(columns.contains_key("fk.x.physics_rms_error_mm") && columns.contains_key("x.rms_error_mm"));
        assert!(!columns.contains_key("x.physics_rms_error_mm") && !columns.keys().any(|k| k.ends_with(".never")));
    }
}
