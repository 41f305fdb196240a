//! The true plant: the nominal model with a scenario's `[plant]` deviations applied.
//! It only prepares inputs for the one plant builder (`MechanismPlant::build`) and the
//! motors and encoders; nothing on the controller's side reads it.

use nalgebra::Point3;

use super::delta_io::DeltaIo;
use crate::kinematics::{assemble, BuiltGeometry, DeltaKinematics};
use crate::model::DeltaModel;
use crate::plant::{DrivetrainModel, EncoderLocation, PlantSection, SensorSettings};
use crate::plant::{Encoder, MechanismPlant, PhysicsConfig, PlantExtras};
use crate::robot::{ActuatorSpec, DeltaMassModel, GearCompliance};
use crate::robot::{JointKind, Mechanism};

#[derive(Debug, Clone)]
pub struct TruePlant {
    /// The mechanism the physics simulates: URDF masses and friction, deviated.
    pub mechanism: Mechanism,
    /// The masses of that mechanism, as the statics sees them (for the initial rest state).
    pub masses: DeltaMassModel,
    /// That mechanism's kinematics: the drawn Delta's closed form, or the machine as
    /// built when `[plant]` has geometric errors (the analytic engine and the rest
    /// state read it; the controller never does).
    pub kinematics: DeltaKinematics,
    /// Everything on the platform: the known payload plus the unknown one.
    pub payload_kg: f64,
    payload_at: Point3<f64>,
    unknown_kg: f64,
    /// The motors, gearheads and drives the physics is driven by, one per arm.
    pub actuators: Vec<ActuatorSpec>,
    pub encoder_offset_counts: [f64; 3],
    pub encoder_noise_counts: f64,
    pub measurement_delay_samples: usize,
}

impl TruePlant {
    /// Checks deviations that only make sense against the model (an efficiency the
    /// scale would push past 1); returns (key below `plant.`, reason).
    pub fn check(model: &DeltaModel, dev: &PlantSection) -> Result<(), (String, String)> {
        let drawn = model.drawn_mechanism();
        drawn.actuators.iter().try_for_each(|a| dev.check_efficiency(a.gearhead.efficiency))?;
        drawn.actuators.iter().filter_map(|a| a.gearhead.compliance).try_for_each(|c| dev.check_backlash(c.backlash_rad))?;
        for (i, arm) in model.geometry.arms.iter().enumerate() {
            let f = drawn.joint_friction(arm.shoulder_joint);
            if let Some(s) = f.stribeck {
                dev.check_static_friction(i, s.static_nm, f.coulomb_nm)?;
            }
        }
        assemble(&mut drawn.clone(), &model.geometry, &dev.geometric_errors())
    }

    /// Checks that the sensors the settings ask for exist on the model; returns (key
    /// below `sensors.`, reason).
    pub fn check_sensors(model: &DeltaModel, sensors: &SensorSettings) -> Result<(), (String, String)> {
        let missing = model.drawn_mechanism().actuators.iter().find(|a| a.arm_encoder.is_none());
        let key = if sensors.encoder_location == EncoderLocation::Arm { "encoder_location" } else { "encoders" };
        match (sensors.fitted().contains(&EncoderLocation::Arm), missing) {
            (true, Some(a)) => Err((
                key.into(),
                format!("\"arm\" needs an <arm_encoder> on every actuator; transmission {} has none in the URDF", a.transmission),
            )),
            _ => Ok(()),
        }
    }

    /// The nominal model itself, with a known payload on the platform.
    pub fn nominal(model: &DeltaModel, payload_kg: f64) -> Self {
        Self::new(model, payload_kg, &PlantSection::default())
    }

    /// The nominal model on the ideal drivetrain (a rigid, play-free gear with the
    /// rotor on the arm, smoothed Coulomb friction): the plant the analytic kinematics,
    /// statics and dynamics are validated against.
    pub fn rigid(model: &DeltaModel, payload_kg: f64) -> Self {
        Self::new(model, payload_kg, &PlantSection { drivetrain: DrivetrainModel::Ideal, ..PlantSection::default() })
    }

    pub fn new(model: &DeltaModel, known_payload_kg: f64, dev: &PlantSection) -> Self {
        let g = &model.geometry;
        let drawn = model.drawn_mechanism();
        let mut mechanism = drawn.clone();
        let platform = mechanism.subtree(g.platform_link);
        for id in 0..mechanism.links.len() {
            let scale = if let Some(arm) = g.arms.iter().position(|a| a.upper_arm_link == id) {
                dev.upper_arm_mass_scale.arm(arm)
            } else if platform.contains(&id) {
                dev.platform_mass_scale
            } else if id == mechanism.root {
                1.0
            } else {
                dev.rod_mass_scale
            };
            let inertial = &mut mechanism.links[id].inertial;
            inertial.mass_kg *= scale;
            inertial.inertia *= scale;
        }
        let ideal = dev.drivetrain == DrivetrainModel::Ideal;
        for (i, arm) in g.arms.iter().enumerate() {
            if let JointKind::Revolute { friction, .. } = &mut mechanism.joints[arm.shoulder_joint].kind {
                friction.coulomb_nm *= dev.coulomb_friction_scale.arm(i);
                friction.viscous_nm_s_per_rad *= dev.viscous_damping_scale.arm(i);
                // the ideal drivetrain keeps the smoothed Coulomb law: no stiction
                friction.stribeck = if ideal { None } else { friction.stribeck };
                if let Some(s) = &mut friction.stribeck {
                    s.static_nm *= dev.coulomb_friction_scale.arm(i) * dev.static_friction_scale.arm(i);
                    s.velocity_rad_s *= dev.stribeck_velocity_scale.arm(i);
                }
            }
        }
        let actuators = drawn
            .actuators
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let mut a = a.clone();
                a.motor.resistance_ohm *= dev.winding_resistance_scale.arm(i);
                a.motor.torque_constant_nm_per_a *= dev.torque_constant_scale.arm(i);
                a.motor.back_emf_v_s_per_rad *= dev.torque_constant_scale.arm(i);
                a.gearhead.efficiency *= dev.gearhead_efficiency_scale.arm(i);
                if let Some(v) = dev.supply_voltage_v {
                    a.drive.supply_voltage_v = v;
                }
                a.gearhead.compliance = match (ideal, a.gearhead.compliance) {
                    (true, _) | (_, None) => None,
                    (false, Some(c)) => {
                        let stiffer = dev.gear_stiffness_scale.arm(i);
                        Some(GearCompliance {
                            backlash_rad: c.backlash_rad * dev.backlash_scale.arm(i),
                            stiffness_nm_per_rad: c.stiffness_nm_per_rad * stiffer,
                            // the same damping ratio: c scales with √k
                            damping_nm_s_per_rad: c.damping_nm_s_per_rad * stiffer.sqrt(),
                        })
                    }
                };
                a
            })
            .collect();
        // errors `check` found assemblable; one that is not leaves the loops open, which
        // the watchdog reports as the run's failure
        let errors = dev.geometric_errors();
        let mut kinematics = DeltaKinematics::new(g);
        if assemble(&mut mechanism, g, &errors).is_ok() && !errors.is_zero() {
            if let Ok(built) = BuiltGeometry::assembled(mechanism.clone(), g, &errors, [0.0; 3]) {
                kinematics = kinematics.with_built(built);
            }
        }
        let masses = DeltaMassModel::from_mechanism(&mechanism, g);
        let at = dev.unknown_payload_offset_mm.map(|v| v * 1e-3);
        TruePlant {
            mechanism,
            masses,
            kinematics,
            payload_kg: known_payload_kg + dev.unknown_payload_kg,
            payload_at: Point3::new(at[0], at[1], at[2]),
            unknown_kg: dev.unknown_payload_kg,
            actuators,
            encoder_offset_counts: [0, 1, 2].map(|i| dev.encoder_offset_counts.arm(i)),
            encoder_noise_counts: dev.encoder_noise_counts,
            measurement_delay_samples: dev.measurement_delay_samples,
        }
    }

    /// `model` as the controllers would know an identified machine: its masses (the
    /// unknown payload among the platform's), friction and motors from `dev`'s keys; the
    /// kinematics and the drawing the true plant is built from stay.
    pub fn identified_model(model: &DeltaModel, dev: &PlantSection) -> DeltaModel {
        let truth = TruePlant::new(model, 0.0, dev);
        let mut mechanism = truth.mechanism;
        mechanism.actuators = truth.actuators;
        let mut masses = truth.masses;
        masses.platform_kg += dev.unknown_payload_kg;
        model.with_identified(mechanism, masses)
    }

    /// Builds the physics, with each motor's reflected inertia on its shoulder when
    /// `with_rotors` and its gear is rigid (a compliant gear's motor side is its own
    /// degree of freedom, in the drivetrain). The known payload sits at the platform
    /// centre, the unknown one at its offset.
    pub fn build(&self, model: &DeltaModel, physics: &PhysicsConfig, with_rotors: bool) -> (MechanismPlant, DeltaIo) {
        let mut extras = PlantExtras::default();
        let platform = model.geometry.platform_link;
        let known = self.payload_kg - self.unknown_kg;
        if known > 0.0 {
            extras.payloads.push((platform, known, Point3::origin()));
        }
        if self.unknown_kg > 0.0 {
            extras.payloads.push((platform, self.unknown_kg, self.payload_at));
        }
        if with_rotors {
            for (arm, spec) in model.geometry.arms.iter().zip(&self.actuators).filter(|(_, a)| a.gearhead.compliance.is_none()) {
                extras.joint_inertia.push((arm.shoulder_joint, spec.reflected_inertia_kg_m2()));
            }
        }
        let plant = MechanismPlant::build(&self.mechanism, physics, &extras);
        let io = DeltaIo::new(model, &plant);
        (plant, io)
    }

    /// The platform's pose (base frame) on the machine as built with its shoulders at
    /// `theta` (rad): the true machine's forward kinematics, independent of the physics.
    pub fn platform_pose(&self, model: &DeltaModel, theta: &[f64; 3]) -> Option<nalgebra::Isometry3<f64>> {
        match self.kinematics.built() {
            Some(b) => b.platform_pose(&self.kinematics, theta),
            // the drawn Delta's platform only translates
            None => {
                let zero = self.mechanism.links[model.geometry.platform_link].zero_pose;
                let p = self.kinematics.fk(theta).ok()?;
                Some(nalgebra::Isometry3::from_parts(nalgebra::Translation3::from(p), zero.rotation))
            }
        }
    }

    /// The arm's inertia a rigid gear adds (the reflected rotor); none for a compliant gear.
    pub fn rotor_on_arm_kg_m2(&self, arm: usize) -> f64 {
        let a = &self.actuators[arm];
        if a.gearhead.compliance.is_none() {
            a.reflected_inertia_kg_m2()
        } else {
            0.0
        }
    }

    /// The real encoders where they sit: the model's resolution (the motor's encoder
    /// through the gear, or the arm's own), the scenario's noise plus the encoder's and
    /// the plant's extra noise, and the homing offset, all in that encoder's counts.
    pub fn encoders(&self, quantize: bool, noise_counts: f64, seed: u64, location: EncoderLocation) -> Vec<Encoder> {
        self.actuators
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let (counts_per_rev, own_noise) = match (location, &a.encoder, &a.arm_encoder) {
                    (EncoderLocation::Motor, Some(e), _) => (e.counts_per_motor_rev as f64 * a.gearhead.ratio, 0.0),
                    (EncoderLocation::Arm, _, Some(e)) => (e.counts_per_rev as f64, e.noise_counts),
                    _ => return Encoder::ideal(),
                };
                let res = std::f64::consts::TAU / counts_per_rev;
                let noise = noise_counts.hypot(self.encoder_noise_counts).hypot(own_noise);
                let encoder =
                    if quantize { Encoder::with_resolution(res, noise * res, seed.wrapping_add(i as u64)) } else { Encoder::ideal() };
                encoder.with_offset(self.encoder_offset_counts[i] * res)
            })
            .collect()
    }
}
