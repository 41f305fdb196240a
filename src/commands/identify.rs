//! `delta-twin identify`: the twin of one machine.
//!
//! - `identify design SCENARIO --out FILE`: an excitation experiment as a scenario the
//!   machine (or the twin) runs and logs (`run --log`);
//! - `identify LOG… --scenario FILE --out machine.toml`: the `[plant]` keys the logs
//!   identify, with standard errors, correlations and what they cannot tell apart; the
//!   file is a machine a scenario loads (`machine = "machine.toml"`). `--validate LOG`
//!   replays a held-out log on the nominal and the identified twin.
//!
//! The work is in `study/identify`.

use std::path::{Path, PathBuf};

use crate::cli::print_json;
use crate::outputs::atomic::write_bytes;
use delta_twin_core::config::Scenario;
use delta_twin_core::machine_log::MachineLog;
use delta_twin_core::plant::{EncoderLocation, Engine};
use delta_twin_core::signals::TrajectorySpec;
use delta_twin_core::sim::{prepare, replay, Fanout, ReplayDrive};
use delta_twin_core::study::identify::{
    design, identify, over_plants, DesignLimits, ExperimentLength, Identification, KnownBias, RAPIER_BIASES,
};
use delta_twin_core::study::sweep::Spread;
use delta_twin_core::{Error, Result};

#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct IdentifyArgs {
    #[command(subcommand)]
    pub command: Option<IdentifyCommand>,
    /// The machine's logs (docs/twin-your-machine.md), from the designed experiment.
    pub logs: Vec<PathBuf>,
    /// The twin's scenario: the model, the known payload, the controller.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// A sidecar with the logs' header and column mapping (a drive's own export).
    #[arg(long, value_name = "FILE.toml")]
    pub map: Option<PathBuf>,
    /// Write the identified machine (default: out/identify/machine.toml).
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<PathBuf>,
    /// A held-out log to validate on: replayed on the nominal and the identified twin.
    #[arg(long, value_name = "LOG.csv")]
    pub validate: Option<PathBuf>,
    /// The scenario the held-out log was recorded under (its payload, disturbances,
    /// noise, trajectory); without it the experiment's own `--scenario` is used, and
    /// the output says so.
    #[arg(long, value_name = "FILE", requires = "validate")]
    pub validate_scenario: Option<PathBuf>,
    /// After the least squares, refine the mechanism's and the gears' keys by output
    /// error on simulations of the logs (the analytic engine; docs/twin-your-machine.md
    /// says when it helps and when it does not).
    #[arg(long)]
    pub refine: bool,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Subcommand)]
pub enum IdentifyCommand {
    /// Design the excitation experiment (Swevers et al. 1997) for a scenario's machine.
    Design {
        /// The scenario the experiment starts from (model, payload, controller, sensors).
        scenario: PathBuf,
        /// Where to write the experiment's scenario (default: out/identify/excitation.toml).
        #[arg(long, value_name = "FILE.toml")]
        out: Option<PathBuf>,
        /// Harmonics of the Fourier series.
        #[arg(long, default_value_t = 5)]
        harmonics: usize,
        /// Evaluations of the search.
        #[arg(long, default_value_t = 1500)]
        budget: usize,
        /// Whole periods of the Fourier series (2 s each): the viscous dampings' standard
        /// errors fall as their square root.
        #[arg(long, default_value_t = 32)]
        periods: u32,
        /// Rounds of slow sweeps (257 s each), where the shoulders turn at one to two
        /// Stribeck velocities: the Stribeck velocities' standard errors fall as their
        /// square root (docs/twin-your-machine.md, "How long").
        #[arg(long, default_value_t = 0)]
        slow_sweeps: u32,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        json: bool,
    },
    /// Identification over plants drawn from the experiment's [uncertainty]: identified
    /// against true, per key, with figures.
    Study(StudyArgs),
}

#[derive(Debug, clap::Args)]
pub struct StudyArgs {
    /// The experiment's scenario (from `identify design`), with an [uncertainty] table.
    scenario: PathBuf,
    #[arg(long, default_value_t = 20)]
    plants: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Parallel plants (default: the available cores). Results do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
    /// Write plant I as a plain scenario (DIR/plant_I.toml) that `run --log` and
    /// `identify` replay, and stop.
    #[arg(long, value_name = "I")]
    sample: Option<usize>,
    /// End each identification with the output-error refinement (as `identify --refine`).
    #[arg(long)]
    refine: bool,
    /// Output folder (default: out/identify/study).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    #[arg(long)]
    json: bool,
}

pub fn run(args: IdentifyArgs) -> Result<()> {
    match args.command {
        Some(IdentifyCommand::Design { scenario, out, harmonics, budget, periods, slow_sweeps, seed, json }) => {
            return run_design(&scenario, out, harmonics, ExperimentLength { periods, slow_sweeps }, budget, seed, json)
        }
        Some(IdentifyCommand::Study(study)) => return run_study(study),
        None => {}
    }
    let scenario_path = args.scenario.clone().ok_or_else(|| Error::Input("identify needs --scenario FILE (the twin's model)".into()))?;
    if args.logs.is_empty() {
        return Err(Error::Input("identify needs at least one machine log (or `identify design SCENARIO`)".into()));
    }
    let mut scenario = Scenario::load_with(&scenario_path, crate::cli::registry())?;
    let model = prepare(&mut scenario)?;
    let logs = args.logs.iter().map(|l| MachineLog::load(l, args.map.as_deref())).collect::<Result<Vec<_>>>()?;
    for log in &logs {
        // the experiment the scenario describes is what the log must cover, and follow
        if matches!(scenario.trajectory, TrajectorySpec::Excitation(_)) {
            log.check_covers(scenario.duration_s, &format!("the experiment of {}", scenario_path.display()))?;
        }
        log.check_experiment(&scenario.trajectory, &model.kinematics, &scenario_path)?;
    }
    // the held-out run's own scenario, read before the work so that a bad one costs nothing
    let held_out = match (&args.validate_scenario, &args.validate) {
        (Some(p), Some(v)) => {
            let mut s = Scenario::load_with(p, crate::cli::registry())?;
            let held_model = prepare(&mut s)?;
            MachineLog::load(v, args.map.as_deref())?.check_experiment(&s.trajectory, &held_model.kinematics, p)?;
            Some((p.clone(), s))
        }
        _ => None,
    };
    let started = std::time::Instant::now();
    let mut found = identify(&model, scenario.payload_kg, &logs)?;
    if args.refine {
        found.refine(&model, &scenario, &logs)?;
    }
    let identify_s = started.elapsed().as_secs_f64();
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out/identify/machine.toml"));
    let sources: Vec<String> = args.logs.iter().map(|l| l.display().to_string()).collect();
    let file = found.machine_file();
    let header = format!(
        "# Identified by `delta-twin identify {} --scenario {}`.\n\
         # A scenario takes this machine as its true plant with machine = \"<this file>\".\n",
        sources.join(" "),
        scenario_path.display()
    );
    write_bytes(&out, file.to_toml(&header).as_bytes())?;
    let validation = match &args.validate {
        Some(v) => {
            let (under, under_path) = match &held_out {
                Some((p, s)) => (s, p.as_path()),
                None => {
                    eprintln!(
                        "note: validating {} under the experiment's scenario {}; give the scenario it was recorded under \
                         with --validate-scenario FILE",
                        v.display(),
                        scenario_path.display()
                    );
                    (&scenario, scenario_path.as_path())
                }
            };
            Some(validate(under, under_path, &out, v, args.map.as_deref())?)
        }
        None => None,
    };
    // the twin's own log on rapier carries the solver's dissipation
    let biases: &[KnownBias] = if scenario.physics.engine == Engine::Rapier { RAPIER_BIASES } else { &[] };
    if args.json {
        print_json(&serde_json::json!({
            "identification": found,
            "identify_s": identify_s,
            "out": out,
            "validation": validation,
            "known_biases": biases,
        }));
    } else {
        print_identification(&found, identify_s);
        for b in biases {
            println!("note: {}", b.note());
        }
        if let Some(v) = &validation {
            println!(
                "validation on {} under {}: free-run RMS (motor encoder, mean of the axes) nominal {:.5}°, identified {:.5}° ({:.1}× smaller)",
                v.log,
                v.scenario,
                v.nominal_rms_deg,
                v.identified_rms_deg,
                v.nominal_rms_deg / v.identified_rms_deg
            );
        }
        println!("wrote {}", out.display());
    }
    Ok(())
}

#[derive(Debug, serde::Serialize)]
pub struct Validation {
    pub log: String,
    /// The scenario the log was replayed under.
    pub scenario: String,
    pub nominal_rms_deg: f64,
    pub identified_rms_deg: f64,
}

/// The held-out log replayed (closed loop, free run, driven by its own references) under
/// `scenario` (read from `scenario_path`) on its nominal plant and on the identified
/// machine: the mean over the axes of the motor encoder's RMS parting.
pub fn validate(scenario: &Scenario, scenario_path: &Path, machine: &Path, log_path: &Path, map: Option<&Path>) -> Result<Validation> {
    let log = MachineLog::load(log_path, map)?;
    let rms = |s: &Scenario| -> Result<f64> {
        let mut s = s.clone();
        let model = prepare(&mut s)?;
        let r = replay(&model, &s, &log, ReplayDrive::Reference, &mut Fanout(Vec::new()))?;
        let p = r
            .partings
            .iter()
            .find(|p| p.quantity.starts_with("motor"))
            .ok_or_else(|| log.lacks("motor_counts_1", "validation compares the motor encoders"))?;
        Ok(p.axes.iter().map(|a| a.rms).sum::<f64>() / 3.0)
    };
    let mut nominal = scenario.clone();
    nominal.machine = None;
    nominal.plant = delta_twin_core::plant::PlantSection::default();
    nominal.sensors.encoders = vec![EncoderLocation::Motor];
    let mut identified = nominal.clone();
    identified.machine = Some(std::fs::canonicalize(machine).unwrap_or_else(|_| machine.to_path_buf()));
    identified.apply_machine()?;
    Ok(Validation {
        log: log_path.display().to_string(),
        scenario: scenario_path.display().to_string(),
        nominal_rms_deg: rms(&nominal)?,
        identified_rms_deg: rms(&identified)?,
    })
}

fn print_identification(f: &Identification, seconds: f64) {
    println!("identified from {} samples in {seconds:.1} s", f.samples);
    println!("{:<28}{:>6}{:>14}{:>14}", "key", "arm", "value", "std error");
    for e in &f.estimates {
        let arm = e.arm.map_or("-".to_string(), |a| a.to_string());
        println!("{:<28}{:>6}{:>14.5}{:>14.5}", e.key, arm, e.value, e.std_error);
    }
    for (stage, rms, condition) in &f.residuals {
        println!("residual {stage}: rms {rms:.5}, condition {condition:.1}");
    }
    for c in &f.correlated {
        println!("hard to tell apart: {} and {} (correlation {:.3})", c.a, c.b, c.correlation);
    }
    for n in &f.not_identified {
        println!("not identified: {n}");
    }
    if !f.held.is_empty() {
        let names: Vec<String> = f.held.iter().map(|h| h.name()).collect();
        println!("held at nominal (the machine file's [held_nominal]): {}", names.join(", "));
    }
    if let Some(r) = &f.refinement {
        println!(
            "output-error refinement: cost {:.3} -> {:.3} (each output in units of its noise), {} simulations, {}",
            r.start_cost, r.cost, r.simulations, r.termination
        );
        if let Some(c) = &r.rapier {
            println!("  checked on rapier: cost {:.3} -> {:.3}", c.start_cost, c.refined_cost);
        }
        println!("  {}", if r.kept { "kept the refined values" } else { "kept the least squares' values" });
        for v in &r.refined {
            let arm = v.arm.map_or("-".to_string(), |a| a.to_string());
            println!("  {:<26}{:>4}{:>12.5} -> {:>9.5} ± {:.5}", v.key, arm, v.start, v.value, v.std_error);
        }
    }
}

fn run_design(
    scenario_path: &Path,
    out: Option<PathBuf>,
    harmonics: usize,
    length: ExperimentLength,
    budget: usize,
    seed: u64,
    json: bool,
) -> Result<()> {
    let mut scenario = Scenario::load_with(scenario_path, crate::cli::registry())?;
    let model = prepare(&mut scenario)?;
    if !(1..=10).contains(&harmonics) {
        return Err(Error::Input(format!("--harmonics {harmonics}: give 1 to 10")));
    }
    let d = design(&model, scenario.payload_kg, harmonics, length, &DesignLimits::for_scenario(&scenario), budget, seed)?;
    let out = out.unwrap_or_else(|| PathBuf::from("out/identify/excitation.toml"));
    let dir = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::Write { file: out.clone(), reason: e.to_string() })?;
    let text = delta_twin_core::config::excitation_scenario(scenario_path, &d.spec, dir)?;
    write_bytes(&out, text.as_bytes())?;
    if json {
        print_json(&serde_json::json!({ "design": d, "out": out, "duration_s": d.spec.duration_s() }));
    } else {
        println!(
            "excitation: {} harmonics of {} Hz over {} periods, then reversals and sweeps ({} rounds slow); {:.1} s in all",
            harmonics,
            d.spec.base_frequency_hz,
            d.spec.periods,
            length.slow_sweeps,
            d.spec.duration_s()
        );
        println!(
            "regressor condition number {:.1} (start {:.1}), peak joint speed {:.3} rad/s, peak torque {:.2} N m",
            d.condition, d.start_condition, d.peak_rate_rad_s, d.peak_torque_nm
        );
        println!("wrote {}: run it with `delta-twin run {} --log LOG.csv`, or on the machine", out.display(), out.display());
    }
    Ok(())
}

fn run_study(args: StudyArgs) -> Result<()> {
    let StudyArgs { scenario, plants, seed, jobs, sample, refine, out, json } = args;
    let path = scenario.as_path();
    if plants == 0 {
        return Err(Error::Input("--plants must be at least 1".into()));
    }
    let spread = Spread::load_with(path, crate::cli::registry())?;
    let out = out.unwrap_or_else(|| PathBuf::from("out/identify/study"));
    std::fs::create_dir_all(&out).map_err(|e| Error::Write { file: out.clone(), reason: e.to_string() })?;
    if let Some(i) = sample {
        if i >= plants {
            return Err(Error::Input(format!("--sample {i}: the study has plants 0 to {}", plants - 1)));
        }
        let sampler = delta_twin_core::study::sampling::Sampler::new(
            delta_twin_core::study::sampling::Method::Lhs,
            seed,
            plants,
            spread.dimensions.len(),
        );
        let (one, _) = spread.sample_scenario(seed, &sampler, i);
        let file = out.join(format!("plant_{i}.toml"));
        let header = format!("# plant {i} of `delta-twin identify study {} --plants {plants} --seed {seed}`\n", path.display());
        write_bytes(&file, format!("{header}{}", spread.sample_document(&one)?).as_bytes())?;
        println!("wrote {}", file.display());
        return Ok(());
    }
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let started = std::time::Instant::now();
    let study = over_plants(&spread, plants, seed, jobs, refine, crate::interrupt::token())?;
    let wall_s = started.elapsed().as_secs_f64();
    write_bytes(&out.join("study.json"), serde_json::to_string_pretty(&study).expect("a study serializes").as_bytes())?;
    crate::plots::study::box_plots(
        &out,
        "identify_study",
        &format!("{plants} plants of {}: identified − true", path.display()),
        &panels(&study),
    )?;
    if json {
        print_json(&serde_json::json!({ "study": study, "wall_s": wall_s, "out": out }));
    } else {
        let failed = study.plants.iter().filter(|p| p.error.is_some()).count();
        println!(
            "identify study: {} plants ({failed} failed) of {} in {wall_s:.1} s, drawn over {}",
            study.plants.len(),
            path.display(),
            study.dimensions.join(", ")
        );
        println!("{:<28}{:>5}{:>16}{:>16}{:>18}", "key", "arm", "median |error|", "max |error|", "within 3 σ (share)");
        for k in &study.keys {
            let within = k.sigmas.iter().filter(|s| s.abs() <= 3.0).count() as f64 / k.sigmas.len().max(1) as f64;
            let arm = k.arm.map_or("-".into(), |a| a.to_string());
            println!("{:<28}{:>5}{:>16.4}{:>16.4}{:>18.2}", k.key, arm, k.median_abs, k.max_abs, within);
        }
        println!("wrote {} and identify_study.png", out.join("study.json").display());
    }
    if study.partial {
        return Err(Error::Cancelled("the study stopped early; the plants done so far are written".into()));
    }
    Ok(())
}

/// One box panel per key: its error per arm, in % of the nominal for scales, in g for the
/// payload, in g m² for the rods' inertia (10 % of the URDF's 9.4 g m² marked).
fn panels(study: &delta_twin_core::study::identify::IdentifyStudy) -> Vec<crate::plots::study::BoxPanel> {
    let mut out: Vec<crate::plots::study::BoxPanel> = Vec::new();
    for k in &study.keys {
        let (unit, scale, tolerance) = match k.key.as_str() {
            "unknown_payload_kg" => ("g", 1000.0, 100.0),
            delta_twin_core::study::identify::ROD_INERTIA_KEY => ("g m²", 1000.0, 0.94),
            _ => ("% of nominal", 100.0, 10.0),
        };
        let metric = format!("{} ({unit})", k.key);
        let group = (k.arm.map_or("all".to_string(), |a| format!("arm {a}")), k.errors.iter().map(|e| e * scale).collect());
        match out.iter_mut().find(|p| p.metric == metric) {
            Some(p) => p.groups.push(group),
            None => out.push(crate::plots::study::BoxPanel { metric, limits: vec![-tolerance, tolerance], groups: vec![group] }),
        }
    }
    out
}
