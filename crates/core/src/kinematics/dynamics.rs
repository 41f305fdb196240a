//! The Delta's rigid-body dynamics in closed form, after Codourey's simplified model
//! (A. Codourey, "Dynamic modeling of parallel robots for computed-torque control
//! implementation", Int. J. Robotics Research 17(12), 1998): each rod's mass is split
//! between its elbow and its platform end (the lever rule of `DeltaMassModel`), the
//! rods' rotational inertia is neglected, and the platform with everything on it is a
//! point mass. Each upper arm turns about its shoulder with its own URDF inertia, the
//! elbow-borne rod masses at Lb and the motor's reflected inertia.
//!
//! With p(θ) the platform position and ṗ = J θ̇, virtual work gives
//!   τ = I θ̈ + m_p Jᵀ p̈ + ∂V/∂θ,   p̈ = J θ̈ + A⁻¹ b,
//! where I = diag(I_arm), V the potential (the statics' holding torque is ∂V/∂θ), and
//! A p̈ = B θ̈ + b is the second derivative of the loop constraints |p − c_i(θ_i)|² = La²
//! (A's rows (p − c_i)ᵀ, B = diag((p − c_i)·c_i'), b_i = (p − c_i)·c_i'' θ̇_i² − |ṗ − c_i' θ̇_i|²).
//! So the mass matrix is M = I + m_p JᵀJ and the velocity term m_p Jᵀ A⁻¹ b.

use nalgebra::{Matrix3, Vector3};

use super::delta::DeltaKinematics;
use super::statics::{self, GRAVITY_M_S2};
use crate::robot::DeltaMassModel;

/// Joint torques as a function of the joint angles and rates (friction, springs).
pub type JointTorques<'a> = dyn Fn(&[f64; 3], &[f64; 3]) -> [f64; 3] + 'a;

#[derive(Debug, Clone)]
pub struct DeltaDynamics {
    pub kinematics: DeltaKinematics,
    pub masses: DeltaMassModel,
    /// Each arm's inertia about its shoulder axis: the link, the elbow-borne rod masses
    /// at Lb, and the reflected rotor inertia (kg m²).
    pub arm_inertia: [f64; 3],
    /// Payload on the platform (kg), on top of the platform's share of the masses.
    pub payload_kg: f64,
}

/// Where the platform is and how it moves at a joint state.
#[derive(Debug, Clone, Copy)]
pub struct PlatformMotion {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub jacobian: Matrix3<f64>,
    /// p̈ − J θ̈: the platform acceleration the joint rates alone cause.
    pub bias_acceleration: Vector3<f64>,
}

impl DeltaDynamics {
    /// From the kinematics and the masses, the reflected rotor inertias, and a payload.
    pub fn new(kinematics: &DeltaKinematics, masses: &DeltaMassModel, reflected_kg_m2: [f64; 3], payload_kg: f64) -> Self {
        let arm_inertia = [0, 1, 2].map(|i| masses.arms[i].shoulder_inertia_kg_m2 + reflected_kg_m2[i]);
        DeltaDynamics { kinematics: kinematics.clone(), masses: masses.clone(), arm_inertia, payload_kg }
    }

    /// The platform's point mass: its share of the masses plus the payload (kg).
    pub fn platform_mass_kg(&self) -> f64 {
        self.masses.platform_kg + self.payload_kg
    }

    /// Position, velocity, Jacobian and the bias acceleration A⁻¹ b at (θ, θ̇).
    pub fn motion(&self, theta: &[f64; 3], rate: &[f64; 3]) -> Option<PlatformMotion> {
        let k = &self.kinematics;
        if k.built().is_some() {
            return self.built_motion(theta, rate);
        }
        let arms = k.arms_at(theta);
        let p = k.fk_of(theta, &arms).ok()?;
        let (jx, jt) = DeltaKinematics::jacobian_parts_of(&arms, &p);
        let jx_inv = jx.try_inverse()?;
        let jacobian = jx_inv * jt;
        let velocity = jacobian * Vector3::from(*rate);
        let mut b = Vector3::zeros();
        for (i, arm) in arms.iter().enumerate() {
            let (s, c, u) = (arm.sin, arm.cos, k.radial(i));
            let rel = p - arm.centre;
            let ddc = k.upper_arm * (-c * u + s * Vector3::z());
            let slip = velocity - arm.d_centre * rate[i];
            b[i] = rel.dot(&ddc) * rate[i] * rate[i] - slip.norm_squared();
        }
        Some(PlatformMotion { position: p, velocity, jacobian, bias_acceleration: jx_inv * b })
    }

    /// The same on a machine as built, from its FK p(θ) and Jacobian (one six-rod
    /// solve), and the bias acceleration p̈ at θ̈ = 0, the second derivative of p along
    /// θ̇, by a central second difference over 1 mrad of the motion.
    fn built_motion(&self, theta: &[f64; 3], rate: &[f64; 3]) -> Option<PlatformMotion> {
        let k = &self.kinematics;
        let (position, jacobian) = k.built()?.fk_and_jacobian(k, theta)?;
        let w = Vector3::from(*rate);
        let velocity = jacobian * w;
        let speed = w.amax();
        let bias_acceleration = if speed > 0.0 {
            let s = 1e-3 / speed;
            let at = |sign: f64| k.fk(&[0, 1, 2].map(|i| theta[i] + sign * s * rate[i])).ok();
            (at(1.0)? - 2.0 * position + at(-1.0)?) / (s * s)
        } else {
            Vector3::zeros()
        };
        Some(PlatformMotion { position, velocity, jacobian, bias_acceleration })
    }

    /// M(θ) = diag(I_arm) + m_p JᵀJ.
    pub fn mass_matrix(&self, theta: &[f64; 3]) -> Option<Matrix3<f64>> {
        let j = self.motion(theta, &[0.0; 3])?.jacobian;
        Some(Matrix3::from_diagonal(&Vector3::from(self.arm_inertia)) + self.platform_mass_kg() * j.transpose() * j)
    }

    /// The gravity torques ∂V/∂θ (the statics' holding torques).
    pub fn gravity(&self, theta: &[f64; 3]) -> Option<[f64; 3]> {
        statics::holding_torques(&self.kinematics, &self.masses, theta, self.payload_kg, Vector3::zeros())
    }

    /// Inverse dynamics: the shoulder torques (N m, positive = elbow down) for θ̈ at (θ, θ̇).
    pub fn inverse(&self, theta: &[f64; 3], rate: &[f64; 3], acc: &[f64; 3]) -> Option<[f64; 3]> {
        let m = self.motion(theta, rate)?;
        let a = Vector3::from(*acc);
        let p_acc = m.jacobian * a + m.bias_acceleration;
        let inertial = Vector3::from(self.arm_inertia).component_mul(&a) + self.platform_mass_kg() * m.jacobian.transpose() * p_acc;
        let g = statics::holding_torques_with(&self.kinematics, &self.masses, theta, &m.jacobian, self.payload_kg, Vector3::zeros());
        Some([0, 1, 2].map(|i| inertial[i] + g[i]))
    }

    /// Forward dynamics: θ̈ under shoulder torques τ at (θ, θ̇).
    pub fn forward(&self, theta: &[f64; 3], rate: &[f64; 3], tau: &[f64; 3]) -> Option<[f64; 3]> {
        let m = self.motion(theta, rate)?;
        let g = statics::holding_torques_with(&self.kinematics, &self.masses, theta, &m.jacobian, self.payload_kg, Vector3::zeros());
        let mass = Matrix3::from_diagonal(&Vector3::from(self.arm_inertia)) + self.platform_mass_kg() * m.jacobian.transpose() * m.jacobian;
        let rhs = Vector3::from(*tau) - Vector3::from(g) - self.platform_mass_kg() * m.jacobian.transpose() * m.bias_acceleration;
        let acc = mass.cholesky()?.solve(&rhs);
        Some([acc.x, acc.y, acc.z])
    }

    /// Kinetic plus potential energy (J), the potential's zero at θ = 0 and p_z = 0.
    pub fn energy(&self, theta: &[f64; 3], rate: &[f64; 3]) -> Option<f64> {
        let m = self.motion(theta, rate)?;
        let kinetic = 0.5 * (0..3).map(|i| self.arm_inertia[i] * rate[i] * rate[i]).sum::<f64>()
            + 0.5 * self.platform_mass_kg() * m.velocity.norm_squared();
        let mut potential = self.platform_mass_kg() * GRAVITY_M_S2 * m.position.z;
        for (i, a) in self.masses.arms.iter().enumerate() {
            let (s, c) = theta[i].sin_cos();
            let z_elbow = -self.kinematics.upper_arm * s;
            let z_arm = -a.com_along_m * s - a.com_normal_m * c;
            potential += GRAVITY_M_S2 * (a.elbow_kg * z_elbow + a.arm_kg * z_arm);
        }
        Some(kinetic + potential)
    }

    /// One fixed step of the classical fourth-order Runge–Kutta scheme under constant
    /// torques; `torque` may add state-dependent terms (friction) to τ.
    pub fn rk4(&self, theta: &[f64; 3], rate: &[f64; 3], dt: f64, torque: &JointTorques<'_>) -> Option<([f64; 3], [f64; 3])> {
        let f = |th: &[f64; 3], w: &[f64; 3]| -> Option<([f64; 3], [f64; 3])> { Some((*w, self.forward(th, w, &torque(th, w))?)) };
        let add = |x: &[f64; 3], d: &[f64; 3], h: f64| [0, 1, 2].map(|i| x[i] + h * d[i]);
        let (k1t, k1w) = f(theta, rate)?;
        let (k2t, k2w) = f(&add(theta, &k1t, dt / 2.0), &add(rate, &k1w, dt / 2.0))?;
        let (k3t, k3w) = f(&add(theta, &k2t, dt / 2.0), &add(rate, &k2w, dt / 2.0))?;
        let (k4t, k4w) = f(&add(theta, &k3t, dt), &add(rate, &k3w, dt))?;
        let mix = |x: &[f64; 3], a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3]| {
            [0, 1, 2].map(|i| x[i] + dt / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]))
        };
        Some((mix(theta, &k1t, &k2t, &k3t, &k4t), mix(rate, &k1w, &k2w, &k3w, &k4w)))
    }
}
