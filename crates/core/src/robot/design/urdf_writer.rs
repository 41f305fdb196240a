//! A resolved design as the twin's URDF: the base, three upper arms on revolute
//! shoulders, six rods as free bodies whose ball joints close the parallelograms
//! (`<loop_joint>`, Isaac Sim's convention), the platform and its tool, and one
//! `<transmission>` per shoulder carrying the motor, gearhead, drive and encoders.
//!
//! The zero configuration is the assembled home pose with every loop closed: each
//! shoulder turned down by the home angle, each rod along the line from its elbow to
//! its platform joint. Inertias are the parts' own (boxes and cylinders) shifted to the
//! link's centre of mass (the parallel-axis theorem).

use super::delta_design::{Resolved, SolidPart};
use super::number_text::{g, shortest};

/// 15 significant digits: every double of the model, to its last meaningful digit.
fn fmt(v: &[f64]) -> String {
    v.iter().map(|c| g(*c, 15)).collect::<Vec<_>>().join(" ")
}

/// A figure the designer gave (a length, a limit): 12 digits, past any unit
/// conversion's last-bit noise.
fn given(v: f64) -> String {
    g(v, 12)
}

fn box_inertia(m: f64, x: f64, y: f64, z: f64) -> [f64; 3] {
    [m * (y * y + z * z) / 12.0, m * (x * x + z * z) / 12.0, m * (x * x + y * y) / 12.0]
}

fn cylinder_inertia_z(m: f64, radius: f64, h: f64) -> [f64; 3] {
    let t = m * (3.0 * radius * radius + h * h) / 12.0;
    [t, t, m * radius * radius / 2.0]
}

fn cylinder_inertia_x(m: f64, radius: f64, h: f64) -> [f64; 3] {
    let t = m * (3.0 * radius * radius + h * h) / 12.0;
    [m * radius * radius / 2.0, t, t]
}

/// A link's mass, centre of mass (in the link frame) and principal inertias there.
pub struct LinkInertial {
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: [f64; 3],
    /// About the shoulder's axis (the link frame's y).
    pub about_shoulder: f64,
}

/// The upper arm: the tube along x from the shoulder, the hub on the shoulder, the
/// elbow block at the arm's end.
pub fn upper_arm_inertial(tube_m: f64, width: f64, height: f64, hub: SolidPart, block_m: f64, block: [f64; 3], lb: f64) -> LinkInertial {
    let m = tube_m + hub.mass + block_m;
    let com_x = (tube_m * lb / 2.0 + block_m * lb) / m;
    let ti = box_inertia(tube_m, lb, height, width);
    let bi = box_inertia(block_m, block[0], block[1], block[2]);
    let hi = cylinder_inertia_z(hub.mass, hub.radius, hub.length);
    let ixx = ti[0] + bi[0] + hi[0];
    let shifted = |own_t: f64, own_b: f64, own_h: f64| {
        own_t + tube_m * (lb / 2.0 - com_x).powi(2) + own_b + block_m * (lb - com_x).powi(2) + own_h + hub.mass * com_x.powi(2)
    };
    let iyy = shifted(ti[1], bi[1], hi[1]);
    let izz = shifted(ti[2], bi[2], hi[2]);
    LinkInertial { mass: m, com: [com_x, 0.0, 0.0], inertia: [ixx, iyy, izz], about_shoulder: iyy + m * com_x * com_x }
}

fn rod_inertial(tube_m: f64, end_m: f64, radius: f64, la: f64) -> LinkInertial {
    let m = tube_m + 2.0 * end_m;
    let tube = cylinder_inertia_x(tube_m, radius, la);
    let ends = 2.0 * end_m * (la / 2.0).powi(2);
    // the ends' own inertia about the rod's axis: two small cups
    let inertia = [tube[0] + 2.0 * end_m * 1e-5, tube[1] + ends, tube[2] + ends];
    LinkInertial { mass: m, com: [la / 2.0, 0.0, 0.0], inertia, about_shoulder: f64::NAN }
}

fn inertial(mass: f64, com: [f64; 3], diag: [f64; 3]) -> String {
    format!(
        "    <inertial>\n      <origin xyz=\"{}\" rpy=\"0 0 0\"/>\n      <mass value=\"{}\"/>\n      <inertia ixx=\"{}\" ixy=\"0\" ixz=\"0\" iyy=\"{}\" iyz=\"0\" izz=\"{}\"/>\n    </inertial>",
        fmt(&com),
        g(mass, 15),
        g(diag[0], 15),
        g(diag[1], 15),
        g(diag[2], 15)
    )
}

fn geometry(shape: &str, origin: [f64; 3], rpy: [f64; 3], material: Option<&str>) -> String {
    let mut out = String::new();
    for tag in ["visual", "collision"] {
        let mat = match (material, tag) {
            (Some(m), "visual") => format!("      <material name=\"{m}\"/>\n"),
            _ => String::new(),
        };
        out += &format!(
            "    <{tag}>\n      <origin xyz=\"{}\" rpy=\"{}\"/>\n      <geometry>{shape}</geometry>\n{mat}    </{tag}>\n",
            fmt(&origin),
            fmt(&rpy)
        );
    }
    out.trim_end_matches('\n').to_string()
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|c| c / n)
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Arm i's (1-based) direction: φᵢ = (4i − 3) π / 6.
fn phi(i: usize) -> f64 {
    (4 * i - 3) as f64 * std::f64::consts::PI / 6.0
}

/// The URDF text of `d`; `generator` names what wrote it (the header's first line).
/// `text` as an XML attribute's value: the five special characters escaped.
fn xml(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;").replace('\'', "&apos;")
}

pub fn urdf_text(d: &Resolved, description: &str, generator: &str) -> String {
    let (rb, rp, lb, la, width, home_z, t0) =
        (d.base_radius, d.platform_radius, d.upper_arm, d.forearm, d.rod_spacing, d.home_z, d.home_theta);
    let mut o: Vec<String> = vec![
        "<?xml version=\"1.0\"?>".into(),
        format!("<!-- Generated by {generator}. {description}:"),
        format!(
            "     R = {} mm, r = {} mm, Lb = {} mm, La = {} mm, width = {} mm,",
            g(rb * 1e3, 6),
            g(rp * 1e3, 6),
            g(lb * 1e3, 6),
            g(la * 1e3, 6),
            g(width * 1e3, 6)
        ),
        format!("     home platform at (0, 0, {}) mm, home arm angle {:.6} deg.", g(home_z * 1e3, 6), t0.to_degrees()),
        "     The zero configuration is the assembled home pose with every loop closed. -->".into(),
        format!("<robot name=\"{}\">", xml(&d.name)),
        "  <material name=\"aluminium\"><color rgba=\"0.75 0.77 0.80 1\"/></material>".into(),
        "  <material name=\"carbon\"><color rgba=\"0.12 0.12 0.14 1\"/></material>".into(),
        "  <material name=\"steel\"><color rgba=\"0.55 0.55 0.58 1\"/></material>".into(),
        "  <material name=\"nozzle\"><color rgba=\"0.95 0.55 0.10 1\"/></material>".into(),
        "  <link name=\"base\">".into(),
        inertial(d.base.mass, [0.0; 3], cylinder_inertia_z(d.base.mass, d.base.radius, d.base.length)),
        geometry(
            &format!("<cylinder radius=\"{}\" length=\"{}\"/>", given(d.base.radius), given(d.base.length)),
            [0.0, 0.0, d.base.length / 2.0 + 0.001],
            [0.0; 3],
            Some("aluminium"),
        ),
        "  </link>".into(),
    ];
    let (tube_m, tube_w, tube_h) = d.tube;
    let arm = upper_arm_inertial(tube_m, tube_w, tube_h, d.hub, d.block_mass, d.block_size, lb);
    let (rod_m, rod_end, rod_radius) = d.rod;
    let rod = rod_inertial(rod_m, rod_end, rod_radius, la);
    for i in 1..=3 {
        let p = phi(i);
        let u = [p.cos(), p.sin(), 0.0];
        let t = [-p.sin(), p.cos(), 0.0];
        let a = [t0.cos() * u[0], t0.cos() * u[1], -t0.sin()];
        let elbow = [0, 1, 2].map(|k| rb * u[k] + lb * a[k]);
        let plat = [rp * u[0], rp * u[1], home_z];
        let dir = unit([0, 1, 2].map(|k| plat[k] - elbow[k]));
        // the rod's direction in the arm frame (x = a, y = t, z = a × t)
        let axt = [a[1] * t[2] - a[2] * t[1], a[2] * t[0] - a[0] * t[2], a[0] * t[1] - a[1] * t[0]];
        let beta = (-dot(dir, axt)).atan2(dot(dir, a));
        o.push(format!("  <link name=\"upper_arm_{i}\">"));
        o.push(inertial(arm.mass, arm.com, arm.inertia));
        o.push(geometry(
            &format!("<box size=\"{} {} {}\"/>", given(lb), given(tube_w), given(tube_h)),
            [lb / 2.0, 0.0, 0.0],
            [0.0; 3],
            Some("aluminium"),
        ));
        o.push("  </link>".into());
        o.push(format!("  <joint name=\"shoulder_{i}\" type=\"revolute\">"));
        o.push(format!("    <parent link=\"base\"/><child link=\"upper_arm_{i}\"/>"));
        o.push(format!("    <origin xyz=\"{}\" rpy=\"0 {} {}\"/>", fmt(&[rb * u[0], rb * u[1], 0.0]), g(t0, 12), g(p, 12)));
        o.push("    <axis xyz=\"0 1 0\"/>".into());
        o.push(format!(
            "    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>",
            given(d.limits_rad[0]),
            given(d.limits_rad[1]),
            d.gearhead.intermittent_torque_nm,
            given(d.speed_limit_rad_s)
        ));
        o.push(format!(
            "    <dynamics damping=\"{}\" friction=\"{}\" static_friction=\"{}\" stribeck_velocity=\"{}\" bristle_stiffness=\"{}\" bristle_damping=\"{}\"/>",
            given(d.viscous),
            given(d.coulomb),
            g(d.static_level, 6),
            given(d.stribeck_rad_s),
            g(d.bristle_stiffness, 6),
            g(d.bristle_damping, 6)
        ));
        o.push("  </joint>".into());
        for (side, s) in [("a", 1.0), ("b", -1.0)] {
            let name = format!("rod_{i}{side}");
            o.push(format!("  <link name=\"{name}\">"));
            o.push(inertial(rod.mass, rod.com, rod.inertia));
            o.push(geometry(
                &format!("<cylinder radius=\"{}\" length=\"{}\"/>", given(rod_radius), given(la)),
                [la / 2.0, 0.0, 0.0],
                [0.0, std::f64::consts::PI / 2.0, 0.0],
                Some("carbon"),
            ));
            o.push("  </link>".into());
            o.push(format!("  <joint name=\"{name}_free\" type=\"floating\">"));
            o.push(format!("    <parent link=\"upper_arm_{i}\"/><child link=\"{name}\"/>"));
            o.push(format!("    <origin xyz=\"{}\" rpy=\"0 {} 0\"/>", fmt(&[lb, s * width / 2.0, 0.0]), g(beta, 12)));
            o.push("  </joint>".into());
        }
    }
    let pl = d.platform;
    o.push("  <link name=\"platform\">".into());
    o.push(inertial(pl.mass, [0.0; 3], cylinder_inertia_z(pl.mass, pl.radius, pl.length)));
    o.push(geometry(
        &format!("<cylinder radius=\"{}\" length=\"{}\"/>", given(pl.radius), given(pl.length)),
        [0.0; 3],
        [0.0; 3],
        Some("aluminium"),
    ));
    o.push("  </link>".into());
    o.push("  <joint name=\"platform_float\" type=\"floating\">".into());
    o.push("    <parent link=\"base\"/><child link=\"platform\"/>".into());
    o.push(format!("    <origin xyz=\"0 0 {}\" rpy=\"0 0 0\"/>", given(home_z)));
    o.push("  </joint>".into());
    // the tool's link frame is the tool frame: its origin is the nozzle's tip
    let tool = d.tool;
    o.push("  <link name=\"nozzle\">".into());
    o.push(inertial(tool.mass, [0.0, 0.0, tool.length / 2.0], cylinder_inertia_z(tool.mass, tool.radius, tool.length)));
    o.push(geometry(
        &format!("<cylinder radius=\"{}\" length=\"{}\"/>", given(tool.radius), given(tool.length)),
        [0.0, 0.0, tool.length / 2.0],
        [0.0; 3],
        Some("nozzle"),
    ));
    o.push("  </link>".into());
    o.push("  <joint name=\"nozzle_mount\" type=\"fixed\">".into());
    o.push("    <parent link=\"platform\"/><child link=\"nozzle\"/>".into());
    // the mount's height at every digit (the one figure of the model written so)
    o.push(format!("    <origin xyz=\"0 0 {}\" rpy=\"0 0 0\"/>", shortest(-pl.length / 2.0 - tool.length)));
    o.push("  </joint>".into());
    // the four ball joints of each parallelogram: two at the elbow, two on the platform
    for i in 1..=3 {
        let p = phi(i);
        let u = [p.cos(), p.sin(), 0.0];
        let t = [-p.sin(), p.cos(), 0.0];
        for (side, s) in [("a", 1.0), ("b", -1.0)] {
            let half = s * width / 2.0;
            let joint = [rp * u[0] + half * t[0], rp * u[1] + half * t[1], 0.0];
            o.push(format!("  <loop_joint name=\"elbow_ball_{i}{side}\" type=\"spherical\">"));
            o.push(format!("    <link1 link=\"rod_{i}{side}\" xyz=\"0 0 0\" rpy=\"0 0 0\"/>"));
            o.push(format!("    <link2 link=\"upper_arm_{i}\" xyz=\"{}\" rpy=\"0 0 0\"/>", fmt(&[lb, half, 0.0])));
            o.push("  </loop_joint>".into());
            o.push(format!("  <loop_joint name=\"wrist_ball_{i}{side}\" type=\"spherical\">"));
            o.push(format!("    <link1 link=\"rod_{i}{side}\" xyz=\"{} 0 0\" rpy=\"0 0 0\"/>", given(la)));
            o.push(format!("    <link2 link=\"platform\" xyz=\"{}\" rpy=\"0 0 0\"/>", fmt(&joint)));
            o.push("  </loop_joint>".into());
        }
    }
    let (m, gh, dr, en) = (&d.motor, &d.gearhead, &d.drive, &d.encoder);
    for i in 1..=3 {
        o.push(format!("  <transmission name=\"shoulder_{i}_transmission\">"));
        o.push("    <type>transmission_interface/SimpleTransmission</type>".into());
        o.push(format!(
            "    <joint name=\"shoulder_{i}\"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>"
        ));
        o.push(format!("    <actuator name=\"motor_{i}\">"));
        o.push(format!("      <mechanicalReduction>{}</mechanicalReduction>", gh.ratio));
        o.push(format!(
            "      <motor part=\"{}\" resistance_ohm=\"{}\" inductance_h=\"{}\"\n             torque_constant_nm_per_a=\"{}\" speed_constant_rpm_per_v=\"{}\" rotor_inertia_kg_m2=\"{}\"\n             nominal_current_a=\"{}\" no_load_current_a=\"{}\"/>",
            xml(&m.part), m.resistance_ohm, m.inductance_h, m.torque_constant_nm_per_a, m.speed_constant_rpm_per_v, m.rotor_inertia_kg_m2, m.nominal_current_a, m.no_load_current_a
        ));
        o.push(format!(
            "      <gearhead part=\"{}\" efficiency=\"{}\" inertia_kg_m2=\"{}\"\n                continuous_torque_nm=\"{}\" intermittent_torque_nm=\"{}\"\n                backlash_rad=\"{}\" torsional_stiffness_nm_per_rad=\"{}\"\n                torsional_damping_nm_s_per_rad=\"{}\"/>",
            xml(&gh.part),
            gh.efficiency,
            gh.inertia_kg_m2,
            gh.continuous_torque_nm,
            gh.intermittent_torque_nm,
            g(d.backlash_rad, 7),
            g(d.stiffness_nm_per_rad, 6),
            g(d.gear_damping, 6)
        ));
        o.push(format!(
            "      <drive part=\"{}\" supply_voltage_v=\"{}\" peak_current_a=\"{}\"\n             continuous_current_a=\"{}\" peak_current_time_s=\"{}\"/>",
            xml(&dr.part), dr.supply_voltage_v, dr.peak_current_a, dr.continuous_current_a, dr.peak_current_time_s
        ));
        o.push(format!("      <encoder part=\"{}\" counts_per_motor_rev=\"{}\"/>", xml(&en.part), en.counts_per_motor_rev));
        if let Some(ae) = &d.arm_encoder {
            o.push(format!(
                "      <arm_encoder part=\"{}\" counts_per_rev=\"{}\" noise_counts=\"{}\"/>",
                xml(&ae.part),
                ae.counts_per_rev,
                ae.noise_counts
            ));
        }
        o.push("    </actuator>".into());
        o.push("  </transmission>".into());
    }
    o.push("</robot>".into());
    o.join("\n") + "\n"
}
