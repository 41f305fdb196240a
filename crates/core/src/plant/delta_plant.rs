//! The mechanism block of the loop, behind one trait: the rapier physics (the twin's
//! truth, with its closure residuals and every link's pose) or the analytic surrogate
//! (`[physics] engine = "analytic"`). Everything else in the loop, motors, sensors,
//! controllers, disturbances and metrics, is the same for both.

use nalgebra::{Isometry3, Vector3};

use super::analytic::AnalyticPlant;
use super::delta_io::DeltaIo;
use super::physics::{Engine, PhysicsConfig};
use super::rapier::MechanismPlant;
use super::true_plant::TruePlant;
use crate::model::DeltaModel;
use crate::robot::LinkId;

/// The Delta mechanism as the loop drives it: shoulder torques and a platform force in,
/// shoulder angles and rates, the platform and link poses out. Angles are θ_i (rad,
/// below the base plane), positions in the base frame (m).
pub trait DeltaPlant: Send {
    fn theta(&self) -> [f64; 3];
    fn theta_rate(&self) -> [f64; 3];
    /// Queue shoulder torques (N m, positive = elbow down) for the next step.
    fn set_torques(&mut self, tau: [f64; 3]);
    /// Queue a world-frame force on the platform for the next step.
    fn add_platform_force(&mut self, f: Vector3<f64>);
    /// One physics step with the queued inputs, which are then cleared.
    fn step(&mut self);
    /// The solver substeps of the steps from now on; an engine without substeps (the
    /// analytic one, RK4 at the physics step) has nothing to change.
    fn set_substeps(&mut self, _substeps: usize) {}
    fn platform_position(&self) -> Vector3<f64>;
    /// The largest loop-closure residual (m); None where there are no loops to close.
    fn max_closure_residual_m(&self) -> Option<f64>;
    fn is_finite(&self) -> bool;
    fn time_s(&self) -> f64;
    /// A link's world pose.
    fn link_pose(&self, link: LinkId) -> Isometry3<f64>;
}

/// The true plant on the engine `physics` names.
pub fn build(model: &DeltaModel, truth: &TruePlant, physics: &PhysicsConfig) -> Box<dyn DeltaPlant> {
    match physics.engine {
        Engine::Rapier => {
            let (plant, io) = truth.build(model, physics, true);
            Box::new(RapierDelta { plant, io })
        }
        Engine::Analytic => Box::new(AnalyticPlant::new(model, truth, physics.dt_s)),
    }
}

/// rapier's mechanism seen as the Delta: which revolute joints are the shoulders.
struct RapierDelta {
    plant: MechanismPlant,
    io: DeltaIo,
}

impl DeltaPlant for RapierDelta {
    fn theta(&self) -> [f64; 3] {
        self.io.theta(&self.plant)
    }

    fn theta_rate(&self) -> [f64; 3] {
        self.io.theta_rate(&self.plant)
    }

    fn set_torques(&mut self, tau: [f64; 3]) {
        self.io.set_torques(&mut self.plant, tau)
    }

    fn add_platform_force(&mut self, f: Vector3<f64>) {
        self.plant.add_link_force(self.io.platform_link, f)
    }

    fn step(&mut self) {
        self.plant.step()
    }

    fn set_substeps(&mut self, n: usize) {
        self.plant.set_substeps(n)
    }

    fn platform_position(&self) -> Vector3<f64> {
        self.io.platform_position(&self.plant)
    }

    fn max_closure_residual_m(&self) -> Option<f64> {
        Some(self.plant.max_closure_residual_m())
    }

    fn is_finite(&self) -> bool {
        self.plant.is_finite()
    }

    fn time_s(&self) -> f64 {
        self.plant.time_s()
    }

    fn link_pose(&self, link: LinkId) -> Isometry3<f64> {
        self.plant.link_pose(link)
    }
}
