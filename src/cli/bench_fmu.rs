//! `delta-twin bench --fmu`: the cost of the FMU layer. The same 3 s of held voltages
//! stepped on the plant session directly, then through the exported C API in this
//! process (per step: set three voltages, fmi2DoStep, get twelve outputs), alternated
//! in one sitting; the fastest of each counts.

use serde::Serialize;
use std::ffi::{c_uint, c_void, CString};
use std::time::Instant;

use crate::error::{Error, Result};
use crate::fmu::c_api::*;
use crate::fmu::package;
use crate::fmu::variables::{guid, Var};
use crate::scenario::Scenario;
use crate::sim::{Drive, PlantInputs, PlantSession, PlantSettings};

#[derive(Debug, Serialize)]
pub struct FmuBench {
    pub scenario: String,
    /// Communication steps per run (each one physics step of 1 ms).
    pub steps: usize,
    pub session_steps_per_s: f64,
    pub fmu_steps_per_s: f64,
    /// FMU wall time over session wall time, minus one.
    pub fmu_overhead: f64,
}

const STEPS: usize = 3000;
const VOLTS: [f64; 3] = [2.0, -1.0, 0.5];

fn session_run(model: &crate::model::DeltaModel, settings: &PlantSettings) -> Result<f64> {
    let mut session = PlantSession::new(model, settings);
    let inputs = PlantInputs { drive: Drive::Voltage(VOLTS), ..PlantInputs::default() };
    let started = Instant::now();
    for _ in 0..STEPS {
        session.step(&inputs, settings.physics.dt_s).map_err(|e| Error::Runtime(e.to_string()))?;
        std::hint::black_box(session.outputs());
    }
    Ok(started.elapsed().as_secs_f64())
}

fn fmu_run(resources: &std::path::Path, dt: f64) -> Result<f64> {
    let fail = |what: &str| Error::Runtime(format!("bench --fmu: {what} failed"));
    let (name, g, uri) = (CString::new("bench").unwrap(), CString::new(guid()).unwrap(), CString::new(format!("file://{}/", resources.display())).unwrap());
    let c = unsafe { fmi2Instantiate(name.as_ptr(), 1, g.as_ptr(), uri.as_ptr(), std::ptr::null(), 0, 0) };
    if c.is_null() {
        return Err(fail("fmi2Instantiate"));
    }
    let free = |c: *mut c_void| unsafe { fmi2FreeInstance(c) };
    if unsafe { fmi2EnterInitializationMode(c) != 0 || fmi2ExitInitializationMode(c) != 0 } {
        free(c);
        return Err(fail("initialization"));
    }
    let volts = [Var::Voltage1, Var::Voltage2, Var::Voltage3].map(|v| v as c_uint);
    let outs = [Var::Theta1, Var::Theta2, Var::Theta3, Var::Omega1, Var::Omega2, Var::Omega3, Var::XFk, Var::YFk, Var::ZFk, Var::X, Var::Y, Var::Z].map(|v| v as c_uint);
    let mut values = [0.0; 12];
    let started = Instant::now();
    for k in 0..STEPS {
        let ok = unsafe {
            fmi2SetReal(c, volts.as_ptr(), 3, VOLTS.as_ptr()) == 0 && fmi2DoStep(c, k as f64 * dt, dt, 1) == 0 && fmi2GetReal(c, outs.as_ptr(), outs.len(), values.as_mut_ptr()) == 0
        };
        if !ok {
            free(c);
            return Err(fail(&format!("step {k}")));
        }
    }
    let wall = started.elapsed().as_secs_f64();
    std::hint::black_box(values);
    free(c);
    Ok(wall)
}

pub fn measure(repeats: usize) -> Result<FmuBench> {
    let path = super::run::default_scenario();
    let scenario = Scenario::load(&path)?;
    let model = crate::model::DeltaModel::load(&scenario.model_path())?;
    let settings = PlantSettings::of(&scenario);
    let dir = tempfile::tempdir().map_err(|e| Error::Runtime(format!("bench --fmu: temporary folder: {e}")))?;
    for (name, bytes) in package::resources(&scenario.model_path(), &settings)? {
        std::fs::write(dir.path().join(name), bytes).map_err(|e| Error::Runtime(format!("bench --fmu: {e}")))?;
    }
    let (mut session, mut fmu) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..repeats.max(1) {
        session = session.min(session_run(&model, &settings)?);
        fmu = fmu.min(fmu_run(dir.path(), settings.physics.dt_s)?);
    }
    Ok(FmuBench { scenario: path.display().to_string(), steps: STEPS, session_steps_per_s: STEPS as f64 / session, fmu_steps_per_s: STEPS as f64 / fmu, fmu_overhead: fmu / session - 1.0 })
}
