//! The loop's inputs from the outside: the reference trajectory (work frame), its
//! joint-space form through IK, and the load disturbances.

pub mod disturbance;
mod excitation;
mod joint_reference;
mod profile;
mod program;
mod trajectory;

pub use disturbance::{DisturbanceKind, DisturbanceSpec};
pub use excitation::ExcitationSpec;
pub use joint_reference::{JointReference, JointTargets};
pub use profile::min_jerk;
pub use program::{BufferMode, ProgramBlock, ProgramSpec, ProgramStep};
pub use trajectory::{
    check_spanned, CleaningPassSpec, MinJerkSpec, Pattern, ReferenceSample, ReferenceSource, SineSpec, SpannedError, StepSpec,
    TrajectorySpec, WaypointsSpec,
};
