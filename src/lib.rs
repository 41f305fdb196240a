//! delta-twin: a rigid-body physics digital twin of a three-arm Delta cleaning robot.
//!
//! The closed loop is a chain of blocks, one module each:
//! trajectory → IK → controller → motor → physics plant → sensors → FK/metrics → telemetry.

pub mod cli;
pub mod error;
pub mod fmu;
pub mod kinematics;
pub mod metrics;
pub mod model;
pub mod plant;
pub mod actuator;
pub mod control;
pub mod scenario;
pub mod sim;
pub mod study;
pub mod telemetry;

pub use error::{Error, Result};
