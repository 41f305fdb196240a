//! The model-based controllers on the twin: computed torque's model earns its keep on
//! an exact plant, ADRC's observer sees a load step for what it is, and both reject
//! the paper's load disturbance on the drivetrain as built.

mod common;

use delta_twin_core::config::Scenario;
use delta_twin_core::plant::{DrivetrainModel, Engine};
use delta_twin_core::signals::{MinJerkSpec, TrajectorySpec};

fn table(text: &str) -> toml::Table {
    toml::from_str(text).unwrap()
}

/// The summed IAE (mm s) of the physics platform over x, y, z.
fn iae(r: &delta_twin_core::sim::ControllerReport) -> f64 {
    r.metrics.physics_axes.values().map(|a| a.iae).sum()
}

#[test]
fn computed_torque_on_an_exact_model_tracks_a_hundred_times_closer_than_its_pd_alone() {
    let mut s = Scenario::load(&common::root().join("scenarios/paper_step.toml")).unwrap();
    // the analytic engine integrates the same closed-form dynamics the controller
    // inverts; ideal drivetrain and exact angles: the model is the plant
    s.physics.engine = Engine::Analytic;
    s.plant.drivetrain = DrivetrainModel::Ideal;
    s.sensors.encoder = false;
    s.trajectory = TrajectorySpec::MinJerk(MinJerkSpec { target_mm: [150.0, 100.0, -80.0], start_s: 0.1, duration_s: 0.6 });
    s.duration_s = 1.0;
    let pd = "bandwidth_hz = 6.0\ndamping = 1.0\nintegral_hz = 0.0\nrate_filter_s = 0.0\n";
    s.controller.insert("with_model".into(), table(&format!("kind = \"computed_torque\"\n{pd}model = \"dynamics\"")));
    s.controller.insert("pd_alone".into(), table(&format!("kind = \"computed_torque\"\n{pd}model = \"none\"")));
    s.compare = vec!["with_model".into(), "pd_alone".into()];
    let r = common::run(s);
    assert!(r.results.iter().all(|c| c.aborted.is_none()));
    let (model, alone) = (iae(&r.results[0]), iae(&r.results[1]));
    eprintln!("computed torque IAE: {model:.6} mm s with the model, {alone:.6} without ({:.3} %)", 100.0 * model / alone);
    assert!(model <= 0.01 * alone, "IAE {model:.5} mm s with the model vs {alone:.5} mm s without");
    assert!(alone > 0.1, "the PD alone lags the move: {alone} mm s");
}

#[test]
fn the_adrc_observer_sees_a_load_step_as_its_size() {
    let mut s = Scenario::load(&common::root().join("scenarios/paper_disturbance.toml")).unwrap();
    // at rest at home, a 2 N m load on every shoulder at 1 s; ideal drivetrain and angles
    s.plant.drivetrain = DrivetrainModel::Ideal;
    s.sensors.encoder = false;
    s.trajectory = TrajectorySpec::MinJerk(MinJerkSpec { target_mm: [0.0, 0.0, 0.0], start_s: 0.0, duration_s: 0.1 });
    s.duration_s = 3.0;
    s.disturbances[0].start_s = 1.0;
    s.compare = vec!["adrc".into()];
    let (report, frames) = common::run_with_frames(s);
    assert!(report.results[0].aborted.is_none());
    let frames = &frames[0];
    let at = |t: f64| frames.iter().find(|f| f.t >= t - 1e-9).unwrap();
    for arm in 1..=3 {
        let name = format!("eso_disturbance{arm}_nm");
        let before = at(0.95).signals.get(&name).unwrap();
        let after = at(2.95).signals.get(&name).unwrap();
        let step = after - before;
        eprintln!("arm {arm}: the disturbance estimate moved by {step:.5} N m");
        // the load's sign: positive torque pushes the elbow down, as the estimate does
        assert!((step.abs() - 2.0).abs() <= 0.02 * 2.0, "arm {arm}: the estimate moved by {step:.4} N m for a 2 N m step");
    }
}

#[test]
fn computed_torque_and_adrc_recover_from_the_papers_disturbance_on_the_drivetrain_as_built() {
    let mut s = Scenario::load(&common::root().join("scenarios/controllers_disturbance.toml")).unwrap();
    s.compare = vec!["computed_torque".into(), "adrc".into()];
    let r = common::run(s);
    for c in &r.results {
        assert!(c.aborted.is_none(), "{}: {:?}", c.controller, c.aborted);
        for (axis, m) in &c.metrics.physics_axes {
            // back within the file's 0.2 mm band after the 2 N m load
            assert!(m.recovery_time_s.is_some(), "{} {axis}: never recovers (peak {:?} mm)", c.controller, m.peak_deviation_mm);
            assert!(m.peak_deviation_mm.unwrap() < 2.0, "{} {axis}: peak {:?} mm", c.controller, m.peak_deviation_mm);
        }
    }
}

#[test]
fn the_four_controllers_run_side_by_side_with_their_own_signals_in_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("four.csv");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_delta-twin"))
        .args(["run", "scenarios/controllers_disturbance.toml", "--json", "--csv", csv.to_str().unwrap()])
        .current_dir(common::root())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let results = v["results"].as_array().unwrap();
    let names: Vec<&str> = results.iter().map(|r| r["controller"].as_str().unwrap()).collect();
    assert_eq!(names, ["pid", "fuzzy_pid", "computed_torque", "adrc"]);
    for r in results {
        for part in ["axes", "physics_axes"] {
            assert_eq!(r[part].as_object().unwrap().len(), 3, "{} {part}", r["controller"]);
        }
        assert_eq!(r["joints"].as_array().unwrap().len(), 3);
        assert!(r["joints"][0]["peak_current_a"].as_f64().is_some());
    }
    // each controller's signals under their names; empty where a controller has none
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap_or_else(|| panic!("no column {n}: {header:?}"));
    let (kp1, dki1, tau1, f1) = (col("kp1"), col("dki1"), col("tau1_nm"), col("eso_disturbance1_nm"));
    for line in text.lines().skip(1).step_by(97) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), header.len(), "{line}");
        let has = |k: usize| !f[k].is_empty();
        let expect = match f[0] {
            "pid" => [true, false, false, false],
            "fuzzy_pid" => [true, true, false, false],
            "computed_torque" => [false, false, true, false],
            "adrc" => [false, false, false, true],
            other => panic!("{other}"),
        };
        assert_eq!([has(kp1), has(dki1), has(tau1), has(f1)], expect, "{line}");
    }
}

/// What a controller is told at rest: the drives' measurements (current, voltage) and the
/// torque the current stands for through the nominal motor, never the true plant's.
mod rest_state {
    use super::*;
    use delta_twin_core::control::{
        BuildContext, ControlInput, ControlOutput, Controller, ControllerConfig, ControllerSpec, Registry, RestState,
    };
    use delta_twin_core::plant::{PerArm, PlantSession};
    use std::sync::Mutex;

    static SEEN: Mutex<Option<RestState>> = Mutex::new(None);

    #[derive(serde::Deserialize)]
    struct WatchConfig {}
    struct Watch;

    impl ControllerConfig for WatchConfig {
        const KIND: &'static str = "watch_rest";
        const SUMMARY: &'static str = "records its RestState";
        fn build(self, _: &BuildContext<'_>) -> Result<Box<dyn Controller>, (String, String)> {
            Ok(Box::new(Watch))
        }
    }

    impl Controller for Watch {
        fn update(&mut self, _: &ControlInput<'_>) -> ControlOutput {
            ControlOutput::new([0.0; 3], [false; 3])
        }
        fn reset(&mut self, rest: &RestState) {
            *SEEN.lock().unwrap() = Some(*rest);
        }
    }

    #[test]
    fn the_rest_state_is_what_the_drives_measure_through_the_nominal_motor() {
        let registry = Registry::builtin().with(ControllerSpec::of::<WatchConfig>());
        let mut s = Scenario::load_with(&common::root().join("scenarios/paper_step.toml"), &registry).unwrap();
        s.compare = vec!["watch_rest".into()];
        s.duration_s = 0.01;
        // an unknown kilogram, and motors 10 % weaker than their datasheet
        s.plant.unknown_payload_kg = 1.0;
        s.plant.torque_constant_scale = PerArm::Shared(0.9);
        let model = delta_twin_core::sim::prepare(&mut s).unwrap();
        delta_twin_core::sim::Runner::new(&model, &s).run_controller("watch_rest", Vec::new()).unwrap();
        let rest = SEEN.lock().unwrap().unwrap();
        let truth = PlantSession::new(&model, &s.plant_settings());
        for i in 0..3 {
            let nominal_per_amp = model.mechanism.actuators[i].joint_torque_per_amp();
            assert_eq!(rest.holding_current_a[i], truth.holding_current_a(i));
            assert_eq!(rest.holding_torque_nm[i], rest.holding_current_a[i] * nominal_per_amp);
            // the payload shows in the current; the weak motor shows as a torque estimate 1/0.9 of the truth
            let ratio = rest.holding_torque_nm[i] / truth.holding_torque_nm()[i];
            assert!((ratio - 1.0 / 0.9).abs() < 1e-9, "joint {i}: estimate / truth {ratio}");
        }
    }
}
