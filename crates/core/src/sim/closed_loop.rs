//! The closed loop, as explicit wiring of blocks (the paper's Fig. 2):
//!
//! reference (work frame) → IK → joint references → per-joint controller (+ feedforward)
//! → motor voltage → DC motor → joint torque (+ load disturbance) → physics
//! → encoders → controller, and FK of the encoder angles → metrics/telemetry.
//!
//! The controller runs at the control rate; the plant session (motors, physics,
//! encoders, watchdog) steps at the physics rate with the voltage held in between.
//!
//! `ClosedLoop` is that wiring as one block stepped sample by sample: `sample` reads the
//! sensors and runs the controller against a reference source, `advance` steps the plant.
//! `run` drives it from a scenario's trajectory (or its motion program, through an axes
//! group); `serve` drives the same block from the commands of a PLC.

use nalgebra::Vector3;
use serde::Serialize;

use super::cancel::{self, CancelToken};
use super::frame::Signals;
use super::frame::{Frame, Observer};
use crate::config::Scenario;
use crate::control::{
    BacklashCompensation, BuildContext, ControlInput, DriveReport, EncoderSetup, FeedforwardModel, RestState, TorqueFeedforward,
    VoltageFeedforward,
};
use crate::error::{Error, Result};
use crate::model::DeltaModel;
use crate::motion::{ErrorId, GroupSettings, ProgramPlayer};
use crate::plant::{Drive, EncoderLocation, LampClearance, PlantInputs, PlantSession};
use crate::signals::disturbance;
use crate::signals::{JointReference, JointTargets, ReferenceSample, ReferenceSource};

#[derive(Debug, Clone, Serialize)]
pub struct RunOutcome {
    pub controller: String,
    pub physics_steps: u64,
    pub wall_s: f64,
    /// Wall time inside the physics step (the rest is control, motors, sensors, telemetry).
    pub physics_wall_s: f64,
    /// Set when the run stopped early (watchdog, lamp contact, or a cancellation).
    pub aborted: Option<String>,
    /// True when the stop was the caller's cancellation.
    pub cancelled: bool,
    /// The time of the last control sample (s): the duration, or less when stopped early.
    pub simulated_s: f64,
}

/// The closed loop of one controller on one plant session, sample by sample.
pub struct ClosedLoop<'a> {
    model: &'a DeltaModel,
    s: &'a Scenario,
    session: PlantSession,
    ctrl: Box<dyn crate::control::Controller>,
    feedforward: Vec<VoltageFeedforward>,
    reference: JointReference<'a>,
    lamp: Option<LampClearance>,
    torque_ff: TorqueFeedforward,
    compensation: Option<(BacklashCompensation, TorqueFeedforward)>,
    shared_feedforward: bool,
    previous_reading: Option<[f64; 3]>,
    /// What the next `advance` applies: the held voltage (or the brake's torques) and the disturbances.
    inputs: PlantInputs,
    /// The arms' angles where the holding brakes caught them (while the drives are off).
    braked_at: Option<[f64; 3]>,
    dt_c: f64,
    h: f64,
}

/// Who drives the motors at a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriveMode {
    /// The scenario's controller closes the servo loops (the drives of the machine).
    Servo,
    /// Voltages from a controller outside the twin (on the wire), held to the next sample.
    External([f64; 3]),
    /// Currents (A) a drive in current mode holds to the next sample (a log's, replayed).
    Current([f64; 3]),
    /// The drives are off; the holding brakes hold the arms.
    Off,
}

/// What stopped a loop: the lamp touched, or the plant's fault.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopFault {
    pub id: ErrorId,
    pub text: String,
}

impl<'a> ClosedLoop<'a> {
    /// The loop of controller `name` at rest at home, the motors holding.
    pub fn new(model: &'a DeltaModel, s: &'a Scenario, name: &str) -> Result<Self> {
        let kin = &model.kinematics;
        // the truth: the session's physics, motors and encoders; the controller keeps `model`
        super::runner::check_plant(model, s)?;
        let session = PlantSession::new(model, &s.plant_settings());
        let feedforward: Vec<VoltageFeedforward> = model.mechanism.actuators.iter().map(VoltageFeedforward::new).collect();
        let dt_c = s.control_dt();
        let context = BuildContext {
            model,
            known_payload_kg: s.payload_kg,
            dt_s: dt_c,
            mode: s.mode,
            feedforward: s.control.feedforward,
            encoders: EncoderSetup::of(model, &s.sensors),
        };
        let mut ctrl = s
            .registry
            .build(name, &s.controller, &context)
            .map_err(|(key, reason)| s.located(Error::Scenario { file: s.source.clone(), location: String::new(), key, reason }))?;
        let reference = JointReference::new(kin);
        let lamp = s.lamp.as_ref().map(|l| LampClearance::new(model, l));
        // the controller's model of the torques a reference needs: the nominal model and the known payload
        let torque_ff = TorqueFeedforward::new(model, s.control.feedforward, s.payload_kg).with_friction(s.control.friction_feedforward);
        // a loop on the motor encoder alone may track the arm's reference through the nominal gear
        let compensation = (s.control.backlash_compensation && s.sensors.encoder_location == EncoderLocation::Motor).then(|| {
            // the gear's torque by the nominal statics even where the loop adds no feedforward
            let torque =
                TorqueFeedforward::new(model, FeedforwardModel::Statics, s.payload_kg).with_friction(s.control.friction_feedforward);
            let home = kin.ik(&kin.home).unwrap_or([0.0; 3]);
            let holding = torque.torque(&home, &[0.0; 3], &[0.0; 3]).unwrap_or([0.0; 3]);
            (BacklashCompensation::new([0, 1, 2].map(|i| context.gear(i)), s.control.backlash_band_nm, holding), torque)
        });
        // the session starts at rest at home with the motors holding
        // what the drives measure at standstill (control::RestState)
        let holding_current_a = [0, 1, 2].map(|i| session.holding_current_a(i));
        ctrl.reset(&RestState {
            theta_rad: session.outputs().theta_encoder_rad,
            holding_current_a,
            holding_voltage_v: [0, 1, 2].map(|i| session.holding_voltage(i)),
            holding_torque_nm: [0, 1, 2].map(|i| holding_current_a[i] * model.mechanism.actuators[i].joint_torque_per_amp()),
        });
        let shared_feedforward = ctrl.uses_shared_feedforward();
        // a whole number of physics steps per control sample, the voltage held in between
        let h = s.physics_steps_per_control() as f64 * s.physics.dt_s;
        let inputs = PlantInputs { drive: Drive::Voltage([0.0; 3]), load_torque_nm: [0.0; 3], platform_force_n: [0.0; 3] };
        Ok(ClosedLoop {
            model,
            s,
            session,
            ctrl,
            feedforward,
            reference,
            lamp,
            torque_ff,
            compensation,
            shared_feedforward,
            previous_reading: None,
            inputs,
            braked_at: None,
            dt_c,
            h,
        })
    }

    /// The control sample at `t`: reads the sensors, runs the controller against
    /// `source`'s reference, and returns what the loop knows. `jet_open` is the nozzle
    /// valve a PLC switches (None: open while the reference is over the lamp, as a
    /// scenario's jet is). `drive` says whose voltage reaches the motors.
    pub fn sample(&mut self, t: f64, source: &dyn ReferenceSource, jet_open: Option<bool>, drive: DriveMode) -> Result<Frame> {
        // reference → IK
        let r = source.sample(t);
        let jr = self.reference.at(source, t)?;
        let jet = jet_open.unwrap_or_else(|| self.s.lamp.as_ref().is_some_and(|l| l.is_below(&r.position)));
        self.sample_targets(t, &r, jr, jet, drive)
    }

    /// The same sample with the work reference `r` and its joint form `jr` given (a
    /// machine log's references, `sim::replay`), and the jet's state.
    pub fn sample_targets(&mut self, t: f64, r: &ReferenceSample, jr: JointTargets, jet: bool, drive: DriveMode) -> Result<Frame> {
        let (model, s, dt_c) = (self.model, self.s, self.dt_c);
        // sensors → FK
        let out = self.session.outputs();
        let theta_meas = out.theta_encoder_rad;
        let fk = Vector3::from(out.platform_fk_m);
        // controller (+ feedforward) → voltage
        let rate = self.previous_reading.map_or([0.0; 3], |p| [0, 1, 2].map(|i| (theta_meas[i] - p[i]) / dt_c));
        self.previous_reading = Some(theta_meas);
        let compensated = self.compensation.as_ref().map(|(c, torque)| {
            let tau = torque.torque(&jr.theta, &jr.rate, &jr.acceleration).unwrap_or([0.0; 3]);
            JointTargets { theta: c.motor_reference(jr.theta, tau), ..jr }
        });
        let input = ControlInput {
            t_s: t,
            dt_s: dt_c,
            theta_rad: theta_meas,
            encoders: out.encoders,
            drive: DriveReport {
                voltage_v: out.motor.map(|m| m.voltage_v),
                current_a: out.current_measured_a,
                current_limited: out.motor.map(|m| m.current_limited),
            },
            theta_rate_rad_s: rate,
            reference: compensated.as_ref().unwrap_or(&jr),
            work_reference: r,
            platform_fk_m: fk,
            model,
            known_payload_kg: s.payload_kg,
        };
        let command = self.ctrl.update(&input);
        let mut voltage = command.voltage;
        if self.shared_feedforward {
            if let Some(tau_ff) = self.torque_ff.torque(&jr.theta, &jr.rate, &jr.acceleration) {
                for i in 0..3 {
                    voltage[i] += self.feedforward[i].voltage(tau_ff[i], jr.rate[i]);
                }
            }
        }
        let (dist_tau, dist_force) = disturbance::sample(&s.disturbances, t, jet);
        let drive = match drive {
            DriveMode::Servo => Drive::Voltage(voltage),
            DriveMode::External(v) => {
                voltage = v;
                Drive::Voltage(v)
            }
            DriveMode::Current(i) => Drive::Current(i),
            DriveMode::Off => {
                let at = *self.braked_at.get_or_insert(out.theta_rad);
                Drive::JointTorque(self.brake_torque(&at, &out.theta_rad, &rate))
            }
        };
        if !matches!(drive, Drive::JointTorque(_)) {
            self.braked_at = None;
        }
        self.inputs = PlantInputs { drive, load_torque_nm: dist_tau, platform_force_n: dist_force.into() };

        let clearance = self.lamp.as_ref().map(|l| l.clearance_m(self.session.plant()));
        Ok(Frame {
            t,
            reference: r.position.into(),
            reference_velocity: r.velocity.into(),
            reference_acceleration: r.acceleration.into(),
            fk_position: out.platform_fk_m,
            physics_position: out.platform_m,
            theta_ref: jr.theta,
            theta_ref_rate: jr.rate,
            theta_ref_acceleration: jr.acceleration,
            theta: theta_meas,
            encoders: out.encoders,
            jet,
            voltage: out.motor.map(|m| m.voltage_v),
            voltage_command: voltage,
            current: out.current_measured_a,
            joint_torque: out.motor.map(|m| m.joint_torque_nm),
            mean_joint_torque: out.mean_joint_torque_nm,
            disturbance_torque: dist_tau,
            disturbance_force: dist_force.into(),
            arm_theta: out.theta_rad,
            motor_theta: out.motor_theta_rad,
            gear_torque: out.gear_torque_nm,
            signals: Signals { names: self.ctrl.signal_names(), values: command.signals },
            saturated: [0, 1, 2].map(|i| command.saturated[i] || out.motor[i].current_limited),
            max_closure_m: out.closure_m,
            clearance_m: clearance,
        })
    }

    /// The spring-applied holding brake on each motor, seen at the arm: it holds the arm
    /// where it caught it, as stiff as a 20 Hz mode of the arm's reflected rotor inertia,
    /// critically damped (a brake that does not slip; the URDF names none, see docs/commissioning.md).
    fn brake_torque(&self, at: &[f64; 3], theta: &[f64; 3], rate: &[f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|i| {
            let inertia = self.model.mechanism.actuators[i].reflected_inertia_kg_m2();
            let w = std::f64::consts::TAU * 20.0;
            -inertia * w * w * (theta[i] - at[i]) - 2.0 * inertia * w * rate[i]
        })
    }

    /// A reason to stop, after a sample: the nozzle on the lamp, or the plant's fault.
    pub fn fault(&self, frame: &Frame) -> Option<LoopFault> {
        if let Some(c) = frame.clearance_m.filter(|c| *c <= 0.0) {
            return Some(LoopFault {
                id: ErrorId::LampContact,
                text: format!("nozzle touched the lamp at t = {:.3} s (clearance {:.3} mm)", frame.t, c * 1e3),
            });
        }
        self.session.fault().map(|reason| LoopFault { id: ErrorId::PlantFault, text: reason.to_string() })
    }

    /// Steps the plant to the next control sample with what the last `sample` decided.
    pub fn advance(&mut self, t: f64) -> Result<()> {
        self.session.step(&self.inputs, self.h).map_err(|e| Error::Runtime(format!("t = {t:.4} s: {e}")))
    }

    pub fn session(&self) -> &PlantSession {
        &self.session
    }

    pub fn signal_names(&self) -> &'static [&'static str] {
        self.ctrl.signal_names()
    }

    pub fn control_dt(&self) -> f64 {
        self.dt_c
    }
}

/// Runs the scenario with one of its controllers (by name), calling `observer` at
/// every control sample, until the end, a fault, or `cancel`.
pub fn run(model: &DeltaModel, s: &Scenario, name: &str, observer: &mut dyn Observer, cancel: &CancelToken) -> Result<RunOutcome> {
    let started = std::time::Instant::now();
    let mut closed = ClosedLoop::new(model, s, name)?;
    let dt_c = closed.control_dt();
    // a motion program plays into an axes group, as `serve` feeds one from the wire
    let mut player = s.trajectory.program().map(|p| ProgramPlayer::new(model, p, GroupSettings::default()));
    let n_control = (s.duration_s / dt_c).round() as usize;
    let (mut aborted, mut cancelled) = (None, false);
    let mut last_t = 0.0;
    for k in 0..=n_control {
        let t = k as f64 * dt_c;
        let frame = match player.as_mut() {
            Some(p) => {
                p.advance(t, dt_c).map_err(|(step, refusal)| Error::Scenario {
                    file: s.source.clone(),
                    location: String::new(),
                    key: format!("trajectory.steps[{step}]"),
                    reason: format!("refused at t = {t:.3} s: {refusal}"),
                })?;
                let group = p.group();
                let drive = if group.drives_on() { DriveMode::Servo } else { DriveMode::Off };
                closed.sample(t, group, Some(group.jet_open()), drive)?
            }
            None => closed.sample(t, &s.trajectory, None, DriveMode::Servo)?,
        };
        observer.observe(model, closed.session().plant(), &frame);
        last_t = t;
        if let Some(fault) = closed.fault(&frame) {
            aborted = Some(fault.text);
            break;
        }
        if cancel.is_cancelled() {
            (aborted, cancelled) = (Some(cancel::message(t)), true);
            break;
        }
        if k == n_control {
            break;
        }
        closed.advance(t)?;
    }
    Ok(RunOutcome {
        controller: name.to_string(),
        physics_steps: closed.session().physics_steps(),
        wall_s: started.elapsed().as_secs_f64(),
        physics_wall_s: closed.session().physics_wall_s(),
        simulated_s: last_t,
        aborted,
        cancelled,
    })
}
