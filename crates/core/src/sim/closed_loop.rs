//! The closed loop, as explicit wiring of blocks (the paper's Fig. 2):
//!
//! reference (work frame) → IK → joint references → per-joint controller (+ feedforward)
//! → motor voltage → DC motor → joint torque (+ load disturbance) → physics
//! → encoders → controller, and FK of the encoder angles → metrics/telemetry.
//!
//! The controller runs at the control rate; the plant session (motors, physics,
//! encoders, watchdog) steps at the physics rate with the voltage held in between.

use nalgebra::Vector3;
use serde::Serialize;

use super::cancel::{self, CancelToken};
use super::frame::Signals;
use super::frame::{Frame, Observer};
use crate::config::Scenario;
use crate::control::{
    BacklashCompensation, BuildContext, ControlInput, DriveReport, EncoderSetup, FeedforwardModel, RestState, TorqueFeedforward,
    VoltageFeedforward,
};
use crate::error::{Error, Result};
use crate::model::DeltaModel;
use crate::plant::{Drive, EncoderLocation, LampClearance, PlantInputs, PlantSession};
use crate::signals::disturbance;
use crate::signals::{JointReference, JointTargets};

#[derive(Debug, Clone, Serialize)]
pub struct RunOutcome {
    pub controller: String,
    pub physics_steps: u64,
    pub wall_s: f64,
    /// Wall time inside the physics step (the rest is control, motors, sensors, telemetry).
    pub physics_wall_s: f64,
    /// Set when the run stopped early (watchdog, lamp contact, or a cancellation).
    pub aborted: Option<String>,
    /// True when the stop was the caller's cancellation.
    pub cancelled: bool,
    /// The time of the last control sample (s): the duration, or less when stopped early.
    pub simulated_s: f64,
}

/// Runs the scenario with one of its controllers (by name), calling `observer` at
/// every control sample, until the end, a fault, or `cancel`.
pub fn run(model: &DeltaModel, s: &Scenario, name: &str, observer: &mut dyn Observer, cancel: &CancelToken) -> Result<RunOutcome> {
    let started = std::time::Instant::now();
    let kin = &model.kinematics;
    // the truth: the session's physics, motors and encoders; the controller keeps `model`
    super::runner::check_plant(model, s)?;
    let mut session = PlantSession::new(model, &s.plant_settings());
    let feedforward: Vec<VoltageFeedforward> = model.mechanism.actuators.iter().map(VoltageFeedforward::new).collect();
    let dt_c = s.control_dt();
    let context = BuildContext {
        model,
        known_payload_kg: s.payload_kg,
        dt_s: dt_c,
        mode: s.mode,
        feedforward: s.control.feedforward,
        encoders: EncoderSetup::of(model, &s.sensors),
    };
    let mut ctrl = s.registry.build(name, &s.controller, &context).map_err(|(key, reason)| Error::Scenario {
        file: s.source.clone(),
        location: String::new(),
        key,
        reason,
    })?;
    let mut reference = JointReference::new(kin);
    let lamp = s.lamp.as_ref().map(|l| LampClearance::new(model, l));
    // the controller's model of the torques a reference needs: the nominal model and the known payload
    let torque_ff = TorqueFeedforward::new(model, s.control.feedforward, s.payload_kg).with_friction(s.control.friction_feedforward);
    // a loop on the motor encoder alone may track the arm's reference through the nominal gear
    let compensation = (s.control.backlash_compensation && s.sensors.encoder_location == EncoderLocation::Motor).then(|| {
        // the gear's torque by the nominal statics even where the loop adds no feedforward
        let torque = TorqueFeedforward::new(model, FeedforwardModel::Statics, s.payload_kg).with_friction(s.control.friction_feedforward);
        let home = kin.ik(&kin.home).unwrap_or([0.0; 3]);
        let holding = torque.torque(&home, &[0.0; 3], &[0.0; 3]).unwrap_or([0.0; 3]);
        (BacklashCompensation::new([0, 1, 2].map(|i| context.gear(i)), s.control.backlash_band_nm, holding), torque)
    });
    // the session starts at rest at home with the motors holding
    // what the drives measure at standstill (control::RestState)
    let holding_current_a = [0, 1, 2].map(|i| session.holding_current_a(i));
    ctrl.reset(&RestState {
        theta_rad: session.outputs().theta_encoder_rad,
        holding_current_a,
        holding_voltage_v: [0, 1, 2].map(|i| session.holding_voltage(i)),
        holding_torque_nm: [0, 1, 2].map(|i| holding_current_a[i] * model.mechanism.actuators[i].joint_torque_per_amp()),
    });
    let shared_feedforward = ctrl.uses_shared_feedforward();
    let mut previous_reading: Option<[f64; 3]> = None;

    // a whole number of physics steps per control sample, the voltage held in between
    let h = s.physics_steps_per_control() as f64 * s.physics.dt_s;
    let n_control = (s.duration_s / dt_c).round() as usize;
    let (mut aborted, mut cancelled) = (None, false);
    let mut last_t = 0.0;
    for k in 0..=n_control {
        let t = k as f64 * dt_c;
        // sensors → FK
        let out = session.outputs();
        let theta_meas = out.theta_encoder_rad;
        let fk = Vector3::from(out.platform_fk_m);
        // reference → IK
        let r = s.trajectory.sample(t);
        let jr = reference.at(&s.trajectory, t)?;
        // controller (+ feedforward) → voltage
        let rate = previous_reading.map_or([0.0; 3], |p| [0, 1, 2].map(|i| (theta_meas[i] - p[i]) / dt_c));
        previous_reading = Some(theta_meas);
        let compensated = compensation.as_ref().map(|(c, torque)| {
            let tau = torque.torque(&jr.theta, &jr.rate, &jr.acceleration).unwrap_or([0.0; 3]);
            JointTargets { theta: c.motor_reference(jr.theta, tau), ..jr }
        });
        let input = ControlInput {
            t_s: t,
            dt_s: dt_c,
            theta_rad: theta_meas,
            encoders: out.encoders,
            drive: DriveReport {
                voltage_v: out.motor.map(|m| m.voltage_v),
                current_a: out.motor.map(|m| m.current_a),
                current_limited: out.motor.map(|m| m.current_limited),
            },
            theta_rate_rad_s: rate,
            reference: compensated.as_ref().unwrap_or(&jr),
            work_reference: &r,
            platform_fk_m: fk,
            model,
            known_payload_kg: s.payload_kg,
        };
        let command = ctrl.update(&input);
        let mut voltage = command.voltage;
        if shared_feedforward {
            if let Some(tau_ff) = torque_ff.torque(&jr.theta, &jr.rate, &jr.acceleration) {
                for i in 0..3 {
                    voltage[i] += feedforward[i].voltage(tau_ff[i], jr.rate[i]);
                }
            }
        }
        let over_lamp = s.lamp.as_ref().is_some_and(|l| l.is_below(&r.position));
        let (dist_tau, dist_force) = disturbance::sample(&s.disturbances, t, over_lamp);

        let clearance = lamp.as_ref().map(|l| l.clearance_m(session.plant()));
        let frame = Frame {
            t,
            reference: r.position.into(),
            fk_position: out.platform_fk_m,
            physics_position: out.platform_m,
            theta_ref: jr.theta,
            theta: theta_meas,
            voltage: out.motor.map(|m| m.voltage_v),
            voltage_command: voltage,
            current: out.motor.map(|m| m.current_a),
            joint_torque: out.motor.map(|m| m.joint_torque_nm),
            disturbance_torque: dist_tau,
            disturbance_force: dist_force.into(),
            arm_theta: out.theta_rad,
            motor_theta: out.motor_theta_rad,
            gear_torque: out.gear_torque_nm,
            signals: Signals { names: ctrl.signal_names(), values: command.signals },
            saturated: [0, 1, 2].map(|i| command.saturated[i] || out.motor[i].current_limited),
            max_closure_m: out.closure_m,
            clearance_m: clearance,
        };
        observer.observe(model, session.plant(), &frame);
        last_t = t;
        if let Some(c) = clearance.filter(|c| *c <= 0.0) {
            aborted = Some(format!("nozzle touched the lamp at t = {t:.3} s (clearance {:.3} mm)", c * 1e3));
            break;
        }
        if let Some(reason) = session.fault() {
            aborted = Some(reason.to_string());
            break;
        }
        if cancel.is_cancelled() {
            (aborted, cancelled) = (Some(cancel::message(t)), true);
            break;
        }
        if k == n_control {
            break;
        }
        let inputs = PlantInputs { drive: Drive::Voltage(voltage), load_torque_nm: dist_tau, platform_force_n: dist_force.into() };
        session.step(&inputs, h).map_err(|e| Error::Runtime(format!("t = {t:.4} s: {e}")))?;
    }
    Ok(RunOutcome {
        controller: name.to_string(),
        physics_steps: session.physics_steps(),
        wall_s: started.elapsed().as_secs_f64(),
        physics_wall_s: session.physics_wall_s(),
        simulated_s: last_t,
        aborted,
        cancelled,
    })
}
