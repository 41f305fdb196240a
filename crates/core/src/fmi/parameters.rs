//! What an FMU instance runs: the model and the baked plant from `resources/`, the
//! parameters applied on top, and the plant session they build. The FMU adds no
//! physics of its own; it is a thin adapter over `sim::PlantSession`.

use std::path::Path;

use super::variables::{Values, Var};
use crate::model::DeltaModel;
use crate::plant::{DrivetrainModel, EncoderLocation, PerArm};
use crate::plant::{PlantSession, PlantSettings, TruePlant};

/// The files `export fmu` writes into `resources/`.
pub const MODEL_FILE: &str = "delta.urdf";
pub const PLANT_FILE: &str = "plant.toml";
/// The calibration the FK outputs use, when the exported scenario names one.
pub const CALIBRATION_FILE: &str = "calibration.toml";

/// The FMU parameters, as one value to compare: a change rebuilds the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuParameters {
    pub payload_kg: f64,
    pub unknown_payload_kg: f64,
    /// upper arm, rod, platform mass; Coulomb, viscous; resistance, torque constant, efficiency
    pub scales: [f64; 8],
    pub supply_voltage_v: f64,
    pub encoder_offset_counts: [f64; 3],
    pub encoder_noise_counts: f64,
    pub ideal_encoders: bool,
    /// Integers as the master set them (FMI 2.0 Integer is 32-bit); 0 keeps the plant's.
    pub noise_seed: i64,
    pub substeps: i64,
    pub pgs_iterations: i64,
    /// backlash, gear stiffness, static friction
    pub drivetrain_scales: [f64; 3],
    pub ideal_drivetrain: bool,
    pub arm_encoders: bool,
}

impl FmuParameters {
    pub fn read(v: &Values) -> Self {
        use Var::*;
        FmuParameters {
            payload_kg: v.get(Payload),
            unknown_payload_kg: v.get(UnknownPayload),
            scales: [
                UpperArmMassScale,
                RodMassScale,
                PlatformMassScale,
                CoulombScale,
                ViscousScale,
                ResistanceScale,
                TorqueConstantScale,
                EfficiencyScale,
            ]
            .map(|s| v.get(s)),
            supply_voltage_v: v.get(SupplyVoltage),
            encoder_offset_counts: v.three([EncoderOffset1, EncoderOffset2, EncoderOffset3]),
            encoder_noise_counts: v.get(EncoderNoise),
            ideal_encoders: v.flag(IdealEncoders),
            noise_seed: v.get(NoiseSeed) as i64,
            substeps: v.get(Substeps) as i64,
            pgs_iterations: v.get(PgsIterations) as i64,
            drivetrain_scales: [BacklashScale, GearStiffnessScale, StaticFrictionScale].map(|s| v.get(s)),
            ideal_drivetrain: v.flag(IdealDrivetrain),
            arm_encoders: v.flag(ArmEncoders),
        }
    }

    /// The baked plant with these changes on top; what each start value leaves alone.
    pub fn apply(&self, baked: &PlantSettings) -> Result<PlantSettings, (String, String)> {
        let counts = [("noise_seed", self.noise_seed), ("substeps", self.substeps), ("pgs_iterations", self.pgs_iterations)];
        if let Some((k, _)) = counts.iter().find(|(_, v)| *v < 0) {
            return Err((k.to_string(), "must be >= 0".into()));
        }
        if !(self.supply_voltage_v >= 0.0 && self.supply_voltage_v.is_finite()) {
            return Err(("supply_voltage_V".into(), format!("{} must be >= 0 (0 keeps the plant's)", self.supply_voltage_v)));
        }
        let mut s = baked.clone();
        let p = &mut s.plant;
        let times = |a: PerArm, k: f64| PerArm::Each([0, 1, 2].map(|i| a.arm(i) * k));
        let [upper, rod, platform, coulomb, viscous, resistance, kt, efficiency] = self.scales;
        p.upper_arm_mass_scale = times(p.upper_arm_mass_scale, upper);
        p.rod_mass_scale *= rod;
        p.platform_mass_scale *= platform;
        p.coulomb_friction_scale = times(p.coulomb_friction_scale, coulomb);
        p.viscous_damping_scale = times(p.viscous_damping_scale, viscous);
        p.winding_resistance_scale = times(p.winding_resistance_scale, resistance);
        p.torque_constant_scale = times(p.torque_constant_scale, kt);
        p.gearhead_efficiency_scale = times(p.gearhead_efficiency_scale, efficiency);
        let [backlash, stiffness, stiction] = self.drivetrain_scales;
        p.backlash_scale = times(p.backlash_scale, backlash);
        p.gear_stiffness_scale = times(p.gear_stiffness_scale, stiffness);
        p.static_friction_scale = times(p.static_friction_scale, stiction);
        if self.ideal_drivetrain {
            // the baked scales describe the catalogue gear this switches off; the master's own must be 1
            if let Some(k) = ["backlash_scale", "gear_stiffness_scale", "static_friction_scale"]
                .iter()
                .zip(self.drivetrain_scales)
                .find_map(|(k, v)| (v != 1.0).then_some(*k))
            {
                return Err((k.into(), "has no effect with ideal_drivetrain = true (a rigid, play-free gear); leave it at 1".into()));
            }
            p.drivetrain = DrivetrainModel::Ideal;
            (p.backlash_scale, p.gear_stiffness_scale, p.static_friction_scale) =
                (PerArm::Shared(1.0), PerArm::Shared(1.0), PerArm::Shared(1.0));
        }
        if self.arm_encoders {
            s.sensors.encoder_location = EncoderLocation::Arm;
        }
        p.unknown_payload_kg += self.unknown_payload_kg;
        if self.supply_voltage_v != 0.0 {
            p.supply_voltage_v = Some(self.supply_voltage_v);
        }
        p.encoder_offset_counts = PerArm::Each([0, 1, 2].map(|i| p.encoder_offset_counts.arm(i) + self.encoder_offset_counts[i]));
        p.encoder_noise_counts = p.encoder_noise_counts.hypot(self.encoder_noise_counts);
        s.payload_kg += self.payload_kg;
        if self.ideal_encoders {
            s.sensors.encoder = false;
            s.sensors.noise_counts = 0.0;
            p.encoder_noise_counts = 0.0;
            p.encoder_offset_counts = PerArm::Shared(0.0);
        }
        if self.noise_seed != 0 {
            s.sensors.seed = self.noise_seed as u64;
        }
        if self.substeps != 0 {
            s.physics.substeps = self.substeps as usize;
        }
        if self.pgs_iterations != 0 {
            s.physics.pgs_iterations = self.pgs_iterations as usize;
        }
        Ok(s)
    }
}

pub struct Runtime {
    model: DeltaModel,
    baked: PlantSettings,
    /// The encoders the packed calibration's offsets were identified on, if one is packed.
    calibrated_for: Option<EncoderLocation>,
    pub built_from: FmuParameters,
    pub session: PlantSession,
}

impl Runtime {
    /// Loads `resources/` and builds the plant at home; the reason names the file or parameter.
    pub fn load(resources: &Path, params: &FmuParameters) -> Result<Self, String> {
        let model = DeltaModel::load(&resources.join(MODEL_FILE)).map_err(|e| e.to_string())?;
        let path = resources.join(PLANT_FILE);
        let text = crate::read_text(&path).map_err(|e| e.to_string())?;
        let baked: PlantSettings = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        baked.validate().map_err(|(k, r)| format!("{}: {k}: {r}", path.display()))?;
        let calibration = resources.join(CALIBRATION_FILE);
        let (model, calibrated_for) = match calibration.is_file() {
            false => (model, None),
            true => {
                let c = crate::config::ModelCalibration::load(&calibration).map_err(|e| e.to_string())?;
                let m = c.apply(&model, baked.sensors.encoder_location).map_err(|(k, r)| format!("{}: {k}: {r}", calibration.display()))?;
                (m, Some(c.encoder_location))
            }
        };
        let session = Self::build(&model, &baked, calibrated_for, params)?;
        Ok(Runtime { model, baked, calibrated_for, built_from: params.clone(), session })
    }

    /// Back to rest at home, with (possibly new) parameters.
    pub fn restart(&mut self, params: &FmuParameters) -> Result<(), String> {
        self.session = Self::build(&self.model, &self.baked, self.calibrated_for, params)?;
        self.built_from = params.clone();
        Ok(())
    }

    fn build(
        model: &DeltaModel,
        baked: &PlantSettings,
        calibrated_for: Option<EncoderLocation>,
        params: &FmuParameters,
    ) -> Result<PlantSession, String> {
        let bad = |(k, r): (String, String)| format!("parameter {k}: {r}");
        let mut settings = params.apply(baked).map_err(bad)?;
        // both encoders where the machine has both: a master reads either
        if model.mechanism.actuators.iter().all(|a| a.arm_encoder.is_some()) {
            settings.sensors.encoders = vec![EncoderLocation::Motor, EncoderLocation::Arm];
        }
        // the FK outputs read the calibration, whose offsets are in its own encoders' counts
        if let Some(c) = calibrated_for.filter(|c| *c != settings.sensors.encoder_location) {
            return Err(format!(
                "parameter arm_encoders: the packed {CALIBRATION_FILE} was identified on {c:?} encoders, \
                 but the plant now reads {:?} encoders; export with a calibration identified on those",
                settings.sensors.encoder_location
            ));
        }
        settings.validate().map_err(bad)?;
        TruePlant::check(model, &settings.plant).map_err(bad)?;
        TruePlant::check_sensors(model, &settings.sensors).map_err(bad)?;
        Ok(PlantSession::new(model, &settings))
    }
}
