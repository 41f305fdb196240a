//! The physics plant: a `Mechanism` as rapier rigid bodies and joints. Nothing holds
//! the platform but its joints. Inputs are joint torques and link forces; outputs
//! are joint angles and velocities, link poses and closure residuals.

use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d_f64::math::{Pose, Vector};
use rapier3d_f64::prelude::*;

use super::convert;
use super::rigid_groups;
use crate::plant::ShoulderFriction;
use crate::plant::{Formulation, PhysicsConfig};
use crate::robot::{JointId, JointKind, LinkId, Mechanism};

/// Mass added to a link at build time (payload, or inertia reflected from a motor).
#[derive(Debug, Clone, Default)]
pub struct PlantExtras {
    /// Point payloads: (link, mass kg, position in the link frame).
    pub payloads: Vec<(LinkId, f64, Point3<f64>)>,
    /// Pure rotational inertia about a revolute joint's axis, added to its child (kg m²).
    pub joint_inertia: Vec<(JointId, f64)>,
}

#[derive(Debug, Clone)]
struct RevoluteState {
    joint: JointId,
    parent: RigidBodyHandle,
    child: RigidBodyHandle,
    /// Joint frame rotation in the parent body frame, and the axis in the joint frame.
    parent_frame: Rotation,
    axis: Vector,
    friction: ShoulderFriction,
    /// Unwrapping: last wrapped angle and whole turns.
    last_wrapped: f64,
    turns: i64,
}

#[derive(Debug, Clone)]
struct ClosureState {
    body1: RigidBodyHandle,
    anchor1: Vector,
    body2: RigidBodyHandle,
    anchor2: Vector,
}

pub struct MechanismPlant {
    pub world: PhysicsWorld,
    /// The body that carries each link, indexed like `Mechanism::links` (links merged
    /// over fixed joints share their host's body).
    pub bodies: Vec<RigidBodyHandle>,
    /// Every body once.
    hosts: Vec<RigidBodyHandle>,
    /// Each link's frame in its body's frame.
    in_host: Vec<Isometry3<f64>>,
    /// Each link's own centre of mass in its body's frame (where a link force acts).
    own_com: Vec<Vector>,
    revolutes: Vec<RevoluteState>,
    closures: Vec<ClosureState>,
    /// Joint torques queued for the next step, one per revolute joint of the tree.
    torques: Vec<f64>,
    forces: Vec<(LinkId, Vector)>,
    time_s: f64,
}

impl MechanismPlant {
    /// Builds the world at the mechanism's zero pose (every loop closed).
    pub fn build(m: &Mechanism, cfg: &PhysicsConfig, extras: &PlantExtras) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -cfg.gravity_m_s2);
        world.integration_parameters.dt = cfg.dt_s;
        world.integration_parameters.num_solver_iterations = cfg.substeps;
        world.integration_parameters.num_internal_pgs_iterations = cfg.pgs_iterations;
        world.integration_parameters.num_internal_stabilization_iterations = cfg.stabilization_iterations;
        world.integration_parameters.warmstart_joints = cfg.warmstart;
        world.integration_parameters.warmstart_coefficient = if cfg.warmstart { 1.0 } else { 0.0 };
        // no colliders take part by default, so continuous collision detection has nothing to sweep
        if !cfg.link_colliders {
            world.integration_parameters.max_ccd_substeps = 0;
        }
        let softness = SpringCoefficients::new(cfg.joint_natural_frequency_hz, cfg.joint_damping_ratio);
        // the mechanism's links never touch each other; other geometry may still touch them
        let groups = InteractionGroups::new(Group::GROUP_1, !Group::GROUP_1, InteractionTestMode::And);

        // one body per host link; merged links ride on their host at a fixed pose
        let placement = rigid_groups::placements(m, cfg.merge_fixed_links);
        let mut bodies = vec![RigidBodyHandle::invalid(); m.links.len()];
        let mut hosts = Vec::new();
        for (id, link) in m.links.iter().enumerate().filter(|(id, _)| placement[*id].host == *id) {
            let members: Vec<LinkId> = (0..m.links.len()).filter(|l| placement[*l].host == id).collect();
            let mut parts = Vec::new();
            for &l in &members {
                let i = &m.links[l].inertial;
                let own = rigid_groups::MassPart { mass_kg: i.mass_kg, com: i.com, inertia: i.inertia };
                parts.push(if l == id { own } else { own.moved(&placement[l].in_host) });
            }
            for &l in &members {
                for (_, pm, at) in extras.payloads.iter().filter(|(pl, _, _)| *pl == l) {
                    parts.push(rigid_groups::MassPart::point(*pm, if l == id { *at } else { placement[l].in_host * at }));
                }
            }
            let mut body_mass = rigid_groups::combine(&parts);
            for (j, extra) in &extras.joint_inertia {
                let joint = &m.joints[*j];
                if joint.child == id {
                    if let JointKind::Revolute { axis, .. } = &joint.kind {
                        // the child frame is the joint frame, so the axis is the same in both
                        body_mass.inertia += *extra * axis.into_inner() * axis.into_inner().transpose();
                    }
                }
            }
            let props =
                MassProperties::with_inertia_matrix(convert::point(&body_mass.com), body_mass.mass_kg, convert::mat(&body_mass.inertia));
            let builder = if id == m.root { RigidBodyBuilder::fixed() } else { RigidBodyBuilder::dynamic() };
            let body = builder.pose(convert::pose(&link.zero_pose)).additional_mass_properties(props).can_sleep(false).build();
            let handle = world.bodies.insert(body);
            if cfg.link_colliders {
                for &l in &members {
                    for shape in &m.links[l].collisions {
                        let (shape, local) = convert::shape(shape);
                        let at = convert::pose(&placement[l].in_host) * local;
                        let collider = ColliderBuilder::new(shape).position(at).density(0.0).collision_groups(groups).build();
                        world.colliders.insert_with_parent(collider, handle, &mut world.bodies);
                    }
                }
            }
            members.iter().for_each(|&l| bodies[l] = handle);
            hosts.push(handle);
        }
        let in_host: Vec<Isometry3<f64>> = placement.iter().map(|p| p.in_host).collect();

        let mut revolutes = Vec::new();
        for (jid, joint) in m.joints.iter().enumerate() {
            let (b1, b2) = (bodies[joint.parent], bodies[joint.child]);
            // the joint frame in the parent's body frame (its host's, when merged)
            let origin = in_host[joint.parent] * joint.origin;
            let data: GenericJoint = match &joint.kind {
                JointKind::Floating => continue,
                JointKind::Fixed if b1 == b2 => continue,
                JointKind::Fixed => FixedJointBuilder::new()
                    .local_frame1(convert::pose(&origin))
                    .local_frame2(Pose::IDENTITY)
                    .contacts_enabled(false)
                    .softness(softness)
                    .build()
                    .into(),
                JointKind::Revolute { axis, limits, friction } => {
                    // rapier's revolute joint turns about the local x of its frames
                    let align = GenericJoint::complete_ang_frame(convert::vec(&axis.into_inner()));
                    let frame1 = convert::pose(&origin) * Pose::from_rotation(align);
                    revolutes.push(RevoluteState {
                        joint: jid,
                        parent: b1,
                        child: b2,
                        parent_frame: convert::rot(&origin.rotation),
                        axis: convert::vec(&axis.into_inner()),
                        friction: ShoulderFriction::of(friction),
                        last_wrapped: 0.0,
                        turns: 0,
                    });
                    GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                        .local_frame1(frame1)
                        .local_frame2(Pose::from_rotation(align))
                        .limits(JointAxis::AngX, [limits.lower_rad, limits.upper_rad])
                        .contacts_enabled(false)
                        .softness(softness)
                        .build()
                }
            };
            match cfg.formulation {
                Formulation::Impulse => {
                    world.impulse_joints.insert(b1, b2, data, true);
                }
                Formulation::Multibody => {
                    if world.multibody_joints.insert(b1, b2, data, true).is_none() {
                        world.impulse_joints.insert(b1, b2, data, true);
                    }
                }
            }
        }

        let mut closures = Vec::new();
        for c in &m.closures {
            let (b1, b2) = (bodies[c.link1], bodies[c.link2]);
            let a1 = convert::vec(&(in_host[c.link1] * c.anchor1).translation.vector);
            let a2 = convert::vec(&(in_host[c.link2] * c.anchor2).translation.vector);
            let joint = SphericalJointBuilder::new().local_anchor1(a1).local_anchor2(a2).contacts_enabled(false).softness(softness).build();
            world.impulse_joints.insert(b1, b2, joint, true);
            closures.push(ClosureState { body1: b1, anchor1: a1, body2: b2, anchor2: a2 });
        }
        let n = revolutes.len();
        let own_com = m.links.iter().zip(&in_host).map(|(l, p)| convert::point(&(p * l.inertial.com))).collect();
        MechanismPlant {
            world,
            bodies,
            hosts,
            in_host,
            own_com,
            revolutes,
            closures,
            torques: vec![0.0; n],
            forces: Vec::new(),
            time_s: 0.0,
        }
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// rapier's substeps for the steps from now on.
    pub fn set_substeps(&mut self, substeps: usize) {
        self.world.integration_parameters.num_solver_iterations = substeps;
    }

    pub fn dt_s(&self) -> f64 {
        self.world.integration_parameters.dt
    }

    /// Position of a joint among the tree's revolute joints (the torque/angle index).
    pub fn revolute_index(&self, joint: JointId) -> Option<usize> {
        self.revolutes.iter().position(|r| r.joint == joint)
    }

    /// Queue a torque about a revolute joint's axis for the next step (replaces any earlier one).
    pub fn set_joint_torque(&mut self, revolute_index: usize, torque_nm: f64) {
        self.torques[revolute_index] = torque_nm;
    }

    /// Queue a world-frame force through a link's own COM for the next step (on a
    /// merged link it also turns its host body).
    pub fn add_link_force(&mut self, link: LinkId, force_n: Vector3<f64>) {
        self.forces.push((link, convert::vec(&force_n)));
    }

    /// Advances one physics step. Torques act on the child with the reaction on the
    /// parent, joint friction opposes the joint rate, and all inputs are then cleared.
    pub fn step(&mut self) {
        let dt = self.dt_s();
        for k in 0..self.revolutes.len() {
            let omega = self.joint_velocity(k);
            let friction = self.revolutes[k].friction.torque(omega, dt);
            let r = &self.revolutes[k];
            let tau = self.torques[k] + friction;
            if tau != 0.0 {
                let axis_world = *self.world.bodies[r.parent].rotation() * r.parent_frame * r.axis;
                let (parent, child) = (r.parent, r.child);
                self.world.bodies[child].add_torque(axis_world * tau, true);
                self.world.bodies[parent].add_torque(-axis_world * tau, true);
            }
        }
        for (link, force) in self.forces.drain(..) {
            let body = &mut self.world.bodies[self.bodies[link]];
            let at = body.position().transform_point(self.own_com[link]);
            body.add_force_at_point(force, at, true);
        }
        self.world.step();
        for b in &self.hosts {
            let body = &mut self.world.bodies[*b];
            body.reset_forces(false);
            body.reset_torques(false);
        }
        self.torques.iter_mut().for_each(|t| *t = 0.0);
        for k in 0..self.revolutes.len() {
            let wrapped = self.wrapped_angle(k);
            let r = &mut self.revolutes[k];
            let jump = wrapped - r.last_wrapped;
            if jump > std::f64::consts::PI {
                r.turns -= 1;
            } else if jump < -std::f64::consts::PI {
                r.turns += 1;
            }
            r.last_wrapped = wrapped;
        }
        self.time_s += self.dt_s();
    }

    fn wrapped_angle(&self, k: usize) -> f64 {
        let r = &self.revolutes[k];
        let parent = self.world.bodies[r.parent].rotation();
        let child = self.world.bodies[r.child].rotation();
        let rel = (*parent * r.parent_frame).inverse() * *child;
        // twist of the relative rotation about the joint axis
        let twist = Vector::new(rel.x, rel.y, rel.z).dot(r.axis);
        let a = 2.0 * twist.atan2(rel.w);
        crate::kinematics::wrap(a)
    }

    /// Joint angle (rad, URDF convention: 0 at the zero pose), absolute and unwrapped.
    pub fn joint_angle(&self, k: usize) -> f64 {
        let r = &self.revolutes[k];
        let wrapped = self.wrapped_angle(k);
        // account for a wrap that happened since the last step's bookkeeping
        let mut turns = r.turns;
        let jump = wrapped - r.last_wrapped;
        if jump > std::f64::consts::PI {
            turns -= 1;
        } else if jump < -std::f64::consts::PI {
            turns += 1;
        }
        wrapped + turns as f64 * std::f64::consts::TAU
    }

    /// Joint rate (rad/s) from the bodies' relative angular velocity.
    pub fn joint_velocity(&self, k: usize) -> f64 {
        let r = &self.revolutes[k];
        let parent = &self.world.bodies[r.parent];
        let child = &self.world.bodies[r.child];
        let axis_world = *parent.rotation() * r.parent_frame * r.axis;
        (child.angvel() - parent.angvel()).dot(axis_world)
    }

    pub fn link_pose(&self, link: LinkId) -> Isometry3<f64> {
        convert::to_na_pose(self.world.bodies[self.bodies[link]].position()) * self.in_host[link]
    }

    /// Number of rigid bodies in the world (links merged over fixed joints count once).
    pub fn body_count(&self) -> usize {
        self.hosts.len()
    }

    /// World positions of both anchors of every loop closure.
    pub fn closure_anchors_world(&self) -> impl Iterator<Item = (Vector3<f64>, Vector3<f64>)> + '_ {
        self.closures.iter().map(|c| {
            let p1 = self.world.bodies[c.body1].position().transform_point(c.anchor1);
            let p2 = self.world.bodies[c.body2].position().transform_point(c.anchor2);
            (convert::to_na(p1), convert::to_na(p2))
        })
    }

    /// Distance between the two anchors of every loop closure (m).
    pub fn closure_residuals_m(&self) -> impl Iterator<Item = f64> + '_ {
        self.closure_anchors_world().map(|(a, b)| (a - b).norm())
    }

    pub fn max_closure_residual_m(&self) -> f64 {
        self.closure_residuals_m().fold(0.0, f64::max)
    }

    /// True when every body pose and velocity is finite.
    pub fn is_finite(&self) -> bool {
        self.hosts.iter().all(|b| {
            let body = &self.world.bodies[*b];
            body.position().is_finite() && body.linvel().is_finite() && body.angvel().is_finite()
        })
    }
}
