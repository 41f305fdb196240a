//! delta-twin on the wire: the machine's real-time loop on a thread of its own, and the
//! protocol servers beside it, the only part of the workspace with an async runtime:
//! OPC UA for a PLC (OPC 40010-1's model, PLCopen's group blocks as methods, secured),
//! and cyclic UDP process data for a servo controller on the wire.

pub mod certificates;
pub mod machine_thread;
pub mod opcua_server;
pub mod process_data;
pub mod realtime_thread;
pub mod users;

pub use certificates::trust_certificate;
pub use machine_thread::{link, run_loop, Answer, Clock, MachineLink, Request};
pub use opcua_server::{build as build_opcua, OpcUaOptions, NAMESPACE};
pub use users::{hash_password, Role, Users};
