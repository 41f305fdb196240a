//! The drivetrain as built (docs/drivetrain.md): the gear's play crossed under a slow
//! reversal with the arm standing still, the locked gear's ring-down, the encoders on
//! either side of the play, the cleaning jet's reversal on `jet_reversal.toml`, the
//! gear's load, and the default solver's convergence against a 0.05 ms step.

mod common;

use common::{root, run_with_frames};
use delta_twin_core::config::Scenario;
use delta_twin_core::plant::{
    Drive, EncoderLocation, Engine, GearCoupling, PhysicsConfig, PlantInputs, PlantSection, PlantSession, PlantSettings, SensorSettings,
};
use delta_twin_core::sim::Frame;
use delta_twin_core::study::drivetrain_validation::{hysteresis, pluck};
use delta_twin_core::DeltaModel;
use nalgebra::Vector3;

fn model() -> DeltaModel {
    DeltaModel::load(&root().join("models/delta.urdf")).unwrap()
}

fn backlash(m: &DeltaModel) -> f64 {
    m.mechanism.actuators[0].gearhead.compliance.expect("the URDF's gear has play").backlash_rad
}

#[test]
fn under_a_slow_reversal_the_arm_stands_still_while_the_motor_crosses_the_play() {
    let m = model();
    let b = backlash(&m);
    let cycle = hysteresis(&m, &PhysicsConfig::default());
    assert!(cycle.arm_travel_rad > 2.0 * b, "the arm moved {:.3}°", cycle.arm_travel_rad.to_degrees());
    assert!(
        (cycle.dead_travel_rad / b - 1.0).abs() < 0.02,
        "motor crossed {:.4}° of a {:.4}° play",
        cycle.dead_travel_rad.to_degrees(),
        b.to_degrees()
    );
    assert!(cycle.arm_motion_in_play_rad < 0.02 * b, "the arm moved {:.5}° meanwhile", cycle.arm_motion_in_play_rad.to_degrees());
    assert!((cycle.width_rad / b - 1.0).abs() < 0.02, "loop width {:.4}°", cycle.width_rad.to_degrees());
}

#[test]
fn plucking_the_locked_gear_rings_at_its_stiffness_and_decays_at_its_damping() {
    let m = model();
    let a = &m.mechanism.actuators[0];
    let gear = a.gearhead.compliance.unwrap();
    let j = a.reflected_inertia_kg_m2();
    let (hz, zeta) = pluck(gear, j, PhysicsConfig::default().dt_s, GearCoupling::Held);
    let model_hz = (gear.stiffness_nm_per_rad / j).sqrt() / std::f64::consts::TAU;
    let model_zeta = gear.damping_nm_s_per_rad / (2.0 * (gear.stiffness_nm_per_rad * j).sqrt());
    assert!((hz / model_hz - 1.0).abs() < 0.02, "{hz} Hz vs sqrt(k/J) = {model_hz} Hz");
    assert!((zeta / model_zeta - 1.0).abs() < 0.02, "damping ratio {zeta} vs {model_zeta}");
    // held over the 1 ms step the ring-down is 0.6 % fast; the multirate coupling's
    // sub-steps take it to √(k/J) within 0.2 %
    assert!(hz / model_hz - 1.0 > 0.004, "held: {hz} Hz vs {model_hz} Hz");
    let (multirate, zeta) = pluck(gear, j, PhysicsConfig::default().dt_s, GearCoupling::Multirate);
    eprintln!("locked ring-down at 1 ms: held {hz:.4} Hz, multirate {multirate:.4} Hz, sqrt(k/J)/2pi {model_hz:.4} Hz");
    assert!((multirate / model_hz - 1.0).abs() < 0.002, "multirate: {multirate} Hz vs {model_hz} Hz");
    assert!((zeta / model_zeta - 1.0).abs() < 0.01, "multirate damping ratio {zeta} vs {model_zeta}");
}

/// At rest at home, the motor sides held where they are by stiff servos on their own
/// angles; then an upward 30 N on the platform (more than the moving parts weigh)
/// reverses every arm's load. Returns each encoder's reading less the arm's angle,
/// before and after, and how far each arm moved.
fn reading_under_reversal(location: EncoderLocation) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let settings = PlantSettings {
        payload_kg: 0.0,
        max_closure_mm: 1.0,
        physics: PhysicsConfig::default(),
        sensors: SensorSettings { encoder_location: location, ..SensorSettings::default() },
        plant: PlantSection::default(),
    };
    let mut s = PlantSession::new(&model(), &settings);
    let hold = s.holding_torque_nm();
    let before = s.outputs();
    let (held, mut last) = (before.motor_theta_rad, before.motor_theta_rad);
    for _ in 0..500 {
        let now = s.outputs().motor_theta_rad;
        let servo = [0, 1, 2].map(|i| hold[i] + 2000.0 * (held[i] - now[i]) - 20.0 * (now[i] - last[i]) / 1e-3);
        last = now;
        s.step(&PlantInputs { drive: Drive::JointTorque(servo), load_torque_nm: [0.0; 3], platform_force_n: [0.0, 0.0, 30.0] }, 1e-3)
            .unwrap();
    }
    let after = s.outputs();
    let read = |o: &delta_twin_core::plant::PlantOutputs, i: usize| o.theta_encoder_rad[i] - o.theta_rad[i];
    ([0, 1, 2].map(|i| read(&before, i)), [0, 1, 2].map(|i| read(&after, i)), [0, 1, 2].map(|i| after.theta_rad[i] - before.theta_rad[i]))
}

#[test]
fn an_arm_side_encoder_follows_the_arm_and_a_motor_side_one_does_not_see_the_play() {
    let b = backlash(&model());
    let (before, after, moved) = reading_under_reversal(EncoderLocation::Arm);
    let counts = std::f64::consts::TAU / 1_048_576.0;
    for i in 0..3 {
        assert!(moved[i] < -0.9 * b, "arm {} moved {:.4}°: across the play", i + 1, moved[i].to_degrees());
        assert!(before[i].abs() < 4.0 * counts && after[i].abs() < 4.0 * counts, "arm encoder {i}: {before:?} {after:?}");
    }
    let (before, after, _) = reading_under_reversal(EncoderLocation::Motor);
    let motor_counts = std::f64::consts::TAU / (2000.0 * 91.0);
    for i in 0..3 {
        // zeroed with the play preloaded at home: it reads true there
        assert!(before[i].abs() <= motor_counts, "motor encoder {i} at home: {:.6}°", before[i].to_degrees());
        // the arm crossed the play; the motor shaft did not
        assert!(after[i] > 0.9 * b, "motor encoder {i} after the reversal reads {:.4}° above the arm", after[i].to_degrees());
    }
}

/// Means of the physics platform, of FK of the encoders, and of the gear torques over
/// [t0, t1).
fn window(frames: &[Frame], t0: f64, t1: f64) -> (Vector3<f64>, Vector3<f64>, [f64; 3], [f64; 3]) {
    let w: Vec<&Frame> = frames.iter().filter(|f| f.t >= t0 && f.t < t1).collect();
    let n = w.len() as f64;
    let mean3 = |g: &dyn Fn(&Frame) -> [f64; 3]| w.iter().fold(Vector3::zeros(), |s, f| s + Vector3::from(g(f))) / n;
    let (p, fk, tau, theta) =
        (mean3(&|f| f.physics_position), mean3(&|f| f.fk_position), mean3(&|f| f.gear_torque), mean3(&|f| f.arm_theta));
    (p, fk, tau.into(), theta.into())
}

fn jet_reversal(location: &str) -> Vec<Vec<Frame>> {
    let path = root().join("scenarios/jet_reversal.toml");
    let text =
        std::fs::read_to_string(&path).unwrap().replace("encoder_location = \"motor\"", &format!("encoder_location = \"{location}\""));
    let s = Scenario::parse(&text, &path).unwrap();
    run_with_frames(s).1
}

#[test]
fn the_jet_lifts_the_platform_by_the_play_unseen_by_the_motor_encoder_and_the_arm_encoder_removes_it() {
    let m = model();
    let (kin, b) = (&m.kinematics, backlash(&m));
    let k = m.mechanism.actuators[0].gearhead.compliance.unwrap().stiffness_nm_per_rad;
    let motor = jet_reversal("motor");
    let arm = jet_reversal("arm");
    for (c, frames) in motor.iter().enumerate() {
        let (p0, fk0, tau0, theta0) = window(frames, 1.1, 1.2);
        let (p1, fk1, tau1, _) = window(frames, 2.0, 2.2);
        assert!((0..3).all(|i| tau0[i] < 0.0 && tau1[i] > 0.0), "the jet reverses every arm's load: {tau0:?} -> {tau1:?}");
        // every arm crosses the play and the gear untwists by the load's change:
        // what moves the platform unseen, mapped through the kinematics
        let crossed = [0, 1, 2].map(|i| theta0[i] - (b + (tau1[i] - tau0[i]) / k));
        let expected = kin.fk(&crossed).unwrap() - kin.fk(&theta0).unwrap();
        let unseen = (p1 - p0) - (fk1 - fk0);
        assert!((unseen - expected).norm() < 0.05 * expected.norm(), "controller {c}: unseen {unseen:?} vs {expected:?} m");
        assert!(expected.z > 6e-3, "the play lifts the platform {:.2} mm", expected.z * 1e3);
        // and the arm-side encoder's loop takes it back out
        let (q0, _, _, _) = window(&arm[c], 1.1, 1.2);
        let (q1, _, _, _) = window(&arm[c], 2.0, 2.2);
        assert!((q1.z - q0.z).abs() < 0.05 * expected.z, "controller {c}: arm encoder leaves {:.3} mm", (q1.z - q0.z) * 1e3);
    }
}

/// The saturated paper step slams the motor sides across the play: the gear passes
/// more than twice the GP 42 C's intermittent rating to the arms in the impacts, while
/// the motor's own torque stays capped at it. The sine never comes near.
#[test]
fn the_saturated_step_drives_the_gear_past_its_intermittent_rating() {
    let step = common::run_file("scenarios/paper_step.toml");
    for r in &step.results {
        let worst = r.metrics.joints.iter().map(|j| j.gear_peak_over_intermittent.unwrap()).fold(0.0, f64::max);
        let peak = r.metrics.joints.iter().map(|j| j.peak_gear_torque_nm).fold(0.0, f64::max);
        let motor = r.metrics.joints.iter().map(|j| j.peak_torque_nm).fold(0.0, f64::max);
        eprintln!("{}: peak gear torque {peak:.1} N m = {worst:.2} × intermittent; motor's torque {motor:.1} N m", r.controller);
        assert!(worst > 1.5, "{}: {worst}", r.controller);
        assert!((motor - 22.5).abs() < 1e-9, "the motor's torque is capped at the rating: {motor}");
        let rms = r.metrics.joints.iter().map(|j| j.gear_rms_over_continuous.unwrap()).fold(0.0, f64::max);
        assert!(rms > 0.0 && rms < 1.0, "the RMS load stays within the continuous rating: {rms}");
    }
    let sine = common::run_file("scenarios/paper_sine.toml");
    for r in &sine.results {
        assert!(r.metrics.joints.iter().all(|j| j.gear_peak_over_intermittent.unwrap() < 0.5), "{}", r.controller);
    }
}

/// The paper step's x and y overshoot (mm, physics platform) of each controller, with
/// the gear coupled as `coupling` at `dt_s` and `substeps` on `engine`, the rest of the
/// solver as `physics` has it.
fn step_overshoot(physics: PhysicsConfig, coupling: GearCoupling, dt_s: f64, substeps: usize, engine: Engine) -> Vec<[f64; 2]> {
    let mut s = Scenario::load(&root().join("scenarios/paper_step.toml")).unwrap();
    s.physics = PhysicsConfig { gear_coupling: coupling, dt_s, substeps, engine, ..physics };
    let r = common::run(s);
    r.results.iter().map(|c| ["x", "y"].map(|a| c.metrics.physics_axes[a].overshoot_mm.unwrap())).collect()
}

/// The reference solver: 0.05 ms, 4 substeps at every step.
fn reference() -> PhysicsConfig {
    PhysicsConfig { dt_s: 5e-5, impact_substeps: 4, ..PhysicsConfig::default() }
}

/// Where the saturated step slams the play, the held coupling is far from the converged
/// answer at the default step; the multirate coupling converges on the analytic engine
/// at the default step itself, and on rapier with its impact substeps: the default
/// settings are within 2 % of the 0.05 ms step, x and y, both controllers.
#[test]
fn the_default_solver_converges_where_the_play_is_crossed_fast() {
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    let d = PhysicsConfig::default();
    let fine = step_overshoot(reference(), GearCoupling::Multirate, 5e-5, 4, Engine::Analytic);
    let held = step_overshoot(d.clone(), GearCoupling::Held, 1e-3, 4, Engine::Analytic);
    let multirate = step_overshoot(d.clone(), GearCoupling::Multirate, 1e-3, 4, Engine::Analytic);
    for ((h, m), f) in held.iter().zip(&multirate).zip(&fine) {
        eprintln!("analytic engine, x/y overshoot: held {h:?}, multirate {m:?}, 0.05 ms {f:?}");
        assert!(rel(h[0], f[0]) > 0.1 && rel(h[1], f[1]) > 0.2, "the held coupling is off: {h:?} vs {f:?}");
        assert!(rel(m[0], f[0]) < 0.01 && rel(m[1], f[1]) < 0.03, "the multirate coupling converges: {m:?} vs {f:?}");
    }
    let fine = step_overshoot(reference(), GearCoupling::Multirate, 5e-5, 4, Engine::Rapier);
    let default = step_overshoot(d.clone(), d.gear_coupling, d.dt_s, d.substeps, d.engine);
    let without_impact_substeps = step_overshoot(PhysicsConfig { impact_substeps: 4, ..d.clone() }, d.gear_coupling, d.dt_s, 4, d.engine);
    for ((m, f), plain) in default.iter().zip(&fine).zip(&without_impact_substeps) {
        eprintln!("rapier, x/y overshoot: the default {m:?}, without impact substeps {plain:?}, 0.05 ms {f:?}");
        assert!(rel(m[0], f[0]) < 0.02 && rel(m[1], f[1]) < 0.02, "{m:?} vs {f:?}");
        assert!(rel(plain[1], f[1]) > 0.1, "4 substeps at the impacts leave rapier's own error: {plain:?} vs {f:?}");
    }
}

/// The jet's slow crossing of the play: the platform's rise under it (mean over
/// 2.0–2.2 s less 1.1–1.2 s, physics z, mm) within 0.01 mm of the 0.05 ms step.
#[test]
fn the_jets_crossing_is_converged_at_the_default_step() {
    let rise = |physics: PhysicsConfig| -> Vec<f64> {
        let mut s = Scenario::load(&root().join("scenarios/jet_reversal.toml")).unwrap();
        s.physics = physics;
        run_with_frames(s).1.iter().map(|f| (window(f, 2.0, 2.2).0.z - window(f, 1.1, 1.2).0.z) * 1e3).collect()
    };
    let (default, fine) = (rise(PhysicsConfig::default()), rise(reference()));
    eprintln!("jet rise (mm): default {default:?}, 0.05 ms {fine:?}");
    for (d, f) in default.iter().zip(&fine) {
        assert!(*d > 5.0 && (d - f).abs() < 0.01, "{d} vs {f}");
    }
}
