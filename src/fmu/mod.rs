//! The twin as an FMI 2.0 co-simulation FMU, over the library's one stepping API
//! (`sim::PlantSession`):
//! - `variables`: the one table of FMU variables (the XML and get/set both read it);
//! - `instance`: one instance's FMI behaviour in safe Rust (phases, do_step, reset, log);
//! - `runtime`: what an instance runs (resources, parameters, the plant session);
//! - `c_api`: the exported fmi2* functions, with panics caught at the boundary;
//! - `package`: the `.fmu` archive `delta-twin export fmu` writes.

pub mod c_api;
pub mod instance;
pub mod package;
pub mod runtime;
pub mod variables;
