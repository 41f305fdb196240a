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

    /// The upper arm's pose at theta_i (rad, below the base plane).
    fn upper_arm_pose(&self, m: &Mechanism, arm: usize, theta: f64) -> Isometry3<f64> {
        let joint = &m.joints[self.shoulders[arm]];
        let axis = match &joint.kind {
            JointKind::Revolute { axis, .. } => *axis,
            _ => Unit::new_normalize(Vector3::y()),
        };
        let q = (theta - self.theta_home[arm]) * self.joint_sign[arm];
        m.links[joint.parent].zero_pose * joint.origin * UnitQuaternion::from_axis_angle(&axis, q)
    }

    /// Each rod's elbow ball (world), its length, and its wrist ball in the platform frame.
    pub(crate) fn rods_at(&self, m: &Mechanism, theta: &[f64; 3]) -> Vec<(Vector3<f64>, f64, Vector3<f64>)> {
        let arms = [0, 1, 2].map(|i| self.upper_arm_pose(m, i, theta[i]));
        self.rods
            .iter()
            .map(|r| {
                let (e, w) = (&m.closures[r.elbow_closure], &m.closures[r.wrist_closure]);
                let elbow = (arms[r.arm] * e.anchor2).translation.vector;
                let length = (w.anchor1.translation.vector - e.anchor1.translation.vector).norm();
                (elbow, length, w.anchor2.translation.vector)
            })
            .collect()
    }

    /// The platform's pose (base frame) with the shoulders at `theta`: the six rods
    /// closed to 1e-12 m, from `start`. None when Newton's method does not converge
    /// (no assembly near `start`).
    pub fn platform_pose(&self, m: &Mechanism, theta: &[f64; 3], start: &Isometry3<f64>) -> Option<Isometry3<f64>> {
        let rods = self.rods_at(m, theta);
        let pose = |x: &Vector6<f64>| {
            Translation3::from(start.translation.vector + x.fixed_rows::<3>(0))
                * UnitQuaternion::from_scaled_axis(x.fixed_rows::<3>(3).into_owned())
                * start.rotation
        };
        let residual = |x: &Vector6<f64>| {
            let p = pose(x);
            Vector6::from_iterator(
                rods.iter().map(|(elbow, length, wrist)| (p * nalgebra::Point3::from(*wrist)).coords.metric_distance(elbow) - length),
            )
        };
        let mut x = Vector6::zeros();
        for _ in 0..50 {
            let r = residual(&x);
            if r.amax() < 1e-12 {
                return Some(pose(&x));
            }
            let h = 1e-7;
            let mut j = Matrix6::zeros();
            for k in 0..6 {
                let mut dx = Vector6::zeros();
                dx[k] = h;
                j.set_column(k, &((residual(&(x + dx)) - residual(&(x - dx))) / (2.0 * h)));
            }
            x -= j.lu().solve(&r)?;
        }
        let r = residual(&x);
        (r.amax() < 1e-10).then(|| pose(&x))
    }
}
