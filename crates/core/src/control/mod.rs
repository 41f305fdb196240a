//! Controllers: blocks at the control rate that read the nominal model only, behind
//! one `Controller` trait; the `Registry` that makes them from a scenario's tables;
//! and the model-based feedforward they may share.

mod adrc;
mod backlash_compensation;
mod computed_torque;
mod controller;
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
pub use decentralized::{ChannelLaw, Decentralized, GAIN_SIGNALS};
pub use dual_loop::{DualLoop, DualLoopConfig};
pub use feedforward::VoltageFeedforward;
pub use fuzzy_pid::{FuzzyPid, FuzzyPidConfig};
pub use fuzzy_pid_controller::FuzzyPidControllerConfig;
pub use pid::{AntiWindup, Pid, PidConfig, PidGains, PidTerms};
pub use pid_controller::PidControllerConfig;
pub use registry::{check_positive, get_number, set_number, ControllerConfig, ControllerSpec, ControllerTables, Registry, Tunable};
pub use torque_feedforward::{FeedforwardModel, TorqueFeedforward};
