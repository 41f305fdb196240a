//! The fast surrogate mechanism: the closed-form dynamics of the *true* plant
//! (Codourey's model on the `[plant]`-deviated masses, friction and geometry, the true
//! payload; a machine with geometric errors moves its platform by its six-rod FK)
//! integrated by RK4 at the physics step, with joint torques and a platform force in
//! and joint angles, rates and the platform position out. It has no loops to close,
//! so it reports no closure residual.

use nalgebra::{Isometry3, Translation3, Vector3};

use super::delta_plant::DeltaPlant;
use super::friction::ShoulderFriction;
use super::true_plant::TruePlant;
use crate::kinematics::dynamics::DeltaDynamics;
use crate::model::DeltaModel;
use crate::robot::LinkId;

#[derive(Debug, Clone)]
pub struct AnalyticPlant {
    dynamics: DeltaDynamics,
    friction: [ShoulderFriction; 3],
    theta: [f64; 3],
    rate: [f64; 3],
    torque: [f64; 3],
    platform_force: Vector3<f64>,
    dt_s: f64,
    time_s: f64,
    /// For link poses: the home pose, the links that ride on the platform, every
    /// link's zero pose.
    home: Vector3<f64>,
    platform_links: Vec<LinkId>,
    zero_poses: Vec<Isometry3<f64>>,
}

impl AnalyticPlant {
    /// At rest at the model's home pose.
    pub fn new(model: &DeltaModel, truth: &TruePlant, dt_s: f64) -> Self {
        // a compliant gear's rotor is the drivetrain's own degree of freedom
        let reflected = [0, 1, 2].map(|i| truth.rotor_on_arm_kg_m2(i));
        let friction = [0, 1, 2].map(|i| ShoulderFriction::of(&truth.mechanism.joint_friction(model.geometry.arms[i].shoulder_joint)));
        let theta = [0, 1, 2].map(|i| model.geometry.arms[i].theta_home_rad);
        AnalyticPlant {
            dynamics: DeltaDynamics::new(&truth.kinematics, &truth.masses, reflected, truth.payload_kg),
            friction,
            theta,
            rate: [0.0; 3],
            torque: [0.0; 3],
            platform_force: Vector3::zeros(),
            dt_s,
            time_s: 0.0,
            // the built machine's platform starts where its rods close, not at the drawn home
            home: match truth.kinematics.built() {
                Some(_) => truth.mechanism.links[model.geometry.platform_link].zero_pose.translation.vector,
                None => model.kinematics.home,
            },
            platform_links: model.mechanism.subtree(model.geometry.platform_link),
            zero_poses: truth.mechanism.links.iter().map(|l| l.zero_pose).collect(),
        }
    }

    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }
}

impl DeltaPlant for AnalyticPlant {
    fn theta(&self) -> [f64; 3] {
        self.theta
    }

    fn theta_rate(&self) -> [f64; 3] {
        self.rate
    }

    fn set_torques(&mut self, tau: [f64; 3]) {
        self.torque = tau;
    }

    fn add_platform_force(&mut self, f: Vector3<f64>) {
        self.platform_force += f;
    }

    fn platform_position(&self) -> Vector3<f64> {
        self.dynamics.kinematics.fk(&self.theta).unwrap_or(Vector3::repeat(f64::NAN))
    }

    fn time_s(&self) -> f64 {
        self.time_s
    }

    fn is_finite(&self) -> bool {
        self.theta.iter().chain(&self.rate).all(|v| v.is_finite())
    }

    /// One RK4 step with the queued torques (and the platform force through Jᵀ) held;
    /// smoothed Coulomb friction follows the state inside the step, LuGre friction is
    /// held over it like the rapier plant's (its bristles advance exactly). Inputs are
    /// then cleared. A state with no assembly (past a singularity) turns to NaN, which
    /// the watchdog reports.
    fn step(&mut self) {
        let d = &self.dynamics;
        let from_force = if self.platform_force == Vector3::zeros() {
            [0.0; 3]
        } else {
            d.motion(&self.theta, &self.rate).map_or([0.0; 3], |m| {
                let t = m.jacobian.transpose() * self.platform_force;
                [t.x, t.y, t.z]
            })
        };
        let mut tau = self.torque;
        let mut smooth = [None; 3];
        for (i, f) in self.friction.iter_mut().enumerate() {
            match f {
                ShoulderFriction::Smooth(law) => smooth[i] = Some(*law),
                ShoulderFriction::LuGre(_) => tau[i] += f.torque(self.rate[i], self.dt_s),
            }
        }
        let input =
            move |_: &[f64; 3], w: &[f64; 3]| [0, 1, 2].map(|i| tau[i] + from_force[i] + smooth[i].map_or(0.0, |f| f.torque_nm(w[i])));
        (self.theta, self.rate) = d.rk4(&self.theta, &self.rate, self.dt_s, &input).unwrap_or(([f64::NAN; 3], [f64::NAN; 3]));
        self.torque = [0.0; 3];
        self.platform_force = Vector3::zeros();
        self.time_s += self.dt_s;
    }

    fn max_closure_residual_m(&self) -> Option<f64> {
        None
    }

    /// The surrogate knows the platform (it only translates) and whatever is fixed
    /// to it; other links stay at their zero pose.
    fn link_pose(&self, link: LinkId) -> Isometry3<f64> {
        let pose = self.zero_poses[link];
        if self.platform_links.contains(&link) {
            Translation3::from(self.platform_position() - self.home) * pose
        } else {
            pose
        }
    }
}
