//! The design of a Delta: what a designer chooses (the geometry, the parts, the shoulder's
//! bearing and the drivetrain by catalogue name), in the user's units (mm, degrees, kg).
//! [`Design::resolve`] checks it and derives, in SI, everything the URDF carries
//! ([`Resolved`]); `urdf_writer.rs` writes it.

use serde::{Deserialize, Serialize};

use super::catalogue::{find, ArmEncoderPart, Catalogue, DrivePart, EncoderPart, GearheadPart, MotorPart};

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Design {
    /// The robot's name in the URDF.
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub geometry: GeometryDesign,
    pub parts: PartsDesign,
    pub shoulder: ShoulderDesign,
    pub drivetrain: DrivetrainDesign,
    /// Your own parts, beside the shipped catalogue's.
    #[serde(default)]
    pub catalogue: Catalogue,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GeometryDesign {
    /// The shoulders' circle.
    pub base_radius_mm: f64,
    /// The circle of the platform's joint pairs' centres.
    pub platform_radius_mm: f64,
    pub upper_arm_mm: f64,
    pub forearm_mm: f64,
    /// The parallelogram's width: the distance between its two rods.
    pub rod_spacing_mm: f64,
    /// The platform's height at home, below the base plane (negative).
    pub home_z_mm: f64,
    /// The shoulders' mechanical stops, relative to the home angle [lower, upper].
    pub shoulder_limits_deg: [f64; 2],
}

/// A part's mass: stated (`mass_kg`), or from its shape and a catalogue `material`.
#[derive(Debug, Clone)]
pub struct PartMass<'a> {
    pub mass_kg: Option<f64>,
    pub material: Option<&'a str>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RectangularTube {
    /// Across the arm, along the shoulder's axis.
    pub width_mm: f64,
    pub height_mm: f64,
    /// The wall, for a mass from the material.
    #[serde(default)]
    pub wall_mm: Option<f64>,
    #[serde(default)]
    pub mass_kg: Option<f64>,
    #[serde(default)]
    pub material: Option<String>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Cylinder {
    pub radius_mm: f64,
    pub length_mm: f64,
    #[serde(default)]
    pub mass_kg: Option<f64>,
    #[serde(default)]
    pub material: Option<String>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Block {
    /// Along the arm, across it (the shoulder's axis), and up.
    pub size_mm: [f64; 3],
    #[serde(default)]
    pub mass_kg: Option<f64>,
    #[serde(default)]
    pub material: Option<String>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RodDesign {
    pub radius_mm: f64,
    /// The tube's bore, for a mass from the material.
    #[serde(default)]
    pub inner_radius_mm: Option<f64>,
    /// Each of the rod's two ends (ball cups).
    pub end_mass_kg: f64,
    #[serde(default)]
    pub mass_kg: Option<f64>,
    #[serde(default)]
    pub material: Option<String>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PartsDesign {
    pub upper_arm_tube: RectangularTube,
    pub shoulder_hub: Cylinder,
    pub elbow_block: Block,
    pub rod: RodDesign,
    /// A disc: its radius and, as length, its thickness.
    pub platform: Cylinder,
    /// The tool on the platform's underside (the nozzle manifold); its tip is the tool point.
    pub tool: Cylinder,
    pub base: Cylinder,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ShoulderDesign {
    /// The shoulder's speed limit (the URDF's `velocity`), at the output.
    pub speed_limit_deg_s: f64,
    /// Viscous loss of the gearhead and bearings at the output.
    pub viscous_nm_s_per_rad: f64,
    /// Coulomb loss.
    pub coulomb_nm: f64,
    /// LuGre (Canudas de Wit et al., IEEE TAC 40(3), 1995): the static level over the
    /// Coulomb one, the Stribeck velocity, and the bristles' deflection at breakaway.
    pub static_over_coulomb: f64,
    pub stribeck_velocity_deg_s: f64,
    pub presliding_deg: f64,
    /// The inertia the bristles' damping is matched to (σ₁ = √(σ₀ J)); default: the
    /// upper arm's about its shoulder.
    #[serde(default)]
    pub bristle_inertia_kg_m2: Option<f64>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DrivetrainDesign {
    pub motor: String,
    pub gearhead: String,
    pub drive: String,
    pub encoder: String,
    #[serde(default)]
    pub arm_encoder: Option<String>,
    /// The gear mesh's damping ratio, within the 0.03–0.17 reported for gear meshes
    /// (Kasuba and Evans 1981).
    pub mesh_damping_ratio: f64,
}

/// A part in SI: mass (kg) and size (m).
#[derive(Debug, Clone, Copy)]
pub struct SolidPart {
    pub mass: f64,
    pub radius: f64,
    pub length: f64,
}

/// Everything the URDF carries, in SI, checked.
#[derive(Debug, Clone)]
pub struct Resolved {
    pub name: String,
    /// R, r, Lb, La, the rods' spacing, the home height (m).
    pub base_radius: f64,
    pub platform_radius: f64,
    pub upper_arm: f64,
    pub forearm: f64,
    pub rod_spacing: f64,
    pub home_z: f64,
    /// The shoulders' angle at home, below the base plane (rad).
    pub home_theta: f64,
    pub limits_rad: [f64; 2],
    pub speed_limit_rad_s: f64,
    /// The arm tube: mass, width (across), height (m).
    pub tube: (f64, f64, f64),
    pub hub: SolidPart,
    pub block_mass: f64,
    pub block_size: [f64; 3],
    /// The rod's tube mass, each end's mass, its radius.
    pub rod: (f64, f64, f64),
    pub platform: SolidPart,
    pub tool: SolidPart,
    pub base: SolidPart,
    pub viscous: f64,
    pub coulomb: f64,
    pub static_level: f64,
    pub stribeck_rad_s: f64,
    pub bristle_stiffness: f64,
    pub bristle_damping: f64,
    pub motor: MotorPart,
    pub gearhead: GearheadPart,
    pub drive: DrivePart,
    pub encoder: EncoderPart,
    pub arm_encoder: Option<ArmEncoderPart>,
    pub backlash_rad: f64,
    pub stiffness_nm_per_rad: f64,
    pub gear_damping: f64,
}

/// What is wrong with a design: the key and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignError {
    pub key: String,
    pub reason: String,
}

fn err(key: &str, reason: impl Into<String>) -> DesignError {
    DesignError { key: key.into(), reason: reason.into() }
}

/// Millimetres to metres, by division: 40 mm is the double nearest 0.04 m, as a
/// designer who wrote 0.04 would have it.
fn m(mm: f64) -> f64 {
    mm / 1000.0
}

/// A length that must be positive (mm → m).
fn length(key: &str, mm: f64) -> Result<f64, DesignError> {
    if mm.is_finite() && mm > 0.0 {
        Ok(m(mm))
    } else {
        Err(err(key, format!("{mm} mm: a length must be positive")))
    }
}

fn positive(key: &str, v: f64, unit: &str) -> Result<f64, DesignError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(err(key, format!("{v} {unit}: must be positive")))
    }
}

impl PartMass<'_> {
    /// The stated mass, or the material's density times `volume` (m³).
    fn resolve(&self, key: &str, catalogue: &Catalogue, volume: Option<f64>) -> Result<f64, DesignError> {
        match (self.mass_kg, self.material) {
            (Some(kg), None) => positive(&format!("{key}.mass_kg"), kg, "kg"),
            (Some(_), Some(_)) => Err(err(key, "give mass_kg or material, not both")),
            (None, Some(name)) => {
                let material = find(&catalogue.materials, "materials", name).map_err(|r| err(&format!("{key}.material"), r))?;
                let v = volume.ok_or_else(|| err(key, "a mass from the material needs the part's wall (wall_mm, inner_radius_mm)"))?;
                positive(&format!("{key}.material"), material.density_kg_m3 * v, "kg")
            }
            (None, None) => Err(err(key, "give the part's mass_kg, or its material")),
        }
    }
}

impl Cylinder {
    fn resolve(&self, key: &str, catalogue: &Catalogue) -> Result<SolidPart, DesignError> {
        let radius = length(&format!("{key}.radius_mm"), self.radius_mm)?;
        let len = length(&format!("{key}.length_mm"), self.length_mm)?;
        let mass = PartMass { mass_kg: self.mass_kg, material: self.material.as_deref() }.resolve(
            key,
            catalogue,
            Some(std::f64::consts::PI * radius * radius * len),
        )?;
        Ok(SolidPart { mass, radius, length: len })
    }
}

/// The elbow-out angle that closes arm 1's loop at home: the root of
/// (R − r + Lb cos θ)² + (−z − Lb sin θ)² = La² on [−0.5, 1.0] rad, by bisection.
fn home_angle(rr: f64, lb: f64, la: f64, z: f64) -> Option<f64> {
    let f = |t: f64| (rr + lb * t.cos()).powi(2) + (-z - lb * t.sin()).powi(2) - la * la;
    let (mut lo, mut hi) = (-0.5f64, 1.0f64);
    if f(lo) * f(hi) > 0.0 {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(lo) * f(mid) <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

impl Design {
    /// Checks the design and derives the URDF's numbers; Err names the key and the reason.
    pub fn resolve(&self) -> Result<Resolved, DesignError> {
        if self.name.trim().is_empty() {
            return Err(err("name", "the robot needs a name"));
        }
        // the description opens the URDF's comment, which `--` would end early
        if self.description.contains("--") || self.description.ends_with('-') {
            return Err(err("description", "may not contain `--` or end with `-`: it is written into an XML comment"));
        }
        if self.description.chars().count() > MAX_DESCRIPTION_CHARS {
            return Err(err(
                "description",
                format!("{} characters; a description is at most {MAX_DESCRIPTION_CHARS}", self.description.chars().count()),
            ));
        }
        check_own_parts(&self.catalogue)?;
        let catalogue = Catalogue::with(&self.catalogue).map_err(|r| err("catalogue", r))?;
        let g = &self.geometry;
        let base_radius = length("geometry.base_radius_mm", g.base_radius_mm)?;
        let platform_radius = length("geometry.platform_radius_mm", g.platform_radius_mm)?;
        let upper_arm = length("geometry.upper_arm_mm", g.upper_arm_mm)?;
        let forearm = length("geometry.forearm_mm", g.forearm_mm)?;
        let rod_spacing = length("geometry.rod_spacing_mm", g.rod_spacing_mm)?;
        if !(g.home_z_mm.is_finite() && g.home_z_mm < 0.0) {
            return Err(err("geometry.home_z_mm", format!("{} mm: home is below the base plane (negative)", g.home_z_mm)));
        }
        let home_z = m(g.home_z_mm);
        if platform_radius >= base_radius {
            return Err(err("geometry.platform_radius_mm", "the platform's joints must lie inside the shoulders' circle"));
        }
        let rr = base_radius - platform_radius;
        // the elbow's nearest and farthest from the platform's joint as the arm turns
        let centre = (rr * rr + home_z * home_z).sqrt();
        let (nearest, farthest) = ((centre - upper_arm).abs(), centre + upper_arm);
        if forearm <= nearest {
            return Err(err(
                "geometry.forearm_mm",
                format!(
                    "{} mm is shorter than needed: at home the elbow comes no nearer than {:.1} mm to the platform's joint",
                    g.forearm_mm,
                    nearest * 1000.0
                ),
            ));
        }
        if forearm >= farthest {
            return Err(err(
                "geometry.home_z_mm",
                format!(
                    "{} mm is unreachable: the forearms ({} mm) are longer than the elbow's farthest reach of home",
                    g.home_z_mm, g.forearm_mm
                ),
            ));
        }
        let home_theta = home_angle(rr, upper_arm, forearm, home_z).ok_or_else(|| {
            err(
                "geometry.home_z_mm",
                format!(
                    "{} mm is unreachable elbow out: no shoulder angle within -28.6 to 57.3 deg below the base plane closes the loop there",
                    g.home_z_mm
                ),
            )
        })?;
        let [lower, upper] = g.shoulder_limits_deg;
        if !(lower < 0.0 && upper > 0.0) {
            return Err(err("geometry.shoulder_limits_deg", "the stops must lie either side of home: [negative, positive]"));
        }

        let p = &self.parts;
        let t = &p.upper_arm_tube;
        let (tw, th) = (length("parts.upper_arm_tube.width_mm", t.width_mm)?, length("parts.upper_arm_tube.height_mm", t.height_mm)?);
        if let Some(w) = t.wall_mm {
            if !(w > 0.0 && 2.0 * w < t.width_mm.min(t.height_mm)) {
                return Err(err(
                    "parts.upper_arm_tube.wall_mm",
                    format!("{w} mm: a wall is positive and under half the profile's smaller side ({} mm)", t.width_mm.min(t.height_mm)),
                ));
            }
        }
        let tube_volume = t.wall_mm.map(|w| (tw * th - (tw - 2.0 * m(w)) * (th - 2.0 * m(w))) * upper_arm);
        let tube_mass =
            PartMass { mass_kg: t.mass_kg, material: t.material.as_deref() }.resolve("parts.upper_arm_tube", &catalogue, tube_volume)?;
        let hub = p.shoulder_hub.resolve("parts.shoulder_hub", &catalogue)?;
        let block_size = p.elbow_block.size_mm.map(m);
        if block_size.iter().any(|s| !(*s > 0.0)) {
            return Err(err("parts.elbow_block.size_mm", "every side must be positive"));
        }
        let e = &p.elbow_block;
        let block_mass = PartMass { mass_kg: e.mass_kg, material: e.material.as_deref() }.resolve(
            "parts.elbow_block",
            &catalogue,
            Some(block_size.iter().product()),
        )?;
        let rod_radius = length("parts.rod.radius_mm", p.rod.radius_mm)?;
        if let Some(ri) = p.rod.inner_radius_mm {
            if !(ri >= 0.0 && ri < p.rod.radius_mm) {
                return Err(err(
                    "parts.rod.inner_radius_mm",
                    format!("{ri} mm: from 0 to under the rod's radius ({} mm)", p.rod.radius_mm),
                ));
            }
        }
        let rod_volume = p.rod.inner_radius_mm.map(|ri| std::f64::consts::PI * (rod_radius * rod_radius - m(ri).powi(2)) * forearm);
        let rod_mass =
            PartMass { mass_kg: p.rod.mass_kg, material: p.rod.material.as_deref() }.resolve("parts.rod", &catalogue, rod_volume)?;
        if !(p.rod.end_mass_kg >= 0.0) {
            return Err(err("parts.rod.end_mass_kg", format!("{} kg: a mass cannot be negative", p.rod.end_mass_kg)));
        }
        let platform = p.platform.resolve("parts.platform", &catalogue)?;
        let tool = p.tool.resolve("parts.tool", &catalogue)?;
        let base = p.base.resolve("parts.base", &catalogue)?;

        let s = &self.shoulder;
        let speed_limit_rad_s = positive("shoulder.speed_limit_deg_s", s.speed_limit_deg_s, "deg/s")?.to_radians();
        let viscous = non_negative("shoulder.viscous_nm_s_per_rad", s.viscous_nm_s_per_rad)?;
        // positive: the LuGre levels (static, bristles) scale from it
        let coulomb = positive("shoulder.coulomb_nm", s.coulomb_nm, "N m")?;
        if !(s.static_over_coulomb >= 1.0) {
            return Err(err("shoulder.static_over_coulomb", "the static level is at least the Coulomb one (1 or more)"));
        }
        let static_level = s.static_over_coulomb * coulomb;
        let stribeck_rad_s = positive("shoulder.stribeck_velocity_deg_s", s.stribeck_velocity_deg_s, "deg/s")?.to_radians();
        let presliding = positive("shoulder.presliding_deg", s.presliding_deg, "deg")?.to_radians();
        let bristle_stiffness = static_level / presliding;
        let arm_about_shoulder =
            super::urdf_writer::upper_arm_inertial(tube_mass, tw, th, hub, block_mass, block_size, upper_arm).about_shoulder;
        let bristle_inertia = match s.bristle_inertia_kg_m2 {
            Some(j) => positive("shoulder.bristle_inertia_kg_m2", j, "kg m^2")?,
            None => arm_about_shoulder,
        };
        let bristle_damping = (bristle_stiffness * bristle_inertia).sqrt();

        let d = &self.drivetrain;
        let motor = find(&catalogue.motors, "motors", &d.motor).map_err(|r| err("drivetrain.motor", r))?.clone();
        let gearhead = find(&catalogue.gearheads, "gearheads", &d.gearhead).map_err(|r| err("drivetrain.gearhead", r))?.clone();
        let drive = find(&catalogue.drives, "drives", &d.drive).map_err(|r| err("drivetrain.drive", r))?.clone();
        let encoder = find(&catalogue.encoders, "encoders", &d.encoder).map_err(|r| err("drivetrain.encoder", r))?.clone();
        let arm_encoder = match &d.arm_encoder {
            Some(name) => Some(find(&catalogue.arm_encoders, "arm_encoders", name).map_err(|r| err("drivetrain.arm_encoder", r))?.clone()),
            None => None,
        };
        if !(0.0..=1.0).contains(&d.mesh_damping_ratio) {
            return Err(err("drivetrain.mesh_damping_ratio", "a damping ratio from 0 to 1 (gear meshes: 0.03-0.17)"));
        }
        let ratio = gearhead.ratio.value();
        let motor_side = (motor.rotor_inertia_kg_m2.value() + gearhead.inertia_kg_m2.value()) * ratio.powi(2);
        let stiffness_nm_per_rad = gearhead.torsional_stiffness_nm_per_arcmin * 60.0 * 180.0 / std::f64::consts::PI;
        let gear_damping = 2.0 * d.mesh_damping_ratio * (stiffness_nm_per_rad * motor_side).sqrt();
        Ok(Resolved {
            name: self.name.clone(),
            base_radius,
            platform_radius,
            upper_arm,
            forearm,
            rod_spacing,
            home_z,
            home_theta,
            limits_rad: [lower.to_radians(), upper.to_radians()],
            speed_limit_rad_s,
            tube: (tube_mass, tw, th),
            hub,
            block_mass,
            block_size,
            rod: (rod_mass, p.rod.end_mass_kg, rod_radius),
            platform,
            tool,
            base,
            viscous,
            coulomb,
            static_level,
            stribeck_rad_s,
            bristle_stiffness,
            bristle_damping,
            backlash_rad: gearhead.backlash_deg.to_radians(),
            motor,
            gearhead,
            drive,
            encoder,
            arm_encoder,
            stiffness_nm_per_rad,
            gear_damping,
        })
    }
}

/// The longest description a design may carry into its URDF.
const MAX_DESCRIPTION_CHARS: usize = 2000;

/// A design's own catalogue entries, checked as the shipped ones are by their tests: each
/// figure in its physical range, with the entry's key (`catalogue.gearheads.NAME.ratio`).
fn check_own_parts(own: &Catalogue) -> Result<(), DesignError> {
    let key = |kind: &str, name: &str, field: &str| format!("catalogue.{kind}.{name}.{field}");
    let above_zero = |kind: &str, name: &str, fields: &[(&str, f64)]| -> Result<(), DesignError> {
        for (field, v) in fields {
            if !(v.is_finite() && *v > 0.0) {
                return Err(err(&key(kind, name, field), format!("{v}: must be positive")));
            }
        }
        Ok(())
    };
    for (name, g) in &own.gearheads {
        let k = |f: &str| key("gearheads", name, f);
        if !(g.ratio.value() >= 1.0 && g.ratio.value().is_finite()) {
            return Err(err(&k("ratio"), format!("{}: a gearhead reduces the speed, so its ratio is 1 or more", g.ratio.value())));
        }
        if !(g.efficiency.value() > 0.0 && g.efficiency.value() <= 1.0) {
            return Err(err(&k("efficiency"), format!("{}: an efficiency lies in (0, 1]", g.efficiency.value())));
        }
        above_zero(
            "gearheads",
            name,
            &[
                ("continuous_torque_nm", g.continuous_torque_nm.value()),
                ("intermittent_torque_nm", g.intermittent_torque_nm.value()),
                ("torsional_stiffness_nm_per_arcmin", g.torsional_stiffness_nm_per_arcmin),
            ],
        )?;
        non_negative(&k("inertia_kg_m2"), g.inertia_kg_m2.value())?;
        non_negative(&k("backlash_deg"), g.backlash_deg)?;
    }
    for (name, m) in &own.motors {
        above_zero(
            "motors",
            name,
            &[
                ("resistance_ohm", m.resistance_ohm.value()),
                ("inductance_h", m.inductance_h.value()),
                ("torque_constant_nm_per_a", m.torque_constant_nm_per_a.value()),
                ("speed_constant_rpm_per_v", m.speed_constant_rpm_per_v.value()),
                ("rotor_inertia_kg_m2", m.rotor_inertia_kg_m2.value()),
                ("nominal_current_a", m.nominal_current_a.value()),
            ],
        )?;
        non_negative(&key("motors", name, "no_load_current_a"), m.no_load_current_a.value())?;
    }
    for (name, d) in &own.drives {
        above_zero(
            "drives",
            name,
            &[
                ("supply_voltage_v", d.supply_voltage_v.value()),
                ("peak_current_a", d.peak_current_a.value()),
                ("continuous_current_a", d.continuous_current_a.value()),
                ("peak_current_time_s", d.peak_current_time_s.value()),
            ],
        )?;
    }
    for (name, e) in &own.encoders {
        above_zero("encoders", name, &[("counts_per_motor_rev", e.counts_per_motor_rev.value())])?;
    }
    for (name, e) in &own.arm_encoders {
        above_zero("arm_encoders", name, &[("counts_per_rev", e.counts_per_rev.value())])?;
        non_negative(&key("arm_encoders", name, "noise_counts"), e.noise_counts.value())?;
    }
    for (name, m) in &own.materials {
        above_zero("materials", name, &[("density_kg_m3", m.density_kg_m3)])?;
    }
    Ok(())
}

fn non_negative(key: &str, v: f64) -> Result<f64, DesignError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(err(key, format!("{v}: cannot be negative")))
    }
}
