//! Simulation: the wiring of blocks into runs.

pub mod analytic_plant;
pub mod clearance;
pub mod closed_loop;
pub mod delta_io;
pub mod delta_plant;
pub mod interrupt;
pub mod joint_reference;
pub mod measurement_delay;
pub mod plant_session;
pub mod true_plant;
pub mod validation;
pub mod watchdog;

pub use closed_loop::{run, Fanout, Frame, Observer, RunOutcome};
pub use delta_io::DeltaIo;
pub use delta_plant::DeltaPlant;
pub use true_plant::TruePlant;
pub use plant_session::{Drive, PlantInputs, PlantOutputs, PlantSession, PlantSettings, StepError};
