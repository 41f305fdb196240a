//! The FMU's variables: one table. `modelDescription.xml` is written from it and the
//! C API's get/set functions read it, so the two cannot drift. The value reference of
//! a variable is its row; `Var` names the rows for the code.
//!
//! Units are in the names, as everywhere on the twin's surface (angles in degrees,
//! positions in mm in the work frame: base axes, origin at the home pose), and in the
//! XML's `unit` attributes. Parameters are changes to the plant baked into
//! `resources/plant.toml` (the scenario's machine when exported); each one's start
//! value changes nothing.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Held over each communication step; start value as given.
    Input,
    /// The state after the last step (FMI: initial = calculated, no start).
    Output,
    /// Fixed once initialization ends (FMI: variability fixed, initial exact).
    Parameter,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub kind: Kind,
    pub causality: Causality,
    pub start: f64,
    /// A unit of `UNITS`, or "" for none.
    pub unit: &'static str,
    pub description: &'static str,
}

macro_rules! variables {
    ($($id:ident = $name:literal $kind:ident $causality:ident start $start:literal unit $unit:literal : $description:literal;)*) => {
        /// The rows of `VARIABLES`; `Var::X as usize` is X's value reference.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[repr(usize)]
        pub enum Var { $($id),* }

        pub const VARIABLES: &[Variable] = &[$(Variable {
            name: $name,
            kind: Kind::$kind,
            causality: Causality::$causality,
            start: $start as f64,
            unit: $unit,
            description: $description,
        }),*];
    };
}

variables! {
    Voltage1 = "voltage1_V" Real Input start 0.0 unit "V": "Motor 1 terminal voltage command, clamped by the drive's supply";
    Voltage2 = "voltage2_V" Real Input start 0.0 unit "V": "Motor 2 terminal voltage command";
    Voltage3 = "voltage3_V" Real Input start 0.0 unit "V": "Motor 3 terminal voltage command";
    JointTorque1 = "joint_torque1_Nm" Real Input start 0.0 unit "N.m": "Shoulder 1 torque command (elbow down), used instead of the voltage when torque_inputs";
    JointTorque2 = "joint_torque2_Nm" Real Input start 0.0 unit "N.m": "Shoulder 2 torque command, used when torque_inputs";
    JointTorque3 = "joint_torque3_Nm" Real Input start 0.0 unit "N.m": "Shoulder 3 torque command, used when torque_inputs";
    LoadTorque1 = "load_torque1_Nm" Real Input start 0.0 unit "N.m": "Load torque on shoulder 1 (elbow down)";
    LoadTorque2 = "load_torque2_Nm" Real Input start 0.0 unit "N.m": "Load torque on shoulder 2 (elbow down)";
    LoadTorque3 = "load_torque3_Nm" Real Input start 0.0 unit "N.m": "Load torque on shoulder 3 (elbow down)";
    ForceX = "force_x_N" Real Input start 0.0 unit "N": "Force on the platform along base x";
    ForceY = "force_y_N" Real Input start 0.0 unit "N": "Force on the platform along base y";
    ForceZ = "force_z_N" Real Input start 0.0 unit "N": "Force on the platform along base z (up)";

    Theta1 = "theta1_deg" Real Output start 0.0 unit "deg": "Encoder reading of shoulder 1 below the base plane: quantized, noisy, offset and delayed as the plant says";
    Theta2 = "theta2_deg" Real Output start 0.0 unit "deg": "Encoder reading of shoulder 2";
    Theta3 = "theta3_deg" Real Output start 0.0 unit "deg": "Encoder reading of shoulder 3";
    ThetaIdeal1 = "theta1_ideal_deg" Real Output start 0.0 unit "deg": "Exact shoulder 1 angle of the physics (an ideal encoder)";
    ThetaIdeal2 = "theta2_ideal_deg" Real Output start 0.0 unit "deg": "Exact shoulder 2 angle of the physics";
    ThetaIdeal3 = "theta3_ideal_deg" Real Output start 0.0 unit "deg": "Exact shoulder 3 angle of the physics";
    MotorTheta1 = "motor_theta1_deg" Real Output start 0.0 unit "deg": "Motor side of gear 1 at the output: the shoulder's angle through a rigid gear, apart by the play and the twist through a real one";
    MotorTheta2 = "motor_theta2_deg" Real Output start 0.0 unit "deg": "Motor side of gear 2 at the output";
    MotorTheta3 = "motor_theta3_deg" Real Output start 0.0 unit "deg": "Motor side of gear 3 at the output";
    Omega1 = "omega1_deg_s" Real Output start 0.0 unit "deg/s": "Shoulder 1 rate";
    Omega2 = "omega2_deg_s" Real Output start 0.0 unit "deg/s": "Shoulder 2 rate";
    Omega3 = "omega3_deg_s" Real Output start 0.0 unit "deg/s": "Shoulder 3 rate";
    Current1 = "current1_A" Real Output start 0.0 unit "A": "Motor 1 armature current";
    Current2 = "current2_A" Real Output start 0.0 unit "A": "Motor 2 armature current";
    Current3 = "current3_A" Real Output start 0.0 unit "A": "Motor 3 armature current";
    Torque1 = "torque1_Nm" Real Output start 0.0 unit "N.m": "Torque motor 1 delivers to its shoulder after the gearhead";
    Torque2 = "torque2_Nm" Real Output start 0.0 unit "N.m": "Torque motor 2 delivers to its shoulder";
    Torque3 = "torque3_Nm" Real Output start 0.0 unit "N.m": "Torque motor 3 delivers to its shoulder";
    XFk = "x_fk_mm" Real Output start 0.0 unit "mm": "Platform x from FK of the encoder reading (work frame): what a controller sees";
    YFk = "y_fk_mm" Real Output start 0.0 unit "mm": "Platform y from FK of the encoder reading";
    ZFk = "z_fk_mm" Real Output start 0.0 unit "mm": "Platform z from FK of the encoder reading";
    X = "x_mm" Real Output start 0.0 unit "mm": "Platform x of the physics body (work frame): the truth";
    Y = "y_mm" Real Output start 0.0 unit "mm": "Platform y of the physics body";
    Z = "z_mm" Real Output start 0.0 unit "mm": "Platform z of the physics body";
    Closure = "closure_residual_mm" Real Output start 0.0 unit "mm": "Largest loop-closure residual of the joints; NaN on the analytic engine, which has no loops";
    WatchdogTripped = "watchdog_tripped" Boolean Output start 0 unit "": "True once the watchdog has stopped the plant (the reason is in the log)";

    TorqueInputs = "torque_inputs" Boolean Parameter start 0 unit "": "Drive the shoulders with joint_torque1..3_Nm (ideal torque sources) instead of the motor voltages";
    Payload = "payload_kg" Real Parameter start 0.0 unit "kg": "Payload added at the platform centre";
    UnknownPayload = "unknown_payload_kg" Real Parameter start 0.0 unit "kg": "Load added at the plant's unknown-payload offset";
    UpperArmMassScale = "upper_arm_mass_scale" Real Parameter start 1.0 unit "": "Scale on each upper arm's mass and inertia";
    RodMassScale = "rod_mass_scale" Real Parameter start 1.0 unit "": "Scale on the six rods' mass and inertia";
    PlatformMassScale = "platform_mass_scale" Real Parameter start 1.0 unit "": "Scale on the platform's mass and inertia (with the nozzle)";
    CoulombScale = "coulomb_friction_scale" Real Parameter start 1.0 unit "": "Scale on the shoulders' Coulomb friction";
    ViscousScale = "viscous_damping_scale" Real Parameter start 1.0 unit "": "Scale on the shoulders' viscous damping";
    ResistanceScale = "winding_resistance_scale" Real Parameter start 1.0 unit "": "Scale on the winding resistance (copper: 1.2 at 50 K above 25 degC)";
    TorqueConstantScale = "torque_constant_scale" Real Parameter start 1.0 unit "": "Scale on the torque and back-EMF constants";
    EfficiencyScale = "gearhead_efficiency_scale" Real Parameter start 1.0 unit "": "Scale on the gearhead efficiency";
    SupplyVoltage = "supply_voltage_V" Real Parameter start 0.0 unit "V": "The drives' supply voltage; 0 keeps the plant's";
    EncoderOffset1 = "encoder_offset1_counts" Real Parameter start 0.0 unit "": "Homing error of encoder 1 (counts), added to the plant's";
    EncoderOffset2 = "encoder_offset2_counts" Real Parameter start 0.0 unit "": "Homing error of encoder 2 (counts), added to the plant's";
    EncoderOffset3 = "encoder_offset3_counts" Real Parameter start 0.0 unit "": "Homing error of encoder 3 (counts), added to the plant's";
    EncoderNoise = "encoder_noise_counts" Real Parameter start 0.0 unit "": "Encoder noise (counts, 1 sigma), added in quadrature to the plant's";
    IdealEncoders = "ideal_encoders" Boolean Parameter start 0 unit "": "Encoders read the exact angles (no quantization, noise or offset)";
    NoiseSeed = "noise_seed" Integer Parameter start 0 unit "": "Seed of the encoder noise; 0 keeps the plant's";
    Substeps = "substeps" Integer Parameter start 0 unit "": "rapier solver substeps per physics step; 0 keeps the plant's";
    PgsIterations = "pgs_iterations" Integer Parameter start 0 unit "": "PGS iterations per substep; 0 keeps the plant's";
    BacklashScale = "backlash_scale" Real Parameter start 1.0 unit "": "Scale on each gear's backlash";
    GearStiffnessScale = "gear_stiffness_scale" Real Parameter start 1.0 unit "": "Scale on each gear's torsional stiffness (its damping ratio kept)";
    StaticFrictionScale = "static_friction_scale" Real Parameter start 1.0 unit "": "Scale on the shoulders' static (breakaway) friction";
    IdealDrivetrain = "ideal_drivetrain" Boolean Parameter start 0 unit "": "A rigid, play-free gear and smoothed Coulomb friction instead of the catalogue drivetrain";
    ArmEncoders = "arm_encoders" Boolean Parameter start 0 unit "": "theta1..3_deg read the arm-side absolute encoders (after the play) instead of the motor encoders";

    // both encoders of a dual-feedback drive (appended, so every earlier value reference stands)
    MotorEncoder1 = "motor_encoder1_deg" Real Output start 0.0 unit "deg": "The motor-side encoder's reading of shoulder 1 (before the play, at the output): quantized, noisy, offset and delayed; theta1_deg when arm_encoders is off";
    MotorEncoder2 = "motor_encoder2_deg" Real Output start 0.0 unit "deg": "The motor-side encoder's reading of shoulder 2";
    MotorEncoder3 = "motor_encoder3_deg" Real Output start 0.0 unit "deg": "The motor-side encoder's reading of shoulder 3";
    ArmEncoder1 = "arm_encoder1_deg" Real Output start 0.0 unit "deg": "The arm-side encoder's reading of shoulder 1 (after the play); theta1_deg when arm_encoders is on; NaN where the URDF has no arm encoder";
    ArmEncoder2 = "arm_encoder2_deg" Real Output start 0.0 unit "deg": "The arm-side encoder's reading of shoulder 2";
    ArmEncoder3 = "arm_encoder3_deg" Real Output start 0.0 unit "deg": "The arm-side encoder's reading of shoulder 3";
}

/// The units the table uses, as FMI 2.0 `<Unit>`s: name, factor to SI, and the SI
/// base-unit exponents (kg, m, s, A, rad).
pub const UNITS: &[(&str, f64, [i32; 5])] = &[
    ("V", 1.0, [1, 2, -3, -1, 0]),
    ("N.m", 1.0, [1, 2, -2, 0, 0]),
    ("N", 1.0, [1, 1, -2, 0, 0]),
    ("A", 1.0, [0, 0, 0, 1, 0]),
    ("kg", 1.0, [1, 0, 0, 0, 0]),
    ("mm", 1e-3, [0, 1, 0, 0, 0]),
    ("deg", std::f64::consts::PI / 180.0, [0, 0, 0, 0, 1]),
    ("deg/s", std::f64::consts::PI / 180.0, [0, 0, -1, 0, 1]),
];

impl Var {
    pub fn spec(self) -> &'static Variable {
        &VARIABLES[self as usize]
    }
}

/// The value of every variable, by value reference (integers and booleans as f64,
/// which holds every i32 exactly).
#[derive(Debug, Clone, PartialEq)]
pub struct Values(Vec<f64>);

impl Default for Values {
    fn default() -> Self {
        Values(VARIABLES.iter().map(|v| if v.causality == Causality::Output { f64::NAN } else { v.start }).collect())
    }
}

impl Values {
    pub fn get(&self, v: Var) -> f64 {
        self.0[v as usize]
    }

    pub fn flag(&self, v: Var) -> bool {
        self.get(v) != 0.0
    }

    pub fn put(&mut self, v: Var, value: f64) {
        self.0[v as usize] = value;
    }

    pub fn three(&self, v: [Var; 3]) -> [f64; 3] {
        v.map(|v| self.get(v))
    }

    pub fn put_three(&mut self, v: [Var; 3], values: [f64; 3]) {
        (0..3).for_each(|i| self.put(v[i], values[i]));
    }

    pub fn by_reference(&self, vr: usize) -> f64 {
        self.0[vr]
    }

    pub fn set_by_reference(&mut self, vr: usize, value: f64) {
        self.0[vr] = value;
    }
}

/// A fingerprint of the table, the FMU's GUID: the XML and the library it ships with
/// must come from the same table (FMI 2.0, `fmi2Instantiate`).
pub fn guid() -> String {
    // FNV-1a over every row, twice with different offsets for 128 bits
    let hash = |mut h: u64| {
        for v in VARIABLES {
            for b in format!("{}|{:?}|{:?}|{}|{};", v.name, v.kind, v.causality, v.start, v.unit)
                .bytes()
                .chain(env!("CARGO_PKG_VERSION").bytes())
            {
                h = (h ^ b as u64).wrapping_mul(0x100000001b3);
            }
        }
        h
    };
    let (a, b) = (hash(0xcbf29ce484222325), hash(0x84222325cbf29ce4));
    format!("{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}", a >> 32, (a >> 16) & 0xffff, a & 0xffff, b >> 48, b & 0xffff_ffff_ffff)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_units_declared() {
        for (i, v) in VARIABLES.iter().enumerate() {
            assert!(VARIABLES[..i].iter().all(|w| w.name != v.name), "{} twice", v.name);
            assert!(v.unit.is_empty() || UNITS.iter().any(|u| u.0 == v.unit), "{}: unit {}", v.name, v.unit);
        }
        assert_eq!(Var::ArmEncoder3 as usize, VARIABLES.len() - 1);
        // appended after the parameters: every earlier value reference stands
        assert_eq!(Var::MotorEncoder1 as usize, Var::ArmEncoders as usize + 1);
        assert_eq!(Var::Voltage3.spec().name, "voltage3_V");
    }
}
