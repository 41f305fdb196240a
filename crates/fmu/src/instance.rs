//! One FMU instance as FMI 2.0 co-simulation sees it, in safe Rust: the phases, the
//! get/set rules of each causality, `do_step`, `reset`, and the log. Each instance
//! owns its values and its plant session, so instances in one process are independent.
//! `c_api` only converts pointers and catches panics around these calls.

use std::path::PathBuf;

use delta_twin_core::fmi::{Causality, FmuParameters, Kind, Runtime, Values, Var, LOG_CALLS, LOG_ERROR, VARIABLES};
use delta_twin_core::plant::{Drive, PlantInputs};

/// fmi2Status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum Status {
    Ok = 0,
    // fmi2Warning (1) is never returned: a problem is an error with its reason
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initializing,
    Stepping,
    Terminated,
}

/// Receives (status, category, message).
pub type LogSink = Box<dyn Fn(Status, &str, &str)>;

pub struct FmuInstance {
    resources: PathBuf,
    values: Values,
    runtime: Option<Runtime>,
    phase: Phase,
    time_s: f64,
    log_calls: bool,
    log: LogSink,
}

impl FmuInstance {
    pub fn new(resources: PathBuf, log_calls: bool, log: LogSink) -> Self {
        FmuInstance { resources, values: Values::default(), runtime: None, phase: Phase::Instantiated, time_s: 0.0, log_calls, log }
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Logs the reason and returns the error status.
    pub fn error(&self, reason: &str) -> Status {
        (self.log)(Status::Error, LOG_ERROR, reason);
        Status::Error
    }

    pub fn trace(&self, call: &str) {
        if self.log_calls {
            (self.log)(Status::Ok, LOG_CALLS, call);
        }
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Status {
        if let Some(c) = categories.iter().find(|c| ![LOG_ERROR, LOG_CALLS].contains(&c.as_str())) {
            return self.error(&format!("unknown log category `{c}` (known: {LOG_ERROR}, {LOG_CALLS})"));
        }
        if categories.is_empty() || categories.iter().any(|c| c == LOG_CALLS) {
            self.log_calls = on;
        }
        Status::Ok
    }

    pub fn setup_experiment(&mut self, start_s: f64) -> Status {
        if self.phase != Phase::Instantiated {
            return self.error("fmi2SetupExperiment is only allowed before initialization");
        }
        self.time_s = start_s;
        Status::Ok
    }

    pub fn enter_initialization(&mut self) -> Status {
        if self.phase != Phase::Instantiated {
            return self.error("fmi2EnterInitializationMode called twice (reset first)");
        }
        self.phase = Phase::Initializing;
        Status::Ok
    }

    /// The plant at rest at home with the final parameters; outputs describe it.
    pub fn exit_initialization(&mut self) -> Status {
        if self.phase != Phase::Initializing {
            return self.error("fmi2ExitInitializationMode without fmi2EnterInitializationMode");
        }
        match self.prepare() {
            Ok(()) => {
                self.phase = Phase::Stepping;
                Status::Ok
            }
            Err(reason) => self.error(&reason),
        }
    }

    /// Builds the session on first use; rebuilds it at home when the parameters
    /// changed or it has stepped (after a reset).
    fn prepare(&mut self) -> Result<(), String> {
        let params = FmuParameters::read(&self.values);
        match &mut self.runtime {
            None => self.runtime = Some(Runtime::load(&self.resources, &params)?),
            Some(rt) if rt.built_from != params || rt.session.physics_steps() > 0 => rt.restart(&params)?,
            Some(_) => {}
        }
        self.write_outputs();
        Ok(())
    }

    pub fn do_step(&mut self, t_s: f64, h_s: f64) -> Status {
        if self.phase != Phase::Stepping {
            return self.error(&format!("fmi2DoStep in phase {:?}: exit initialization first", self.phase));
        }
        let inputs = self.inputs();
        let Some(rt) = self.runtime.as_mut() else {
            return self.error("the plant was lost after an internal error; call fmi2Reset");
        };
        if let Err(e) = rt.session.step(&inputs, h_s) {
            return self.error(&format!("fmi2DoStep(t = {t_s} s, h = {h_s} s) refused: {e}"));
        }
        self.time_s = t_s + h_s;
        self.write_outputs();
        match self.runtime.as_ref().and_then(|rt| rt.session.fault()) {
            Some(reason) => self.error(&format!("the plant stopped: {reason}")),
            None => Status::Ok,
        }
    }

    /// Back to the state after instantiation: start values, and home on the next initialization.
    pub fn reset(&mut self) -> Status {
        self.values = Values::default();
        self.phase = Phase::Instantiated;
        self.time_s = 0.0;
        Status::Ok
    }

    pub fn terminate(&mut self) -> Status {
        self.phase = Phase::Terminated;
        Status::Ok
    }

    /// After a panic the session may be half-stepped: drop it (a reset rebuilds it).
    pub fn poison(&mut self, reason: &str) -> Status {
        self.runtime = None;
        self.error(&format!("internal error, caught at the FMI boundary: {reason}"))
    }

    fn variable(&self, vr: u32, kind: Kind) -> Result<usize, String> {
        let v = VARIABLES.get(vr as usize).ok_or(format!("no variable has value reference {vr}"))?;
        if v.kind != kind {
            return Err(format!("variable {} is {:?}, not {kind:?}", v.name, v.kind));
        }
        Ok(vr as usize)
    }

    /// fmi2Get*: values of `kind`, as f64.
    pub fn get(&mut self, vrs: &[u32], kind: Kind, out: &mut [f64]) -> Status {
        if self.phase == Phase::Initializing {
            if let Err(reason) = self.prepare() {
                return self.error(&reason);
            }
        }
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            match self.variable(*vr, kind) {
                Ok(i) => *slot = self.values.by_reference(i),
                Err(reason) => return self.error(&reason),
            }
        }
        Status::Ok
    }

    /// fmi2Set*: inputs at any time, parameters until initialization ends, outputs never.
    pub fn set(&mut self, vrs: &[u32], kind: Kind, values: &[f64]) -> Status {
        for (vr, value) in vrs.iter().zip(values) {
            let i = match self.variable(*vr, kind) {
                Ok(i) => i,
                Err(reason) => return self.error(&reason),
            };
            let v = &VARIABLES[i];
            let allowed = match v.causality {
                Causality::Input => self.phase != Phase::Terminated,
                Causality::Parameter => matches!(self.phase, Phase::Instantiated | Phase::Initializing),
                Causality::Output => false,
            };
            if !allowed {
                return self.error(&format!("variable {} ({:?}) cannot be set in phase {:?}", v.name, v.causality, self.phase));
            }
            self.values.set_by_reference(i, *value);
        }
        Status::Ok
    }

    fn inputs(&self) -> PlantInputs {
        use Var::*;
        let v = &self.values;
        let drive = if v.flag(TorqueInputs) {
            Drive::JointTorque(v.three([JointTorque1, JointTorque2, JointTorque3]))
        } else {
            Drive::Voltage(v.three([Voltage1, Voltage2, Voltage3]))
        };
        PlantInputs {
            drive,
            load_torque_nm: v.three([LoadTorque1, LoadTorque2, LoadTorque3]),
            platform_force_n: v.three([ForceX, ForceY, ForceZ]),
        }
    }

    fn write_outputs(&mut self) {
        use Var::*;
        let Some(rt) = &self.runtime else { return };
        let o = rt.session.outputs();
        let v = &mut self.values;
        let mm = |m: [f64; 3]| m.map(|x| x * 1e3);
        v.put_three([Theta1, Theta2, Theta3], o.theta_encoder_rad.map(f64::to_degrees));
        v.put_three([ThetaIdeal1, ThetaIdeal2, ThetaIdeal3], o.theta_rad.map(f64::to_degrees));
        v.put_three([MotorTheta1, MotorTheta2, MotorTheta3], o.motor_theta_rad.map(f64::to_degrees));
        let degrees = |r: Option<[f64; 3]>| r.map_or([f64::NAN; 3], |r| r.map(f64::to_degrees));
        v.put_three([MotorEncoder1, MotorEncoder2, MotorEncoder3], degrees(o.encoders.motor));
        v.put_three([ArmEncoder1, ArmEncoder2, ArmEncoder3], degrees(o.encoders.arm));
        v.put_three([Omega1, Omega2, Omega3], o.omega_rad_s.map(f64::to_degrees));
        v.put_three([Current1, Current2, Current3], o.motor.map(|m| m.current_a));
        v.put_three([Torque1, Torque2, Torque3], o.motor.map(|m| m.joint_torque_nm));
        v.put_three([XFk, YFk, ZFk], mm(o.platform_fk_m));
        v.put_three([X, Y, Z], mm(o.platform_m));
        v.put(Closure, o.closure_m.map_or(f64::NAN, |c| c * 1e3));
        v.put(WatchdogTripped, if rt.session.fault().is_some() { 1.0 } else { 0.0 });
    }
}
