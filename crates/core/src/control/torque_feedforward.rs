//! The model-based joint torque the feedforward asks of each motor, from the nominal
//! model only (the controller's side never sees `[plant]`):
//! - `statics`: gravity (the statics' holding torque) plus the rotor's reflected
//!   inertia times the reference acceleration, plus the joint friction to overcome;
//! - `dynamics`: computed torque from the closed-form dynamics (Codourey's model: arm,
//!   rod and platform inertia and the coupling through the Jacobian, gravity), plus the
//!   same friction.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::kinematics::dynamics::DeltaDynamics;
use crate::kinematics::statics;
use crate::model::DeltaModel;
use crate::robot::JointFriction;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FeedforwardModel {
    /// No model: the controller alone (its integrator starts holding the rest pose).
    None,
    #[default]
    Statics,
    Dynamics,
}

#[derive(Debug, Clone)]
pub struct TorqueFeedforward {
    kind: FeedforwardModel,
    dynamics: DeltaDynamics,
    reflected_kg_m2: [f64; 3],
    friction: [JointFriction; 3],
}

impl TorqueFeedforward {
    /// From the nominal model and the payload the controller knows about.
    pub fn new(model: &DeltaModel, kind: FeedforwardModel, known_payload_kg: f64) -> Self {
        let reflected_kg_m2 = model.reflected_inertias_kg_m2();
        let friction = [0, 1, 2].map(|i| model.mechanism.joint_friction(model.geometry.arms[i].shoulder_joint));
        TorqueFeedforward { kind, dynamics: model.dynamics(reflected_kg_m2, known_payload_kg), reflected_kg_m2, friction }
    }

    /// The same, with the joint friction left out when `include` is false.
    pub fn with_friction(mut self, include: bool) -> Self {
        if !include {
            self.friction = self.friction.map(|_| JointFriction::default());
        }
        self
    }

    pub fn kind(&self) -> FeedforwardModel {
        self.kind
    }

    /// The joint torques (N m, positive = elbow down) for the reference (θ, θ̇, θ̈);
    /// None when there is no feedforward.
    pub fn torque(&self, theta: &[f64; 3], rate: &[f64; 3], acc: &[f64; 3]) -> Option<[f64; 3]> {
        let d = &self.dynamics;
        let model = match self.kind {
            FeedforwardModel::None => return None,
            FeedforwardModel::Statics => {
                let g = statics::holding_torques(&d.kinematics, &d.masses, theta, d.payload_kg, Vector3::zeros()).unwrap_or([0.0; 3]);
                [0, 1, 2].map(|i| g[i] + self.reflected_kg_m2[i] * acc[i])
            }
            FeedforwardModel::Dynamics => d.inverse(theta, rate, acc).unwrap_or([0.0; 3]),
        };
        Some([0, 1, 2].map(|i| model[i] - self.friction[i].torque_nm(rate[i])))
    }
}
