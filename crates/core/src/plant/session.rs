//! The twin as a plant with inputs and outputs: the one stepping API.
//!
//! A session is the true plant (physics, motors, encoders, watchdog) built from a
//! model and a scenario's `[physics]`, `[sensors]`, `[plant]` and payload. `step`
//! advances it by a communication step that is a whole number of physics steps, with
//! its inputs held (zero-order hold); the outputs are read after it. `run`'s closed
//! loop, `sweep`, `tune` and the FMU all drive this one path from inputs to physics.
//!
//! Your own controller in Rust drives it the same way:
//!
//! ```
//! use delta_twin_core::config::Scenario;
//! use delta_twin_core::plant::{Drive, PlantInputs, PlantSession};
//! use delta_twin_core::DeltaModel;
//!
//! let scenario = Scenario::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper_step.toml").as_ref())?;
//! let model = DeltaModel::load(&scenario.model_path())?;
//! let mut plant = PlantSession::new(&model, &scenario.plant_settings());
//! // the voltages that carry the arms at rest: the platform stays home
//! let hold = [0, 1, 2].map(|i| plant.holding_voltage(i));
//! for _ in 0..200 {
//!     plant.step(&PlantInputs { drive: Drive::Voltage(hold), ..PlantInputs::default() }, 1e-3)?;
//! }
//! let [x, y, z] = plant.outputs().platform_m; // work frame, m
//! assert!(x.abs().max(y.abs()).max(z.abs()) < 1e-4);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use nalgebra::{Matrix3, Vector3};

use super::delta_plant::DeltaPlant;
use super::drivetrain::{transmit, Arms, Drivetrain, GearTrain};
use super::encoder_bank::{EncoderBank, EncoderReadings};
use super::impact_substeps::ImpactSubsteps;
use super::true_plant::TruePlant;
use super::watchdog::Watchdog;
use crate::kinematics::{statics, DeltaDynamics, DeltaKinematics};
use crate::model::DeltaModel;
pub use crate::plant::PlantSettings;
use crate::plant::{DcMotor, MotorOutput};

/// How the shoulders are driven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// Motor terminal voltage commands (V), through the DC motor and drive model.
    Voltage([f64; 3]),
    /// Joint torques (N m, positive elbow down) at the gear's output: the motors'
    /// electrics are bypassed (an ideal torque source; the rotors' inertia stays in the
    /// physics, and a compliant gear still carries the torque through its play).
    JointTorque([f64; 3]),
    /// Motor currents (A) the drives' current loops hold (an ideal current loop within
    /// the drive's limits): the torque follows the true torque constant and gear.
    Current([f64; 3]),
}

/// The inputs, held over one communication step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantInputs {
    pub drive: Drive,
    /// Load torques on the shoulders (N m, positive elbow down).
    pub load_torque_nm: [f64; 3],
    /// A force on the platform (N, base axes).
    pub platform_force_n: [f64; 3],
}

impl Default for PlantInputs {
    fn default() -> Self {
        PlantInputs { drive: Drive::Voltage([0.0; 3]), load_torque_nm: [0.0; 3], platform_force_n: [0.0; 3] }
    }
}

/// Why a step was refused. A watchdog trip is not one: it is the session's state
/// (`fault`), reached by a step that ran.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error("communication step {h_s} s is not a positive whole multiple of the physics step {dt_s} s")]
    NotMultiple { h_s: f64, dt_s: f64 },
    #[error("input {name} is {value}, not a finite number")]
    NotFinite { name: &'static str, value: f64 },
    #[error("the plant stopped earlier: {0}")]
    Stopped(String),
}

/// The state after the last step, as the outputs read it. Angles in rad, positions in
/// the work frame (m).
#[derive(Debug, Clone, Copy)]
pub struct PlantOutputs {
    pub t_s: f64,
    /// The reading of the encoders the position loop reads (`[sensors]
    /// encoder_location`; quantized, noisy, offset and delayed as the plant says).
    pub theta_encoder_rad: [f64; 3],
    /// Every fitted encoder's reading, by where it sits.
    pub encoders: EncoderReadings,
    /// The physics' exact shoulder (arm) angles.
    pub theta_rad: [f64; 3],
    /// The motor sides' exact angles at the output (θ convention): the arm's through a
    /// rigid gear, on the other side of the play and the gear's twist through a compliant one.
    pub motor_theta_rad: [f64; 3],
    pub omega_rad_s: [f64; 3],
    /// The torque the gear passed to each arm over the last physics step (N m): the
    /// motor's through a rigid gear, the play's and spring's through a compliant one.
    pub gear_torque_nm: [f64; 3],
    /// The last physics step's motor outputs (voltage applied, current, joint torque);
    /// under the multirate gear coupling, those of the step's last winding sub-step.
    pub motor: [MotorOutput; 3],
    /// The motors' joint torque averaged over the last `step` (N m): what a replay in
    /// another engine applies over that step. Under the multirate coupling it parts from
    /// `motor[i].joint_torque_nm` by how much the torque moved within the step.
    pub mean_joint_torque_nm: [f64; 3],
    /// The currents the drives report: the motors' with the drives' measurement noise
    /// (`[sensors] current_noise_a`).
    pub current_measured_a: [f64; 3],
    /// FK of the encoder reading with the controller's (nominal or calibrated) kinematics;
    /// NaN where FK fails.
    pub platform_fk_m: [f64; 3],
    /// The physics platform body.
    pub platform_m: [f64; 3],
    /// The largest loop-closure residual (m); None on a plant with no loops.
    pub closure_m: Option<f64>,
}

pub struct PlantSession {
    kinematics: DeltaKinematics,
    plant: Box<dyn DeltaPlant>,
    motors: Vec<DcMotor>,
    joint_torque_per_amp: [f64; 3],
    /// The gear between each motor and its arm.
    drivetrains: [Drivetrain; 3],
    /// The contact's sub-steps in a physics step: 1 for the held coupling.
    gear_sub_steps: usize,
    /// The true arms' closed-form dynamics (the arm side of a compliant gear), which the
    /// gears' contact sub-steps move the arms by; None when every gear is rigid or the
    /// coupling takes one sub-step.
    arm_dynamics: Option<DeltaDynamics>,
    /// The arms' rates and the torques they were given at the last physics step: the
    /// rest of their acceleration (gravity, rods, friction) is what that step showed.
    last_arms: ([f64; 3], [f64; 3]),
    /// rapier's substeps per step, raised at the gears' impacts (None: always the same).
    impact_substeps: Option<ImpactSubsteps>,
    /// The fitted encoders, the set the loop reads first.
    encoders: EncoderBank,
    readings: EncoderReadings,
    /// The drives' current measurement noise (A, 1 sigma) and its stream.
    current_noise: Option<(f64, rand_chacha::ChaCha8Rng)>,
    current_measured: [f64; 3],
    watchdog: Watchdog,
    dt_s: f64,
    motor: [MotorOutput; 3],
    mean_joint_torque: [f64; 3],
    gear_torque: [f64; 3],
    /// The static torques that carry the arms at home (N m, at the gear's output).
    holding_torque: [f64; 3],
    /// The state at the last sample, read once: exact angles and rates, the encoders'
    /// reading, the closure residual.
    theta: [f64; 3],
    omega: [f64; 3],
    motor_theta: [f64; 3],
    /// The read encoders' reading and its FK (work frame), the FK kept while the reading
    /// does not change (an arm at rest reads the same counts for many samples).
    measured_fk: ([f64; 3], Vector3<f64>),
    closure_m: Option<f64>,
    fault: Option<String>,
    steps: u64,
    physics_wall_s: f64,
}

impl PlantSession {
    /// The true plant at rest at home, the motors carrying its static holding torque.
    /// Settings are taken as validated (the scenario loader and `TruePlant::check`).
    pub fn new(model: &DeltaModel, settings: &PlantSettings) -> Self {
        let truth = TruePlant::new(model, settings.payload_kg, &settings.plant);
        let plant = super::delta_plant::build(model, &truth, &settings.physics);
        let mut motors: Vec<DcMotor> = truth.actuators.iter().map(DcMotor::new).collect();
        let (home, home_rate) = (plant.theta(), plant.theta_rate());
        let hold =
            statics::holding_torques(&truth.kinematics, &truth.masses, &home, truth.payload_kg, Vector3::zeros()).unwrap_or([0.0; 3]);
        let joint_torque_per_amp = [0, 1, 2].map(|i| truth.actuators[i].joint_torque_per_amp());
        for i in 0..3 {
            motors[i].set_current(hold[i] / joint_torque_per_amp[i]);
        }
        // each compliant gear starts with its play taken up by the holding torque
        let drivetrains = [0, 1, 2].map(|i| {
            let a = &truth.actuators[i];
            match a.gearhead.compliance {
                Some(gear) => Drivetrain::Compliant(GearTrain::at_rest(gear, a.reflected_inertia_kg_m2(), home[i], hold[i])),
                None => Drivetrain::Rigid,
            }
        });
        let gear_sub_steps = settings.physics.gear_coupling.sub_steps(settings.physics.dt_s, settings.physics.contact_step_s);
        let compliant = !drivetrains.iter().all(Drivetrain::is_rigid);
        let arm_dynamics = (gear_sub_steps > 1 && compliant).then(|| {
            let rotors = [0, 1, 2].map(|i| truth.rotor_on_arm_kg_m2(i));
            DeltaDynamics::new(&truth.kinematics, &truth.masses, rotors, truth.payload_kg)
        });
        let s = &settings.sensors;
        let mut session = PlantSession {
            kinematics: model.kinematics.clone(),
            plant,
            motors,
            joint_torque_per_amp,
            drivetrains,
            gear_sub_steps,
            arm_dynamics,
            last_arms: (home_rate, hold),
            impact_substeps: ImpactSubsteps::of(&settings.physics, compliant),
            encoders: EncoderBank::new(&truth, s),
            readings: EncoderReadings::default(),
            current_noise: (s.current_noise_a > 0.0).then(|| {
                // a stream of its own, so the encoders' noise is the same with or without it
                (s.current_noise_a, <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(s.seed ^ CURRENT_NOISE_STREAM))
            }),
            current_measured: [0.0; 3],
            watchdog: Watchdog::new(model, settings.max_closure_mm * 1e-3),
            dt_s: settings.physics.dt_s,
            motor: [MotorOutput::default(); 3],
            mean_joint_torque: hold,
            gear_torque: hold,
            holding_torque: hold,
            theta: [0.0; 3],
            omega: [0.0; 3],
            motor_theta: [0.0; 3],
            measured_fk: ([f64::NAN; 3], Vector3::repeat(f64::NAN)),
            closure_m: None,
            fault: None,
            steps: 0,
            physics_wall_s: 0.0,
        };
        session.sample();
        session
    }

    /// Physics steps in a communication step of `h_s`, or why it is not a whole number.
    pub fn steps_in(&self, h_s: f64) -> Result<usize, StepError> {
        let n = (h_s / self.dt_s).round();
        if !(n >= 1.0 && (n * self.dt_s - h_s).abs() <= 1e-9 * h_s) {
            return Err(StepError::NotMultiple { h_s, dt_s: self.dt_s });
        }
        Ok(n as usize)
    }

    /// Advances by `h_s` with `inputs` held; the outputs then describe the new state.
    pub fn step(&mut self, inputs: &PlantInputs, h_s: f64) -> Result<(), StepError> {
        let n = self.steps_in(h_s)?;
        check_finite(inputs)?;
        if let Some(reason) = &self.fault {
            return Err(StepError::Stopped(reason.clone()));
        }
        let force = Vector3::from(inputs.platform_force_n);
        let rigid = self.drivetrains.iter().all(Drivetrain::is_rigid);
        // ∫ joint torque dt over the step, sub-step by sub-step
        let mut impulse = [0.0; 3];
        for _ in 0..n {
            let omega = self.plant.theta_rate();
            // a compliant gear couples through the arm's angle too
            let theta = if rigid { [0.0; 3] } else { self.plant.theta() };
            let (motors, out, per_amp) = (&mut self.motors, &mut self.motor, self.joint_torque_per_amp);
            let mut drive = |i: usize, speed: f64, h: f64| {
                out[i] = match inputs.drive {
                    Drive::Voltage(v) => motors[i].step(v[i], speed, h),
                    Drive::Current(c) => motors[i].step_current(c[i], speed, h),
                    Drive::JointTorque(t) => MotorOutput { current_a: t[i] / per_amp[i], joint_torque_nm: t[i], ..MotorOutput::default() },
                };
                impulse[i] += out[i].joint_torque_nm * h;
                out[i].joint_torque_nm
            };
            self.gear_torque = match rigid {
                // a rigid gear passes the motor's torque at the step's start, held over it
                true => [0, 1, 2].map(|i| drive(i, omega[i], self.dt_s)),
                false => {
                    let arms = arms_over_step(self.arm_dynamics.as_ref(), self.last_arms, self.dt_s, theta, omega, inputs.load_torque_nm);
                    transmit(&mut self.drivetrains, &arms, self.dt_s, self.gear_sub_steps, &mut drive)
                }
            };
            let tau = [0, 1, 2].map(|i| self.gear_torque[i] + inputs.load_torque_nm[i]);
            if let Some(schedule) = &self.impact_substeps {
                self.plant.set_substeps(schedule.for_step(self.last_arms.1, tau, self.dt_s));
            }
            self.last_arms = (omega, tau);
            self.plant.set_torques(tau);
            if force != Vector3::zeros() {
                self.plant.add_platform_force(force);
            }
            let tick = std::time::Instant::now();
            self.plant.step();
            self.physics_wall_s += tick.elapsed().as_secs_f64();
            self.steps += 1;
        }
        self.mean_joint_torque = impulse.map(|x| x / (n as f64 * self.dt_s));
        self.sample();
        Ok(())
    }

    /// Sensors and watchdog, once per communication step: the encoders' noise and the
    /// delay advance here, never on a read.
    fn sample(&mut self) {
        self.theta = self.plant.theta();
        self.omega = self.plant.theta_rate();
        self.motor_theta = [0, 1, 2].map(|i| self.drivetrains[i].motor_theta(self.theta[i]));
        self.readings = self.encoders.sample(self.theta, &self.drivetrains);
        self.current_measured = self.motor.map(|m| m.current_a);
        if let Some((sigma, rng)) = &mut self.current_noise {
            for c in &mut self.current_measured {
                *c += *sigma * super::encoder::standard_normal(rng);
            }
        }
        let measured = self.readings.at(self.encoders.read()).expect("the read encoder is fitted");
        if measured.iter().zip(&self.measured_fk.0).any(|(a, b)| a.to_bits() != b.to_bits()) {
            let kin = &self.kinematics;
            let fk = kin.fk(&measured).map(|p| kin.base_to_work(p)).unwrap_or(Vector3::repeat(f64::NAN));
            self.measured_fk = (measured, fk);
        }
        self.closure_m = self.plant.max_closure_residual_m();
        if self.fault.is_none() {
            self.fault = self
                .watchdog
                .check(self.plant.as_ref(), self.closure_m, &self.omega)
                .err()
                .map(|r| format!("watchdog at t = {:.4} s: {r}", self.plant.time_s()));
        }
    }

    pub fn outputs(&self) -> PlantOutputs {
        let kin = &self.kinematics;
        let fk = self.measured_fk.1;
        PlantOutputs {
            t_s: self.plant.time_s(),
            theta_encoder_rad: self.measured_fk.0,
            encoders: self.readings,
            theta_rad: self.theta,
            motor_theta_rad: self.motor_theta,
            omega_rad_s: self.omega,
            gear_torque_nm: self.gear_torque,
            motor: self.motor,
            mean_joint_torque_nm: self.mean_joint_torque,
            current_measured_a: self.current_measured,
            platform_fk_m: fk.into(),
            platform_m: kin.base_to_work(self.plant.platform_position()).into(),
            closure_m: self.closure_m,
        }
    }

    /// Set once the watchdog has stopped the plant; further steps are refused.
    pub fn fault(&self) -> Option<&str> {
        self.fault.as_deref()
    }

    /// Motor `i`'s present current (A): at the start, the one that holds the arms.
    pub fn holding_current_a(&self, i: usize) -> f64 {
        self.motors[i].current_a()
    }

    /// The terminal voltage that holds motor `i`'s present current at rest (V).
    pub fn holding_voltage(&self, i: usize) -> f64 {
        self.motors[i].steady_voltage(self.motors[i].current_a(), 0.0)
    }

    /// The static torques at the gears' outputs that carry the arms at home (N m): what
    /// `Drive::JointTorque` needs to hold the platform still.
    pub fn holding_torque_nm(&self) -> [f64; 3] {
        self.holding_torque
    }

    pub fn plant(&self) -> &dyn DeltaPlant {
        self.plant.as_ref()
    }

    pub fn physics_steps(&self) -> u64 {
        self.steps
    }

    /// Wall time spent inside the physics step (s).
    pub fn physics_wall_s(&self) -> f64 {
        self.physics_wall_s
    }
}

/// Mixed into the seed for the current measurement's stream.
const CURRENT_NOISE_STREAM: u64 = 0x6375_7272_656e_7473;

fn check_finite(inputs: &PlantInputs) -> Result<(), StepError> {
    let (name, drive) = match inputs.drive {
        Drive::Voltage(v) => ("voltage", v),
        Drive::JointTorque(t) => ("joint torque", t),
        Drive::Current(c) => ("current", c),
    };
    let all = [(name, drive), ("load torque", inputs.load_torque_nm), ("platform force", inputs.platform_force_n)];
    match all.iter().flat_map(|(n, v)| v.iter().map(move |x| (*n, *x))).find(|(_, x)| !x.is_finite()) {
        Some((name, value)) => Err(StepError::NotFinite { name, value }),
        None => Ok(()),
    }
}

/// The arms as the gears' contact sub-steps see them over the next physics step of
/// `dt`: the true mass matrix at `theta`, and the acceleration the last step showed
/// (`last`: its rates and the torques it gave) less what its torques gave, plus what
/// this step's load gives.
fn arms_over_step(
    dynamics: Option<&DeltaDynamics>,
    last: ([f64; 3], [f64; 3]),
    dt: f64,
    theta: [f64; 3],
    omega: [f64; 3],
    load_nm: [f64; 3],
) -> Arms {
    // one sub-step (the held coupling) reads the arms' angles and rates only
    let Some(dynamics) = dynamics else { return Arms { theta, omega, ..Arms::locked(theta) } };
    let inverse_inertia = dynamics.mass_matrix(&theta).and_then(|m| m.try_inverse()).unwrap_or_else(Matrix3::zeros);
    let (last_omega, last_tau) = last;
    let acceleration = Vector3::from_fn(|i, _| (omega[i] - last_omega[i]) / dt);
    let since = Vector3::from_fn(|i, _| last_tau[i] - load_nm[i]);
    let free = acceleration - inverse_inertia * since;
    Arms { theta, omega, inverse_inertia, free_acceleration: free.into() }
}
