//! The FMU's C API in-process: the exported fmi2* functions on the files an archive
//! holds (modelDescription.xml and resources/, written here as the packer writes them),
//! as a master (Simulink, FMPy, C) would call them.

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::Mutex;

use crate::c_api::*;
use delta_twin_core::config::Scenario;
use delta_twin_core::fmi::{guid, model_description, resources, Var, VARIABLES};

const OK: c_int = 0;
const ERROR: c_int = 3;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The messages the FMU logged, per instance environment.
struct Log(Mutex<Vec<String>>);

/// The logger, declared with its one "%s" argument. The FMU calls it through the
/// variadic fmi2CallbackLogger type; on x86-64 System V a variadic call passes the same
/// registers, so this test-only stand-in receives the message.
unsafe extern "C" fn logger(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    category: *const c_char,
    _fmt: *const c_char,
    message: *const c_char,
) {
    let log = &*(env as *const Log);
    let text = format!("[{status}] {}: {}", CStr::from_ptr(category).to_string_lossy(), CStr::from_ptr(message).to_string_lossy());
    log.0.lock().unwrap().push(text);
}

struct Fmu {
    dir: tempfile::TempDir,
}

impl Fmu {
    /// The paper-step plant's files as an unpacked archive holds them.
    fn unpacked() -> Self {
        Self::unpacked_from(&Scenario::load(&root().join("../../scenarios/paper_step.toml")).unwrap())
    }

    /// A scenario's plant (and its calibration) as an unpacked archive holds them.
    fn unpacked_from(s: &Scenario) -> Self {
        let dir = tempfile::tempdir().unwrap();
        let settings = s.plant_settings();
        let x = dir.path().join("x");
        std::fs::create_dir_all(x.join("resources")).unwrap();
        std::fs::write(x.join("modelDescription.xml"), model_description(&settings)).unwrap();
        for (name, bytes) in resources(&s.model_path(), s.calibration_path().as_deref(), &settings).unwrap() {
            std::fs::write(x.join("resources").join(name), bytes).unwrap();
        }
        Fmu { dir }
    }

    fn path(&self, rel: &str) -> PathBuf {
        self.dir.path().join("x").join(rel)
    }

    fn resource_uri(&self) -> CString {
        CString::new(format!("file://{}/", self.path("resources").display())).unwrap()
    }
}

struct Instance {
    c: *mut c_void,
    log: Box<Log>,
    _callbacks: Box<CallbackFunctions>,
}

impl Instance {
    fn new(fmu: &Fmu, guid_text: &str, kind: c_int) -> Self {
        let log = Box::new(Log(Mutex::new(Vec::new())));
        type Variadic = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(unsafe {
                std::mem::transmute::<
                    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, *const c_char),
                    Variadic,
                >(logger)
            }),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: &*log as *const Log as *mut c_void,
        });
        let name = CString::new("test").unwrap();
        let g = CString::new(guid_text).unwrap();
        let c = unsafe { fmi2Instantiate(name.as_ptr(), kind, g.as_ptr(), fmu.resource_uri().as_ptr(), &*callbacks, 0, 0) };
        Instance { c, log, _callbacks: callbacks }
    }

    fn initialized(fmu: &Fmu) -> Self {
        let i = Instance::new(fmu, &guid(), 1);
        assert!(!i.c.is_null(), "{:?}", i.messages());
        i.init();
        i
    }

    fn init(&self) {
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(self.c), OK);
            assert_eq!(fmi2ExitInitializationMode(self.c), OK, "{:?}", self.messages());
        }
    }

    fn messages(&self) -> Vec<String> {
        self.log.0.lock().unwrap().clone()
    }

    fn reals(&self, vars: &[Var]) -> Vec<f64> {
        let vr: Vec<c_uint> = vars.iter().map(|v| *v as c_uint).collect();
        let mut out = vec![0.0; vr.len()];
        assert_eq!(unsafe { fmi2GetReal(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) }, OK);
        out
    }

    fn set_real(&self, v: Var, value: f64) -> c_int {
        let vr = v as c_uint;
        unsafe { fmi2SetReal(self.c, &vr, 1, &value) }
    }

    fn step(&self, t: f64, h: f64) -> c_int {
        unsafe { fmi2DoStep(self.c, t, h, 1) }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

const STATE: [Var; 6] = [Var::X, Var::Y, Var::Z, Var::Theta1, Var::Theta2, Var::Theta3];

#[test]
fn the_description_holds_every_variable_of_the_table() {
    let fmu = Fmu::unpacked();
    for rel in ["modelDescription.xml", "resources/delta.urdf", "resources/plant.toml"] {
        assert!(fmu.path(rel).is_file(), "{rel}");
    }
    let xml = std::fs::read_to_string(fmu.path("modelDescription.xml")).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let vars: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("ScalarVariable")).collect();
    assert_eq!(vars.len(), VARIABLES.len());
    for (vr, (node, v)) in vars.iter().zip(VARIABLES).enumerate() {
        assert_eq!((node.attribute("name"), node.attribute("valueReference")), (Some(v.name), Some(vr.to_string().as_str())));
    }
    let root = doc.root_element();
    assert_eq!((root.attribute("fmiVersion"), root.attribute("guid")), (Some("2.0"), Some(guid().as_str())));
    let outputs = doc.descendants().find(|n| n.has_tag_name("Outputs")).unwrap().children().filter(|n| n.is_element()).count();
    assert_eq!(outputs, VARIABLES.iter().filter(|v| v.causality == delta_twin_core::fmi::Causality::Output).count());
}

#[test]
fn a_wrong_guid_or_model_exchange_is_refused_with_a_reason() {
    let fmu = Fmu::unpacked();
    let wrong = Instance::new(&fmu, "{00000000-0000-0000-0000-000000000000}", 1);
    assert!(wrong.c.is_null());
    assert!(wrong.messages()[0].contains("different builds"), "{:?}", wrong.messages());
    let me = Instance::new(&fmu, &guid(), 0);
    assert!(me.c.is_null());
    assert!(me.messages()[0].contains("co-simulation"), "{:?}", me.messages());
}

#[test]
fn steps_that_are_not_whole_physics_steps_get_an_error_status_and_change_nothing() {
    let fmu = Fmu::unpacked();
    let i = Instance::initialized(&fmu);
    let home = i.reals(&STATE);
    assert_eq!(i.step(0.0, 1.5e-3), ERROR);
    assert!(i.messages().last().unwrap().contains("not a positive whole multiple of the physics step 0.001 s"), "{:?}", i.messages());
    assert_eq!(i.reals(&STATE), home);
    assert_eq!(i.step(0.0, 5e-3), OK);
    assert_eq!(i.set_real(Var::Voltage1, f64::NAN), OK);
    assert_eq!(i.step(5e-3, 1e-3), ERROR);
    assert!(i.messages().last().unwrap().contains("not a finite number"));
}

#[test]
fn parameters_are_fixed_after_initialization_and_outputs_never_settable() {
    let fmu = Fmu::unpacked();
    let i = Instance::initialized(&fmu);
    assert_eq!(i.set_real(Var::Payload, 1.0), ERROR);
    assert_eq!(i.set_real(Var::X, 1.0), ERROR);
    assert_eq!(i.set_real(Var::Voltage1, 1.0), OK);
    let vr = Var::WatchdogTripped as c_uint;
    let mut x = 0.0;
    assert_eq!(unsafe { fmi2GetReal(i.c, &vr, 1, &mut x) }, ERROR, "a Boolean read as Real");
    assert!(i.messages().last().unwrap().contains("is Boolean, not Real"));
}

#[test]
fn a_bad_parameter_fails_initialization_naming_it() {
    let fmu = Fmu::unpacked();
    let i = Instance::new(&fmu, &guid(), 1);
    assert_eq!(i.set_real(Var::RodMassScale, -1.0), OK);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(i.c), OK);
        assert_eq!(fmi2ExitInitializationMode(i.c), ERROR);
    }
    assert!(i.messages().iter().any(|m| m.contains("parameter plant.rod_mass_scale")), "{:?}", i.messages());
}

#[test]
fn reset_returns_to_home() {
    let fmu = Fmu::unpacked();
    let i = Instance::initialized(&fmu);
    let home = i.reals(&STATE);
    i.set_real(Var::Voltage2, 8.0);
    (0..100).for_each(|k| assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK));
    let moved = i.reals(&STATE);
    assert!((moved[2] - home[2]).abs() > 1.0, "the platform moved: {moved:?}");
    assert_eq!(unsafe { fmi2Reset(i.c) }, OK);
    i.init();
    assert_eq!(i.reals(&STATE), home);
    // and the inputs are back at their start values: a step from home at 0 V matches a fresh instance's
    let fresh = Instance::initialized(&fmu);
    assert_eq!((i.step(0.0, 1e-2), fresh.step(0.0, 1e-2)), (OK, OK));
    assert_eq!(i.reals(&STATE), fresh.reals(&STATE));
}

#[test]
fn a_watchdog_stop_is_an_error_status_with_the_reason_in_the_log() {
    let fmu = Fmu::unpacked();
    let i = Instance::initialized(&fmu);
    for (k, v) in [(Var::LoadTorque1, 400.0), (Var::LoadTorque2, -400.0), (Var::LoadTorque3, 400.0)] {
        i.set_real(k, v);
    }
    let status = (0..2000).map(|k| i.step(k as f64 * 1e-3, 1e-3)).find(|s| *s != OK);
    assert_eq!(status, Some(ERROR));
    assert!(i.messages().last().unwrap().contains("watchdog"), "{:?}", i.messages());
    let (vr, mut tripped, mut terminated) = (Var::WatchdogTripped as c_uint, 0, 0);
    unsafe {
        assert_eq!(fmi2GetBoolean(i.c, &vr, 1, &mut tripped), OK);
        assert_eq!(fmi2GetBooleanStatus(i.c, 3, &mut terminated), OK);
    }
    assert_eq!((tripped, terminated), (1, 1));
    assert_eq!(i.step(2.0, 1e-3), ERROR, "a stopped plant refuses further steps");
}

/// On a rigid gear (the motor shaft turns with the arm) an ideal encoder reads the
/// physics angle; a quantized one is a count from it.
#[test]
fn ideal_encoders_read_the_physics_angles() {
    let fmu = Fmu::unpacked();
    let (quantized, ideal) = (Instance::new(&fmu, &guid(), 1), Instance::new(&fmu, &guid(), 1));
    let on = 1;
    let rigid = Var::IdealDrivetrain as c_uint;
    for i in [&quantized, &ideal] {
        assert_eq!(unsafe { fmi2SetBoolean(i.c, &rigid, 1, &on) }, OK);
    }
    let vr = Var::IdealEncoders as c_uint;
    assert_eq!(unsafe { fmi2SetBoolean(ideal.c, &vr, 1, &on) }, OK);
    quantized.init();
    ideal.init();
    for i in [&quantized, &ideal] {
        i.set_real(Var::Voltage1, 5.0);
        assert_eq!(i.step(0.0, 0.05), OK);
    }
    let [a, b] = [&quantized, &ideal].map(|i| i.reals(&[Var::Theta1, Var::ThetaIdeal1]));
    assert_eq!(b[0], b[1]);
    assert_ne!(a[0], a[1]);
    assert_eq!(a[1], b[1], "the physics is the same");
    assert!((a[0] - a[1]).abs() < 360.0 / 182_000.0, "one count apart at most: {a:?}");
}

#[test]
fn instances_in_one_process_are_independent() {
    let fmu = Fmu::unpacked();
    let (a, b, alone) = (Instance::initialized(&fmu), Instance::initialized(&fmu), Instance::initialized(&fmu));
    a.set_real(Var::Voltage1, 4.0);
    alone.set_real(Var::Voltage1, 4.0);
    b.set_real(Var::Voltage3, -6.0);
    for k in 0..100 {
        let t = k as f64 * 1e-3;
        assert_eq!((a.step(t, 1e-3), b.step(t, 1e-3)), (OK, OK));
    }
    assert_eq!(alone.step(0.0, 0.1), OK);
    assert_eq!(a.reals(&STATE), alone.reals(&STATE));
    assert_ne!(a.reals(&STATE), b.reals(&STATE));
}

/// On the catalogue gear an ideal arm-side encoder reads the arm; the motor side is
/// half the play and the twist from it, pushed against the flank by the arm's weight.
#[test]
fn an_ideal_arm_encoder_reads_the_arm_through_the_play() {
    let fmu = Fmu::unpacked();
    let i = Instance::new(&fmu, &guid(), 1);
    let on = 1;
    for v in [Var::IdealEncoders, Var::ArmEncoders] {
        let vr = v as c_uint;
        assert_eq!(unsafe { fmi2SetBoolean(i.c, &vr, 1, &on) }, OK);
    }
    i.init();
    for k in 0..200 {
        assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
    }
    let r = i.reals(&[Var::Theta1, Var::ThetaIdeal1, Var::MotorTheta1]);
    let (theta, arm, motor) = (r[0], r[1], r[2]);
    assert_eq!(theta, arm, "the arm encoder reads the arm");
    assert!((motor - arm).abs() > 0.5, "the motor side is {:.3}° from the arm", motor - arm);
}

/// A scenario's calibration travels with the FMU: its FK outputs are the calibrated
/// machine's, so on a machine built off its drawing they read where the physics
/// platform is, where the nominal model's miss it by tenths of a millimetre.
#[test]
fn the_fk_outputs_use_the_exported_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("../../scenarios/calibration.toml")).unwrap();
    let nominal = Scenario::parse(&text, &root().join("../../scenarios/calibration.toml")).unwrap();
    // the truth itself as the calibration: the FK outputs must then meet the physics
    let calibration = delta_twin_core::config::ModelCalibration::of(&nominal.plant, nominal.sensors.encoder_location);
    std::fs::write(dir.path().join("calibration.toml"), calibration.to_toml("")).unwrap();
    let model =
        format!("model = {:?}\nmodel_calibration = \"calibration.toml\"\n", root().join("../../models/delta.urdf").display().to_string());
    let calibrated = Scenario::parse(&format!("{model}{text}"), &dir.path().join("calibrated.toml")).unwrap();
    let miss = |s: &Scenario| {
        let fmu = Fmu::unpacked_from(s);
        let i = Instance::initialized(&fmu);
        assert_eq!(i.step(0.0, 0.2), OK, "{:?}", i.messages());
        let v = i.reals(&[Var::X, Var::Y, Var::Z, Var::XFk, Var::YFk, Var::ZFk]);
        ((v[0] - v[3]).powi(2) + (v[1] - v[4]).powi(2) + (v[2] - v[5]).powi(2)).sqrt()
    };
    let (without, with) = (miss(&nominal), miss(&calibrated));
    eprintln!("FK output vs physics platform: nominal model {without:.4} mm, calibrated {with:.4} mm");
    assert!(without > 0.2, "the nominal FK must miss the built machine: {without} mm");
    assert!(with < 0.005, "the calibrated FK must meet it: {with} mm");
}

/// A calibration's offsets are counts of the encoders it was identified on: switching
/// the plant to the other encoders would leave the FK outputs off by the gear's play
/// and offsets, so initialization refuses it and says why, as `run` and `export` do.
#[test]
fn arm_encoders_on_a_motor_side_calibration_are_refused_at_initialization() {
    let dir = tempfile::tempdir().unwrap();
    let path = root().join("../../scenarios/calibration.toml");
    let text = std::fs::read_to_string(&path).unwrap().replace("encoder_location = \"arm\"", "encoder_location = \"motor\"");
    let motor_side = Scenario::parse(&text, &path).unwrap();
    let calibration = delta_twin_core::config::ModelCalibration::of(&motor_side.plant, motor_side.sensors.encoder_location);
    std::fs::write(dir.path().join("calibration.toml"), calibration.to_toml("")).unwrap();
    let head =
        format!("model = {:?}\nmodel_calibration = \"calibration.toml\"\n", root().join("../../models/delta.urdf").display().to_string());
    let s = Scenario::parse(&format!("{head}{text}"), &dir.path().join("motor_side.toml")).unwrap();
    let fmu = Fmu::unpacked_from(&s);
    // as exported, it initializes
    Instance::initialized(&fmu);
    let i = Instance::new(&fmu, &guid(), 1);
    let (vr, on) = (Var::ArmEncoders as c_uint, 1);
    assert_eq!(unsafe { fmi2SetBoolean(i.c, &vr, 1, &on) }, OK);
    unsafe {
        assert_eq!(fmi2SetupExperiment(i.c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(i.c), OK);
        assert_eq!(fmi2ExitInitializationMode(i.c), ERROR, "{:?}", i.messages());
    }
    let log = i.messages().join("\n");
    assert!(log.contains("arm_encoders") && log.contains("identified on Motor encoders"), "{log}");
}
