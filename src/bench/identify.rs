//! `bench identify`: the wall time of identifying a machine from a 60 s log at 1 kHz
//! (target: at most 60 s on this machine's two cores), beside the baseline of simulating
//! the experiment that wrote it, in one sitting. The experiment is `identify design`'s on
//! the shipped model, run on rapier with the drives' current noise, and logged.

use std::time::Instant;

use serde::Serialize;

use crate::commands::run::{execute_scenario, RunOptions};
use delta_twin_core::config::{excitation_scenario, Scenario};
use delta_twin_core::machine_log::MachineLog;
use delta_twin_core::sim::prepare;
use delta_twin_core::study::identify::{design, identify, DesignLimits, ExperimentLength};
use delta_twin_core::{Error, Result};

#[derive(Debug, Serialize)]
pub struct IdentifyBench {
    pub log_s: f64,
    pub log_rows: usize,
    pub design_s: f64,
    /// The baseline: the experiment simulated and logged (rapier).
    pub experiment_s: f64,
    pub read_s: f64,
    /// The least squares alone.
    pub least_squares_s: f64,
    /// The output-error refinement after them (its simulations, and rapier's check).
    pub refinement_s: f64,
    pub refinement_simulations: usize,
    /// Both: what `identify` takes, against the target.
    pub identify_s: f64,
    pub target_s: f64,
}

pub fn measure() -> Result<IdentifyBench> {
    let dir = tempfile::tempdir().map_err(|e| Error::Runtime(e.to_string()))?;
    let base = crate::cli::default_scenario();
    let mut s = Scenario::load(&base)?;
    let model = prepare(&mut s)?;
    let started = Instant::now();
    let d = design(&model, s.payload_kg, 5, ExperimentLength::default(), &DesignLimits::for_scenario(&s), 800, 1)?;
    let design_s = started.elapsed().as_secs_f64();
    let text = excitation_scenario(&base, &d.spec, dir.path())?.replacen("[sensors]\n", "[sensors]\ncurrent_noise_a = 0.3\n", 1);
    let path = dir.path().join("excitation.toml");
    std::fs::write(&path, text).map_err(|e| Error::Write { file: path.clone(), reason: e.to_string() })?;
    let log = dir.path().join("excitation.csv");
    let started = Instant::now();
    let scenario = Scenario::load_with(&path, crate::cli::registry())?;
    execute_scenario(scenario, &RunOptions { log: Some(log.clone()), ..RunOptions::default() })?;
    let experiment_s = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let logs = vec![MachineLog::load(&log, None)?];
    let read_s = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let mut found = identify(&model, s.payload_kg, &logs)?;
    let least_squares_s = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let mut twin = Scenario::load_with(&path, crate::cli::registry())?;
    let twin_model = prepare(&mut twin)?;
    found.refine(&twin_model, &twin, &logs)?;
    let refinement_s = started.elapsed().as_secs_f64();
    let refinement_simulations = found.refinement.as_ref().map_or(0, |r| r.simulations);
    Ok(IdentifyBench {
        log_s: logs[0].duration_s(),
        log_rows: logs[0].len(),
        design_s,
        experiment_s,
        read_s,
        least_squares_s,
        refinement_s,
        refinement_simulations,
        identify_s: least_squares_s + refinement_s,
        target_s: 60.0,
    })
}
