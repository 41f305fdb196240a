//! Closed-form Delta kinematics: IK per arm, FK by three-sphere intersection,
//! and the Jacobian. Pure functions of the parameters measured on the model.
//!
//! Derivation (base frame, arm i along u_i = (cos φ_i, sin φ_i, 0), θ below the plane):
//! the elbow is S_i + Lb(cos θ u_i − sin θ z). Shifting the forearm by −r u_i puts
//! its lower end on the platform centre P, so |P − C_i(θ_i)| = La with
//! C_i = (R − r + Lb cos θ_i) u_i − Lb sin θ_i z. Expanding with q = P − (R − r) u_i:
//!   A cos θ + B sin θ = C,  A = 2 Lb (q·u_i),  B = −2 Lb q_z,  C = |q|² + Lb² − La².
//! With ρ = √(A² + B²) and α = atan2(B, A): θ = α ± acos(C / ρ).

use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use super::built_geometry::BuiltGeometry;
use crate::robot::DeltaGeometry;

/// Which of the two IK solutions of an arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Branch {
    /// The elbow farther from the robot axis (the assembled Delta).
    ElbowOut,
    ElbowIn,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize)]
#[error("point ({:.3}, {:.3}, {:.3}) mm (base frame) is out of reach of arm {arm}: {how}", point_mm[0], point_mm[1], point_mm[2])]
pub struct Unreachable {
    /// 1-based arm number.
    pub arm: usize,
    pub point_mm: [f64; 3],
    /// How far the forearm would have to stretch (positive) or shrink (negative), in mm.
    pub out_of_reach_mm: f64,
    pub how: String,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("forward kinematics has no solution for theta = ({:.4}, {:.4}, {:.4}) deg: the forearm spheres do not meet ({reason})", .theta_deg[0], .theta_deg[1], .theta_deg[2])]
pub struct NoAssembly {
    pub theta_deg: [f64; 3],
    pub reason: String,
}

#[derive(Debug, Clone)]
pub struct DeltaKinematics {
    pub base_radius: f64,
    pub platform_radius: f64,
    pub upper_arm: f64,
    pub forearm: f64,
    pub phi: [f64; 3],
    pub home: Vector3<f64>,
    /// The radial unit vector of each arm, (cos φ_i, sin φ_i, 0), worked out once.
    radial: [Vector3<f64>; 3],
    /// The machine as built, when it is not the drawn Delta: IK, FK and the Jacobian
    /// then answer for it (`built_geometry.rs`); the closed form stays its first guess.
    built: Option<Arc<BuiltGeometry>>,
}

/// One arm at an angle θ: its forearm sphere's centre C(θ) and ∂C/∂θ, from one sine
/// and cosine of θ.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ArmAt {
    pub(crate) sin: f64,
    pub(crate) cos: f64,
    pub(crate) centre: Vector3<f64>,
    pub(crate) d_centre: Vector3<f64>,
}

impl DeltaKinematics {
    pub fn new(g: &DeltaGeometry) -> Self {
        let phi = g.phi();
        DeltaKinematics {
            base_radius: g.base_radius_m,
            platform_radius: g.platform_radius_m,
            upper_arm: g.upper_arm_m,
            forearm: g.forearm_m,
            phi,
            home: g.home(),
            radial: phi.map(|f| Vector3::new(f.cos(), f.sin(), 0.0)),
            built: None,
        }
    }

    /// The same Delta as built with `built`'s errors and encoder offsets.
    pub fn with_built(mut self, built: BuiltGeometry) -> Self {
        self.built = Some(Arc::new(built));
        self
    }

    /// The machine as built, if it is not the drawn Delta.
    pub fn built(&self) -> Option<&BuiltGeometry> {
        self.built.as_deref()
    }

    pub(crate) fn radial(&self, i: usize) -> Vector3<f64> {
        self.radial[i]
    }

    /// Arm `i` at θ: the sphere centre and its derivative.
    pub(crate) fn arm_at(&self, i: usize, theta: f64) -> ArmAt {
        let u = self.radial[i];
        let (sin, cos) = (theta.sin(), theta.cos());
        ArmAt {
            sin,
            cos,
            centre: (self.base_radius - self.platform_radius + self.upper_arm * cos) * u - self.upper_arm * sin * Vector3::z(),
            d_centre: self.upper_arm * (-sin * u - cos * Vector3::z()),
        }
    }

    /// Every arm at its angle.
    pub(crate) fn arms_at(&self, theta: &[f64; 3]) -> [ArmAt; 3] {
        [0, 1, 2].map(|i| self.arm_at(i, theta[i]))
    }

    /// Base-frame point from a work-frame point (the work frame sits at home).
    pub fn work_to_base(&self, p_work: Vector3<f64>) -> Vector3<f64> {
        p_work + self.home
    }

    pub fn base_to_work(&self, p_base: Vector3<f64>) -> Vector3<f64> {
        p_base - self.home
    }

    /// Coefficients of A cos θ + B sin θ = C for arm `i` (0-based).
    pub fn ik_coefficients(&self, i: usize, p: &Vector3<f64>) -> (f64, f64, f64) {
        let u = self.radial(i);
        let q = p - (self.base_radius - self.platform_radius) * u;
        let lb = self.upper_arm;
        (2.0 * lb * q.dot(&u), -2.0 * lb * q.z, q.norm_squared() + lb * lb - self.forearm * self.forearm)
    }

    /// Both solutions of arm `i`: (elbow out, elbow in), in radians.
    pub fn ik_arm(&self, i: usize, p: &Vector3<f64>) -> Result<(f64, f64), Unreachable> {
        let (a, b, c) = self.ik_coefficients(i, p);
        let rho = a.hypot(b);
        let ratio = c / rho;
        if !(ratio.abs() <= 1.0) {
            return Err(self.unreachable(i, p));
        }
        let alpha = b.atan2(a);
        let delta = ratio.acos();
        let (t1, t2) = (wrap(alpha + delta), wrap(alpha - delta));
        // elbow-out: the elbow farther out radially, i.e. the larger cos θ
        Ok(if t1.cos() >= t2.cos() { (t1, t2) } else { (t2, t1) })
    }

    /// IK on the chosen branch for all three arms; on a built machine, the elbow-out
    /// branch is its own (the elbow-in one stays the drawn Delta's).
    pub fn ik_branch(&self, p: &Vector3<f64>, branch: Branch) -> Result<[f64; 3], Unreachable> {
        let mut theta = [0.0; 3];
        for (i, t) in theta.iter_mut().enumerate() {
            let (out, inn) = self.ik_arm(i, p)?;
            *t = if branch == Branch::ElbowOut { out } else { inn };
        }
        match (&self.built, branch) {
            (Some(b), Branch::ElbowOut) => b.ik(self, p, theta).ok_or_else(|| Unreachable {
                arm: 1,
                point_mm: [p.x * 1e3, p.y * 1e3, p.z * 1e3],
                out_of_reach_mm: 0.0,
                how: "the built geometry's IK does not converge there (the edge of its reach)".into(),
            }),
            _ => Ok(theta),
        }
    }

    /// Elbow-out IK (the assembled mechanism), base-frame point in metres.
    pub fn ik(&self, p: &Vector3<f64>) -> Result<[f64; 3], Unreachable> {
        self.ik_branch(p, Branch::ElbowOut)
    }

    fn unreachable(&self, i: usize, p: &Vector3<f64>) -> Unreachable {
        // distance from P' = P − (R − r)u to the elbow circle (radius Lb in the arm plane)
        let u = self.radial(i);
        let q = p - (self.base_radius - self.platform_radius) * u;
        let t = Vector3::z().cross(&u);
        let out_of_plane = q.dot(&t);
        let in_plane = (q - out_of_plane * t).norm();
        let nearest = ((in_plane - self.upper_arm).powi(2) + out_of_plane.powi(2)).sqrt();
        let farthest = ((in_plane + self.upper_arm).powi(2) + out_of_plane.powi(2)).sqrt();
        let (mm, how) = if nearest > self.forearm {
            let d = (nearest - self.forearm) * 1e3;
            (d, format!("{d:.3} mm too far (forearm would have to stretch)"))
        } else {
            let d = (self.forearm - farthest) * 1e3;
            (-d, format!("{d:.3} mm too close (forearm would have to shrink)"))
        };
        Unreachable { arm: i + 1, point_mm: [p.x * 1e3, p.y * 1e3, p.z * 1e3], out_of_reach_mm: mm, how }
    }

    /// Centre of arm i's forearm sphere after shifting the platform joint to P.
    pub fn sphere_centre(&self, i: usize, theta: f64) -> Vector3<f64> {
        self.arm_at(i, theta).centre
    }

    /// FK: the platform at the angles `theta`; on a built machine, its six-rod FK.
    pub fn fk(&self, theta: &[f64; 3]) -> Result<Vector3<f64>, NoAssembly> {
        match &self.built {
            None => self.fk_drawn(theta),
            Some(b) => b.fk(self, theta).ok_or_else(|| NoAssembly {
                theta_deg: theta.map(f64::to_degrees),
                reason: "the built geometry's rods do not close there".into(),
            }),
        }
    }

    /// The drawn Delta's FK: intersection of the three spheres |P − C_i| = La, the
    /// solution below the base.
    pub fn fk_drawn(&self, theta: &[f64; 3]) -> Result<Vector3<f64>, NoAssembly> {
        self.fk_of(theta, &self.arms_at(theta))
    }

    /// FK from the arms already worked out at `theta`.
    pub(crate) fn fk_of(&self, theta: &[f64; 3], arms: &[ArmAt; 3]) -> Result<Vector3<f64>, NoAssembly> {
        let fail = |reason: &str| NoAssembly { theta_deg: theta.map(f64::to_degrees), reason: reason.into() };
        let c = arms.map(|a| a.centre);
        let d12 = c[1] - c[0];
        let d = d12.norm();
        if d < 1e-12 {
            return Err(fail("two sphere centres coincide"));
        }
        let ex = d12 / d;
        let c13 = c[2] - c[0];
        let i = ex.dot(&c13);
        let ey_raw = c13 - i * ex;
        let j = ey_raw.norm();
        if j < 1e-12 {
            return Err(fail("the sphere centres are collinear"));
        }
        let ey = ey_raw / j;
        let ez = ex.cross(&ey);
        // equal radii: x = d/2, y = (i² + j² − 2 i x) / 2j
        let x = d / 2.0;
        let y = (i * i + j * j - 2.0 * i * x) / (2.0 * j);
        let z2 = self.forearm * self.forearm - x * x - y * y;
        if z2 < 0.0 {
            return Err(fail("the forearms are too short to meet"));
        }
        let z = z2.sqrt();
        let base = c[0] + x * ex + y * ey;
        let (p1, p2) = (base + z * ez, base - z * ez);
        Ok(if p1.z <= p2.z { p1 } else { p2 })
    }

    /// The drawn Delta's Ṗ = J θ̇ at the configuration (θ, P). Rows of J_x are
    /// (P − C_i)ᵀ and J_θ is diagonal with (P − C_i)·∂C_i/∂θ_i, so J = J_x⁻¹ J_θ.
    pub fn jacobian_parts(&self, theta: &[f64; 3], p: &Vector3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
        Self::jacobian_parts_of(&self.arms_at(theta), p)
    }

    /// The same from the arms already worked out.
    pub(crate) fn jacobian_parts_of(arms: &[ArmAt; 3], p: &Vector3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
        let mut jx = Matrix3::zeros();
        let mut jt = Matrix3::zeros();
        for (i, arm) in arms.iter().enumerate() {
            let rel = p - arm.centre;
            jx.set_row(i, &rel.transpose());
            jt[(i, i)] = rel.dot(&arm.d_centre);
        }
        (jx, jt)
    }

    /// Platform velocity per joint rate. None at a singular configuration. A built
    /// machine's is its FK's derivative (`p` is then unused).
    pub fn jacobian(&self, theta: &[f64; 3], p: &Vector3<f64>) -> Option<Matrix3<f64>> {
        match &self.built {
            None => {
                let (jx, jt) = self.jacobian_parts(theta, p);
                jx.try_inverse().map(|inv| inv * jt)
            }
            Some(b) => b.jacobian(self, theta),
        }
    }

    /// Joint rates per platform velocity. None at a singular configuration.
    pub fn inverse_jacobian(&self, theta: &[f64; 3], p: &Vector3<f64>) -> Option<Matrix3<f64>> {
        match &self.built {
            None => self.inverse_jacobian_drawn(theta, p),
            Some(b) => b.jacobian(self, theta)?.try_inverse(),
        }
    }

    /// The drawn Delta's J⁻¹ = J_θ⁻¹ J_x.
    pub fn inverse_jacobian_drawn(&self, theta: &[f64; 3], p: &Vector3<f64>) -> Option<Matrix3<f64>> {
        let (jx, jt) = self.jacobian_parts(theta, p);
        jt.try_inverse().map(|inv| inv * jx)
    }

    /// Condition number σ_max/σ_min of J (1 is isotropic; ∞ is singular).
    pub fn condition_number(&self, theta: &[f64; 3], p: &Vector3<f64>) -> f64 {
        match self.jacobian(theta, p) {
            Some(j) => {
                let s = j.singular_values();
                let (mx, mn) = (s.max(), s.min());
                if mn > 0.0 {
                    mx / mn
                } else {
                    f64::INFINITY
                }
            }
            None => f64::INFINITY,
        }
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

impl From<Unreachable> for crate::Error {
    fn from(e: Unreachable) -> Self {
        crate::Error::Unreachable(e.to_string())
    }
}
