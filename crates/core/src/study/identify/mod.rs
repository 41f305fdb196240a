//! Identification of a machine's dynamics from its logs, and the experiment that
//! makes them informative: `design` (an excitation trajectory whose regressor is well
//! conditioned) and `identify` (least squares stage by stage, with standard errors,
//! correlations and what the data cannot tell apart). docs/twin-your-machine.md walks
//! through it.

mod design;
mod electrical;
mod filter;
mod gear;
mod identification;
mod least_squares;
mod measurements;
mod refinement;
mod rigid_body;
mod study;
mod winding;

pub use design::{design, Design, DesignLimits, ExperimentLength};
pub use filter::ZeroPhaseLowPass;
pub use identification::{identify, Correlated, Estimate, Identification, KnownBias, RAPIER_BIASES, ROD_INERTIA_KEY};
pub use least_squares::{condition, solve, Fit, Rows};
pub use refinement::{RapierCheck, Refined, Refinement, REFINED_KEYS};
pub use study::{over_plants, IdentifyStudy, KeyErrors, PlantResult};
