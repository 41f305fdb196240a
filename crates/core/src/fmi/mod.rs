//! The plant session as an FMI 2.0 co-simulation slave, in safe Rust: the one table of
//! variables (the XML and get/set both read it), the parameters applied on top of the
//! baked plant, `modelDescription.xml` and `resources/`. The C ABI lives in the FMU
//! crate (`crates/fmu`); the archive is written by `delta-twin export fmu`.

mod description;
mod parameters;
mod variables;

pub use description::{model_description, resources, LOG_CALLS, LOG_ERROR, MODEL_IDENTIFIER, PLATFORM};
pub use parameters::{FmuParameters, Runtime, CALIBRATION_FILE, MODEL_FILE, PLANT_FILE};
pub use variables::{guid, Causality, Kind, Values, Var, Variable, UNITS, VARIABLES};
