//! `delta-twin replay LOG --scenario FILE`: the digital shadow. The log's own inputs
//! drive the twin (`sim::replay`); this prints where the two part, per axis, draws it,
//! and records the twin with the logged machine as a ghost beside it.

use std::path::PathBuf;

use crate::cli::{by_name, print_json};
use crate::commands::run::RerunArgs;
use crate::plots::report::{time_series, Panel, Series};
use crate::recording::{self, GhostMachine, RerunObserver, RerunTarget};
use delta_twin_core::config::Scenario;
use delta_twin_core::machine_log::MachineLog;
use delta_twin_core::plant::{DeltaPlant, EncoderLocation};
use delta_twin_core::sim::{prepare, replay, Fanout, Frame, Observer, ReplayDrive, ReplayReport};
use delta_twin_core::{DeltaModel, Error, Result};
use plotters::style::RGBColor;

#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The machine log (CSV; docs/twin-your-machine.md).
    pub log: PathBuf,
    /// The twin to replay it on: model, `[plant]`, drivetrain, sensors, controller.
    #[arg(long, value_name = "FILE")]
    pub scenario: PathBuf,
    /// A sidecar with the log's header and `[columns]` mapping (a drive's own export).
    #[arg(long, value_name = "FILE.toml")]
    pub map: Option<PathBuf>,
    /// What drives the twin: the logged references through the scenario's controller
    /// (closed loop), or the logged voltages or currents (open loop).
    #[arg(long, value_name = "reference|voltage|current", default_value = "reference", value_parser = by_name::<ReplayDrive>)]
    pub drive: ReplayDrive,
    /// Write the figure of where the two part (DIR/replay.png and .svg).
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub recording: RerunArgs,
}

/// The twin's Rerun view with the logged machine beside it.
struct Shadow<'a> {
    live: RerunObserver,
    ghost: GhostMachine,
    logged: &'a [[f64; 3]],
    count: usize,
}

impl Observer for Shadow<'_> {
    fn observe(&mut self, model: &DeltaModel, plant: &dyn DeltaPlant, frame: &Frame) {
        self.live.observe(model, plant, frame);
        if let Some(theta) = self.logged.get(self.count) {
            self.ghost.observe(model, frame.t, theta);
        }
        self.count += 1;
    }
}

pub fn run(args: ReplayArgs) -> Result<()> {
    let log = MachineLog::load(&args.log, args.map.as_deref())?;
    let mut scenario = Scenario::load_with(&args.scenario, crate::cli::registry())?;
    let model = prepare(&mut scenario)?;
    let controller = scenario.compare.first().map(|c| c.as_str().to_string()).unwrap_or_default();
    let target = args.recording.target();
    let report = match &target {
        None => replay(&model, &scenario, &log, args.drive, &mut Fanout(Vec::new()))?,
        Some(t) => {
            let rec = recording::open(t, &format!("replay of {}", args.log.display()), &[controller.as_str()])?;
            if let Some(lamp) = &scenario.lamp {
                recording::log_lamp(&rec, &model, lamp)?;
            }
            let o = &scenario.outputs;
            let logged = log.encoder(EncoderLocation::Arm).or(log.encoder(EncoderLocation::Motor)).map_or(&[][..], |v| v.as_slice());
            let mut shadow = Shadow {
                live: RerunObserver::new(&rec, &controller, scenario.control.rate_hz, o.rerun_rate_hz, o.rerun_signals_rate_hz),
                ghost: GhostMachine::new(&rec, &controller, scenario.control.rate_hz, o.rerun_rate_hz),
                logged,
                count: 0,
            };
            let report = replay(&model, &scenario, &log, args.drive, &mut shadow)?;
            shadow.live.flush();
            if let Some(e) = shadow.live.error().or(shadow.ghost.error()) {
                return Err(Error::Runtime(format!("rerun logging failed: {e}")));
            }
            drop(shadow);
            recording::finish(rec, t)?;
            report
        }
    };
    if let Some(dir) = &args.plots {
        plot(dir, &report)?;
    }
    if args.json {
        print_json(&report);
    } else {
        print_report(&report);
        if let Some(dir) = &args.plots {
            println!("figure: {}", dir.join("replay.png").display());
        }
        if let Some(RerunTarget::Save(p)) = &target {
            println!("recording: {} (the logged machine is the grey ghost)", p.display());
        }
    }
    Ok(())
}

fn print_report(r: &ReplayReport) {
    let how = match r.drive {
        ReplayDrive::Reference => format!("closed loop: the logged references through `{}`", r.controller.as_deref().unwrap_or("?")),
        ReplayDrive::Voltage => "open loop: the logged voltages".into(),
        ReplayDrive::Current => "open loop: the logged currents".into(),
    };
    println!("replay of {} on {} ({how}), {} samples", r.log, r.scenario, r.samples);
    if let Some(s) = &r.stopped {
        println!("the twin stopped early: {s}");
    }
    println!("{:<24}{:>6}{:>14}{:>14}{:>12}{:>14}", "twin − machine", "axis", "rms", "max", "max at s", "parts at s");
    for p in &r.partings {
        for (i, a) in p.axes.iter().enumerate() {
            let parts = a.parts_at_s.map_or("never".to_string(), |t| format!("{t:.3}"));
            println!("{:<24}{:>6}{:>14.6}{:>14.6}{:>12.3}{:>14}", p.quantity, i + 1, a.rms, a.max, a.max_at_s, parts);
        }
        println!("{:<24}(parting: a difference above {:.6})", "", p.threshold);
    }
}

const AXES: [RGBColor; 3] = [RGBColor(214, 39, 40), RGBColor(31, 119, 180), RGBColor(44, 160, 44)];

/// One panel per compared quantity: twin − machine, per axis, over the log.
fn plot(dir: &std::path::Path, r: &ReplayReport) -> Result<()> {
    let panels: Vec<Panel> = r
        .partings
        .iter()
        .zip(&r.traces)
        .map(|(p, trace)| Panel {
            title: format!("{}: twin − machine", p.quantity),
            y_label: p.quantity.clone(),
            series: (0..3)
                .map(|i| Series {
                    name: format!("axis {} (rms {:.4})", i + 1, p.axes[i].rms),
                    color: AXES[i],
                    dashed: false,
                    points: trace.iter().map(|s| (s.t_s, s.twin[i] - s.logged[i])).collect(),
                })
                .collect(),
        })
        .collect();
    let end = r.traces.iter().flatten().map(|s| s.t_s).fold(0.0, f64::max).max(1e-3);
    time_series(dir, "replay", &format!("replay of {}", r.log), &panels, (0.0, end))
}
