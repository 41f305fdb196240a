//! `delta-twin bench fmu`: the cost of the FMU layer. The same 3 s of held voltages
//! stepped on the plant session directly, then through the FMU library's C API loaded
//! with dlopen, as a master loads it (per step: set three voltages, fmi2DoStep, get
//! twelve outputs), alternated in one sitting; the fastest of each counts.

use serde::Serialize;
use std::ffi::{c_char, c_int, c_uint, c_void, CString};
use std::path::{Path, PathBuf};
use std::time::Instant;

use delta_twin_core::config::Scenario;
use delta_twin_core::fmi::{guid, resources, Var};
use delta_twin_core::plant::{Drive, PlantInputs, PlantSession, PlantSettings};
use delta_twin_core::{Error, Result};

type Instantiate = unsafe extern "C" fn(*const c_char, c_int, *const c_char, *const c_char, *const c_void, c_int, c_int) -> *mut c_void;
type Free = unsafe extern "C" fn(*mut c_void);
type Phase = unsafe extern "C" fn(*mut c_void) -> c_int;
type Real = unsafe extern "C" fn(*mut c_void, *const c_uint, usize, *mut f64) -> c_int;
type DoStep = unsafe extern "C" fn(*mut c_void, f64, f64, c_int) -> c_int;

/// The FMU's functions, from the library loaded with dlopen.
struct Fmi {
    instantiate: Instantiate,
    free: Free,
    enter_init: Phase,
    exit_init: Phase,
    set_real: Real,
    get_real: Real,
    do_step: DoStep,
}

impl Fmi {
    fn load(library: &Path) -> Result<Self> {
        let fail = |what: String| Error::Input(format!("{}: {what}", library.display()));
        let path = CString::new(library.display().to_string()).map_err(|e| fail(e.to_string()))?;
        // SAFETY: dlopen/dlsym with valid C strings; the library is the FMU crate's own,
        // whose symbols have these signatures (fmi2FunctionTypes.h). It stays loaded.
        unsafe {
            let handle = libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
            if handle.is_null() {
                return Err(fail("cannot be loaded (dlopen); build it with `cargo build --release -p delta-twin-fmu`".into()));
            }
            let symbol = |name: &str| -> Result<*mut c_void> {
                let c = CString::new(name).expect("no NUL in a symbol name");
                let f = libc::dlsym(handle, c.as_ptr());
                if f.is_null() {
                    Err(fail(format!("has no {name}")))
                } else {
                    Ok(f)
                }
            };
            Ok(Fmi {
                instantiate: std::mem::transmute::<*mut c_void, Instantiate>(symbol("fmi2Instantiate")?),
                free: std::mem::transmute::<*mut c_void, Free>(symbol("fmi2FreeInstance")?),
                enter_init: std::mem::transmute::<*mut c_void, Phase>(symbol("fmi2EnterInitializationMode")?),
                exit_init: std::mem::transmute::<*mut c_void, Phase>(symbol("fmi2ExitInitializationMode")?),
                set_real: std::mem::transmute::<*mut c_void, Real>(symbol("fmi2SetReal")?),
                get_real: std::mem::transmute::<*mut c_void, Real>(symbol("fmi2GetReal")?),
                do_step: std::mem::transmute::<*mut c_void, DoStep>(symbol("fmi2DoStep")?),
            })
        }
    }
}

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

fn session_run(model: &delta_twin_core::DeltaModel, settings: &PlantSettings) -> Result<f64> {
    let mut session = PlantSession::new(model, settings);
    let inputs = PlantInputs { drive: Drive::Voltage(VOLTS), ..PlantInputs::default() };
    let started = Instant::now();
    for _ in 0..STEPS {
        session.step(&inputs, settings.physics.dt_s).map_err(|e| Error::Runtime(e.to_string()))?;
        std::hint::black_box(session.outputs());
    }
    Ok(started.elapsed().as_secs_f64())
}

fn fmu_run(fmi: &Fmi, resources: &Path, dt: f64) -> Result<f64> {
    let fail = |what: &str| Error::Runtime(format!("bench fmu: {what} failed"));
    let (name, g, uri) =
        (CString::new("bench").unwrap(), CString::new(guid()).unwrap(), CString::new(format!("file://{}/", resources.display())).unwrap());
    // SAFETY: the FMI 2.0 calling sequence on one instance, with valid pointers and lengths.
    unsafe {
        let c = (fmi.instantiate)(name.as_ptr(), 1, g.as_ptr(), uri.as_ptr(), std::ptr::null(), 0, 0);
        if c.is_null() {
            return Err(fail("fmi2Instantiate"));
        }
        if (fmi.enter_init)(c) != 0 || (fmi.exit_init)(c) != 0 {
            (fmi.free)(c);
            return Err(fail("initialization"));
        }
        let volts = [Var::Voltage1, Var::Voltage2, Var::Voltage3].map(|v| v as c_uint);
        let outs = [
            Var::Theta1,
            Var::Theta2,
            Var::Theta3,
            Var::Omega1,
            Var::Omega2,
            Var::Omega3,
            Var::XFk,
            Var::YFk,
            Var::ZFk,
            Var::X,
            Var::Y,
            Var::Z,
        ]
        .map(|v| v as c_uint);
        let mut values = [0.0; 12];
        let mut input = VOLTS;
        let started = Instant::now();
        for k in 0..STEPS {
            let ok = (fmi.set_real)(c, volts.as_ptr(), 3, input.as_mut_ptr()) == 0
                && (fmi.do_step)(c, k as f64 * dt, dt, 1) == 0
                && (fmi.get_real)(c, outs.as_ptr(), outs.len(), values.as_mut_ptr()) == 0;
            if !ok {
                (fmi.free)(c);
                return Err(fail(&format!("step {k}")));
            }
        }
        let wall = started.elapsed().as_secs_f64();
        std::hint::black_box(values);
        (fmi.free)(c);
        Ok(wall)
    }
}

pub fn measure(repeats: usize, library: Option<PathBuf>) -> Result<FmuBench> {
    let library = library.or_else(crate::outputs::fmu_archive::default_library).ok_or_else(|| {
        Error::Input("no libdelta_twin.so beside this binary: build the FMU library with `cargo build --release -p delta-twin-fmu`, or pass --library FILE".into())
    })?;
    let fmi = Fmi::load(&library)?;
    let path = crate::cli::default_scenario();
    let scenario = Scenario::load_with(&path, crate::cli::registry())?;
    let model = delta_twin_core::DeltaModel::load(&scenario.model_path())?;
    let settings = scenario.plant_settings();
    let dir = tempfile::tempdir().map_err(|e| Error::Runtime(format!("bench fmu: temporary folder: {e}")))?;
    for (name, bytes) in resources(&scenario.model_path(), None, &settings)? {
        std::fs::write(dir.path().join(name), bytes).map_err(|e| Error::Runtime(format!("bench fmu: {e}")))?;
    }
    let (mut session, mut fmu) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..repeats.max(1) {
        session = session.min(session_run(&model, &settings)?);
        fmu = fmu.min(fmu_run(&fmi, dir.path(), settings.physics.dt_s)?);
    }
    Ok(FmuBench {
        scenario: path.display().to_string(),
        steps: STEPS,
        session_steps_per_s: STEPS as f64 / session,
        fmu_steps_per_s: STEPS as f64 / fmu,
        fmu_overhead: fmu / session - 1.0,
    })
}
