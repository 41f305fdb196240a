//! The report's drivetrain section: the paper's experiments on the ideal drivetrain
//! (rigid, play-free, smoothed Coulomb friction: the twin before the drivetrain), on
//! the catalogue drivetrain with the motor-side encoder (the machine as built, the
//! default) and with the arm-side encoder; then the cleaning jet's load reversal
//! (`jet_reversal.toml`) with both encoders, and its figure. Figures on the physics
//! platform, the worst axis or joint.

use std::fmt::Write as _;
use std::path::Path;

use super::run::{execute_scenario, RunOptions, Runs};
use crate::cli::default_scenario;
use crate::plots::report::{time_series, Panel, Series, FUZZY, PID};
use delta_twin_core::config::Scenario;
use delta_twin_core::plant::{DrivetrainModel, EncoderLocation};
use delta_twin_core::sim::metrics::{AxisMetrics, RunMetrics};
use delta_twin_core::sim::Frame;
use delta_twin_core::Result;

/// How the machine is set up for one column of the comparison.
#[derive(Debug, Clone, Copy)]
enum Setup {
    Ideal,
    Motor,
    Arm,
}

impl Setup {
    const ALL: [Setup; 3] = [Setup::Ideal, Setup::Motor, Setup::Arm];

    fn label(self) -> &'static str {
        match self {
            Setup::Ideal => "ideal drivetrain",
            Setup::Motor => "catalogue, motor encoder",
            Setup::Arm => "catalogue, arm encoder",
        }
    }

    fn apply(self, mut s: Scenario) -> Scenario {
        match self {
            Setup::Ideal => s.plant.drivetrain = DrivetrainModel::Ideal,
            Setup::Motor => s.sensors.encoder_location = EncoderLocation::Motor,
            Setup::Arm => s.sensors.encoder_location = EncoderLocation::Arm,
        }
        s
    }
}

fn load(name: &str) -> Result<Scenario> {
    Scenario::load_with(&default_scenario().with_file_name(name), crate::cli::registry())
}

fn worst(m: &RunMetrics, pick: fn(&AxisMetrics) -> Option<f64>) -> Option<f64> {
    m.physics_axes.values().filter_map(pick).map(f64::abs).fold(None, |w, v| Some(w.map_or(v, |w: f64| w.max(v))))
}

fn cell(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |x| format!("{x:.digits$}"))
}

/// The worst joint's gear load against its gearhead's ratings: peak (× intermittent),
/// RMS (× continuous).
fn gear_load(m: &RunMetrics) -> String {
    let worst = |pick: fn(&delta_twin_core::sim::metrics::JointMetrics) -> f64| m.joints.iter().map(pick).fold(0.0, f64::max);
    format!(
        "{:.1} | {:.2} | {:.2} | {:.2}",
        worst(|j| j.peak_gear_torque_nm),
        worst(|j| j.gear_peak_over_intermittent.unwrap_or(f64::NAN)),
        worst(|j| j.rms_gear_torque_nm),
        worst(|j| j.gear_rms_over_continuous.unwrap_or(f64::NAN))
    )
}

fn chatter(m: &RunMetrics) -> f64 {
    m.joints.iter().map(|j| j.voltage_step_rms_v).fold(0.0, f64::max)
}

/// Every controller of `name` on every setup: (setup, runs).
fn on_every_setup(name: &str, keep_frames: bool) -> Result<Vec<(Setup, Runs)>> {
    let options = RunOptions { keep_frames, ..RunOptions::default() };
    Setup::ALL.iter().map(|&setup| Ok((setup, execute_scenario(setup.apply(load(name)?), &options)?))).collect()
}

fn table(runs: &[(Setup, Runs)], header: &str, row: fn(&RunMetrics) -> String) -> String {
    let mut s = format!("| controller | machine | {header} |\n|---|---|{}\n", "---|".repeat(header.matches('|').count() + 1));
    for controller in ["pid", "fuzzy_pid"] {
        for (setup, r) in runs {
            if let Some(c) = r.report.results.iter().find(|c| c.controller == controller) {
                let _ = writeln!(s, "| {controller} | {} | {} |", setup.label(), row(&c.metrics));
            }
        }
    }
    s
}

/// The mean of `pick` over the frames in [t0, t1).
fn mean(frames: &[Frame], t0: f64, t1: f64, pick: fn(&Frame) -> f64) -> f64 {
    let w: Vec<f64> = frames.iter().filter(|f| f.t >= t0 && f.t < t1).map(pick).collect();
    w.iter().sum::<f64>() / w.len().max(1) as f64
}

/// The largest peak-to-peak of the platform's position on any axis over [t0, t1) (mm).
fn hunting_mm(frames: &[Frame], t0: f64, t1: f64) -> f64 {
    let w: Vec<&Frame> = frames.iter().filter(|f| f.t >= t0 && f.t < t1).collect();
    (0..3)
        .map(|a| {
            let (lo, hi) =
                w.iter().map(|f| f.physics_position[a]).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
            (hi - lo) * 1e3
        })
        .fold(0.0, f64::max)
}

pub fn section(dir: &Path) -> Result<String> {
    let mut s = String::from(
        "\n## The drivetrain as built\n\nThe paper's experiments on the ideal drivetrain (the twin before the drivetrain), on the catalogue \
drivetrain with the HEDL 5540 on the motor shaft (the default) and with the arm-side AksIM-2 (docs/drivetrain.md). Physics platform, worst axis; \
chatter is the largest RMS change of a joint's voltage command from one control sample to the next.\n\n### Step\n\n",
    );
    let step = on_every_setup("paper_step.toml", false)?;
    s += &table(&step, "overshoot (mm) | settling (s) | steady-state error (mm) | chatter (V)", |m| {
        format!(
            "{} | {} | {} | {:.4}",
            cell(worst(m, |a| a.overshoot_mm), 3),
            cell(worst(m, |a| a.settling_time_s), 3),
            cell(worst(m, |a| a.steady_state_error_mm), 4),
            chatter(m)
        )
    });
    s += "\n### Load torque at 3 s\n\n";
    let dist = on_every_setup("paper_disturbance.toml", false)?;
    s += &table(&dist, "peak deviation (mm) | recovery (s) | chatter (V)", |m| {
        let never = m.physics_axes.values().any(|a| a.recovery_time_s.is_none());
        let recovery = if never { "not within the run".into() } else { cell(worst(m, |a| a.recovery_time_s), 3) };
        format!("{} | {recovery} | {:.4}", cell(worst(m, |a| a.peak_deviation_mm), 3), chatter(m))
    });
    s += "\n### Sine tracking\n\n";
    let sine = on_every_setup("paper_sine.toml", false)?;
    s += &table(&sine, "RMS error (mm) | max error (mm) | chatter (V)", |m| {
        format!("{} | {} | {:.4}", cell(worst(m, |a| a.rms_error_mm), 4), cell(worst(m, |a| a.max_error_mm), 4), chatter(m))
    });

    s += "\n### The gear's load\n\nThe torque the GP 42 C passes to the arm, worst joint, against the catalogue's ratings in the URDF \
(15 N m continuous, 22.5 N m intermittent): above 1 the gearhead is driven past its rating (docs/drivetrain.md).\n\n";
    for (name, runs) in [("step", &step), ("load torque", &dist), ("sine", &sine)] {
        let _ = writeln!(s, "**{name}**\n");
        s += &table(runs, "peak gear torque (N m) | × intermittent | RMS gear torque (N m) | × continuous", gear_load);
        s += "\n";
    }

    // the jet: the play crossed where the load reverses, seen or not
    let options = RunOptions { keep_frames: true, ..RunOptions::default() };
    let jet: Vec<(Setup, Runs)> = [Setup::Motor, Setup::Arm]
        .iter()
        .map(|&k| Ok((k, execute_scenario(k.apply(load("jet_reversal.toml")?), &options)?)))
        .collect::<Result<_>>()?;
    let z = |f: &Frame| f.physics_position[2] * 1e3;
    let fk_z = |f: &Frame| f.fk_position[2] * 1e3;
    let _ = writeln!(
        s,
        "\n### The cleaning jet reverses the load (`jet_reversal.toml`)\n\nA 29.6 N jet (size 4.0 tip at 138 bar) for 1 s over the lamp, from 1.2 s: \
the platform's rise under it (mean over 2.0–2.2 s less 1.1–1.2 s), on the physics and as FK of the encoders sees it, and the largest \
peak-to-peak of the platform's position on any axis once the jet has been on for 0.5 s (1.7–2.2 s).\n\n| controller | encoder | rise, physics (mm) | rise, seen (mm) | peak-to-peak under the jet (mm) |\n|---|---|---|---|---|"
    );
    let mut panels = Vec::new();
    for (setup, r) in &jet {
        for (controller, color) in [("pid", PID), ("fuzzy_pid", FUZZY)] {
            let f = r.frames(controller);
            let rise = |pick: fn(&Frame) -> f64| mean(f, 2.0, 2.2, pick) - mean(f, 1.1, 1.2, pick);
            let _ =
                writeln!(s, "| {controller} | {} | {:.3} | {:.3} | {:.3} |", setup.label(), rise(z), rise(fk_z), hunting_mm(f, 1.7, 2.2));
            let points =
                |pick: fn(&Frame) -> f64| -> Vec<(f64, f64)> { f.iter().map(|fr| (fr.t, pick(fr) - fr.reference[2] * 1e3)).collect() };
            panels.push((setup.label(), controller, color, points(z), points(fk_z)));
        }
    }
    let figure: Vec<Panel> = Setup::ALL[1..]
        .iter()
        .map(|setup| Panel {
            title: format!("z error, {} (solid: physics, dashed: FK of the encoders)", setup.label()),
            y_label: "z − reference (mm)".into(),
            series: panels
                .iter()
                .filter(|p| p.0 == setup.label())
                .flat_map(|(_, c, color, phys, seen)| {
                    [
                        Series { name: format!("{c}, physics"), color: *color, dashed: false, points: phys.clone() },
                        Series { name: format!("{c}, seen"), color: *color, dashed: true, points: seen.clone() },
                    ]
                })
                .collect(),
        })
        .collect();
    time_series(dir, "jet_reversal", "The cleaning jet lifts the platform across the play (jet_reversal.toml)", &figure, (0.6, 2.6))?;
    s += "\n![jet reversal](jet_reversal.png)\n";
    Ok(s)
}
