//! The Delta's analytic model: closed-form IK and FK, the Jacobian, the workspace,
//! statics and dynamics (Codourey's model), and the paper's printed equations. Pure
//! functions of the measured geometry and masses, no physics.

mod built_geometry;
mod delta;
pub mod dynamics;
mod geometric_errors;
pub mod paper_equations;
mod rod_closure;
mod rod_rotation;
pub mod statics;
mod workspace;

pub use built_geometry::BuiltGeometry;
pub use delta::{wrap, Branch, DeltaKinematics, NoAssembly, Unreachable};
pub use dynamics::{DeltaDynamics, PlatformMotion};
pub use geometric_errors::{assemble, GeometricErrors};
pub use rod_closure::RodClosure;
pub use rod_rotation::{rod_rotation_matrix, rod_rotation_torque};
pub use workspace::{check_point, WorkspacePoint, WorkspaceViolation};
