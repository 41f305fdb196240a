//! What the loop knows at each control sample (a `Frame`), and who receives it
//! (`Observer`s: metrics, the CSV, a recording, a progress bar).

use serde::Serialize;

use crate::control::{GAIN_SIGNALS, MAX_SIGNALS};
use crate::model::DeltaModel;
use crate::plant::DeltaPlant;

/// A controller's named signals at one sample: `names[k]` is `values[k]`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Signals {
    pub names: &'static [&'static str],
    #[serde(skip)]
    pub values: [f64; MAX_SIGNALS],
}

impl Default for Signals {
    fn default() -> Self {
        Signals { names: &[], values: [f64::NAN; MAX_SIGNALS] }
    }
}

impl Signals {
    pub fn get(&self, name: &str) -> Option<f64> {
        self.names.iter().position(|n| *n == name).map(|k| self.values[k])
    }

    /// (name, value) pairs.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        self.names.iter().zip(&self.values).map(|(n, v)| (*n, *v))
    }

    /// The pairs beyond the gains kp1..kd3 (which the outputs give fixed places): ΔK,
    /// observer states, torque commands.
    pub fn beyond_gains(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        self.iter().filter(|(n, _)| !GAIN_SIGNALS.contains(n))
    }
}

/// Everything the loop knows at one control sample. Positions in the work frame (m).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Frame {
    pub t: f64,
    pub reference: [f64; 3],
    /// The work reference's velocity (m/s) and acceleration (m/s²).
    pub reference_velocity: [f64; 3],
    pub reference_acceleration: [f64; 3],
    /// FK of the encoder angles: the position the controller sees.
    pub fk_position: [f64; 3],
    /// The physics platform body: the twin's truth.
    pub physics_position: [f64; 3],
    pub theta_ref: [f64; 3],
    /// The joint reference's rates (rad/s) and accelerations (rad/s²).
    pub theta_ref_rate: [f64; 3],
    pub theta_ref_acceleration: [f64; 3],
    pub theta: [f64; 3],
    /// Every fitted encoder's reading (rad): what a drive logs.
    pub encoders: crate::plant::EncoderReadings,
    /// The nozzle valve at this sample.
    pub jet: bool,
    /// The voltage the last physics step applied (after the drive's limits).
    pub voltage: [f64; 3],
    /// The controller's command at this sample, held until the next one: replaying it
    /// into the plant session (or the FMU) reproduces the run.
    pub voltage_command: [f64; 3],
    pub current: [f64; 3],
    /// The motors' joint torque at the last physics step's end (its last winding
    /// sub-step's under the multirate gear coupling).
    pub joint_torque: [f64; 3],
    /// The motors' joint torque averaged over the control period that just ended: what a
    /// replay in another engine applies over it.
    pub mean_joint_torque: [f64; 3],
    pub disturbance_torque: [f64; 3],
    /// The force on the platform from the disturbances (N, base axes): the jet's reaction.
    pub disturbance_force: [f64; 3],
    /// The physics' arm (shoulder) angles and the motor sides' angles at the output:
    /// equal through a rigid gear, apart by the play and the twist through a real one.
    pub arm_theta: [f64; 3],
    pub motor_theta: [f64; 3],
    /// The torque each gear passes to its arm (N m).
    pub gear_torque: [f64; 3],
    /// The controller's named signals (gains, observer states, …).
    pub signals: Signals,
    pub saturated: [bool; 3],
    /// None on a surrogate with no loops to close.
    pub max_closure_m: Option<f64>,
    pub clearance_m: Option<f64>,
}

/// Receives every control sample (recorders, live telemetry).
pub trait Observer {
    fn observe(&mut self, model: &DeltaModel, plant: &dyn DeltaPlant, frame: &Frame);
}

/// Several observers fed the same samples.
pub struct Fanout<'a>(pub Vec<&'a mut dyn Observer>);

impl Observer for Fanout<'_> {
    fn observe(&mut self, model: &DeltaModel, plant: &dyn DeltaPlant, frame: &Frame) {
        self.0.iter_mut().for_each(|o| o.observe(model, plant, frame));
    }
}

impl Observer for Vec<Frame> {
    fn observe(&mut self, _: &DeltaModel, _: &dyn DeltaPlant, frame: &Frame) {
        self.push(*frame);
    }
}

impl Frame {
    /// What a drive would log at this sample (`machine_log`): the encoders, the
    /// currents, the voltage commanded, the references and the jet.
    pub fn log_row(&self) -> crate::machine_log::LogRow {
        use crate::signals::{JointTargets, ReferenceSample};
        crate::machine_log::LogRow {
            t_s: self.t,
            encoders: self.encoders,
            current_a: self.current,
            voltage_v: self.voltage_command,
            reference: JointTargets { theta: self.theta_ref, rate: self.theta_ref_rate, acceleration: self.theta_ref_acceleration },
            work_reference: ReferenceSample {
                position: self.reference.into(),
                velocity: self.reference_velocity.into(),
                acceleration: self.reference_acceleration.into(),
            },
            jet: self.jet,
        }
    }
}
