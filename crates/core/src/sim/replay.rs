//! The digital shadow: a machine's log drives the twin with the log's own inputs, and
//! the twin's encoders are set beside the log's to show where the two part.
//!
//! - **Reference** (closed loop): the logged references, through the scenario's
//!   controller, as the machine's drives ran them.
//! - **Voltage** / **Current** (open loop): the logged voltages through the drive
//!   model, or the logged currents held by an ideal current loop, with no controller.
//!
//! The scenario is the plant: its model, `[plant]`, drivetrain, sensors and
//! disturbances. A replay of a log the twin wrote, against the scenario that wrote it,
//! is the same run: every input reaches the loop with the bits it had, so it agrees to
//! the bit (`tests/replay.rs`).

use nalgebra::Vector3;
use serde::Serialize;

use super::closed_loop::{ClosedLoop, DriveMode};
use super::frame::{Frame, Observer};
use crate::config::Scenario;
use crate::error::{Error, Result};
use crate::machine_log::{columns, MachineLog};
use crate::model::DeltaModel;
use crate::plant::EncoderLocation;
use crate::signals::{JointTargets, ReferenceSample};

/// What drives the twin in a replay.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReplayDrive {
    /// The logged references through the scenario's controller (closed loop).
    Reference,
    /// The logged voltages through the drive model (open loop).
    Voltage,
    /// The logged currents, held by the drives' current loops (open loop).
    Current,
}

/// Where the twin and the machine part on one axis, over the whole log.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct AxisParting {
    pub rms: f64,
    pub max: f64,
    /// When the largest difference was (s).
    pub max_at_s: f64,
    /// The first time the difference passed the threshold (s); None if it never did.
    pub parts_at_s: Option<f64>,
}

/// The difference of one logged quantity, per axis.
#[derive(Debug, Clone, Serialize)]
pub struct Parting {
    /// What is compared, with its unit ("motor encoder (deg)").
    pub quantity: String,
    /// The difference that counts as parting (same unit).
    pub threshold: f64,
    pub axes: [AxisParting; 3],
}

/// One sample of the comparison: the log's value and the twin's, per axis.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ReplaySample {
    pub t_s: f64,
    pub logged: [f64; 3],
    pub twin: [f64; 3],
}

#[derive(Debug, Clone, Serialize)]
pub struct ReplayReport {
    pub log: String,
    pub scenario: String,
    pub drive: ReplayDrive,
    pub controller: Option<String>,
    pub samples: usize,
    /// Set when the twin stopped before the log's end (its watchdog, the lamp).
    pub stopped: Option<String>,
    pub partings: Vec<Parting>,
    /// Per parting, its samples (for figures); not in the JSON.
    #[serde(skip)]
    pub traces: Vec<Vec<ReplaySample>>,
}

/// Two encoders' counts apart (at the motor encoder's resolution) count as parting; so
/// does 5 % of the drive's continuous current.
const PARTING_COUNTS: f64 = 2.0;
const PARTING_CURRENT_SHARE: f64 = 0.05;

/// Replays `log` on the twin the scenario `s` describes (its model `model`), calling
/// `observer` with the twin's frames.
pub fn replay(model: &DeltaModel, s: &Scenario, log: &MachineLog, drive: ReplayDrive, observer: &mut dyn Observer) -> Result<ReplayReport> {
    let rate = s.control.rate_hz;
    if (rate / log.header.sample_rate_hz - 1.0).abs() > 1e-9 {
        return Err(Error::Scenario {
            file: s.source.clone(),
            location: String::new(),
            key: "control.rate_hz".into(),
            reason: format!(
                "is {rate} Hz, but the log {} was sampled at {} Hz: a replay runs at the log's rate",
                log.source.display(),
                log.header.sample_rate_hz
            ),
        });
    }
    let need = |c: &str, what: &str| log.lacks(&columns::axes(c)[0], &format!("a replay from the {what} needs them"));
    let voltages = match drive {
        ReplayDrive::Voltage => Some(log.voltage_v.as_ref().ok_or_else(|| need(columns::VOLTAGE, "voltages"))?),
        _ => None,
    };
    let currents = match drive {
        ReplayDrive::Current => Some(log.current_a.as_ref().ok_or_else(|| need(columns::CURRENT, "currents"))?),
        _ => None,
    };
    if drive == ReplayDrive::Reference && log.reference.is_none() {
        return Err(need(columns::REFERENCE, "references"));
    }
    let controller = s.compare.first().map(|c| c.as_str().to_string()).unwrap_or_else(|| "pid".into());
    let mut closed = ClosedLoop::new(model, s, &controller)?;
    let kin = &model.kinematics;
    let home = kin.ik(&kin.home).unwrap_or([0.0; 3]);
    let dt = closed.control_dt();
    let targets = LoggedTargets::of(log, model, home);

    // what is compared: every encoder both carry, and the currents unless they are the input
    let fitted = s.sensors.fitted();
    let actuators = &model.mechanism.actuators;
    let mut compared: Vec<(Parting, Quantity)> = Vec::new();
    for location in [EncoderLocation::Motor, EncoderLocation::Arm] {
        if let (Some(_), true) = (log.encoder(location), fitted.contains(&location)) {
            let per_count = location.rad_per_count(actuators);
            let threshold = PARTING_COUNTS * per_count.iter().cloned().fold(0.0, f64::max).to_degrees();
            let name = if location == EncoderLocation::Motor { "motor encoder (deg)" } else { "arm encoder (deg)" };
            compared.push((Parting { quantity: name.into(), threshold, axes: Default::default() }, Quantity::Encoder(location)));
        }
    }
    if let (Some(_), false) = (&log.current_a, drive == ReplayDrive::Current) {
        let continuous = actuators.iter().map(|a| a.motor.nominal_current_a.min(a.drive.continuous_current_a)).fold(0.0, f64::max);
        compared.push((
            Parting { quantity: "current (A)".into(), threshold: PARTING_CURRENT_SHARE * continuous, axes: Default::default() },
            Quantity::Current,
        ));
    }
    let mut traces: Vec<Vec<ReplaySample>> = vec![Vec::with_capacity(log.len()); compared.len()];
    let mut stopped = None;
    for k in 0..log.len() {
        let t = k as f64 * dt;
        let (r, jr, jet) = targets.at(k, s);
        let mode = match (voltages, currents) {
            (Some(v), _) => DriveMode::External(v[k]),
            // a sample's current is where the last interval ended; the next one is where this one ends
            (_, Some(c)) => DriveMode::Current(c[(k + 1).min(log.len() - 1)]),
            _ => DriveMode::Servo,
        };
        let frame = closed.sample_targets(t, &r, jr, jet, mode)?;
        observer.observe(model, closed.session().plant(), &frame);
        for ((_, q), trace) in compared.iter().zip(&mut traces) {
            if let Some((logged, twin)) = q.pair(log, &frame, k) {
                trace.push(ReplaySample { t_s: t, logged, twin });
            }
        }
        if let Some(fault) = closed.fault(&frame) {
            stopped = Some(fault.text);
            break;
        }
        if k + 1 < log.len() {
            closed.advance(t)?;
        }
    }
    let partings = compared.into_iter().zip(&traces).map(|((p, _), trace)| p.measured(trace)).collect();
    Ok(ReplayReport {
        log: log.source.display().to_string(),
        scenario: s.source.display().to_string(),
        drive,
        controller: (drive == ReplayDrive::Reference).then_some(controller),
        samples: traces.first().map_or(0, Vec::len),
        stopped,
        partings,
        traces,
    })
}

/// A compared quantity.
#[derive(Debug, Clone, Copy)]
enum Quantity {
    Encoder(EncoderLocation),
    Current,
}

impl Quantity {
    /// (logged, twin) at sample `k`, in the parting's unit.
    fn pair(&self, log: &MachineLog, frame: &Frame, k: usize) -> Option<([f64; 3], [f64; 3])> {
        match self {
            Quantity::Encoder(l) => {
                let logged = log.encoder(*l)?[k];
                let twin = frame.encoders.at(*l)?;
                Some((logged.map(f64::to_degrees), twin.map(f64::to_degrees)))
            }
            Quantity::Current => Some((log.current_a.as_ref()?[k], frame.current)),
        }
    }
}

impl Parting {
    fn measured(mut self, trace: &[ReplaySample]) -> Parting {
        for i in 0..3 {
            let a = &mut self.axes[i];
            let mut sum = 0.0;
            for s in trace {
                let d = (s.twin[i] - s.logged[i]).abs();
                sum += d * d;
                if d > a.max {
                    (a.max, a.max_at_s) = (d, s.t_s);
                }
                if a.parts_at_s.is_none() && d > self.threshold {
                    a.parts_at_s = Some(s.t_s);
                }
            }
            a.rms = (sum / trace.len().max(1) as f64).sqrt();
        }
        self
    }
}

/// The references a log gives the loop at each sample: its own (the reader derives
/// missing rates), the work reference by FK where the log has none.
struct LoggedTargets {
    joint: Vec<JointTargets>,
    work: Vec<ReferenceSample>,
    jet: Option<Vec<bool>>,
}

impl LoggedTargets {
    fn of(log: &MachineLog, model: &DeltaModel, home: [f64; 3]) -> Self {
        let n = log.len();
        let kin = &model.kinematics;
        let joint: Vec<JointTargets> = match &log.reference {
            None => vec![JointTargets { theta: home, rate: [0.0; 3], acceleration: [0.0; 3] }; n],
            Some(r) => (0..n).map(|k| JointTargets { theta: r.theta[k], rate: r.rate[k], acceleration: r.acceleration[k] }).collect(),
        };
        let work = match &log.work_reference {
            Some(w) => w.clone(),
            None => joint
                .iter()
                .map(|j| {
                    let Ok(base) = kin.fk(&j.theta) else {
                        return ReferenceSample { position: Vector3::zeros(), velocity: Vector3::zeros(), acceleration: Vector3::zeros() };
                    };
                    let v = kin.jacobian(&j.theta, &base).map_or(Vector3::zeros(), |jac| jac * Vector3::from(j.rate));
                    ReferenceSample { position: kin.base_to_work(base), velocity: v, acceleration: Vector3::zeros() }
                })
                .collect(),
        };
        LoggedTargets { joint, work, jet: log.jet.clone() }
    }

    fn at(&self, k: usize, s: &Scenario) -> (ReferenceSample, JointTargets, bool) {
        let r = self.work[k];
        let jet = match &self.jet {
            Some(j) => j[k],
            None => s.lamp.as_ref().is_some_and(|l| l.is_below(&r.position)),
        };
        (r, self.joint[k], jet)
    }
}
