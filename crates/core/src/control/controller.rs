//! The controller block: once per control sample, on the whole machine.
//!
//! In the style of Drake's state-feedback controllers, a `Controller` sees the three
//! measured joint angles and an estimate of their rates, the joint reference (angle,
//! rate, acceleration) and the work-frame reference, and the nominal model (never the
//! true plant); it answers with three motor voltages and, optionally, named signals
//! (gains, observer states, a sliding variable) that the CSV, Rerun and the metrics
//! pick up by name. Built-in controllers and yours are made the same way, from a
//! `[controller.<name>]` table through a `ControllerSpec` in the `Registry`.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::control::FeedforwardModel;
use crate::kinematics::DeltaDynamics;
use crate::model::DeltaModel;
use crate::plant::{EncoderLocation, EncoderReadings, SensorSettings};
use crate::signals::{JointTargets, ReferenceSample};

/// Named signals at most per controller (the CSV's and Rerun's columns).
pub const MAX_SIGNALS: usize = 24;

/// One control sample's inputs. Angles in rad, positions in the work frame (m).
pub struct ControlInput<'a> {
    pub t_s: f64,
    pub dt_s: f64,
    /// The position loop's encoders' reading (`[sensors] encoder_location`): what the
    /// machine's sensors say, nothing truer.
    pub theta_rad: [f64; 3],
    /// Every fitted encoder's reading by where it sits (`[sensors] encoders`): the motor
    /// encoder before the gear's play, the arm encoder after it. `theta_rad` is one of them.
    pub encoders: EncoderReadings,
    /// What the drives report of the last control period: the voltage they applied
    /// (after the shared feedforward and their limits), their measured current, and
    /// whether their current limit acted. Zero current and no limit at the first sample.
    pub drive: DriveReport,
    /// The backward difference of the reading over the last sample (rad/s; 0 at the
    /// first sample): filter it as your law needs.
    pub theta_rate_rad_s: [f64; 3],
    /// The joint reference from IK of the work-frame reference.
    pub reference: &'a JointTargets,
    pub work_reference: &'a ReferenceSample,
    /// FK of the reading (NaN where it has none).
    pub platform_fk_m: Vector3<f64>,
    /// The nominal model and the payload the controller is told of.
    pub model: &'a DeltaModel,
    pub known_payload_kg: f64,
}

/// What a servo drive reports of the last control period, per joint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriveReport {
    /// The terminal voltage applied (V): the command plus the shared feedforward, after
    /// the supply's and the current limit's clamps.
    pub voltage_v: [f64; 3],
    /// The measured motor current (A).
    pub current_a: [f64; 3],
    /// Whether the drive's current limit (peak or the i²t budget) cut the voltage.
    pub current_limited: [bool; 3],
}

/// What a controller commands for the next control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Motor terminal voltages (V), before the shared feedforward is added (when the
    /// controller uses it) and before the drive's limits.
    pub voltage: [f64; 3],
    /// Whether each joint's command is at its controller's own limit.
    pub saturated: [bool; 3],
    /// Values of `Controller::signal_names`, in order.
    pub signals: [f64; MAX_SIGNALS],
}

impl ControlOutput {
    pub fn new(voltage: [f64; 3], saturated: [bool; 3]) -> Self {
        ControlOutput { voltage, saturated, signals: [f64::NAN; MAX_SIGNALS] }
    }
}

/// The encoders a controller is built against (from the scenario's `[sensors]` and the
/// nominal model's datasheets).
#[derive(Debug, Clone, PartialEq)]
pub struct EncoderSetup {
    /// Where the encoders that `ControlInput::theta_rad` reads sit.
    pub read: EncoderLocation,
    /// Every fitted encoder, `read` first.
    pub fitted: Vec<EncoderLocation>,
    /// One count of the motor's and of the arm's encoder, at the arm (rad; infinite
    /// where the model has no such encoder).
    pub motor_rad_per_count: [f64; 3],
    pub arm_rad_per_count: [f64; 3],
}

impl EncoderSetup {
    pub fn new(model: &DeltaModel, read: EncoderLocation, fitted: Vec<EncoderLocation>) -> Self {
        let actuators = &model.mechanism.actuators;
        EncoderSetup {
            read,
            fitted,
            motor_rad_per_count: EncoderLocation::Motor.rad_per_count(actuators),
            arm_rad_per_count: EncoderLocation::Arm.rad_per_count(actuators),
        }
    }

    /// The setup of a scenario's `[sensors]`.
    pub fn of(model: &DeltaModel, sensors: &SensorSettings) -> Self {
        Self::new(model, sensors.encoder_location, sensors.fitted())
    }

    pub fn has(&self, location: EncoderLocation) -> bool {
        self.fitted.contains(&location)
    }
}

/// The nominal gear of one joint, from the catalogue (the URDF): what a controller may
/// compensate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalGear {
    /// The whole play (rad at the output).
    pub backlash_rad: f64,
    pub stiffness_nm_per_rad: f64,
    pub damping_nm_s_per_rad: f64,
    /// The motor side's inertia at the output, (J_m + J_g)·N² (kg m²).
    pub motor_side_inertia_kg_m2: f64,
}

/// The machine at rest at home, where every run starts: for a bumpless start. It holds
/// what the drives measure at standstill, nothing truer: the encoders' reading, the
/// current each drive holds and the voltage it applies for it (a drive knows both), and
/// the torque that current stands for through the nominal motor and gear (the drive's
/// torque estimate). An unknown payload or a weaker motor shows in the current and the
/// voltage, as on a real machine, and is not otherwise told.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestState {
    pub theta_rad: [f64; 3],
    /// The current each drive holds at rest (A), measured.
    pub holding_current_a: [f64; 3],
    /// The voltage each drive applies for it (V).
    pub holding_voltage_v: [f64; 3],
    /// The measured current through the nominal torque per ampere (N m at the joint).
    pub holding_torque_nm: [f64; 3],
}

pub trait Controller: Send {
    fn update(&mut self, input: &ControlInput<'_>) -> ControlOutput;

    /// Back to rest at `rest` before a run.
    fn reset(&mut self, _rest: &RestState) {}

    /// The names of `ControlOutput::signals` (at most `MAX_SIGNALS`).
    fn signal_names(&self) -> &'static [&'static str] {
        &[]
    }

    /// Whether the loop adds the scenario's shared model feedforward (`control.feedforward`)
    /// to this controller's voltages; a controller with its own model says no.
    fn uses_shared_feedforward(&self) -> bool {
        true
    }
}

/// What a controller is built against, besides its own table.
pub struct BuildContext<'a> {
    pub model: &'a DeltaModel,
    pub known_payload_kg: f64,
    /// The control period (s).
    pub dt_s: f64,
    /// `mode`: joint space, or the paper's task-space loop.
    pub mode: LoopMode,
    /// The shared feedforward the loop adds (`control.feedforward`).
    pub feedforward: FeedforwardModel,
    /// The encoders fitted and the one the position loop reads.
    pub encoders: EncoderSetup,
}

impl BuildContext<'_> {
    /// The nominal dynamics with the rotors and the known payload, and its mass matrix
    /// at home (where every run starts).
    pub fn dynamics_at_home(&self) -> Result<(DeltaDynamics, Matrix3<f64>), (String, String)> {
        let dynamics = self.model.dynamics_with_rotors(self.known_payload_kg);
        let kin = &self.model.kinematics;
        let home = kin.ik(&kin.home).map_err(|e| (String::new(), format!("no IK at home: {e}")))?;
        let mass = dynamics.mass_matrix(&home).ok_or((String::new(), "the nominal model has no mass matrix at home".to_string()))?;
        Ok((dynamics, mass))
    }

    /// Err (key, reason) unless `hz` lies below `fraction` (named `share`) of the
    /// control rate's Nyquist frequency: a discrete loop or observer needs the room.
    pub fn check_bandwidth(&self, key: &str, hz: f64, fraction: f64, share: &str) -> Result<(), (String, String)> {
        let nyquist_hz = 0.5 / self.dt_s;
        match hz >= fraction * nyquist_hz {
            true => Err((key.into(), format!("{hz} Hz is above {share} the control rate's Nyquist frequency ({nyquist_hz} Hz)"))),
            false => Ok(()),
        }
    }

    /// Joint `i`'s nominal gear; None where the URDF's gear is rigid.
    pub fn gear(&self, i: usize) -> Option<NominalGear> {
        let a = &self.model.mechanism.actuators[i];
        a.gearhead.compliance.map(|g| NominalGear {
            backlash_rad: g.backlash_rad,
            stiffness_nm_per_rad: g.stiffness_nm_per_rad,
            damping_nm_s_per_rad: g.damping_nm_s_per_rad,
            motor_side_inertia_kg_m2: a.reflected_inertia_kg_m2(),
        })
    }

    /// The drives' supply: the voltage a command is clamped to (the lowest of the three).
    pub fn supply_voltage_v(&self) -> f64 {
        self.model.mechanism.actuators.iter().map(|a| a.drive.supply_voltage_v).fold(f64::MAX, f64::min)
    }
}

/// Where the controllers close their loops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LoopMode {
    /// IK of the reference → per-joint controllers on encoder angles (the default).
    #[default]
    Joint,
    /// The paper's Fig. 2/3: per-axis Cartesian error from FK feedback, mapped to the
    /// joints through the inverse Jacobian.
    TaskSpace,
}
