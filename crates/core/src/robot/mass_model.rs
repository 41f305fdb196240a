//! How the Delta's masses load the joints, measured on the mechanism: what rides on
//! the platform, what rides on each elbow, and each upper arm's own COM. It is exact
//! for gravity (potential energy is linear in the COM heights) when each rod's COM
//! lies on the line between its two joint centres, which the loader's model has.

use nalgebra::{Point3, Vector3};
use serde::Serialize;

use super::delta_geometry::DeltaGeometry;
use super::mechanism::{JointKind, Mechanism};

#[derive(Debug, Clone, Serialize)]
pub struct ArmMass {
    /// Upper arm mass and its COM in the arm plane: distance along the arm and along
    /// n = ∂a/∂θ (pointing below the arm), from the shoulder.
    pub arm_kg: f64,
    pub com_along_m: f64,
    pub com_normal_m: f64,
    /// The upper share of the rods (and anything else on the elbow side), which moves with the elbow.
    pub elbow_kg: f64,
    /// The arm's inertia about its shoulder axis: the link's own (about the axis, with
    /// the parallel-axis term) and the elbow-borne mass at Lb (kg m²).
    pub shoulder_inertia_kg_m2: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct DeltaMassModel {
    /// Platform and everything fixed to it, plus the lower share of the rods.
    pub platform_kg: f64,
    pub arms: Vec<ArmMass>,
}

impl DeltaMassModel {
    pub fn from_mechanism(m: &Mechanism, g: &DeltaGeometry) -> Self {
        let mut platform_kg: f64 = m.subtree(g.platform_link).iter().map(|&l| m.links[l].inertial.mass_kg).sum();
        let mut arms = Vec::new();
        for arm in &g.arms {
            let link = &m.links[arm.upper_arm_link];
            let shoulder = m.joint_zero_frame(&m.joints[arm.shoulder_joint]).translation.vector;
            let com_world = link.zero_pose * link.inertial.com;
            let rel = com_world.coords - shoulder;
            let (u, z) = (Vector3::new(arm.phi_rad.cos(), arm.phi_rad.sin(), 0.0), Vector3::z());
            let (t0c, t0s) = (arm.theta_home_rad.cos(), arm.theta_home_rad.sin());
            let a = t0c * u - t0s * z;
            let n = -t0s * u - t0c * z;
            let mut elbow_kg = 0.0;
            for l in m.subtree(arm.upper_arm_link).into_iter().skip(1) {
                let mass = m.links[l].inertial.mass_kg;
                match RodSplit::of(m, g, l) {
                    Some(rod) => {
                        platform_kg += rod.lower_share * mass;
                        elbow_kg += (1.0 - rod.lower_share) * mass;
                    }
                    None => elbow_kg += mass,
                }
            }
            let joint = &m.joints[arm.shoulder_joint];
            let frame = m.joint_zero_frame(joint);
            let axis = match &joint.kind {
                JointKind::Revolute { axis, .. } => frame.rotation * axis.into_inner(),
                _ => Vector3::z(),
            };
            let r = link.zero_pose.rotation.to_rotation_matrix();
            let inertia_world = r.matrix() * link.inertial.inertia * r.matrix().transpose();
            let com = (link.zero_pose * link.inertial.com).coords - frame.translation.vector;
            let perp = com - com.dot(&axis) * axis;
            let own = axis.dot(&(inertia_world * axis)) + link.inertial.mass_kg * perp.norm_squared();
            let shoulder_inertia_kg_m2 = own + elbow_kg * g.upper_arm_m.powi(2);
            arms.push(ArmMass {
                arm_kg: link.inertial.mass_kg,
                com_along_m: rel.dot(&a),
                com_normal_m: rel.dot(&n),
                elbow_kg,
                shoulder_inertia_kg_m2,
            });
        }
        DeltaMassModel { platform_kg, arms }
    }

    /// What the lever-rule split leaves out of each arm's rods: their rotational inertia
    /// about their cross axes, less what the two point masses carry
    /// (m f (1 − f) L², f the centre of mass's share of the length L), summed over the
    /// parallelogram's rods (kg m²; `kinematics/rod_rotation.rs`). Negative for slender
    /// rods: an even split gives m L²/4, a uniform rod has m L²/12.
    pub fn rods_missing_inertia_kg_m2(m: &Mechanism, g: &DeltaGeometry) -> [f64; 3] {
        let mut out = [0.0; 3];
        for (i, arm) in g.arms.iter().enumerate() {
            for l in m.subtree(arm.upper_arm_link).into_iter().skip(1) {
                let Some(rod) = RodSplit::of(m, g, l) else { continue };
                let link = &m.links[l];
                let (axis, length) = (rod.span.normalize(), rod.span.norm());
                let r = link.zero_pose.rotation.to_rotation_matrix();
                let inertia = r.matrix() * link.inertial.inertia * r.matrix().transpose();
                let cross = 0.5 * (inertia.trace() - axis.dot(&(inertia * axis)));
                let f = rod.lower_share;
                out[i] += cross - link.inertial.mass_kg * f * (1.0 - f) * length * length;
            }
        }
        out
    }
}

/// A rod closed onto the platform, split by the lever rule between its top joint and its
/// closure anchor.
struct RodSplit {
    /// Top joint to closure anchor, at the zero pose (m).
    span: Vector3<f64>,
    /// The share of its mass that goes to the platform end: where its centre of mass
    /// lies along the span.
    lower_share: f64,
}

impl RodSplit {
    /// Link `l` as such a rod, or None if it closes onto nothing.
    fn of(m: &Mechanism, g: &DeltaGeometry, l: usize) -> Option<Self> {
        let c = m.closures.iter().find(|c| c.link1 == l && c.link2 == g.platform_link)?;
        let top: Point3<f64> = m.links[l].zero_pose.translation.vector.into();
        let bottom = m.closure_anchor_world(l, &c.anchor1);
        let com = m.links[l].zero_pose * m.links[l].inertial.com;
        let span = bottom - top;
        Some(RodSplit { span, lower_share: ((com - top).dot(&span) / span.norm_squared()).clamp(0.0, 1.0) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped rods: 0.074 kg over 0.8 m, 0.00714706 kg m² about their cross axes at
    /// the centre of mass, which sits at mid-length, so the split carries m L²/4 of each.
    #[test]
    fn the_shipped_rods_miss_their_cross_inertia_less_the_even_splits() {
        let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/delta.urdf"));
        let model = crate::model::DeltaModel::load(path).unwrap();
        let missing = DeltaMassModel::rods_missing_inertia_kg_m2(&model.mechanism, &model.geometry);
        let per_rod = 0.00714706266666667 - 0.074 * 0.8 * 0.8 / 4.0;
        for m in missing {
            assert!((m - 2.0 * per_rod).abs() < 1e-9, "{m} against {}", 2.0 * per_rod);
        }
    }
}
