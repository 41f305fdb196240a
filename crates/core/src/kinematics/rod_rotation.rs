//! The rods' rotational inertia, which Codourey's model (`dynamics.rs`) leaves out.
//!
//! Each parallelogram's two rods stay parallel to the vector r_i = p − C_i(θ_i) from the
//! forearm sphere's centre to the platform (|r_i| = the forearm length), so both turn at
//! ω_i = r_i × ṙ_i / |r_i|², ṙ_i = J θ̇ − C_i' θ̇_i: linear in θ̇, ω_i = W_i(θ) θ̇. A
//! rotational inertia I about the rods' cross axes then adds the kinetic energy
//! ½ I θ̇ᵀ R(θ) θ̇ with R = Σ_i W_iᵀ W_i (a slender rod's spin about its own axis stores
//! nothing), and Lagrange's equations give its torque
//!
//!   τ = I (R θ̈ + Ṙ θ̇ − ½ ∂(θ̇ᵀ R θ̇)/∂θ),
//!
//! linear in I. The closed form's lever-rule split of each rod's mass between its ends
//! already carries a rotational inertia (m_a m_b L²/m about the rod's centre of mass,
//! m L²/4 for an even split), so what it misses is I_rod − m_a m_b L²/m per rod: negative
//! for a uniform rod (m L²/12 − m L²/4 = −m L²/6). Identification fits that difference as
//! a column of its own (`study/identify/rigid_body.rs`), so the model's error does not
//! bend the masses.

use nalgebra::{Matrix3, Vector3};

use super::dynamics::DeltaDynamics;

/// The angle step of the derivatives of R along θ (rad).
const STEP_RAD: f64 = 1e-6;

/// R(θ) = Σ_i W_iᵀ W_i: the joint-space inertia of a unit rotational inertia on every
/// parallelogram's rods (dimensionless: the rods' rad/s per the joints', squared). None where the
/// drawn Delta does not assemble; a machine as built is taken at its drawn geometry.
pub fn rod_rotation_matrix(dynamics: &DeltaDynamics, theta: &[f64; 3]) -> Option<Matrix3<f64>> {
    let k = &dynamics.kinematics;
    let arms = k.arms_at(theta);
    let p = k.fk_of(theta, &arms).ok()?;
    let (jx, jt) = super::DeltaKinematics::jacobian_parts_of(&arms, &p);
    let jacobian = jx.try_inverse()? * jt;
    let mut r = Matrix3::zeros();
    for (i, arm) in arms.iter().enumerate() {
        let rel = p - arm.centre;
        // ṙ_i = S_i θ̇, S_i = J − C_i' e_iᵀ
        let mut s = jacobian;
        for row in 0..3 {
            s[(row, i)] -= arm.d_centre[row];
        }
        let w = rel.cross_matrix() * s / rel.norm_squared();
        r += w.transpose() * w;
    }
    Some(r)
}

/// The torque a unit rotational inertia on every parallelogram's rods takes at
/// (θ, θ̇, θ̈) (N m per kg m²).
pub fn rod_rotation_torque(dynamics: &DeltaDynamics, theta: &[f64; 3], rate: &[f64; 3], acc: &[f64; 3]) -> Option<[f64; 3]> {
    let r = rod_rotation_matrix(dynamics, theta)?;
    let (w, a) = (Vector3::from(*rate), Vector3::from(*acc));
    let mut r_dot = Matrix3::zeros();
    let mut quadratic = Vector3::zeros();
    for k in 0..3 {
        let at = |sign: f64| {
            let mut t = *theta;
            t[k] += sign * STEP_RAD;
            rod_rotation_matrix(dynamics, &t)
        };
        let d = (at(1.0)? - at(-1.0)?) / (2.0 * STEP_RAD);
        r_dot += d * w[k];
        quadratic[k] = w.dot(&(d * w));
    }
    let tau = r * a + r_dot * w - 0.5 * quadratic;
    Some([tau.x, tau.y, tau.z])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::DeltaModel;
    use crate::plant::TruePlant;

    fn dynamics() -> DeltaDynamics {
        let model = DeltaModel::load(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/delta.urdf"))).unwrap();
        let t = TruePlant::nominal(&model, 0.0);
        DeltaDynamics::new(&t.kinematics, &t.masses, [0.0; 3], 0.0)
    }

    /// The torque is the energy's: along a motion, τ · θ̇ is the rate of change of
    /// ½ θ̇ᵀ R θ̇ (the power it takes), checked by central differences in time.
    #[test]
    fn its_power_is_the_rate_of_its_kinetic_energy() {
        let d = dynamics();
        let theta = |t: f64| [0.3 + 0.2 * t.sin(), 0.25 - 0.3 * (1.3 * t).sin(), 0.35 + 0.1 * (0.7 * t).cos()];
        let rate = |t: f64| [0.2 * t.cos(), -0.39 * (1.3 * t).cos(), -0.07 * (0.7 * t).sin()];
        let acc = |t: f64| [-0.2 * t.sin(), 0.507 * (1.3 * t).sin(), -0.049 * (0.7 * t).cos()];
        let energy = |t: f64| {
            let w = Vector3::from(rate(t));
            0.5 * w.dot(&(rod_rotation_matrix(&d, &theta(t)).unwrap() * w))
        };
        for t in [0.1, 0.8, 1.7] {
            let tau = rod_rotation_torque(&d, &theta(t), &rate(t), &acc(t)).unwrap();
            let power: f64 = (0..3).map(|i| tau[i] * rate(t)[i]).sum();
            let h = 1e-4;
            let de = (energy(t + h) - energy(t - h)) / (2.0 * h);
            assert!((power - de).abs() < 1e-6 * de.abs().max(1e-3), "t {t}: power {power}, dE/dt {de}");
        }
    }
}
