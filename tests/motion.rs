//! The axes group and its moves: PLCopen's states and refusals, the jerk-limited
//! profile against the reference Ruckig (the `ruckig` package from PyPI), buffer modes,
//! and a motion program run offline through the closed loop.

mod common;

use std::io::Write;
use std::process::{Command, Stdio};

use delta_twin_core::motion::{AxesGroup, BufferMode, GroupCommand, GroupSettings, GroupState, LinearMove, MoveLimits, RefusalKind};
use delta_twin_core::signals::ReferenceSample;
use delta_twin_core::DeltaModel;
use nalgebra::Vector3;

fn model() -> DeltaModel {
    DeltaModel::load(&common::root().join("models/delta.urdf")).unwrap()
}

fn limits() -> MoveLimits {
    MoveLimits::from_mm(200.0, 2000.0, 40000.0).unwrap()
}

fn at_rest(p: Vector3<f64>) -> ReferenceSample {
    ReferenceSample { position: p, velocity: Vector3::zeros(), acceleration: Vector3::zeros() }
}

fn move_to(p_mm: [f64; 3], buffer: BufferMode) -> GroupCommand {
    GroupCommand::MoveAbsolute { position_m: Vector3::from(p_mm) * 1e-3, limits: limits(), buffer }
}

#[test]
fn each_state_refuses_what_plcopen_does_not_allow_and_says_why() {
    let model = model();
    let mut g = AxesGroup::new(&model, GroupSettings::default());
    assert_eq!(g.state(), GroupState::GroupDisabled);
    let refused = g.command(&move_to([10.0, 0.0, 0.0], BufferMode::Aborting), 0.0).unwrap_err();
    assert_eq!(refused.kind, RefusalKind::InvalidState);
    assert!(refused.reason.contains("MC_MoveLinearAbsolute is not allowed in GroupDisabled"), "{}", refused.reason);
    assert_eq!(g.command(&GroupCommand::Home, 0.0).unwrap_err().kind, RefusalKind::InvalidState);

    g.command(&GroupCommand::Enable, 0.0).unwrap();
    assert_eq!(g.state(), GroupState::GroupStandby);
    // bad values: NaN and limits <= 0 are invalid arguments, an unreachable target out of range
    let nan = GroupCommand::MoveAbsolute { position_m: Vector3::new(f64::NAN, 0.0, 0.0), limits: limits(), buffer: BufferMode::Aborting };
    assert_eq!(g.command(&nan, 0.0).unwrap_err().kind, RefusalKind::InvalidArgument);
    let slow = GroupCommand::MoveAbsolute {
        position_m: Vector3::new(0.01, 0.0, 0.0),
        limits: MoveLimits { velocity_m_s: 0.0, ..limits() },
        buffer: BufferMode::Aborting,
    };
    let why = g.command(&slow, 0.0).unwrap_err();
    assert_eq!(why.kind, RefusalKind::InvalidArgument);
    assert!(why.reason.contains("velocity_mm_per_s"), "{}", why.reason);
    let far = g.command(&move_to([0.0, 0.0, -900.0], BufferMode::Aborting), 0.0).unwrap_err();
    assert_eq!(far.kind, RefusalKind::OutOfRange);
    assert!(far.reason.contains("leaves the workspace"), "{}", far.reason);
    // a path speed the motors cannot give
    let fast = GroupCommand::MoveAbsolute {
        position_m: Vector3::new(0.05, 0.0, 0.0),
        limits: MoveLimits::from_mm(20000.0, 2000.0, 40000.0).unwrap(),
        buffer: BufferMode::Aborting,
    };
    let why = g.command(&fast, 0.0).unwrap_err();
    assert_eq!(why.kind, RefusalKind::OutOfRange);
    assert!(why.reason.contains("no-load"), "{}", why.reason);
    assert_eq!(g.state(), GroupState::GroupStandby, "a refused command changes nothing");

    g.command(&move_to([40.0, 0.0, -20.0], BufferMode::Aborting), 0.0).unwrap();
    assert_eq!(g.state(), GroupState::GroupMoving);
    assert_eq!(g.command(&GroupCommand::Home, 0.01).unwrap_err().kind, RefusalKind::InvalidState);
    assert_eq!(g.command(&GroupCommand::Disable, 0.01).unwrap_err().kind, RefusalKind::InvalidState);
    g.command(&GroupCommand::Stop { deceleration_m_s2: 2.0, jerk_m_s3: 40.0 }, 0.1).unwrap();
    assert_eq!(g.state(), GroupState::GroupStopping);
    assert_eq!(g.command(&move_to([0.0, 0.0, 0.0], BufferMode::Buffered), 0.1).unwrap_err().kind, RefusalKind::InvalidState);
    g.tick(2.0);
    assert_eq!(g.state(), GroupState::GroupStandby);
    assert!(g.sample(2.0).velocity.norm() == 0.0);

    // an emergency stop: GroupErrorStop, the drives off at standstill, a reset needed
    g.command(&move_to([-40.0, 0.0, -20.0], BufferMode::Aborting), 2.0).unwrap();
    g.command(&GroupCommand::SetJet { open: true, buffer: BufferMode::Aborting }, 2.05).unwrap();
    g.command(&GroupCommand::EmergencyStop, 2.1).unwrap();
    assert_eq!(g.state(), GroupState::GroupErrorStop);
    assert!(!g.jet_open(), "the stop closes the jet");
    assert_eq!(g.command(&GroupCommand::Reset, 2.1).unwrap_err().kind, RefusalKind::InvalidState, "not before standstill");
    assert_eq!(g.command(&move_to([0.0, 0.0, 0.0], BufferMode::Aborting), 2.2).unwrap_err().kind, RefusalKind::InvalidState);
    g.tick(3.0);
    assert!(!g.drives_on());
    assert_eq!(g.status(3.0).error_id, 1);
    g.command(&GroupCommand::Reset, 3.0).unwrap();
    assert_eq!(g.state(), GroupState::GroupDisabled, "drives off after an emergency stop: enable again");
}

#[test]
fn a_move_from_rest_runs_the_straight_line_within_its_path_limits() {
    let from = Vector3::new(0.0, 0.0, 0.0);
    let target = Vector3::new(0.06, -0.03, -0.08);
    let l = limits();
    let m = LinearMove::plan(&at_rest(from), target, &l, 1.0).unwrap();
    let u = (target - from).normalize();
    let n = 2000;
    for k in 0..=n {
        let t = 1.0 + m.duration_s() * k as f64 / n as f64;
        let r = m.sample(t);
        let off_line = (r.position - from) - u * (r.position - from).dot(&u);
        assert!(off_line.norm() < 1e-12, "{} m off the line at t = {t}", off_line.norm());
        assert!(r.velocity.norm() <= l.velocity_m_s * (1.0 + 1e-9), "{} m/s", r.velocity.norm());
        assert!(r.acceleration.norm() <= l.acceleration_m_s2 * (1.0 + 1e-9), "{} m/s²", r.acceleration.norm());
    }
    assert_eq!(m.sample(m.end_s()).position, target);
    // time-optimal: the path speed reaches the limit on a move this long
    let peak = (0..=n).map(|k| m.sample(1.0 + m.duration_s() * k as f64 / n as f64).velocity.norm()).fold(0.0, f64::max);
    assert!(peak > 0.999 * l.velocity_m_s, "peak {peak}");
}

#[test]
fn the_profiles_match_the_reference_ruckig_package() {
    let python = common::python_with("ruckig-venv", &["ruckig==0.19.4"], "import ruckig");
    let l = limits();
    // from rest, and from motion (an aborting move's start)
    let starts = [
        at_rest(Vector3::zeros()),
        ReferenceSample {
            position: Vector3::new(0.01, 0.02, -0.03),
            velocity: Vector3::new(0.05, -0.1, 0.02),
            acceleration: Vector3::new(0.5, 0.0, -1.0),
        },
        at_rest(Vector3::new(0.04, 0.0, -0.05)),
    ];
    let targets = [Vector3::new(0.06, -0.03, -0.08), Vector3::new(-0.05, 0.04, -0.01), Vector3::new(0.04, 0.0, -0.0501)];
    let moves: Vec<LinearMove> = starts.iter().zip(&targets).map(|(s, t)| LinearMove::plan(s, *t, &l, 0.0).unwrap()).collect();
    let cases: Vec<serde_json::Value> = starts
        .iter()
        .zip(&targets)
        .zip(&moves)
        .map(|((s, t), m)| {
            // the twin's per-axis limits: the path limit times the larger of the line's and
            // the start motion's direction cosine (linear_move.rs)
            let u = (t - s.position).normalize();
            let w = if s.velocity.norm() > 0.0 { s.velocity.normalize() } else { Vector3::zeros() };
            let share = |k: f64| [0, 1, 2].map(|i| k * u[i].abs().max(w[i].abs()).max(1e-3));
            serde_json::json!({
                "current": s.position.as_slice(), "velocity": s.velocity.as_slice(), "acceleration": s.acceleration.as_slice(),
                "target": t.as_slice(),
                "max_velocity": share(l.velocity_m_s), "max_acceleration": share(l.acceleration_m_s2), "max_jerk": share(l.jerk_m_s3),
                "times": (0..=50).map(|k| m.duration_s() * k as f64 / 50.0).collect::<Vec<_>>(),
            })
        })
        .collect();
    let mut child = Command::new(python)
        .arg(common::root().join("tests/motion/ruckig_reference.py"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(serde_json::to_string(&cases).unwrap().as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let reference: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    for (k, (m, r)) in moves.iter().zip(&reference).enumerate() {
        let d = r["duration"].as_f64().unwrap();
        assert!((m.duration_s() - d).abs() <= 1e-9 * d.max(1.0), "move {k}: {} s against Ruckig's {d} s", m.duration_s());
        for (j, p) in r["position"].as_array().unwrap().iter().enumerate() {
            let t = m.duration_s() * j as f64 / 50.0;
            let ours = m.sample(t);
            for i in 0..3 {
                let (p, v) = (p[i].as_f64().unwrap(), r["velocity"][j][i].as_f64().unwrap());
                assert!((ours.position[i] - p).abs() < 1e-9, "move {k} t = {t}: position {} against {p}", ours.position[i]);
                assert!((ours.velocity[i] - v).abs() < 1e-7, "move {k} t = {t}: velocity {} against {v}", ours.velocity[i]);
            }
        }
    }
}

#[test]
fn buffered_moves_chain_and_an_aborting_one_replaces_them() {
    let model = model();
    let mut g = AxesGroup::new(&model, GroupSettings::default());
    g.command(&GroupCommand::Enable, 0.0).unwrap();
    let a = [30.0, 0.0, -20.0];
    let b = [30.0, 30.0, -20.0];
    g.command(&move_to(a, BufferMode::Buffered), 0.0).unwrap();
    g.command(&move_to(b, BufferMode::Buffered), 0.0).unwrap();
    assert_eq!(g.status(0.0).queued, 1);
    // the second starts where and when the first ends: it passes through a at rest
    let mut t = 0.0;
    let mut passed_a = false;
    while t < 3.0 {
        g.tick(t);
        let r = g.sample(t);
        passed_a |= (r.position * 1e3 - Vector3::from(a)).norm() < 1e-6;
        t += 1e-3;
    }
    assert!(passed_a);
    assert!((g.sample(t).position * 1e3 - Vector3::from(b)).norm() < 1e-9);
    assert_eq!(g.state(), GroupState::GroupStandby);

    // an aborting move leaves the queue and the move in progress for its own target
    g.command(&move_to([0.0, 0.0, 0.0], BufferMode::Buffered), t).unwrap();
    g.command(&move_to([-30.0, 0.0, -20.0], BufferMode::Buffered), t).unwrap();
    let t1 = t + 0.1;
    g.tick(t1);
    let moving = g.sample(t1);
    assert!(moving.velocity.norm() > 0.0);
    g.command(&move_to([0.0, -30.0, -20.0], BufferMode::Aborting), t1).unwrap();
    assert_eq!(g.status(t1).queued, 0);
    assert_eq!(g.sample(t1).position, moving.position, "it starts from the motion in progress");
    assert_eq!(g.sample(t1).velocity, moving.velocity);
    g.tick(t1 + 3.0);
    let end = g.sample(t1 + 3.0).position * 1e3;
    assert!((end - Vector3::new(0.0, -30.0, -20.0)).norm() < 1e-9, "{end:?} {:?}", g.status(t1 + 3.0));
}

/// The machine `serve` runs, fed the program's blocks at their samples, moves the physics
/// platform exactly as an offline `run` of the program does.
#[test]
fn a_served_machine_fed_the_program_equals_the_offline_run_to_the_bit() {
    use delta_twin_core::config::Scenario;
    use delta_twin_core::motion::command_of;
    use delta_twin_core::sim::{prepare, Machine, MachineSettings};
    let mut s = Scenario::load(&common::root().join("scenarios/commissioning/cleaning_program.toml")).unwrap();
    s.duration_s = 3.0;
    let (_, frames) = common::run_with_frames(s.clone());
    let offline = &frames[0];
    let model = prepare(&mut s).unwrap();
    let program = s.trajectory.program().unwrap().clone();
    let mut machine = Machine::new(&model, &s, "pid", MachineSettings::default(), false).unwrap();
    let dt = machine.control_dt();
    let mut next = 0;
    for (k, frame) in offline.iter().enumerate() {
        let t = k as f64 * dt;
        while let Some(step) = program.steps.get(next).filter(|st| st.at_s <= t + 0.5 * dt) {
            machine.command(&command_of(step)).unwrap();
            next += 1;
        }
        if k + 1 == offline.len() {
            break;
        }
        machine.step().unwrap();
        let served = machine.frame();
        assert_eq!(served.physics_position, frame.physics_position, "sample {k}");
        assert_eq!(served.voltage_command, frame.voltage_command, "sample {k}");
    }
    assert!(next > 10, "the program's blocks were sent");
    assert!((offline.last().unwrap().physics_position[2] - offline[0].physics_position[2]).abs() > 0.05, "the platform moved");
}
