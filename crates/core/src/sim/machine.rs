//! The twin as a machine: the one closed loop, its references from an axes group that
//! takes commands as they come, the watchdogs of a machine on the wire (the commanding
//! client's heartbeat, the process data's timeout), and the state it publishes at every
//! control sample. `serve` runs it paced by the wall clock or in lockstep; `run` plays a
//! motion program through the same `ClosedLoop` and `AxesGroup`, so the two agree to the bit.
//!
//! A step allocates nothing and takes no lock: the state is a `Copy` struct.

use super::closed_loop::{ClosedLoop, DriveMode};
use super::frame::Frame;
use super::realtime::LoopFigures;
use crate::config::Scenario;
use crate::error::Result;
use crate::model::DeltaModel;
use crate::motion::{AxesGroup, ErrorId, GroupCommand, GroupSettings, GroupStatus, Refusal};
use crate::plant::PlantOutputs;

/// The watchdogs (None: off).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MachineSettings {
    /// The commanding client must call `heartbeat` at least this often (s).
    pub heartbeat_timeout_s: Option<f64>,
    /// With a controller on the wire: process data must arrive at least this often (s).
    pub process_data_timeout_s: Option<f64>,
    pub group: GroupSettings,
}

/// The mechanism's link poses at one sample (base frame), for a live view off the loop.
#[derive(Debug, Clone, Copy)]
pub struct LinkPoses {
    pub count: usize,
    pub poses: [nalgebra::Isometry3<f64>; MAX_LINKS],
}

/// The most links a published state carries (the Delta has 12).
pub const MAX_LINKS: usize = 32;

impl Default for LinkPoses {
    fn default() -> Self {
        LinkPoses { count: 0, poses: [nalgebra::Isometry3::identity(); MAX_LINKS] }
    }
}

/// What the machine reports at one control sample (SI inside; the servers convert).
#[derive(Debug, Clone, Copy)]
pub struct MachineState {
    pub sample: u64,
    pub t_s: f64,
    /// The axes group: its state, the active command and its progress, the jet, the drives, the ErrorID.
    pub group: GroupStatus,
    /// The plant's outputs: the drives' encoder angles (the loop's feedback), the motor
    /// sides' angles, the motors' voltages and currents, the gear torques, the platform
    /// by FK and by the physics.
    pub outputs: PlantOutputs,
    /// The encoder angles' rates, differenced over one period, as a drive reports them.
    pub axis_speed_rad_s: [f64; 3],
    /// Motor-shaft encoder counts (from θ = 0, the base plane) and the arm encoders', when fitted.
    pub motor_encoder_counts: [i64; 3],
    pub arm_encoder_counts: Option<[i64; 3]>,
    /// The group's reference, work frame (m).
    pub reference_m: [f64; 3],
    pub figures: LoopFigures,
    /// The last process data's sequence number (a controller on the wire).
    pub process_data_sequence: u32,
    /// The last sample's frame and link poses: what a recording of `run` shows.
    pub frame: Frame,
    pub links: LinkPoses,
}

pub struct Machine<'a> {
    model: &'a DeltaModel,
    closed: ClosedLoop<'a>,
    group: AxesGroup<'a>,
    settings: MachineSettings,
    dt: f64,
    k: u64,
    /// With a controller on the wire: its last voltages and their sequence number.
    wire: Option<([f64; 3], u32)>,
    external: bool,
    last_heartbeat_s: f64,
    last_process_data_s: f64,
    frame: Frame,
    figures: LoopFigures,
    /// The drives' encoder angles one sample back, for the speed a drive reports.
    previous_encoder_rad: [f64; 3],
    encoder_rate_rad_s: [f64; 3],
}

impl<'a> Machine<'a> {
    /// The machine at rest at home, drives off. `external` hands the motors' voltages to
    /// a controller on the wire (`set_voltages`) in place of the scenario's `controller`.
    pub fn new(model: &'a DeltaModel, s: &'a Scenario, controller: &str, settings: MachineSettings, external: bool) -> Result<Self> {
        let closed = ClosedLoop::new(model, s, controller)?;
        let dt = closed.control_dt();
        Ok(Machine {
            model,
            closed,
            group: AxesGroup::new(model, settings.group),
            settings,
            dt,
            k: 0,
            wire: None,
            external,
            last_heartbeat_s: 0.0,
            last_process_data_s: 0.0,
            frame: Frame::default(),
            figures: LoopFigures::default(),
            previous_encoder_rad: [f64::NAN; 3],
            encoder_rate_rad_s: [0.0; 3],
        })
    }

    pub fn t(&self) -> f64 {
        self.k as f64 * self.dt
    }

    pub fn control_dt(&self) -> f64 {
        self.dt
    }

    /// A group block, taken at the coming control sample.
    pub fn command(&mut self, command: &GroupCommand) -> std::result::Result<u32, Refusal> {
        let t = self.t();
        self.group.tick(t);
        // the watchdogs start when the drives come on
        if matches!(command, GroupCommand::Enable) && !self.group.drives_on() {
            self.last_heartbeat_s = t;
            self.last_process_data_s = t;
        }
        self.group.command(command, t)
    }

    pub fn heartbeat(&mut self) {
        self.last_heartbeat_s = self.t();
    }

    /// Voltages from the controller on the wire, held until the next.
    pub fn set_voltages(&mut self, voltage_v: [f64; 3], sequence: u32) {
        self.wire = Some((voltage_v, sequence));
        self.last_process_data_s = self.t();
    }

    /// Trips the group (a fault seen outside the loop: the server's watchdogs).
    pub fn trip(&mut self, id: ErrorId, text: String) {
        let t = self.t();
        self.group.trip(id, text, t);
    }

    pub fn set_figures(&mut self, figures: LoopFigures) {
        self.figures = figures;
    }

    /// The error text of the group's trip, if any.
    pub fn error_text(&self) -> &str {
        self.group.error_text()
    }

    /// One control period: the watchdogs, the group's reference, the loop's sample, the
    /// plant's step. A fault trips the group (GroupErrorStop) and the machine runs on.
    pub fn step(&mut self) -> Result<()> {
        let t = self.t();
        self.group.tick(t);
        if self.group.drives_on() {
            if let Some(limit) = self.settings.heartbeat_timeout_s.filter(|l| t - self.last_heartbeat_s > *l) {
                self.group.trip(ErrorId::HeartbeatLost, format!("no heartbeat from the commanding client for {limit} s"), t);
            }
            if self.external {
                if let Some(limit) = self.settings.process_data_timeout_s.filter(|l| t - self.last_process_data_s > *l) {
                    self.group.trip(ErrorId::ProcessDataTimeout, format!("no process data for {limit} s"), t);
                }
            }
        }
        let drive = match (self.group.drives_on(), self.external) {
            (false, _) => DriveMode::Off,
            (true, false) => DriveMode::Servo,
            (true, true) => DriveMode::External(self.wire.map_or([0.0; 3], |w| w.0)),
        };
        let frame = self.closed.sample(t, &self.group, Some(self.group.jet_open()), drive)?;
        self.frame = frame;
        if self.previous_encoder_rad[0].is_finite() {
            self.encoder_rate_rad_s = [0, 1, 2].map(|i| (frame.theta[i] - self.previous_encoder_rad[i]) / self.dt);
        }
        self.previous_encoder_rad = frame.theta;
        if let Some(fault) = self.closed.fault(&frame) {
            self.group.trip(fault.id, fault.text, t);
        }
        self.closed.advance(t)?;
        self.k += 1;
        Ok(())
    }

    /// The last sample's frame (the offline run's `Frame`, for recordings and comparisons).
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    pub fn state(&self) -> MachineState {
        let t = self.t();
        let status = self.group.status(t);
        let out = self.closed.session().outputs();
        let acts = &self.model.mechanism.actuators;
        let counts = |angle: f64, resolution: f64| (angle / resolution).round() as i64;
        let motor_counts = [0, 1, 2].map(|i| {
            let a = &acts[i];
            let per_rev = a.encoder.as_ref().map_or(0, |e| e.counts_per_motor_rev) as f64 * a.gearhead.ratio;
            counts(out.encoders.motor.map_or(out.motor_theta_rad[i], |m| m[i]), std::f64::consts::TAU / per_rev.max(1.0))
        });
        let arm_counts = out.encoders.arm.map(|arm| {
            [0, 1, 2].map(|i| counts(arm[i], std::f64::consts::TAU / acts[i].arm_encoder.as_ref().map_or(1, |e| e.counts_per_rev) as f64))
        });
        MachineState {
            sample: self.k,
            t_s: t,
            group: status,
            outputs: out,
            axis_speed_rad_s: self.encoder_rate_rad_s,
            motor_encoder_counts: motor_counts,
            arm_encoder_counts: arm_counts,
            reference_m: self.group.sample(t).position.into(),
            figures: self.figures,
            process_data_sequence: self.wire.map_or(0, |w| w.1),
            frame: self.frame,
            links: {
                let plant = self.closed.session().plant();
                let count = self.model.mechanism.links.len().min(MAX_LINKS);
                let mut links = LinkPoses { count, ..LinkPoses::default() };
                for (id, pose) in links.poses.iter_mut().enumerate().take(count) {
                    *pose = plant.link_pose(id);
                }
                links
            },
        }
    }
}
