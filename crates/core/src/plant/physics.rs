//! Solver settings of the physics plant, with measured defaults (see README, "Physics").

use serde::{Deserialize, Serialize};

/// How the tree joints are expressed in rapier. Loop closures are always impulse
/// joints, since multibodies cannot close loops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Formulation {
    /// Every joint an impulse joint (measured fastest at equal closure error).
    Impulse,
    /// Tree joints as a reduced-coordinate multibody, closures as impulse joints.
    Multibody,
}

/// What simulates the mechanism.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Engine {
    /// rapier rigid bodies and joints: the twin's truth.
    #[default]
    Rapier,
    /// The closed-form dynamics (Codourey's model) by RK4: a fast surrogate for searches.
    Analytic,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsConfig {
    /// The mechanism's simulator; the solver keys below apply to rapier.
    pub engine: Engine,
    /// Physics time step (s).
    pub dt_s: f64,
    /// Solver substeps per step (rapier's `num_solver_iterations`).
    pub substeps: usize,
    /// PGS iterations inside each substep (rapier's `num_internal_pgs_iterations`).
    pub pgs_iterations: usize,
    /// Warm-start joint impulses from the previous step. Off by default: rapier 0.36
    /// orthogonalises each joint's rows before its first solve, which discards the
    /// warm impulse, so it changes no result (measured bit for bit) and only costs a pass.
    pub warmstart: bool,
    /// Joint constraint softness: natural frequency (Hz) and damping ratio.
    pub joint_natural_frequency_hz: f64,
    pub joint_damping_ratio: f64,
    pub formulation: Formulation,
    /// Gravity along −z (m/s²).
    pub gravity_m_s2: f64,
    /// Give the links rapier colliders from their URDF collision shapes. Off by default:
    /// nothing in the world can touch the links (the links never touch each other and
    /// lamp clearance is a parry query), and the colliders' bounding-box updates cost
    /// a fifth of a step.
    pub link_colliders: bool,
    /// Carry links on fixed joints in their parent's body (one body, no fixed joint to
    /// solve), as the PyBullet, Isaac and MuJoCo importers do. Poses, forces, anchors
    /// and shapes of the merged links are unchanged from outside the plant.
    pub merge_fixed_links: bool,
    /// rapier's `num_internal_stabilization_iterations`: the bias-free pass after each
    /// substep's solve. Measured to change no result on this mechanism (README, "Physics").
    pub stabilization_iterations: usize,
    /// How each gear's contact couples to the mechanism over a step (`plant/drivetrain.rs`):
    /// `multirate` (the default: converges where the play is crossed fast) or `held`.
    pub gear_coupling: super::drivetrain::GearCoupling,
    /// The longest sub-step of the multirate coupling's contacts and motors (s).
    pub contact_step_s: f64,
    /// rapier's substeps in a step whose arm torque changed fast (a gear's impact), under
    /// the multirate coupling with a compliant gear (`plant/impact_substeps.rs`); never
    /// fewer than `substeps`.
    pub impact_substeps: usize,
    /// The change of an arm's torque per second, from one step to the next, above which
    /// a step takes `impact_substeps` (N m/s).
    pub impact_torque_rate_nm_per_s: f64,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig {
            engine: Engine::Rapier,
            dt_s: 1e-3,
            substeps: 4,
            pgs_iterations: 10,
            warmstart: false,
            joint_natural_frequency_hz: 1.0e6,
            joint_damping_ratio: 1.0,
            formulation: Formulation::Impulse,
            gravity_m_s2: crate::kinematics::statics::GRAVITY_M_S2,
            link_colliders: false,
            merge_fixed_links: true,
            stabilization_iterations: 0,
            gear_coupling: super::drivetrain::GearCoupling::Multirate,
            contact_step_s: super::drivetrain::DEFAULT_CONTACT_STEP_S,
            impact_substeps: 16,
            impact_torque_rate_nm_per_s: 500.0,
        }
    }
}

impl PhysicsConfig {
    /// Checks ranges; the message names the key.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |k: &str, r: String| Err((k.to_string(), r));
        if !(self.dt_s > 0.0 && self.dt_s <= 0.02) {
            return bad("dt_s", format!("{} must be in (0, 0.02] s", self.dt_s));
        }
        if !(self.contact_step_s >= 1e-6 && self.contact_step_s <= 0.02) {
            return bad("contact_step_s", format!("{} must be in [1e-6, 0.02] s", self.contact_step_s));
        }
        if self.substeps == 0 || self.substeps > 64 {
            return bad("substeps", format!("{} must be in 1..=64", self.substeps));
        }
        if self.pgs_iterations == 0 || self.pgs_iterations > 64 {
            return bad("pgs_iterations", format!("{} must be in 1..=64", self.pgs_iterations));
        }
        if self.impact_substeps == 0 || self.impact_substeps > 64 {
            return bad("impact_substeps", format!("{} must be in 1..=64", self.impact_substeps));
        }
        if !(self.impact_torque_rate_nm_per_s > 0.0 && self.impact_torque_rate_nm_per_s.is_finite()) {
            return bad("impact_torque_rate_nm_per_s", format!("{} must be positive and finite", self.impact_torque_rate_nm_per_s));
        }
        if self.stabilization_iterations > 64 {
            return bad("stabilization_iterations", format!("{} must be in 0..=64", self.stabilization_iterations));
        }
        if !(self.joint_natural_frequency_hz > 0.0 && self.joint_natural_frequency_hz.is_finite()) {
            return bad("joint_natural_frequency_hz", "must be positive and finite".into());
        }
        if !(self.joint_damping_ratio > 0.0 && self.joint_damping_ratio.is_finite()) {
            return bad("joint_damping_ratio", "must be positive and finite".into());
        }
        if !self.gravity_m_s2.is_finite() {
            return bad("gravity_m_s2", "must be finite".into());
        }
        Ok(())
    }
}

impl PhysicsConfig {
    /// The setting that should bring a closure residual of `closure_mm` at this one
    /// within `target_mm`: the residual falls as the square of the substeps (the shipped
    /// model's frontier at 2 PGS iterations, docs/physics.md: 4 → 8 → 12 substeps gave
    /// 0.032 → 0.0079 → 0.0035 mm), with a fifth to spare, and at least two PGS
    /// iterations (one leaves the joints' coupling unresolved).
    pub fn suggested_for(&self, closure_mm: f64, target_mm: f64) -> PhysicsConfig {
        let factor = (closure_mm / target_mm).sqrt() * 1.2;
        let substeps = ((self.substeps as f64 * factor).ceil() as usize).max(self.substeps + 1);
        PhysicsConfig { substeps, pgs_iterations: self.pgs_iterations.max(2), ..self.clone() }
    }
}
