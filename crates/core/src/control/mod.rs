//! Controllers: blocks at the control rate that read the nominal model only, behind
//! one `Controller` trait; the `Registry` that makes them from a scenario's tables;
//! and the model-based feedforward they may share.

mod adrc;
mod backlash_compensation;
mod computed_torque;
mod controller;
mod controller_config;
mod decentralized;
mod dual_loop;
mod feedforward;
pub mod fuzzy;
mod fuzzy_pid;
mod fuzzy_pid_controller;
mod pid;
mod pid_controller;
mod registry;
mod torque_feedforward;

pub use adrc::{Adrc, AdrcConfig};
pub use backlash_compensation::BacklashCompensation;
pub use computed_torque::{ComputedTorque, ComputedTorqueConfig, InnerModel};
pub use controller::{
    BuildContext, ControlInput, ControlOutput, Controller, DriveReport, EncoderSetup, LoopMode, NominalGear, RestState, MAX_SIGNALS,
};
pub use controller_config::{check_positive, ControllerConfig, ControllerTables, KeyError, Tunable};
pub use decentralized::{ChannelLaw, Decentralized, GAIN_SIGNALS};
pub use dual_loop::{DualLoop, DualLoopConfig};
pub use feedforward::VoltageFeedforward;
pub use fuzzy_pid::{FuzzyPid, FuzzyPidConfig};
pub use fuzzy_pid_controller::FuzzyPidControllerConfig;
pub use pid::{AntiWindup, Pid, PidConfig, PidGains, PidTerms};
pub use pid_controller::PidControllerConfig;
pub use registry::{get_number, set_number, ControllerSpec, Registry};
pub use torque_feedforward::{FeedforwardModel, TorqueFeedforward};

// every type the trait and its build context name, so that a kind of your own imports
// this room alone
pub use crate::kinematics::DeltaDynamics;
pub use crate::model::DeltaModel;
pub use crate::plant::{EncoderLocation, EncoderReadings, SensorSettings};
pub use crate::signals::{JointTargets, ReferenceSample};
