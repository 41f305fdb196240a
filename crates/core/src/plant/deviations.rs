//! `[plant]`: how the true machine differs from the nominal model. The controller side
//! (IK, FK, Jacobian, feedforward, statics, the known `payload_kg`) never reads these;
//! they reach the physics and the motors only, through the same plant builder.
//! Every key defaults to "no deviation", and an absent table changes nothing.

use serde::{Deserialize, Serialize};

/// One value for all three arms, or one per arm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum PerArm {
    Shared(f64),
    Each([f64; 3]),
}

/// Read by hand, so that a bad value is told in the user's words (serde's untagged
/// enum says only that no variant matched) and a fourth arm is refused, not dropped.
impl<'de> Deserialize<'de> for PerArm {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = PerArm;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number (all three arms), or an array of 3 numbers (one per arm)")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<PerArm, E> {
                Ok(PerArm::Shared(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<PerArm, E> {
                Ok(PerArm::Shared(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<PerArm, E> {
                Ok(PerArm::Shared(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<PerArm, A::Error> {
                let mut arms = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    arms.push(v);
                }
                let n = arms.len();
                arms.try_into().map(PerArm::Each).map_err(|_| {
                    serde::de::Error::custom(format!("expected a number, or an array of 3 numbers (one per arm); found an array of {n}"))
                })
            }
        }
        d.deserialize_any(Visitor)
    }
}

impl PerArm {
    /// Sets arm i's value (the others keep theirs).
    pub fn set_arm(&mut self, i: usize, v: f64) {
        let mut all = self.values();
        all[i] = v;
        *self = PerArm::Each(all);
    }

    pub fn arm(&self, i: usize) -> f64 {
        match self {
            PerArm::Shared(v) => *v,
            PerArm::Each(v) => v[i],
        }
    }

    pub fn values(&self) -> [f64; 3] {
        [0, 1, 2].map(|i| self.arm(i))
    }
}

fn one() -> PerArm {
    PerArm::Shared(1.0)
}

fn zero() -> PerArm {
    PerArm::Shared(0.0)
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// A load on the platform that the controller does not know about (kg): tools,
    /// water, a dirty nozzle. Its weight and inertia act on the physics only.
    #[serde(default)]
    pub unknown_payload_kg: f64,
    /// Where that load sits, from the platform centre (mm, platform frame).
    #[serde(default, deserialize_with = "crate::fixed_array::exact")]
    pub unknown_payload_offset_mm: [f64; 3],
    /// Scale on the URDF mass and inertia of each upper arm (manufacturing spread).
    #[serde(default = "one")]
    pub upper_arm_mass_scale: PerArm,
    /// Scale on the mass and inertia of all six rods.
    #[serde(default = "one_f64")]
    pub rod_mass_scale: f64,
    /// Scale on the platform and everything fixed to it (the nozzle).
    #[serde(default = "one_f64")]
    pub platform_mass_scale: f64,
    /// Scale on the shoulders' Coulomb friction (seal wear, grease, temperature).
    #[serde(default = "one")]
    pub coulomb_friction_scale: PerArm,
    /// Scale on the shoulders' viscous damping.
    #[serde(default = "one")]
    pub viscous_damping_scale: PerArm,
    /// Scale on the winding resistance: copper gains about +0.39 %/K, so a winding
    /// 50 K above the datasheet's 25 °C is ×1.2.
    #[serde(default = "one")]
    pub winding_resistance_scale: PerArm,
    /// Scale on the torque constant, which is also the back-EMF constant in SI (a
    /// hot or aged magnet weakens both alike).
    #[serde(default = "one")]
    pub torque_constant_scale: PerArm,
    /// Scale on the gearhead efficiency (the product must stay in (0, 1]).
    #[serde(default = "one")]
    pub gearhead_efficiency_scale: PerArm,
    /// The drive's actual supply (V), e.g. a sagging battery; default: the URDF's.
    #[serde(default)]
    pub supply_voltage_v: Option<f64>,
    /// Homing error: each encoder reads this many counts off (counts, may be fractional).
    #[serde(default = "zero")]
    pub encoder_offset_counts: PerArm,
    /// Extra Gaussian encoder noise of the real sensor (counts, 1 sigma), on top of
    /// `sensors.noise_counts`.
    #[serde(default)]
    pub encoder_noise_counts: f64,
    /// Control samples between a measurement and the controller using it.
    #[serde(default)]
    pub measurement_delay_samples: usize,
    /// The gear as built (`catalogue`: the URDF's backlash, torsional compliance and
    /// LuGre friction) or the ideal one (`ideal`: rigid, play-free, smoothed Coulomb
    /// friction, the twin before the drivetrain, to trace what the drivetrain changes).
    #[serde(default)]
    pub drivetrain: DrivetrainModel,
    /// Scale on each gear's backlash (wear, a low-backlash option).
    #[serde(default = "one")]
    pub backlash_scale: PerArm,
    /// Scale on each gear's torsional stiffness (its damping keeps its damping ratio).
    #[serde(default = "one")]
    pub gear_stiffness_scale: PerArm,
    /// Scale on the shoulders' static (breakaway) friction, on top of the Coulomb scale.
    #[serde(default = "one")]
    pub static_friction_scale: PerArm,
    /// Scale on the shoulders' Stribeck velocity (where the friction falls from the
    /// static to the Coulomb level).
    #[serde(default = "one")]
    pub stribeck_velocity_scale: PerArm,
    /// The machine as built, not as drawn (`kinematics/geometric_errors.rs`): each upper arm's length
    /// from the shoulder axis to its elbow balls (mm).
    #[serde(default = "zero")]
    pub upper_arm_length_error_mm: PerArm,
    /// Each arm's first and second rod, ball centre to ball centre, on its own (mm), so
    /// a parallelogram need not be one.
    #[serde(default = "zero")]
    pub rod_a_length_error_mm: PerArm,
    #[serde(default = "zero")]
    pub rod_b_length_error_mm: PerArm,
    /// Each shoulder's place on the base: its radius (mm), its angle about z (deg), its
    /// height (mm), and its axis's tilt about the arm's radial direction (deg).
    #[serde(default = "zero")]
    pub shoulder_radius_error_mm: PerArm,
    #[serde(default = "zero")]
    pub shoulder_angle_error_deg: PerArm,
    #[serde(default = "zero")]
    pub shoulder_height_error_mm: PerArm,
    #[serde(default = "zero")]
    pub shoulder_tilt_error_deg: PerArm,
    /// Each arm's pair of wrist balls on the platform, moved out along the arm's radial
    /// direction (mm).
    #[serde(default = "zero")]
    pub platform_joint_radius_error_mm: PerArm,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DrivetrainModel {
    #[default]
    Catalogue,
    Ideal,
}

fn one_f64() -> f64 {
    1.0
}

impl Default for PlantSection {
    fn default() -> Self {
        PlantSection {
            unknown_payload_kg: 0.0,
            unknown_payload_offset_mm: [0.0; 3],
            upper_arm_mass_scale: one(),
            rod_mass_scale: 1.0,
            platform_mass_scale: 1.0,
            coulomb_friction_scale: one(),
            viscous_damping_scale: one(),
            winding_resistance_scale: one(),
            torque_constant_scale: one(),
            gearhead_efficiency_scale: one(),
            supply_voltage_v: None,
            encoder_offset_counts: zero(),
            encoder_noise_counts: 0.0,
            measurement_delay_samples: 0,
            drivetrain: DrivetrainModel::Catalogue,
            backlash_scale: one(),
            gear_stiffness_scale: one(),
            static_friction_scale: one(),
            stribeck_velocity_scale: one(),
            upper_arm_length_error_mm: zero(),
            rod_a_length_error_mm: zero(),
            rod_b_length_error_mm: zero(),
            shoulder_radius_error_mm: zero(),
            shoulder_angle_error_deg: zero(),
            shoulder_height_error_mm: zero(),
            shoulder_tilt_error_deg: zero(),
            platform_joint_radius_error_mm: zero(),
        }
    }
}

impl PlantSection {
    /// The geometric errors (`*_error_mm`, `*_error_deg`), by key.
    pub fn geometry_errors(&self) -> [(&'static str, PerArm); 8] {
        [
            ("upper_arm_length_error_mm", self.upper_arm_length_error_mm),
            ("rod_a_length_error_mm", self.rod_a_length_error_mm),
            ("rod_b_length_error_mm", self.rod_b_length_error_mm),
            ("shoulder_radius_error_mm", self.shoulder_radius_error_mm),
            ("shoulder_angle_error_deg", self.shoulder_angle_error_deg),
            ("shoulder_height_error_mm", self.shoulder_height_error_mm),
            ("shoulder_tilt_error_deg", self.shoulder_tilt_error_deg),
            ("platform_joint_radius_error_mm", self.platform_joint_radius_error_mm),
        ]
    }

    /// The per-arm value at `key` among the keys `calibrate` identifies.
    pub fn calibration_value(&self, key: &str) -> Option<PerArm> {
        self.clone().calibration_value_mut(key).copied()
    }

    /// The per-arm value at `key` among the geometric errors and the homing offsets
    /// (the keys `calibrate` identifies).
    pub fn calibration_value_mut(&mut self, key: &str) -> Option<&mut PerArm> {
        Some(match key {
            "upper_arm_length_error_mm" => &mut self.upper_arm_length_error_mm,
            "rod_a_length_error_mm" => &mut self.rod_a_length_error_mm,
            "rod_b_length_error_mm" => &mut self.rod_b_length_error_mm,
            "shoulder_radius_error_mm" => &mut self.shoulder_radius_error_mm,
            "shoulder_angle_error_deg" => &mut self.shoulder_angle_error_deg,
            "shoulder_height_error_mm" => &mut self.shoulder_height_error_mm,
            "shoulder_tilt_error_deg" => &mut self.shoulder_tilt_error_deg,
            "platform_joint_radius_error_mm" => &mut self.platform_joint_radius_error_mm,
            "encoder_offset_counts" => &mut self.encoder_offset_counts,
            _ => return None,
        })
    }

    /// The geometric errors in SI, for the mechanism's re-assembly.
    pub fn geometric_errors(&self) -> crate::kinematics::GeometricErrors {
        let mm = |v: &PerArm| v.values().map(|x| x * 1e-3);
        let deg = |v: &PerArm| v.values().map(f64::to_radians);
        crate::kinematics::GeometricErrors {
            upper_arm_length_m: mm(&self.upper_arm_length_error_mm),
            rod_a_length_m: mm(&self.rod_a_length_error_mm),
            rod_b_length_m: mm(&self.rod_b_length_error_mm),
            shoulder_radius_m: mm(&self.shoulder_radius_error_mm),
            shoulder_angle_rad: deg(&self.shoulder_angle_error_deg),
            shoulder_height_m: mm(&self.shoulder_height_error_mm),
            shoulder_tilt_rad: deg(&self.shoulder_tilt_error_deg),
            platform_joint_radius_m: mm(&self.platform_joint_radius_error_mm),
        }
    }

    /// True when the table deviates in nothing (it is then left out when written).
    pub fn is_nominal(&self) -> bool {
        *self == PlantSection::default()
    }

    /// Range checks; returns (key below `plant.`, reason) for the first bad value.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |k: &str, r: String| Err((k.to_string(), r));
        if !(self.unknown_payload_kg >= 0.0 && self.unknown_payload_kg.is_finite()) {
            return bad("unknown_payload_kg", format!("{} must be a finite number >= 0", self.unknown_payload_kg));
        }
        if !self.unknown_payload_offset_mm.iter().all(|v| v.is_finite() && v.abs() <= 500.0) {
            return bad("unknown_payload_offset_mm", "each component must be finite and within ±500 mm".into());
        }
        let scales = [
            ("upper_arm_mass_scale", self.upper_arm_mass_scale.values()),
            ("rod_mass_scale", [self.rod_mass_scale; 3]),
            ("platform_mass_scale", [self.platform_mass_scale; 3]),
            ("winding_resistance_scale", self.winding_resistance_scale.values()),
            ("torque_constant_scale", self.torque_constant_scale.values()),
            ("gearhead_efficiency_scale", self.gearhead_efficiency_scale.values()),
            ("gear_stiffness_scale", self.gear_stiffness_scale.values()),
            ("static_friction_scale", self.static_friction_scale.values()),
            ("stribeck_velocity_scale", self.stribeck_velocity_scale.values()),
        ];
        for (k, v) in scales {
            if let Some(x) = v.iter().find(|x| !(**x > 0.0 && x.is_finite())) {
                return bad(k, format!("{x} must be a finite scale > 0"));
            }
        }
        for (k, v) in [
            ("coulomb_friction_scale", self.coulomb_friction_scale.values()),
            ("viscous_damping_scale", self.viscous_damping_scale.values()),
            ("backlash_scale", self.backlash_scale.values()),
        ] {
            if let Some(x) = v.iter().find(|x| !(**x >= 0.0 && x.is_finite())) {
                return bad(k, format!("{x} must be a finite scale >= 0"));
            }
        }
        if let Some(v) = self.supply_voltage_v {
            if !(v > 0.0 && v.is_finite()) {
                return bad("supply_voltage_v", format!("{v} must be > 0"));
            }
        }
        if let Some(x) = self.encoder_offset_counts.values().iter().find(|x| !x.is_finite()) {
            return bad("encoder_offset_counts", format!("{x} must be finite"));
        }
        if !(self.encoder_noise_counts >= 0.0 && self.encoder_noise_counts.is_finite()) {
            return bad("encoder_noise_counts", format!("{} must be >= 0", self.encoder_noise_counts));
        }
        for (k, v) in self.geometry_errors() {
            // tolerances of a built machine, not a redesign: within ±20 mm and ±5°
            let limit = if k.ends_with("_deg") { 5.0 } else { 20.0 };
            if let Some(x) = v.values().iter().find(|x| !(x.is_finite() && x.abs() <= limit)) {
                return bad(k, format!("{x} must be finite and within ±{limit}"));
            }
        }
        // the ideal gear has no play, no compliance and no stiction for these to scale
        if self.drivetrain == DrivetrainModel::Ideal {
            let gear = [
                ("backlash_scale", self.backlash_scale),
                ("gear_stiffness_scale", self.gear_stiffness_scale),
                ("static_friction_scale", self.static_friction_scale),
                ("stribeck_velocity_scale", self.stribeck_velocity_scale),
            ];
            if let Some((k, _)) = gear.iter().find(|(_, v)| v.values() != [1.0; 3]) {
                return bad(
                    k,
                    "has no effect with drivetrain = \"ideal\" (a rigid, play-free gear with Coulomb friction): \
                     remove it, or set drivetrain = \"catalogue\""
                        .into(),
                );
            }
        }
        if self.measurement_delay_samples > 1000 {
            return bad("measurement_delay_samples", format!("{} must be at most 1000", self.measurement_delay_samples));
        }
        Ok(())
    }

    /// The backlash after the scale, checked against the model's gear (rad).
    pub fn check_backlash(&self, nominal_rad: f64) -> Result<(), (String, String)> {
        match self.backlash_scale.values().iter().find(|s| *s * nominal_rad >= 0.2) {
            Some(s) => Err(("backlash_scale".into(), format!("{s} × the URDF's {nominal_rad:.5} rad reaches 0.2 rad (11°) of play"))),
            None => Ok(()),
        }
    }

    /// The static friction after its scales, checked against the Coulomb level after its.
    pub fn check_static_friction(&self, arm: usize, static_nm: f64, coulomb_nm: f64) -> Result<(), (String, String)> {
        let (s, c) = (self.static_friction_scale.arm(arm) * static_nm, coulomb_nm);
        if s < c {
            return Err((
                "static_friction_scale".into(),
                format!("arm {}: the static friction {s:.4} N m falls below the Coulomb level {c:.4} N m", arm + 1),
            ));
        }
        Ok(())
    }

    /// Gearhead efficiency after the scale, checked against a nominal efficiency.
    pub fn check_efficiency(&self, nominal: f64) -> Result<(), (String, String)> {
        match self.gearhead_efficiency_scale.values().iter().find(|s| *s * nominal > 1.0) {
            Some(s) => Err(("gearhead_efficiency_scale".into(), format!("{s} × the URDF's {nominal} exceeds an efficiency of 1"))),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant(text: &str) -> Result<PlantSection, String> {
        toml::from_str(text).map_err(|e| e.message().to_string())
    }

    #[test]
    fn a_per_arm_key_takes_a_number_or_three_and_says_so() {
        assert_eq!(plant("backlash_scale = 2").unwrap().backlash_scale, PerArm::Shared(2.0));
        assert_eq!(plant("backlash_scale = [1, 2.5, 3]").unwrap().backlash_scale, PerArm::Each([1.0, 2.5, 3.0]));
        for (text, says) in [
            ("backlash_scale = [1, 2]", "found an array of 2"),
            ("backlash_scale = [1, 2, 3, 4]", "found an array of 4"),
            ("backlash_scale = \"big\"", "a number (all three arms), or an array of 3 numbers (one per arm)"),
        ] {
            let e = plant(text).unwrap_err();
            assert!(e.contains(says) && !e.contains("untagged"), "{text}: {e}");
        }
        assert!(plant("unknown_payload_offset_mm = [0, 0, 0, 7]").unwrap_err().contains("found 4"));
    }

    #[test]
    fn the_ideal_gear_refuses_the_keys_it_ignores() {
        let (k, r) = plant("drivetrain = \"ideal\"\nbacklash_scale = 5").unwrap().validate().unwrap_err();
        assert_eq!(k, "backlash_scale");
        assert!(r.contains("no effect with drivetrain = \"ideal\""), "{r}");
        plant("drivetrain = \"ideal\"\ncoulomb_friction_scale = 2").unwrap().validate().unwrap();
        plant("backlash_scale = 5").unwrap().validate().unwrap();
    }
}
