//! The physics plant: the mechanism in rapier, its sensors and solver settings.

pub mod config;
pub mod convert;
pub mod mechanism_plant;
pub mod rigid_groups;
pub mod sensors;

pub use config::{Engine, Formulation, PhysicsConfig};
pub use mechanism_plant::{MechanismPlant, PlantExtras};
pub use sensors::Encoder;
