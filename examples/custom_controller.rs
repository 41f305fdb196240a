//! A controller the library does not contain (`shared/pd_gravity.rs`: PD plus gravity
//! compensation), driven through the library's API: it runs the paper's step, then a
//! small sweep of the robustness study's plants, and prints its metrics.
//!
//!   cargo run --release --example custom_controller

#[path = "shared/pd_gravity.rs"]
mod pd_gravity;

use std::path::Path;

use pd_gravity::PdGravityConfig;

use delta_twin_core::config::Scenario;
use delta_twin_core::control::{ControllerSpec, Registry};
use delta_twin_core::sim::{prepare, CancelToken, Runner};
use delta_twin_core::study::sampling::Method;
use delta_twin_core::study::sweep::{self, Shard, Study, SweepSpec};

/// `scenario` running the PD + gravity alone, with its gains.
fn with_pd_gravity(scenario: &mut Scenario) {
    let gains: toml::Table = toml::from_str("kp_nm_per_rad = 100.0\nkd_nm_s_per_rad = 6.0").expect("a table");
    scenario.controller.insert("pd_gravity".into(), gains);
    scenario.compare = vec!["pd_gravity".into()];
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let registry = Registry::builtin().with(ControllerSpec::of::<PdGravityConfig>());
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");

    let mut step = Scenario::load_with(&scenarios.join("paper_step.toml"), &registry)?;
    with_pd_gravity(&mut step);
    let model = prepare(&mut step)?;
    let report = Runner::new(&model, &step).run_controller("pd_gravity", Vec::new())?;
    println!("pd_gravity on the paper's step (physics platform, work frame):");
    for (axis, m) in &report.metrics.physics_axes {
        let f = |v: Option<f64>| v.map_or("never".to_string(), |x| format!("{x:.4}"));
        println!(
            "  {axis}: settling {} s, overshoot {} %, steady-state error {} mm, IAE {:.3} mm s",
            f(m.settling_time_s),
            f(m.overshoot_pct),
            f(m.steady_state_error_mm),
            m.iae
        );
    }
    if let Some(why) = &report.aborted {
        return Err(format!("the step stopped early: {why}").into());
    }

    let file = scenarios.join("robustness_disturbance.toml");
    let mut study = Study::load_with(&file, &registry)?;
    with_pd_gravity(&mut study.spread.scenario);
    let spec = SweepSpec { file, seed: 1, samples: 8, method: Method::Lhs };
    let outcome = sweep::run(&study, &spec, Shard::ALL, 2, &CancelToken::default(), &|| {})?;
    let passed = outcome.records.iter().filter(|r| r.runs[0].pass).count();
    // a PD has no integral: a constant load stays as an offset (τ_L / Kp), which the
    // study's recovery goal does not forgive
    println!("pd_gravity on {} plants of robustness_disturbance.toml: {passed} meet the study's goals", outcome.records.len());
    for r in &outcome.records {
        let run = &r.runs[0];
        let recovery = run.metrics.get("z.recovery_time_s").copied().flatten();
        println!(
            "  plant {}: z recovery {}, {}",
            r.sample,
            recovery.map_or("never".into(), |s| format!("{s:.3} s")),
            if run.pass { "pass" } else { "fail" }
        );
    }
    Ok(())
}
