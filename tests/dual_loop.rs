//! The dual-loop servo (`control/dual_loop.rs`): both encoders on the paper's step, the
//! integral held on the drive's real limit, and the error when an encoder is missing.

mod common;

use common::{root, run_with_frames};
use delta_twin_core::config::Scenario;

/// A shipped scenario with both encoders fitted, the loop reading the arm's, running
/// `compare`.
fn dual_encoders(name: &str, compare: &str) -> Scenario {
    let path = root().join("scenarios").join(name);
    let mut doc: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
    doc.insert("compare".into(), toml::Value::Array(compare.split(',').map(|c| c.into()).collect()));
    let sensors = doc.entry("sensors").or_insert_with(|| toml::Table::new().into()).as_table_mut().unwrap();
    sensors.insert("encoder_location".into(), "arm".into());
    sensors.insert("encoders".into(), toml::Value::Array(vec!["motor".into(), "arm".into()]));
    Scenario::parse(&toml::to_string(&doc).unwrap(), &path).unwrap()
}

/// On the saturated paper step the drives hit their current limit; while they report it
/// and the velocity error pushes further into it, the velocity PI's integral does not
/// move, and it is held at no other time.
#[test]
fn the_integral_is_held_while_the_drive_limits_the_current() {
    let (report, frames) = run_with_frames(dual_encoders("paper_step.toml", "dual_loop"));
    assert!(report.results[0].aborted.is_none());
    let f = &frames[0];
    let names = f[0].signals.names;
    let at = |name: &str| names.iter().position(|n| *n == name).unwrap();
    let mut held_samples = 0;
    for i in 0..3 {
        let (integral, held) = (at(&format!("integral{}_nm", i + 1)), at(&format!("integral_held{}", i + 1)));
        for k in 1..f.len() {
            if f[k].signals.values[held] == 1.0 {
                held_samples += 1;
                assert_eq!(f[k].signals.values[integral], f[k - 1].signals.values[integral], "joint {i}, sample {k}: held, yet it moved");
                // held only on a limit the drive reported (or the supply clamp)
                assert!(f[k].saturated[i] || f[k - 1].saturated[i], "joint {i}, sample {k}: held without a limit");
            }
        }
    }
    let limited = f.iter().filter(|x| x.saturated.iter().any(|s| *s)).count();
    eprintln!("dual_loop on the paper step: {limited} samples at a limit, the integral held on {held_samples} joint-samples");
    assert!(held_samples > 10, "the step saturates the drives: {held_samples}");
}

/// The paper's step with both encoders: the dual loop against the PID and the fuzzy PID
/// reading the arm encoder, on the physics platform.
#[test]
fn the_dual_loop_on_both_encoders_meets_the_steady_state_goal_on_the_paper_step() {
    let (report, _) = run_with_frames(dual_encoders("paper_step.toml", "pid,fuzzy_pid,dual_loop"));
    let figure = |c: usize, a: &str| {
        let m = &report.results[c].metrics.physics_axes[a];
        (m.steady_state_error_mm.unwrap(), m.overshoot_mm.unwrap(), m.settling_time_s)
    };
    for a in ["x", "y", "z"] {
        let (pid, fuzzy, dual) = (figure(0, a), figure(1, a), figure(2, a));
        eprintln!("{a}: (SSE mm, overshoot mm, settling s) PID {pid:?}, fuzzy PID {fuzzy:?}, dual loop {dual:?}");
        assert!(dual.0.abs() <= 0.1, "{a}: the dual loop's SSE {} mm", dual.0);
        assert!(dual.1 < 0.1 && dual.1 < pid.1, "{a}: the dual loop's overshoot {} mm against the PID's {}", dual.1, pid.1);
    }
}

#[test]
fn the_dual_loop_without_its_encoders_names_the_key() {
    let mut s = Scenario::load(&root().join("scenarios/paper_step.toml")).unwrap();
    s.compare = vec!["dual_loop".into()];
    let model = delta_twin_core::sim::prepare(&mut s).unwrap();
    let err = delta_twin_core::sim::Runner::new(&model, &s).run_controller("dual_loop", Vec::new()).unwrap_err().to_string();
    assert!(err.contains("sensors.encoders") && err.contains("[sensors] encoders = [\"motor\", \"arm\"]"), "{err}");
    // the suggestion is TOML a scenario takes as it stands
    let suggestion = err.split("[sensors] ").last().unwrap();
    let sensors: toml::Table = toml::from_str(suggestion).unwrap();
    assert_eq!(sensors["encoders"].as_array().unwrap().len(), 2);
}
