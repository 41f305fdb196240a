//! The forward kinematics of a Delta as built: six rods, ball centre to ball centre.
//!
//! A Delta with geometric errors is no longer the closed-form one: a rod pair that is
//! not a parallelogram lets the platform tilt, so its pose has six unknowns, held by six
//! rods. `RodClosure::platform_pose` solves them by Newton's method from a nearby pose.
//! The same solve assembles a deviated mechanism (`geometric_errors.rs`) and gives the
//! built machine's FK (`built_geometry.rs`), for the true plant and for a calibrated
//! model alike.

use nalgebra::{Isometry3, Matrix6, Translation3, Unit, UnitQuaternion, Vector3, Vector6};

use crate::robot::{DeltaGeometry, JointKind, LinkId, Mechanism};

/// One rod: its link, the balls at both of its ends, where they sit on the upper arm
/// and on the platform.
#[derive(Debug, Clone)]
pub(crate) struct Rod {
    pub(crate) arm: usize,
    pub(crate) link: LinkId,
    pub(crate) elbow_closure: usize,
    pub(crate) wrist_closure: usize,
}

/// The mechanism's rods and where they attach, found from its loop closures.
#[derive(Debug, Clone)]
pub struct RodClosure {
    pub(crate) rods: Vec<Rod>,
    pub(crate) platform: LinkId,
    shoulders: [usize; 3],
    joint_sign: [f64; 3],
    pub(crate) theta_home: [f64; 3],
}

impl RodClosure {
    /// The rods of `m`: each arm's closures from an upper arm to a rod, and that rod's
    /// closure to the platform. None when the mechanism is not built that way.
    pub fn of(m: &Mechanism, g: &DeltaGeometry) -> Option<Self> {
        let mut rods = Vec::new();
        for (arm, a) in g.arms.iter().enumerate() {
            for (elbow_closure, c) in m.closures.iter().enumerate().filter(|(_, c)| c.link2 == a.upper_arm_link) {
                let wrist_closure = m.closures.iter().position(|w| w.link1 == c.link1 && w.link2 == g.platform_link)?;
                rods.push(Rod { arm, link: c.link1, elbow_closure, wrist_closure });
            }
        }
        (rods.len() == 6 && (0..3).all(|i| rods.iter().filter(|r| r.arm == i).count() == 2)).then_some(RodClosure {
            rods,
            platform: g.platform_link,
            shoulders: [0, 1, 2].map(|i| g.arms[i].shoulder_joint),
            joint_sign: [0, 1, 2].map(|i| g.arms[i].joint_sign),
            theta_home: [0, 1, 2].map(|i| g.arms[i].theta_home_rad),
        })
    }

    /// The upper arm's pose at theta_i (rad, below the base plane), and its shoulder
    /// axis (world) times the joint's sign: the elbow's velocity per θ̇ is that × (elbow − shoulder).
    fn upper_arm_pose(&self, m: &Mechanism, arm: usize, theta: f64) -> (Isometry3<f64>, Vector3<f64>) {
        let joint = &m.joints[self.shoulders[arm]];
        let axis = match &joint.kind {
            JointKind::Revolute { axis, .. } => *axis,
            _ => Unit::new_normalize(Vector3::y()),
        };
        let q = (theta - self.theta_home[arm]) * self.joint_sign[arm];
        let frame = m.links[joint.parent].zero_pose * joint.origin;
        (frame * UnitQuaternion::from_axis_angle(&axis, q), frame.rotation * axis.into_inner() * self.joint_sign[arm])
    }

    /// Each rod at the shoulders' `theta`.
    pub(crate) fn rods_at(&self, m: &Mechanism, theta: &[f64; 3]) -> Vec<RodAt> {
        let arms = [0, 1, 2].map(|i| self.upper_arm_pose(m, i, theta[i]));
        self.rods
            .iter()
            .map(|r| {
                let (e, w) = (&m.closures[r.elbow_closure], &m.closures[r.wrist_closure]);
                let (pose, axis) = arms[r.arm];
                let elbow = (pose * e.anchor2).translation.vector;
                RodAt {
                    arm: r.arm,
                    elbow,
                    d_elbow: axis.cross(&(elbow - pose.translation.vector)),
                    length: (w.anchor1.translation.vector - e.anchor1.translation.vector).norm(),
                    wrist: w.anchor2.translation.vector,
                }
            })
            .collect()
    }

    /// The six rods' length residuals at `pose`, and their derivatives by a small
    /// translation and rotation of the platform (the rotation applied on the left, in
    /// the base frame): rod k's row is (u_kᵀ, ((R w_k) × u_k)ᵀ), u_k the unit vector
    /// from its elbow ball to its wrist ball.
    fn residual(rods: &[RodAt], pose: &Isometry3<f64>) -> (Vector6<f64>, Matrix6<f64>) {
        let mut r = Vector6::zeros();
        let mut j = Matrix6::zeros();
        for (k, rod) in rods.iter().enumerate() {
            let arm = pose.rotation * rod.wrist;
            let gap = pose.translation.vector + arm - rod.elbow;
            let distance = gap.norm();
            let u = gap / distance;
            r[k] = distance - rod.length;
            j.fixed_view_mut::<1, 3>(k, 0).copy_from(&u.transpose());
            j.fixed_view_mut::<1, 3>(k, 3).copy_from(&arm.cross(&u).transpose());
        }
        (r, j)
    }

    /// The platform's pose (base frame) with the shoulders at `theta`: the six rods
    /// closed to 1e-12 m by Newton's method from `start`. None when it does not
    /// converge (no assembly near `start`).
    pub fn platform_pose(&self, m: &Mechanism, theta: &[f64; 3], start: &Isometry3<f64>) -> Option<Isometry3<f64>> {
        Self::close(&self.rods_at(m, theta), start).map(|(pose, _)| pose)
    }

    /// The same pose and ∂p/∂θ of the platform's origin there, from the one solve, by
    /// implicit differentiation of the six rods: A δx + C δθ = 0, A the residual's
    /// derivative by the pose (the solve's last) and C_ki = −u_k · ∂e_k/∂θ_i (rod k's
    /// elbow ball moves with its arm only).
    pub fn platform_pose_and_jacobian(
        &self,
        m: &Mechanism,
        theta: &[f64; 3],
        start: &Isometry3<f64>,
    ) -> Option<(Isometry3<f64>, nalgebra::Matrix3<f64>)> {
        let rods = self.rods_at(m, theta);
        let (pose, a) = Self::close(&rods, start)?;
        let mut c = nalgebra::Matrix6x3::zeros();
        for (k, rod) in rods.iter().enumerate() {
            let u = a.fixed_view::<1, 3>(k, 0).transpose();
            c[(k, rod.arm)] = -u.dot(&rod.d_elbow);
        }
        let dx = a.lu().solve(&(-c))?;
        Some((pose, dx.fixed_rows::<3>(0).into_owned()))
    }

    /// Newton's method on the six rods from `start`: the closed pose and the residual's
    /// derivative there.
    fn close(rods: &[RodAt], start: &Isometry3<f64>) -> Option<(Isometry3<f64>, Matrix6<f64>)> {
        let mut pose = *start;
        for _ in 0..50 {
            let (r, j) = Self::residual(rods, &pose);
            if r.amax() < 1e-12 {
                return Some((pose, j));
            }
            let step = j.lu().solve(&r)?;
            let turn = UnitQuaternion::from_scaled_axis(-step.fixed_rows::<3>(3).into_owned());
            pose = Isometry3::from_parts(Translation3::from(pose.translation.vector - step.fixed_rows::<3>(0)), turn * pose.rotation);
        }
        None
    }
}

/// One rod with the shoulders at some θ: its elbow ball (world) and that ball's velocity
/// per unit rate of its arm, its length, and its wrist ball in the platform frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RodAt {
    pub(crate) arm: usize,
    pub(crate) elbow: Vector3<f64>,
    pub(crate) d_elbow: Vector3<f64>,
    pub(crate) length: f64,
    pub(crate) wrist: Vector3<f64>,
}
