//! # delta-twin-core
//!
//! The library of delta-twin, a rigid-body physics digital twin of a three-arm Delta
//! robot that carries cleaning nozzles over airport inset runway lights. It returns
//! data and writes no files; the `delta-twin` command and the FMU are thin layers over
//! it. The rooms, from the bottom up (a room imports only rooms above it in this list):
//!
//! - [`robot`]: the URDF as a `Mechanism`, its actuators, the measured Delta geometry
//!   and masses;
//! - [`kinematics`]: closed-form IK, FK, Jacobian, workspace, statics and dynamics;
//! - [`DeltaModel`]: the nominal model the controller's side reads, loaded once;
//! - [`plant`]: the true machine: rapier or the analytic surrogate, motors, encoders,
//!   delay, watchdog, `[plant]` deviations, and `PlantSession`, the one stepping API;
//! - [`signals`]: trajectories, their joint-space form, disturbances;
//! - [`motion`]: the axes group a PLC commands (PLCopen Part 4 states and blocks),
//!   its jerk-limited moves and motion programs;
//! - [`control`]: the `Controller` block, its `Registry` (pid, fuzzy_pid,
//!   computed_torque, adrc, and yours) and the shared feedforward;
//! - [`config`]: scenario files as typed configs, errors located at their key;
//! - [`machine_log`]: a machine's log (encoder counts, currents, references), read
//!   and written;
//! - [`sim`]: the closed loop, its frames and metrics, and the `Runner`;
//! - [`study`]: sweeps, tuning, validation;
//! - [`fmi`]: the plant session's FMI 2.0 description (the C ABI is `crates/fmu`).

pub mod config;
pub mod control;
mod error;
mod fixed_array;
pub mod fmi;
mod input_file;
pub mod kinematics;
pub mod machine_log;
mod model;
pub mod motion;
pub mod plant;
pub mod robot;
pub mod signals;
pub mod sim;
pub mod study;

pub use error::{Error, Result};
pub use input_file::{open_stream, read_bytes, read_text, MAX_INPUT_BYTES, MAX_LOG_BYTES};
pub use model::{DeltaModel, DEFAULT_MODEL};
