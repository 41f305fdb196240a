//! The machine as built: geometric errors in `[plant]` re-assemble the true mechanism,
//! which closes its loops at rest, and the physics platform sits where the true
//! geometry's own forward kinematics puts it, away from what the controller's nominal
//! FK of the encoders believes.

mod common;

use delta_twin_core::config::Scenario;
use delta_twin_core::plant::TruePlant;
use delta_twin_core::signals::{MinJerkSpec, TrajectorySpec};
use nalgebra::Vector3;

/// The paper step's file holding home for 1.5 s, with `plant` as its `[plant]` table.
fn holding(plant: &str) -> Scenario {
    let text = std::fs::read_to_string(common::root().join("scenarios/paper_step.toml")).unwrap();
    let text = text.replace("name = \"paper_step\"", &format!("name = \"built\"\nmodel = {:?}", common::root().join("models/delta.urdf")));
    let mut s = Scenario::parse(&format!("{text}\n[plant]\n{plant}\n"), &common::root().join("scenarios/built.toml")).unwrap();
    s.trajectory = TrajectorySpec::MinJerk(MinJerkSpec { target_mm: [0.0, 0.0, 0.0], start_s: 0.0, duration_s: 0.1 });
    s.duration_s = 1.5;
    s.compare = vec!["fuzzy_pid".into()];
    s
}

const ERRORS: &str = "rod_a_length_error_mm = [0.5, 0.0, 0.0]\nupper_arm_length_error_mm = [0.0, -0.3, 0.0]\n\
shoulder_tilt_error_deg = [0.0, 0.0, 0.2]\nencoder_offset_counts = [10.0, 0.0, 0.0]\n";

#[test]
fn the_built_machine_closes_its_loops_and_sits_where_its_own_kinematics_say() {
    let s = holding(ERRORS);
    let (report, frames) = common::run_with_frames(s.clone());
    assert!(report.results[0].aborted.is_none(), "{:?}", report.results[0].aborted);
    let last = frames[0].last().unwrap();
    let closure_mm = last.max_closure_m.unwrap() * 1e3;
    eprintln!("closure at rest: {closure_mm:.5} mm");
    assert!(closure_mm <= 0.01, "the re-assembled loops open by {closure_mm} mm at rest");

    let mut s = s;
    let model = delta_twin_core::sim::prepare(&mut s).unwrap();
    let truth = TruePlant::new(&model, s.payload_kg, &s.plant);
    // the platform by the built geometry's FK at the arms' true angles, against the
    // nominal FK of what the encoders read
    let true_fk = truth.platform_pose(&model, &last.arm_theta).expect("the built machine assembles").translation.vector;
    let nominal_fk = model.kinematics.fk(&last.theta).unwrap();
    let predicted = true_fk - nominal_fk;
    let measured = Vector3::from(last.physics_position) - Vector3::from(last.fk_position);
    let miss_mm = (measured - predicted).norm() * 1e3;
    eprintln!(
        "physics − nominal FK: {:.4} mm measured, {:.4} mm predicted by the true geometry, {miss_mm:.5} mm apart",
        measured.norm() * 1e3,
        predicted.norm() * 1e3
    );
    assert!(predicted.norm() > 0.2e-3, "the errors move the platform by a fraction of a millimetre: {predicted:?}");
    assert!(miss_mm <= 0.01, "measured {measured:?} vs predicted {predicted:?}");
}

#[test]
fn an_exact_geometry_changes_nothing() {
    let zero = "rod_a_length_error_mm = 0.0\nshoulder_tilt_error_deg = [0.0, 0.0, 0.0]\n";
    let (a, b) = (common::run(holding("")), common::run(holding(zero)));
    assert_eq!(serde_json::to_string(&a.results[0].metrics).unwrap(), serde_json::to_string(&b.results[0].metrics).unwrap());
}

/// The analytic engine moves the same built machine: its platform, held by the same
/// controller at home, settles where rapier's does, both off the nominal FK.
#[test]
fn the_analytic_engine_simulates_the_built_machine_like_rapier() {
    let settle = |engine| {
        let mut s = holding(ERRORS);
        s.physics.engine = engine;
        let (report, frames) = common::run_with_frames(s);
        assert!(report.results[0].aborted.is_none(), "{:?}", report.results[0].aborted);
        let last = frames[0].last().unwrap();
        (Vector3::from(last.physics_position), Vector3::from(last.fk_position))
    };
    let (rapier, rapier_fk) = settle(delta_twin_core::plant::Engine::Rapier);
    let (analytic, analytic_fk) = settle(delta_twin_core::plant::Engine::Analytic);
    let apart_mm = (rapier - analytic).norm() * 1e3;
    let off_mm = (analytic - analytic_fk).norm() * 1e3;
    eprintln!(
        "at rest: rapier {:?} mm, analytic {:?} mm, {apart_mm:.4} mm apart; analytic platform {off_mm:.4} mm off its nominal FK (rapier {:.4})",
        (rapier * 1e3).as_slice(),
        (analytic * 1e3).as_slice(),
        (rapier - rapier_fk).norm() * 1e3
    );
    assert!(off_mm > 0.2, "the analytic platform must sit off the nominal FK on a built machine: {off_mm} mm");
    assert!(apart_mm <= 0.01, "rapier and the analytic engine settle {apart_mm} mm apart");
}

/// A model calibrated with exactly the true errors is the true machine on the
/// controller's side: its IK sends the encoders where the true machine's FK puts the
/// platform on the point, and its Jacobian is that FK's derivative.
#[test]
fn a_model_calibrated_with_the_true_errors_has_the_true_machines_kinematics() {
    let mut s = holding(ERRORS);
    let model = delta_twin_core::sim::prepare(&mut s).unwrap();
    let truth = TruePlant::new(&model, 0.0, &s.plant);
    let per_count = s.sensors.encoder_location.rad_per_count(&model.mechanism.actuators);
    let offsets = [0, 1, 2].map(|i| s.plant.encoder_offset_counts.arm(i) * per_count[i]);
    let calibrated = model.calibrated(&s.plant.geometric_errors(), offsets).unwrap();
    let kin = &calibrated.kinematics;
    for work_mm in [[0.0, 0.0, 0.0], [150.0, -100.0, -80.0], [-200.0, 120.0, 40.0]] {
        let p = kin.work_to_base(Vector3::from(work_mm) * 1e-3);
        let read = kin.ik(&p).unwrap();
        let theta = [0, 1, 2].map(|i| read[i] - offsets[i]);
        let true_p = truth.platform_pose(&model, &theta).unwrap().translation.vector;
        let nominal = model.kinematics.ik(&p).unwrap();
        let shift = (0..3).map(|i| (read[i] - nominal[i]).abs()).fold(0.0, f64::max);
        eprintln!("{work_mm:?} mm: calibrated IK {:.2e} m from the true FK; {shift:.2e} rad from the nominal IK", (true_p - p).norm());
        assert!((true_p - p).norm() < 1e-9, "{work_mm:?}: {true_p:?} vs {p:?}");
        assert!(shift > 1e-4, "the calibration must move the IK: {shift}");
        let j = kin.jacobian(&read, &p).unwrap();
        let d = [1e-4, -2e-4, 1.5e-4];
        let moved = kin.fk(&[0, 1, 2].map(|i| read[i] + d[i])).unwrap() - p;
        let predicted = j * Vector3::from(d);
        assert!((moved - predicted).norm() < 1e-3 * moved.norm(), "{moved:?} vs {predicted:?}");
    }
}
