//! The compensations any controller can switch on (`[control]`): the nominal friction in
//! the shared feedforward, and backlash compensation for a loop on the motor encoder.

mod common;

use common::{root, run};
use delta_twin_core::config::Scenario;
use delta_twin_core::plant::EncoderLocation;

fn scenario(name: &str, edit: impl Fn(&mut Scenario)) -> Scenario {
    let mut s = Scenario::load(&root().join("scenarios").join(name)).unwrap();
    edit(&mut s);
    s
}

/// The fuzzy PID's worst |SSE| (mm, physics platform) on the paper step.
fn worst_sse(s: Scenario) -> f64 {
    let r = run(s);
    let fuzzy = r.results.iter().find(|c| c.controller == "fuzzy_pid").unwrap();
    fuzzy.metrics.physics_axes.values().map(|a| a.steady_state_error_mm.unwrap().abs()).fold(0.0, f64::max)
}

/// Behind the motor encoder the arm settles off by the play's share; tracking the
/// reference through the nominal gear's twist takes the step's steady state within
/// 0.1 mm. On the arm encoder it changes nothing, to the bit.
#[test]
fn backlash_compensation_takes_the_motor_encoders_steady_state_error_out() {
    let plain = worst_sse(scenario("paper_step.toml", |_| {}));
    let compensated = worst_sse(scenario("paper_step.toml", |s| s.control.backlash_compensation = true));
    eprintln!("fuzzy PID, paper step, worst |SSE|: {plain:.4} mm, compensated {compensated:.4} mm");
    assert!(plain > 0.1 && compensated < 0.05, "{plain} -> {compensated}");
    let arm = |on: bool| {
        run(scenario("paper_step.toml", |s| {
            s.sensors.encoder_location = EncoderLocation::Arm;
            s.control.backlash_compensation = on;
        }))
        .results
        .iter()
        .map(|c| serde_json::to_string(&c.metrics).unwrap())
        .collect::<Vec<_>>()
    };
    assert_eq!(arm(false), arm(true), "the arm encoder sees the arm: nothing to compensate");
}

/// The flank is guessed from the model's torque, which knows nothing of the jet: the
/// platform still rises across the play under it, as without the compensation.
#[test]
fn backlash_compensation_cannot_see_a_load_the_model_does_not_know() {
    let rise = |on: bool| {
        let (_, frames) = common::run_with_frames(scenario("jet_reversal.toml", |s| s.control.backlash_compensation = on));
        frames
            .iter()
            .map(|f| {
                let mean = |a: f64, b: f64| {
                    let z: Vec<f64> = f.iter().filter(|x| x.t >= a && x.t < b).map(|x| x.physics_position[2]).collect();
                    z.iter().sum::<f64>() / z.len() as f64
                };
                (mean(2.0, 2.2) - mean(1.1, 1.2)) * 1e3
            })
            .collect::<Vec<f64>>()
    };
    let (plain, compensated) = (rise(false), rise(true));
    eprintln!("jet rise (mm): {plain:?}, compensated {compensated:?}");
    for (p, c) in plain.iter().zip(&compensated) {
        assert!(*p > 5.0 && (p - c).abs() < 0.05, "{p} -> {c}");
    }
}

/// The nominal friction in the shared feedforward earns its keep where the joints keep
/// reversing: the PID's sine tracking is a quarter worse without it.
#[test]
fn the_friction_feedforward_helps_the_sine() {
    let rms = |friction: bool| {
        let r = run(scenario("paper_sine.toml", |s| s.control.friction_feedforward = friction));
        let pid = r.results.iter().find(|c| c.controller == "pid").unwrap();
        pid.metrics.physics_axes.values().map(|a| a.rms_error_mm.unwrap()).fold(0.0, f64::max)
    };
    let (with, without) = (rms(true), rms(false));
    eprintln!("PID sine RMS (mm): with friction feedforward {with:.4}, without {without:.4}");
    assert!(without > 1.2 * with, "{with} vs {without}");
}
