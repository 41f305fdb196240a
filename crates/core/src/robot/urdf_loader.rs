//! URDF → `Mechanism`. urdf-rs parses the standard elements; roxmltree reads what
//! standard parsers ignore (`<loop_joint>`, the actuator data inside
//! `<transmission>`) and gives line numbers for error messages.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::{HashMap, HashSet, VecDeque};
use std::path::{Path, PathBuf};

use super::actuation::{ActuatorSpec, ArmEncoderSpec, DriveSpec, EncoderSpec, GearCompliance, GearheadSpec, MotorSpec};
use super::mechanism::*;
use crate::error::{Error, Result};

/// Closure anchors farther apart than this at the zero pose are rejected.
pub const MAX_CLOSURE_GAP_M: f64 = 1e-4;

pub fn load_mechanism(path: &Path) -> Result<Mechanism> {
    let bytes = crate::read_bytes(path)?;
    let text = String::from_utf8(bytes).map_err(|_| Error::model(path, "file", "is not UTF-8 text (binary file?)"))?;
    parse_mechanism(&text, path)
}

pub fn parse_mechanism(text: &str, path: &Path) -> Result<Mechanism> {
    if text.trim().is_empty() {
        return Err(Error::model(path, "file", "is empty"));
    }
    let doc = roxmltree::Document::parse(text).map_err(|e| Error::model(path, "XML", e.to_string()))?;
    let ctx = Ctx { path: path.to_path_buf(), doc: &doc };
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(ctx.err(robot, "root element", "must be <robot>"));
    }
    ctx.check_unique_names(robot)?;
    ctx.check_inertials_present(robot)?;
    // urdf-rs would panic on nothing here, but it reports some errors without a
    // location; the roxmltree pass above already caught the common ones.
    let urdf = urdf_rs::read_from_string(text).map_err(|e| Error::model(path, "URDF", e.to_string()))?;

    let mut links = Vec::with_capacity(urdf.links.len());
    let materials: HashMap<String, [f32; 4]> =
        urdf.materials.iter().filter_map(|m| m.color.as_ref().map(|c| (m.name.clone(), rgba(&c.rgba.0)))).collect();
    for l in &urdf.links {
        links.push(ctx.link(l, &materials)?);
    }
    let link_ids: HashMap<&str, LinkId> = urdf.links.iter().enumerate().map(|(i, l)| (l.name.as_str(), i)).collect();
    let find_link = |name: &str, element: String| -> Result<LinkId> {
        link_ids.get(name).copied().ok_or_else(|| Error::model(path, element, format!("unknown link `{name}`")))
    };

    let mut joints = Vec::with_capacity(urdf.joints.len());
    for j in &urdf.joints {
        let element = format!("<joint name=\"{}\">", j.name);
        let parent = find_link(&j.parent.link, element.clone())?;
        let child = find_link(&j.child.link, element.clone())?;
        if parent == child {
            return Err(Error::model(path, element, "parent and child are the same link (a cycle)"));
        }
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute => {
                let axis = Vector3::from(j.axis.xyz.0);
                if !(axis.norm() > 1e-12) || !axis.iter().all(|c| c.is_finite()) {
                    return Err(Error::model(path, element, format!("revolute axis {:?} is zero or not finite", j.axis.xyz.0)));
                }
                let lim = &j.limit;
                if !(lim.lower.is_finite() && lim.upper.is_finite()) || lim.lower > lim.upper {
                    return Err(Error::model(path, element, "revolute joint needs <limit lower <= upper>, both finite"));
                }
                if !(lim.velocity > 0.0) || !(lim.effort >= 0.0) {
                    return Err(Error::model(path, element, "limit velocity must be > 0 and effort >= 0"));
                }
                let mut friction = j
                    .dynamics
                    .as_ref()
                    .map(|d| JointFriction { viscous_nm_s_per_rad: d.damping, coulomb_nm: d.friction, stribeck: None })
                    .unwrap_or_default();
                if friction.viscous_nm_s_per_rad < 0.0 || friction.coulomb_nm < 0.0 {
                    return Err(Error::model(path, element, "dynamics damping and friction must be >= 0"));
                }
                friction.stribeck = ctx.stribeck(robot, &j.name, friction.coulomb_nm)?;
                JointKind::Revolute {
                    axis: Unit::new_normalize(axis),
                    limits: RevoluteLimits {
                        lower_rad: lim.lower,
                        upper_rad: lim.upper,
                        effort_nm: lim.effort,
                        velocity_rad_s: lim.velocity,
                    },
                    friction,
                }
            }
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            urdf_rs::JointType::Floating => JointKind::Floating,
            ref other => {
                return Err(Error::model(path, element, format!("joint type {other:?} is not supported (revolute, fixed, floating)")))
            }
        };
        joints.push(Joint { name: j.name.clone(), kind, parent, child, origin: pose(&j.origin.xyz.0, &j.origin.rpy.0) });
    }

    let root = tree_root(&links, &joints, path)?;
    compute_zero_poses(&mut links, &joints, root);

    let mut mech =
        Mechanism { name: urdf.name.clone(), source: path.to_path_buf(), links, joints, closures: Vec::new(), actuators: Vec::new(), root };
    mech.closures = ctx.loop_joints(robot, &mech)?;
    mech.actuators = ctx.transmissions(robot, &mech)?;
    Ok(mech)
}

fn rgba(c: &[f64; 4]) -> [f32; 4] {
    [c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32]
}

fn pose(xyz: &[f64; 3], rpy: &[f64; 3]) -> Isometry3<f64> {
    // URDF rpy: fixed-axis roll, pitch, yaw = Rz(yaw)·Ry(pitch)·Rx(roll), which is nalgebra's from_euler_angles.
    Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]))
}

/// The one link that is no joint's child; every other link has exactly one parent
/// and is reachable from it, so the joint graph is a tree.
fn tree_root(links: &[Link], joints: &[Joint], path: &Path) -> Result<LinkId> {
    let mut parent_of: HashMap<LinkId, &Joint> = HashMap::new();
    for j in joints {
        if let Some(prev) = parent_of.insert(j.child, j) {
            return Err(Error::model(
                path,
                format!("<joint name=\"{}\">", j.name),
                format!(
                    "link `{}` already has parent joint `{}`: a link may have one parent (close loops with <loop_joint>)",
                    links[j.child].name, prev.name
                ),
            ));
        }
    }
    let roots: Vec<LinkId> = (0..links.len()).filter(|i| !parent_of.contains_key(i)).collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => return Err(Error::model(path, "<robot>", "the joints form a cycle: no link is free of a parent")),
        many => {
            let names: Vec<&str> = many.iter().map(|&i| links[i].name.as_str()).collect();
            return Err(Error::model(path, "<robot>", format!("more than one root link: {}", names.join(", "))));
        }
    };
    let mut seen = HashSet::from([root]);
    let mut queue = VecDeque::from([root]);
    while let Some(l) = queue.pop_front() {
        for j in joints.iter().filter(|j| j.parent == l) {
            if seen.insert(j.child) {
                queue.push_back(j.child);
            }
        }
    }
    if let Some(orphan) = (0..links.len()).find(|i| !seen.contains(i)) {
        return Err(Error::model(
            path,
            format!("<link name=\"{}\">", links[orphan].name),
            "is on a cycle of joints, not reachable from the root",
        ));
    }
    Ok(root)
}

fn compute_zero_poses(links: &mut [Link], joints: &[Joint], root: LinkId) {
    links[root].zero_pose = Isometry3::identity();
    let mut queue = VecDeque::from([root]);
    while let Some(l) = queue.pop_front() {
        for j in joints.iter().filter(|j| j.parent == l) {
            links[j.child].zero_pose = links[l].zero_pose * j.origin;
            queue.push_back(j.child);
        }
    }
}

struct Ctx<'a, 'input> {
    path: PathBuf,
    doc: &'a roxmltree::Document<'input>,
}

impl Ctx<'_, '_> {
    fn err(&self, node: roxmltree::Node, element: impl Into<String>, reason: impl Into<String>) -> Error {
        let pos = self.doc.text_pos_at(node.range().start);
        Error::model(&self.path, format!("line {}: {}", pos.row, element.into()), reason)
    }

    fn elements<'b>(&self, parent: roxmltree::Node<'b, 'b>, tag: &'static str) -> impl Iterator<Item = roxmltree::Node<'b, 'b>> + 'b {
        parent.children().filter(move |n| n.is_element() && n.tag_name().name() == tag)
    }

    fn check_unique_names(&self, robot: roxmltree::Node) -> Result<()> {
        for tag in ["link", "joint", "loop_joint", "transmission"] {
            let mut seen = HashSet::new();
            for n in robot.children().filter(|n| n.is_element() && n.tag_name().name() == tag) {
                let name = n.attribute("name").ok_or_else(|| self.err(n, format!("<{tag}>"), "has no name attribute"))?;
                if !seen.insert(name) {
                    return Err(self.err(n, format!("<{tag} name=\"{name}\">"), format!("duplicate {tag} name `{name}`")));
                }
            }
        }
        // a joint and a loop_joint must not share a name either
        let joint_names: HashSet<&str> = robot.children().filter(|n| n.has_tag_name("joint")).filter_map(|n| n.attribute("name")).collect();
        for n in robot.children().filter(|n| n.has_tag_name("loop_joint")) {
            let name = n.attribute("name").unwrap_or_default();
            if joint_names.contains(name) {
                return Err(self.err(n, format!("<loop_joint name=\"{name}\">"), "duplicate name: a <joint> already has it"));
            }
        }
        Ok(())
    }

    fn check_inertials_present(&self, robot: roxmltree::Node) -> Result<()> {
        for n in robot.children().filter(|n| n.has_tag_name("link")) {
            let name = n.attribute("name").unwrap_or_default();
            let Some(inertial) = self.elements(n, "inertial").next() else {
                return Err(self.err(n, format!("<link name=\"{name}\">"), "has no <inertial>: every link needs mass and inertia"));
            };
            if self.elements(inertial, "mass").next().is_none() || self.elements(inertial, "inertia").next().is_none() {
                return Err(self.err(inertial, format!("<link name=\"{name}\"> <inertial>"), "needs both <mass> and <inertia>"));
            }
        }
        Ok(())
    }

    fn link(&self, l: &urdf_rs::Link, materials: &HashMap<String, [f32; 4]>) -> Result<Link> {
        let element = format!("<link name=\"{}\"> <inertial>", l.name);
        let i = &l.inertial;
        let mass = i.mass.value;
        if !(mass > 0.0 && mass.is_finite()) {
            return Err(Error::model(&self.path, element, format!("mass {mass} kg must be positive and finite")));
        }
        let t = &i.inertia;
        let local = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
        let eig = local.symmetric_eigenvalues();
        if !local.iter().all(|c| c.is_finite()) || eig.iter().any(|&e| !(e > 0.0)) {
            return Err(Error::model(
                &self.path,
                element,
                format!("inertia tensor is not positive definite (eigenvalues {:.3e}, {:.3e}, {:.3e} kg m²)", eig[0], eig[1], eig[2]),
            ));
        }
        let origin = pose(&i.origin.xyz.0, &i.origin.rpy.0);
        let rot = origin.rotation.to_rotation_matrix();
        let shape = |origin: &urdf_rs::Pose, g: &urdf_rs::Geometry, material: Option<&urdf_rs::Material>| -> Result<Option<Shape>> {
            let kind = match g {
                urdf_rs::Geometry::Box { size } => ShapeKind::Box { size: Vector3::from(size.0) },
                urdf_rs::Geometry::Cylinder { radius, length } => ShapeKind::Cylinder { radius: *radius, length: *length },
                urdf_rs::Geometry::Sphere { radius } => ShapeKind::Sphere { radius: *radius },
                _ => return Ok(None), // meshes and capsules are not drawn
            };
            let dims_ok = match &kind {
                ShapeKind::Box { size } => size.iter().all(|&s| s > 0.0),
                ShapeKind::Cylinder { radius, length } => *radius > 0.0 && *length > 0.0,
                ShapeKind::Sphere { radius } => *radius > 0.0,
            };
            if !dims_ok {
                return Err(Error::model(&self.path, format!("<link name=\"{}\"> <geometry>", l.name), "dimensions must be positive"));
            }
            let rgba = material.and_then(|m| m.color.as_ref().map(|c| rgba(&c.rgba.0)).or_else(|| materials.get(&m.name).copied()));
            Ok(Some(Shape { kind, origin: pose(&origin.xyz.0, &origin.rpy.0), rgba }))
        };
        let mut visuals = Vec::new();
        for v in &l.visual {
            visuals.extend(shape(&v.origin, &v.geometry, v.material.as_ref())?);
        }
        let mut collisions = Vec::new();
        for c in &l.collision {
            collisions.extend(shape(&c.origin, &c.geometry, None)?);
        }
        Ok(Link {
            name: l.name.clone(),
            inertial: Inertial { mass_kg: mass, com: Point3::from(origin.translation.vector), inertia: rot * local * rot.transpose() },
            visuals,
            collisions,
            zero_pose: Isometry3::identity(),
        })
    }

    fn attr_f64(&self, node: roxmltree::Node, element: &str, key: &str) -> Result<f64> {
        let raw = node.attribute(key).ok_or_else(|| self.err(node, element, format!("missing attribute `{key}`")))?;
        let v: f64 = raw.trim().parse().map_err(|_| self.err(node, element, format!("attribute `{key}`=\"{raw}\" is not a number")))?;
        if !v.is_finite() {
            return Err(self.err(node, element, format!("attribute `{key}` must be finite")));
        }
        Ok(v)
    }

    fn positive(&self, node: roxmltree::Node, element: &str, key: &str) -> Result<f64> {
        let v = self.attr_f64(node, element, key)?;
        if v <= 0.0 {
            return Err(self.err(node, element, format!("attribute `{key}` = {v} must be > 0")));
        }
        Ok(v)
    }

    fn vec3(&self, node: roxmltree::Node, element: &str, key: &str) -> Result<[f64; 3]> {
        let raw = node.attribute(key).unwrap_or("0 0 0");
        let v: Vec<f64> = raw
            .split_whitespace()
            .map(str::parse)
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| self.err(node, element, format!("`{key}`=\"{raw}\" is not three numbers")))?;
        match v.as_slice() {
            [a, b, c] if v.iter().all(|x| x.is_finite()) => Ok([*a, *b, *c]),
            _ => Err(self.err(node, element, format!("`{key}`=\"{raw}\" must be three finite numbers"))),
        }
    }

    /// The LuGre levels on a joint's `<dynamics>` (attributes standard parsers ignore):
    /// all four of `static_friction`, `stribeck_velocity`, `bristle_stiffness` and
    /// `bristle_damping`, or none.
    fn stribeck(&self, robot: roxmltree::Node, joint: &str, coulomb_nm: f64) -> Result<Option<Stribeck>> {
        let Some(node) = self.elements(robot, "joint").find(|n| n.attribute("name") == Some(joint)) else { return Ok(None) };
        let Some(d) = self.elements(node, "dynamics").next() else { return Ok(None) };
        let element = format!("<joint name=\"{joint}\"> <dynamics>");
        const KEYS: [&str; 4] = ["static_friction", "stribeck_velocity", "bristle_stiffness", "bristle_damping"];
        match KEYS.iter().filter(|k| d.attribute(**k).is_some()).count() {
            0 => return Ok(None),
            4 => {}
            _ => return Err(self.err(d, &element, format!("the LuGre friction needs all of {} or none", KEYS.join(", ")))),
        }
        let stribeck = Stribeck {
            static_nm: self.positive(d, &element, KEYS[0])?,
            velocity_rad_s: self.positive(d, &element, KEYS[1])?,
            bristle_stiffness_nm_per_rad: self.positive(d, &element, KEYS[2])?,
            bristle_damping_nm_s_per_rad: self.attr_f64(d, &element, KEYS[3])?.max(0.0),
        };
        if stribeck.static_nm < coulomb_nm {
            return Err(self.err(
                d,
                &element,
                format!("static_friction {} must be at least friction {coulomb_nm} (the Coulomb level)", stribeck.static_nm),
            ));
        }
        Ok(Some(stribeck))
    }

    fn loop_joints(&self, robot: roxmltree::Node, mech: &Mechanism) -> Result<Vec<LoopClosure>> {
        let mut out = Vec::new();
        for n in self.elements(robot, "loop_joint") {
            let name = n.attribute("name").unwrap_or_default().to_string();
            let element = format!("<loop_joint name=\"{name}\">");
            match n.attribute("type") {
                Some("spherical") => {}
                other => return Err(self.err(n, &element, format!("type {other:?} is not supported (only \"spherical\")"))),
            }
            let end = |tag: &'static str| -> Result<(LinkId, Isometry3<f64>)> {
                let e = self.elements(n, tag).next().ok_or_else(|| self.err(n, &element, format!("missing <{tag}>")))?;
                let sub = format!("{element} <{tag}>");
                let link_name = e.attribute("link").ok_or_else(|| self.err(e, &sub, "missing attribute `link`"))?;
                let id = mech.link_id(link_name).ok_or_else(|| self.err(e, &sub, format!("unknown link `{link_name}`")))?;
                Ok((id, pose(&self.vec3(e, &sub, "xyz")?, &self.vec3(e, &sub, "rpy")?)))
            };
            let (link1, anchor1) = end("link1")?;
            let (link2, anchor2) = end("link2")?;
            if link1 == link2 {
                return Err(self.err(n, &element, "link1 and link2 are the same link"));
            }
            let gap = (mech.closure_anchor_world(link1, &anchor1) - mech.closure_anchor_world(link2, &anchor2)).norm();
            if gap > MAX_CLOSURE_GAP_M {
                return Err(self.err(
                    n,
                    &element,
                    format!("anchors are {:.4} mm apart at the zero pose (at most {} mm)", gap * 1e3, MAX_CLOSURE_GAP_M * 1e3),
                ));
            }
            out.push(LoopClosure { name, link1, anchor1, link2, anchor2 });
        }
        Ok(out)
    }

    fn transmissions(&self, robot: roxmltree::Node, mech: &Mechanism) -> Result<Vec<ActuatorSpec>> {
        let mut out = Vec::new();
        for n in self.elements(robot, "transmission") {
            let name = n.attribute("name").unwrap_or_default().to_string();
            let element = format!("<transmission name=\"{name}\">");
            let joint_node = self.elements(n, "joint").next().ok_or_else(|| self.err(n, &element, "missing <joint>"))?;
            let joint = joint_node.attribute("name").ok_or_else(|| self.err(joint_node, &element, "<joint> has no name"))?;
            match mech.joint_id(joint).map(|j| &mech.joints[j].kind) {
                Some(JointKind::Revolute { .. }) => {}
                Some(_) => return Err(self.err(joint_node, &element, format!("joint `{joint}` is not revolute"))),
                None => return Err(self.err(joint_node, &element, format!("unknown joint `{joint}`"))),
            }
            let act = self.elements(n, "actuator").next().ok_or_else(|| self.err(n, &element, "missing <actuator>"))?;
            let ratio_node =
                self.elements(act, "mechanicalReduction").next().ok_or_else(|| self.err(act, &element, "missing <mechanicalReduction>"))?;
            let ratio_txt = ratio_node.text().unwrap_or("").trim();
            let ratio: f64 =
                ratio_txt.parse().ok().filter(|r: &f64| *r > 0.0 && r.is_finite()).ok_or_else(|| {
                    self.err(ratio_node, &element, format!("<mechanicalReduction> `{ratio_txt}` must be a positive number"))
                })?;
            let part = |tag: &'static str| -> Result<(roxmltree::Node, String, String)> {
                let e = self.elements(act, tag).next().ok_or_else(|| self.err(act, &element, format!("missing <{tag}> in <actuator>")))?;
                Ok((e, format!("{element} <{tag}>"), e.attribute("part").unwrap_or("unnamed").to_string()))
            };
            let (m, me, mpart) = part("motor")?;
            let kt = self.positive(m, &me, "torque_constant_nm_per_a")?;
            let speed_constant = self.positive(m, &me, "speed_constant_rpm_per_v")?;
            // In SI Ke = Kt for an ideal machine; a datasheet's two figures differ only by rounding.
            let ke_from_speed = 60.0 / (2.0 * std::f64::consts::PI * speed_constant);
            if ((ke_from_speed - kt) / kt).abs() > 0.03 {
                return Err(self.err(
                    m,
                    &me,
                    format!(
                        "speed constant {speed_constant} rpm/V gives Ke = {ke_from_speed:.5} V s/rad, more than 3 % from Kt = {kt} N m/A"
                    ),
                ));
            }
            let motor = MotorSpec {
                part: mpart,
                resistance_ohm: self.positive(m, &me, "resistance_ohm")?,
                inductance_h: self.positive(m, &me, "inductance_h")?,
                torque_constant_nm_per_a: kt,
                back_emf_v_s_per_rad: kt,
                rotor_inertia_kg_m2: self.positive(m, &me, "rotor_inertia_kg_m2")?,
                nominal_current_a: self.positive(m, &me, "nominal_current_a")?,
                no_load_current_a: self.attr_f64(m, &me, "no_load_current_a")?.max(0.0),
            };
            let (g, ge, gpart) = part("gearhead")?;
            let efficiency = self.positive(g, &ge, "efficiency")?;
            if efficiency > 1.0 {
                return Err(self.err(g, &ge, format!("efficiency {efficiency} must be in (0, 1]")));
            }
            const GEAR: [&str; 3] = ["backlash_rad", "torsional_stiffness_nm_per_rad", "torsional_damping_nm_s_per_rad"];
            let compliance = match GEAR.iter().filter(|k| g.attribute(**k).is_some()).count() {
                0 => None,
                3 => Some(GearCompliance {
                    backlash_rad: self.attr_f64(g, &ge, GEAR[0])?,
                    stiffness_nm_per_rad: self.positive(g, &ge, GEAR[1])?,
                    damping_nm_s_per_rad: self.attr_f64(g, &ge, GEAR[2])?,
                }),
                _ => return Err(self.err(g, &ge, format!("a compliant gear needs all of {} or none (a rigid gear)", GEAR.join(", ")))),
            };
            if let Some(c) = &compliance {
                if !(c.backlash_rad >= 0.0 && c.backlash_rad < 0.2) || c.damping_nm_s_per_rad < 0.0 {
                    return Err(self.err(g, &ge, format!("backlash_rad {} must be in [0, 0.2) and the damping >= 0", c.backlash_rad)));
                }
            }
            let gearhead = GearheadSpec {
                part: gpart,
                ratio,
                efficiency,
                inertia_kg_m2: self.attr_f64(g, &ge, "inertia_kg_m2")?.max(0.0),
                continuous_torque_nm: self.positive(g, &ge, "continuous_torque_nm")?,
                intermittent_torque_nm: self.positive(g, &ge, "intermittent_torque_nm")?,
                compliance,
            };
            let (d, de, dpart) = part("drive")?;
            let drive = DriveSpec {
                part: dpart,
                supply_voltage_v: self.positive(d, &de, "supply_voltage_v")?,
                peak_current_a: self.positive(d, &de, "peak_current_a")?,
                continuous_current_a: self.positive(d, &de, "continuous_current_a")?,
                peak_current_time_s: self.positive(d, &de, "peak_current_time_s")?,
            };
            if drive.peak_current_a < drive.continuous_current_a {
                return Err(self.err(d, &de, "peak_current_a must be >= continuous_current_a"));
            }
            let encoder = match self.elements(act, "encoder").next() {
                None => None,
                Some(e) => {
                    let ee = format!("{element} <encoder>");
                    let counts = self.positive(e, &ee, "counts_per_motor_rev")?;
                    Some(EncoderSpec {
                        part: e.attribute("part").unwrap_or("unnamed").to_string(),
                        counts_per_motor_rev: counts.round() as u32,
                    })
                }
            };
            let arm_encoder = match self.elements(act, "arm_encoder").next() {
                None => None,
                Some(e) => {
                    let ee = format!("{element} <arm_encoder>");
                    Some(ArmEncoderSpec {
                        part: e.attribute("part").unwrap_or("unnamed").to_string(),
                        counts_per_rev: self.positive(e, &ee, "counts_per_rev")?.round() as u32,
                        noise_counts: self.attr_f64(e, &ee, "noise_counts")?.max(0.0),
                    })
                }
            };
            out.push(ActuatorSpec { transmission: name, joint: joint.to_string(), motor, gearhead, drive, encoder, arm_encoder });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_model_loads_with_closed_loops() {
        let m = load_mechanism(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/delta.urdf"))).unwrap();
        // four ball joints per parallelogram forearm
        assert_eq!(m.closures.len(), 12);
        assert_eq!(m.actuators.len(), 3);
        assert_eq!(m.links[m.root].name, "base");
        for c in &m.closures {
            let gap = (m.closure_anchor_world(c.link1, &c.anchor1) - m.closure_anchor_world(c.link2, &c.anchor2)).norm();
            assert!(gap < 1e-9, "{} gap {gap}", c.name);
        }
    }

    #[test]
    fn inertia_is_rotated_into_the_link_frame() {
        let l = urdf_rs::Link {
            name: "l".into(),
            inertial: urdf_rs::Inertial {
                origin: urdf_rs::Pose { xyz: urdf_rs::Vec3([0.0; 3]), rpy: urdf_rs::Vec3([0.0, 0.0, std::f64::consts::FRAC_PI_2]) },
                mass: urdf_rs::Mass { value: 1.0 },
                inertia: urdf_rs::Inertia { ixx: 1.0, ixy: 0.0, ixz: 0.0, iyy: 2.0, iyz: 0.0, izz: 3.0 },
            },
            visual: vec![],
            collision: vec![],
        };
        let doc = roxmltree::Document::parse("<robot/>").unwrap();
        let ctx = Ctx { path: PathBuf::from("x"), doc: &doc };
        let link = ctx.link(&l, &HashMap::new()).unwrap();
        // a 90° yaw swaps the x and y principal moments
        assert!((link.inertial.inertia[(0, 0)] - 2.0).abs() < 1e-12);
        assert!((link.inertial.inertia[(1, 1)] - 1.0).abs() < 1e-12);
    }
}
