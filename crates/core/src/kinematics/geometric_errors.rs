//! Geometric errors: how a Delta as built differs from its drawing, and the mechanism
//! re-assembled with them. The true plant applies a scenario's `[plant]` errors here;
//! a calibrated model applies the identified ones. Either way the result is a
//! mechanism whose loops close, so the one plant builder and the one rod-closure FK
//! serve both.

use nalgebra::{Isometry3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use super::rod_closure::RodClosure;
use crate::robot::{DeltaGeometry, LinkId, Mechanism};

/// Per arm (SI): lengths in m, angles in rad.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GeometricErrors {
    /// Each upper arm's length, shoulder axis to elbow balls.
    pub upper_arm_length_m: [f64; 3],
    /// Each arm's first and second rod, ball centre to ball centre.
    pub rod_a_length_m: [f64; 3],
    pub rod_b_length_m: [f64; 3],
    /// Each shoulder's radius, angle about z and height on the base.
    pub shoulder_radius_m: [f64; 3],
    pub shoulder_angle_rad: [f64; 3],
    pub shoulder_height_m: [f64; 3],
    /// The shoulder axis's tilt about the arm's radial direction.
    pub shoulder_tilt_rad: [f64; 3],
    /// Each arm's pair of wrist balls moved out along its radial direction.
    pub platform_joint_radius_m: [f64; 3],
}

impl GeometricErrors {
    /// True when the machine is built to its drawing.
    pub fn is_zero(&self) -> bool {
        *self == GeometricErrors::default()
    }
}

/// Applies `errors` to `m` and re-assembles it: shoulder frames moved
/// and tilted, elbow balls along the upper arms, wrist balls along the rods and out on
/// the platform; then the platform placed where the six rods close with the shoulders
/// at their zero, and each rod between its balls. Err names the key at fault when the
/// errors leave no assembly.
pub fn assemble(m: &mut Mechanism, g: &DeltaGeometry, e: &GeometricErrors) -> Result<(), (String, String)> {
    if e.is_zero() {
        return Ok(());
    }
    let Some(geometry) = RodClosure::of(m, g) else {
        return Err(("upper_arm_length_error_mm".into(), "the model's rods are not six closures from upper arms to the platform".into()));
    };
    for (i, arm) in g.arms.iter().enumerate() {
        let radial = Vector3::new(arm.phi_rad.cos(), arm.phi_rad.sin(), 0.0);
        let joint = &mut m.joints[arm.shoulder_joint];
        let tilt = UnitQuaternion::from_axis_angle(&Unit::new_normalize(radial), e.shoulder_tilt_rad[i]);
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), e.shoulder_angle_rad[i]);
        let at = joint.origin.translation.vector + radial * e.shoulder_radius_m[i] + Vector3::z() * e.shoulder_height_m[i];
        joint.origin = Isometry3::from_parts(Translation3::from(turn * at), turn * tilt * joint.origin.rotation);
    }
    for (k, rod) in geometry.rods.iter().enumerate() {
        let i = rod.arm;
        let first = geometry.rods.iter().position(|r| r.arm == i) == Some(k);
        let rod_error = if first { e.rod_a_length_m[i] } else { e.rod_b_length_m[i] };
        let radial = Vector3::new(g.arms[i].phi_rad.cos(), g.arms[i].phi_rad.sin(), 0.0);
        // the elbow ball along the upper arm, away from the shoulder axis
        let elbow = &mut m.closures[rod.elbow_closure].anchor2.translation.vector;
        let along = Vector3::new(elbow.x, 0.0, 0.0).normalize();
        *elbow += along * e.upper_arm_length_m[i];
        let elbow_on_rod = m.closures[rod.elbow_closure].anchor1.translation.vector;
        let wrist = &mut m.closures[rod.wrist_closure];
        let axis = (wrist.anchor1.translation.vector - elbow_on_rod).normalize();
        wrist.anchor1.translation.vector += axis * rod_error;
        wrist.anchor2.translation.vector += radial * e.platform_joint_radius_m[i];
    }
    // the tree at the joints' zero, then the free bodies where the loops close
    place_tree(m);
    let nominal = m.links[geometry.platform].zero_pose;
    let theta = geometry.theta_home;
    let Some(platform) = geometry.platform_pose(m, &theta, &nominal) else {
        return Err(("rod_a_length_error_mm".into(), "the errors leave no assembly of the rods near the zero pose".into()));
    };
    set_free_pose(m, geometry.platform, platform);
    let rods = geometry.rods_at(m, &theta);
    for (rod, at) in geometry.rods.iter().zip(rods) {
        let (elbow, wrist_on_platform) = (at.elbow, at.wrist);
        let (el, w) = (&m.closures[rod.elbow_closure], &m.closures[rod.wrist_closure]);
        let (e_local, w_local) = (el.anchor1.translation.vector, w.anchor1.translation.vector);
        let wrist = (platform * nalgebra::Point3::from(wrist_on_platform)).coords;
        let old = m.links[rod.link].zero_pose.rotation;
        // the least rotation from the drawn rod onto the built one (no spin about its axis)
        let turn =
            Rotation3::rotation_between(&(old * (w_local - e_local)), &(wrist - elbow)).map_or(UnitQuaternion::identity(), |r| r.into());
        let rotation = turn * old;
        set_free_pose(m, rod.link, Isometry3::from_parts(Translation3::from(elbow - rotation * e_local), rotation));
    }
    Ok(())
}

/// Every link's zero pose from its joints' origins, from the root.
fn place_tree(m: &mut Mechanism) {
    let mut queue = std::collections::VecDeque::from([m.root]);
    while let Some(l) = queue.pop_front() {
        for j in 0..m.joints.len() {
            if m.joints[j].parent == l {
                let child = m.joints[j].child;
                m.links[child].zero_pose = m.links[l].zero_pose * m.joints[j].origin;
                queue.push_back(child);
            }
        }
    }
}

/// Places a free-floating link (and what is fixed below it) at `pose`; its joint's
/// origin follows, so the tree stays consistent.
fn set_free_pose(m: &mut Mechanism, link: LinkId, pose: Isometry3<f64>) {
    if let Some(j) = m.joints.iter().position(|j| j.child == link) {
        let parent = m.joints[j].parent;
        m.joints[j].origin = m.links[parent].zero_pose.inverse() * pose;
    }
    m.links[link].zero_pose = pose;
    let below: Vec<LinkId> = m.subtree(link).into_iter().skip(1).collect();
    for l in below {
        if let Some(j) = m.joints.iter().position(|j| j.child == l) {
            m.links[l].zero_pose = m.links[m.joints[j].parent].zero_pose * m.joints[j].origin;
        }
    }
}
