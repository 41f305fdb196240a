//! `delta-twin bench` (speed): the paper step with fuzzy PID at dt = 1 ms, rerun off and
//! then on, and beside it the same run on the baseline plant (no fixed-link merge,
//! rapier's default stabilization pass, joint warm start on) and under the held gear
//! coupling (what the converging coupling costs), alternated in one sitting so that
//! all see the same machine. Speed is measured here, never asserted in tests.

use serde::Serialize;

use crate::cli::{default_scenario, print_json, SolverArgs};
use crate::commands::run::{execute_scenario, RunOptions};
use crate::recording::RerunTarget;
use delta_twin_core::config::Scenario;
use delta_twin_core::plant::GearCoupling;
use delta_twin_core::{Error, Result};

#[derive(Debug, Serialize)]
pub struct BenchReport {
    pub scenario: String,
    pub dt_s: f64,
    pub substeps: usize,
    pub pgs_iterations: usize,
    pub engine: delta_twin_core::plant::Engine,
    pub merge_fixed_links: bool,
    pub stabilization_iterations: usize,
    pub gear_coupling: GearCoupling,
    pub impact_substeps: usize,
    pub repeats: usize,
    pub steps_per_second: f64,
    pub real_time_factor: f64,
    pub real_time_factor_rerun: f64,
    pub rerun_speed_ratio: f64,
    /// None on the analytic engine (no loops to close).
    pub max_closure_error_mm: Option<f64>,
    /// Share of each step's wall time spent outside the physics step (rerun off).
    pub non_physics_share: f64,
    /// The same run on the plant before the speed work: `merge_fixed_links = false`,
    /// one stabilization iteration and the joint warm start on; rerun off.
    pub baseline: Baseline,
    /// The same run under the held gear coupling (rerun off): the cost of the
    /// converging one. None when the bench runs the held coupling itself.
    pub held_coupling: Option<HeldCoupling>,
    pub targets: Targets,
}

#[derive(Debug, Serialize)]
pub struct HeldCoupling {
    pub real_time_factor: f64,
    /// real_time_factor / held real_time_factor (the floor: 0.8).
    pub ratio: f64,
}

#[derive(Debug, Serialize)]
pub struct Baseline {
    pub steps_per_second: f64,
    pub real_time_factor: f64,
    pub max_closure_error_mm: f64,
    /// real_time_factor / baseline real_time_factor.
    pub speedup: f64,
}

#[derive(Debug, Serialize)]
pub struct Targets {
    pub real_time_factor_min: f64,
    pub max_closure_error_mm_max: f64,
    pub non_physics_share_max: f64,
    pub rerun_speed_ratio_min: f64,
}

struct Timing {
    sim_s: f64,
    wall_s: f64,
    physics_wall_s: f64,
    steps: u64,
    closure_mm: f64,
}

/// One run of `scenario` (already set to fuzzy PID and the bench's physics).
fn once(scenario: &Scenario, target: Option<&RerunTarget>) -> Result<Timing> {
    let runs = execute_scenario(scenario.clone(), &RunOptions { rerun: target.cloned(), ..Default::default() })?;
    // a run the watchdog stopped has no speed worth reporting
    runs.report.check_complete()?;
    let r = &runs.report.results[0];
    Ok(Timing {
        sim_s: r.simulated_s,
        wall_s: r.wall_s,
        physics_wall_s: r.physics_wall_s,
        steps: r.physics_steps,
        closure_mm: runs.report.max_closure_error_mm.unwrap_or(f64::NAN),
    })
}

/// `solver` overrides the physics defaults (dt 1 ms and the default solver), e.g. to
/// trace the speed/accuracy frontier.
pub fn run(repeats: usize, json: bool, solver: &SolverArgs) -> Result<()> {
    if repeats == 0 {
        return Err(Error::Input("--repeats must be at least 1".into()));
    }
    let mut scenario = Scenario::load_with(&default_scenario(), crate::cli::registry())?;
    scenario.compare = vec!["fuzzy_pid".into()];
    scenario.physics = solver.physics()?;
    let physics = &scenario.physics;
    let dir = tempfile::tempdir().map_err(|e| Error::Runtime(e.to_string()))?;
    let rrd = RerunTarget::Save(dir.path().join("bench.rrd"));
    let mut baseline_scenario = scenario.clone();
    baseline_scenario.physics.engine = delta_twin_core::plant::Engine::Rapier;
    baseline_scenario.physics.merge_fixed_links = false;
    baseline_scenario.physics.stabilization_iterations = 1;
    baseline_scenario.physics.warmstart = true;
    let mut held_scenario = scenario.clone();
    held_scenario.physics.gear_coupling = GearCoupling::Held;
    let compare_held = physics.gear_coupling != GearCoupling::Held;
    let (mut off, mut on, mut base, mut held) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for _ in 0..repeats {
        off.push(once(&scenario, None)?);
        base.push(once(&baseline_scenario, None)?);
        if compare_held {
            held.push(once(&held_scenario, None)?);
        }
        on.push(once(&scenario, Some(&rrd))?);
    }
    // the fastest repeat of each: the least disturbed by the rest of the machine
    let best = |v: &[Timing]| {
        v.iter()
            .min_by(|a, b| a.wall_s.total_cmp(&b.wall_s))
            .map(|t| (t.sim_s / t.wall_s, t.steps as f64 / t.wall_s, 1.0 - t.physics_wall_s / t.wall_s))
            .unwrap()
    };
    let (rtf, sps, non_physics) = best(&off);
    let (rtf_rerun, _, _) = best(&on);
    let (rtf_base, sps_base, _) = best(&base);
    let held_coupling = compare_held.then(|| {
        let (rtf_held, _, _) = best(&held);
        HeldCoupling { real_time_factor: rtf_held, ratio: rtf / rtf_held }
    });
    let closure = |v: &[Timing]| v.iter().map(|t| t.closure_mm).fold(0.0, f64::max);
    let report = BenchReport {
        scenario: scenario.display_name(),
        dt_s: physics.dt_s,
        substeps: physics.substeps,
        pgs_iterations: physics.pgs_iterations,
        engine: physics.engine,
        merge_fixed_links: physics.merge_fixed_links,
        stabilization_iterations: physics.stabilization_iterations,
        gear_coupling: physics.gear_coupling,
        impact_substeps: physics.impact_substeps,
        repeats,
        steps_per_second: sps,
        real_time_factor: rtf,
        real_time_factor_rerun: rtf_rerun,
        rerun_speed_ratio: rtf_rerun / rtf,
        max_closure_error_mm: (physics.engine == delta_twin_core::plant::Engine::Rapier).then(|| closure(&off)),
        non_physics_share: non_physics,
        baseline: Baseline {
            steps_per_second: sps_base,
            real_time_factor: rtf_base,
            max_closure_error_mm: closure(&base),
            speedup: rtf / rtf_base,
        },
        held_coupling,
        targets: Targets {
            real_time_factor_min: 50.0,
            max_closure_error_mm_max: 0.01,
            non_physics_share_max: 0.10,
            rerun_speed_ratio_min: 0.75,
        },
    };
    if json {
        print_json(&report);
    } else {
        println!(
            "bench: {} with fuzzy PID, dt = {} ms, {} substeps ({} at an impact) x {} PGS iterations, {} stabilization, merge_fixed_links = {}, {:?} gear coupling, best of {repeats}",
            report.scenario,
            report.dt_s * 1e3,
            report.substeps,
            report.impact_substeps,
            report.pgs_iterations,
            report.stabilization_iterations,
            report.merge_fixed_links,
            report.gear_coupling
        );
        println!("  steps_per_second        {:>10.0}", report.steps_per_second);
        println!("  real_time_factor        {:>10.2}   (target >= 50)", report.real_time_factor);
        println!(
            "  real_time_factor_rerun  {:>10.2}   ({:.0} % of rerun off; target >= 75 %)",
            report.real_time_factor_rerun,
            100.0 * report.rerun_speed_ratio
        );
        println!(
            "  max_closure_error_mm    {:>10}   (target <= 0.01)",
            report.max_closure_error_mm.map_or("-".into(), |c| format!("{c:.5}"))
        );
        println!("  non_physics_share       {:>10.3}   (target <= 0.10)", report.non_physics_share);
        let b = &report.baseline;
        println!("  baseline (no merge, 1 stabilization iteration, warm start on), same sitting:");
        println!("    steps_per_second      {:>10.0}", b.steps_per_second);
        println!("    real_time_factor      {:>10.2}   (speed-up {:.3}x)", b.real_time_factor, b.speedup);
        println!("    max_closure_error_mm  {:>10.5}", b.max_closure_error_mm);
        if let Some(h) = &report.held_coupling {
            println!("  held gear coupling (the unconverged one), same sitting:");
            println!("    real_time_factor      {:>10.2}   (this coupling runs at {:.3}x; floor 0.8x)", h.real_time_factor, h.ratio);
        }
    }
    Ok(())
}
