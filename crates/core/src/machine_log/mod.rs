//! A machine's log, as its drives record it at their own rate: per-axis encoder counts,
//! drive currents and voltages, the commanded reference. The twin reads it to replay a
//! machine against the model (`sim::replay`) and to identify the machine's dynamics
//! (`study::identify`); `run --log` writes the same format, so the twin's logs and a
//! machine's are read by one piece of code.
//!
//! The file is CSV with the unit in every column's name (`current_a_1`, SI and encoder
//! counts, so the twin's own logs replay to the bit), after a header of `#` lines that
//! is TOML:
//!
//! ```text
//! # model = "../models/delta.urdf"     (relative to this file)
//! # sample_rate_hz = 1000
//! # encoders = ["motor", "arm"]
//! t_s,motor_counts_1,motor_counts_2,motor_counts_3,arm_counts_1,…,current_a_1,…
//! ```
//!
//! A drive's own export keeps its file: a sidecar (`--map FILE.toml`) holds the same
//! keys and a `[columns]` table that names, scales and offsets its columns
//! ([`ColumnSource`]). The columns are in [`columns`]; docs/twin-your-machine.md has the
//! whole format.

pub mod columns;
mod experiment;
mod header;
mod reader;
mod writer;

pub use columns::{ColumnSource, ARM_COUNTS_RANGE_NOTE};
pub use experiment::{JOINT_TOLERANCE_RAD, WORK_TOLERANCE_M};
pub use header::LogHeader;
pub use reader::{JointReferenceLog, MachineLog};
pub use writer::{LogRow, LogWriter};
