//! The true plant: everything on the machine's side of the loop, and nothing the
//! controller reads. A `PlantSession` (the one stepping API) is built from a model and a
//! `PlantSettings`; inside it the motors drive the mechanism (rapier's rigid bodies, or
//! the analytic surrogate), the sensors measure it and the watchdog guards it. `[plant]`
//! deviations reach the machine only here, through `TruePlant` and the one plant builder.

mod analytic;
mod clearance;
mod delay;
mod delta_io;
mod delta_plant;
mod deviations;
mod drivetrain;
mod encoder;
mod encoder_bank;
mod friction;
mod impact_substeps;
mod lamp;
mod motor;
mod physics;
mod rapier;
pub mod seed;
mod session;
mod settings;
mod true_plant;
mod watchdog;

pub use analytic::AnalyticPlant;
pub use clearance::LampClearance;
pub use delay::MeasurementDelay;
pub use delta_io::DeltaIo;
pub use delta_plant::DeltaPlant;
pub use deviations::{DrivetrainModel, PerArm, PlantSection};
pub use drivetrain::{transmit, Arms, Drivetrain, GearCoupling, GearTrain, DEFAULT_CONTACT_STEP_S};
pub use encoder::{standard_normal, Encoder};
pub use encoder_bank::{EncoderBank, EncoderReadings};
pub use friction::{LuGre, ShoulderFriction};
pub use impact_substeps::ImpactSubsteps;
pub use lamp::LampSpec;
pub use motor::{DcMotor, MotorOutput};
pub use physics::{Engine, Formulation, PhysicsConfig};
pub use rapier::{combine, placements, MassPart, MechanismPlant, PlantExtras};
pub use session::{Drive, PlantInputs, PlantOutputs, PlantSession, StepError};
pub use settings::{encoder_union, EncoderLocation, PlantSettings, SensorSettings};
pub use true_plant::TruePlant;
pub use watchdog::Watchdog;
