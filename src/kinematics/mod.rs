//! Analytic kinematics of the Delta: pure functions, no physics.

pub mod delta;
pub mod dynamics;
pub mod paper_equations;
pub mod statics;
pub mod workspace;

pub use delta::{wrap, Branch, DeltaKinematics, NoAssembly, Unreachable};
pub use workspace::{check_point, WorkspacePoint, WorkspaceViolation};
