//! Links on fixed joints carried in their parent's body: the merged body has the
//! members' total mass, COM and inertia; members keep their poses, anchors and force
//! points; with the option off every link is its own body; and validate and the paper
//! step agree with and without the merge within the solver's error; the joint warm
//! start, off by default, changes no result.

mod common;

use delta_twin_core::config::Scenario;
use delta_twin_core::plant::TruePlant;
use delta_twin_core::plant::{combine, placements, MassPart};
use delta_twin_core::plant::{MechanismPlant, PhysicsConfig, PlantExtras};
use delta_twin_core::robot::parse_mechanism;
use delta_twin_core::study::validation::{validate, ValidationConfig};
use delta_twin_core::DeltaModel;
use nalgebra::{Point3, Vector3};
use std::path::Path;

fn model() -> DeltaModel {
    DeltaModel::load(&DeltaModel::default_path()).unwrap()
}

fn physics(merge: bool) -> PhysicsConfig {
    PhysicsConfig { merge_fixed_links: merge, ..Default::default() }
}

/// A pendulum whose bob is a chain of two fixed links, each turned against its parent.
const CHAIN: &str = r#"<robot name="chain">
  <link name="base"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="arm"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0.02 0"/><mass value="0.3"/><inertia ixx="0.0004" ixy="0.0001" ixz="0" iyy="0.0002" iyz="0" izz="0.0003"/></inertial></link>
  <link name="tip"><inertial><origin xyz="0 0 -0.01"/><mass value="0.2"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00005"/></inertial></link>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="50"/></joint>
  <joint name="tool_mount" type="fixed"><parent link="arm"/><child link="tool"/><origin xyz="0.2 0 0" rpy="0.4 0.2 0.9"/></joint>
  <joint name="tip_mount" type="fixed"><parent link="tool"/><child link="tip"/><origin xyz="0 0.05 -0.03" rpy="-0.3 0.7 0"/></joint>
</robot>"#;

#[test]
fn a_fixed_chain_becomes_one_body_with_the_members_mass_com_and_inertia() {
    let m = parse_mechanism(CHAIN, Path::new("chain.urdf")).unwrap();
    let p = placements(&m, true);
    let (arm, tool, tip) = (m.link_id("arm").unwrap(), m.link_id("tool").unwrap(), m.link_id("tip").unwrap());
    assert_eq!((p[tool].host, p[tip].host), (arm, arm), "both fixed links ride on the arm");
    // the placement is the chain of joint origins, i.e. the links' relative zero poses
    for l in [tool, tip] {
        let expected = m.links[arm].zero_pose.inverse() * m.links[l].zero_pose;
        assert!((p[l].in_host.to_homogeneous() - expected.to_homogeneous()).abs().max() < 1e-12);
    }
    assert!(placements(&m, false).iter().enumerate().all(|(l, q)| q.host == l), "off: every link is its own host");

    // the merged body against the composite computed independently in world axes
    let mut plant = MechanismPlant::build(&m, &PhysicsConfig { gravity_m_s2: 0.0, ..Default::default() }, &PlantExtras::default());
    assert_eq!(plant.body_count(), 2);
    // rapier finishes the mass properties on the first step (nothing moves without gravity or input)
    plant.step();
    let body = &plant.world.bodies[plant.bodies[arm]];
    let world_parts: Vec<MassPart> = [arm, tool, tip]
        .iter()
        .map(|&l| {
            let i = &m.links[l].inertial;
            MassPart { mass_kg: i.mass_kg, com: i.com, inertia: i.inertia }.moved(&m.links[l].zero_pose)
        })
        .collect();
    let total = combine(&world_parts);
    assert!((body.mass() - 1.0).abs() < 1e-12, "mass {}", body.mass());
    let com = body.center_of_mass();
    assert!((Vector3::new(com.x, com.y, com.z) - total.com.coords).norm() < 1e-12);
    // the body's world inertia about its COM: principal moments agree
    let mprops = body.mass_properties().local_mprops;
    let mut ours: Vec<f64> = total.inertia.symmetric_eigenvalues().iter().copied().collect();
    let mut rapiers = [mprops.principal_inertia().x, mprops.principal_inertia().y, mprops.principal_inertia().z];
    ours.sort_by(f64::total_cmp);
    rapiers.sort_by(f64::total_cmp);
    for (a, b) in ours.iter().zip(rapiers) {
        assert!((a - b).abs() < 1e-9 * a.abs().max(1e-6), "principal moments {ours:?} vs {rapiers:?}");
    }
    // a payload on a member joins the host too
    let extras = PlantExtras { payloads: vec![(tip, 0.25, Point3::new(0.0, 0.0, 0.01))], ..Default::default() };
    let mut loaded = MechanismPlant::build(&m, &PhysicsConfig::default(), &extras);
    loaded.step();
    assert!((loaded.world.bodies[loaded.bodies[tip]].mass() - 1.25).abs() < 1e-12);
}

#[test]
fn merged_members_keep_their_poses_and_their_force_points() {
    let m = parse_mechanism(CHAIN, Path::new("chain.urdf")).unwrap();
    let tip = m.link_id("tip").unwrap();
    let mut plants = [true, false]
        .map(|merge| MechanismPlant::build(&m, &PhysicsConfig { gravity_m_s2: 0.0, ..physics(merge) }, &PlantExtras::default()));
    assert_eq!(plants.each_ref().map(|p| p.body_count()), [2, 4]);
    for p in &plants {
        let pose = p.link_pose(tip);
        assert!((pose.to_homogeneous() - m.links[tip].zero_pose.to_homogeneous()).abs().max() < 1e-12, "zero pose of the tip");
    }
    // a sideways push on the tip's own COM turns the pendulum alike in both plants
    for _ in 0..200 {
        for p in plants.iter_mut() {
            p.add_link_force(tip, Vector3::new(0.0, 0.0, -2.0));
            p.step();
        }
    }
    let (merged, split) = (&plants[0], &plants[1]);
    let angle = merged.joint_angle(0);
    assert!(angle.abs() > 0.1, "the force turned the hinge: {angle} rad");
    assert!((angle - split.joint_angle(0)).abs() < 1e-3 * angle.abs(), "hinge {angle} vs {}", split.joint_angle(0));
    let gap = (merged.link_pose(tip).translation.vector - split.link_pose(tip).translation.vector).norm();
    assert!(gap < 1e-4, "tip position differs by {gap} m");
}

#[test]
fn the_delta_nozzle_merges_into_the_platform() {
    let m = model();
    let nozzle = m.mechanism.link_id("nozzle").unwrap();
    for merge in [true, false] {
        let (plant, _) = TruePlant::rigid(&m, 0.0).build(&m, &physics(merge), true);
        let expected = m.mechanism.links.len() - usize::from(merge);
        assert_eq!(plant.body_count(), expected, "merge = {merge}");
        assert_eq!(plant.bodies[nozzle] == plant.bodies[m.geometry.platform_link], merge);
        let pose = plant.link_pose(nozzle);
        assert!((pose.to_homogeneous() - m.mechanism.links[nozzle].zero_pose.to_homogeneous()).abs().max() < 1e-12);
    }
}

#[test]
fn validate_agrees_with_and_without_the_merge() {
    let m = model();
    let run = |merge| validate(&m, &ValidationConfig { physics: physics(merge), ..Default::default() });
    let (on, off) = (run(true), run(false));
    assert!(on.pass && off.pass);
    // the solver's own error at the default settings is a few micrometres
    assert!((on.fk_max_error_mm - off.fk_max_error_mm).abs() < 2e-3, "fk {} vs {}", on.fk_max_error_mm, off.fk_max_error_mm);
    assert!((on.ik_max_error_mm - off.ik_max_error_mm).abs() < 2e-3, "ik {} vs {}", on.ik_max_error_mm, off.ik_max_error_mm);
    assert!((on.max_closure_error_mm - off.max_closure_error_mm).abs() < 2e-3);
}

#[test]
fn the_paper_step_agrees_with_and_without_the_merge() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper_step.toml");
    let run = |merge| {
        let mut s = Scenario::load(&path).unwrap();
        s.physics = physics(merge);
        // on the rigid gear: the play's impacts turn the solver's micrometres into
        // tens of them (the merge is a change of the solver's representation only)
        s.plant.drivetrain = delta_twin_core::plant::DrivetrainModel::Ideal;
        common::run(s)
    };
    let (on, off) = (run(true), run(false));
    for (a, b) in on.results.iter().zip(&off.results) {
        for axis in ["x", "y", "z"] {
            let (ma, mb) = (&a.metrics.axes[axis], &b.metrics.axes[axis]);
            let dt = (ma.settling_time_s.unwrap() - mb.settling_time_s.unwrap()).abs();
            assert!(dt < 2e-3, "{} {axis}: settling differs by {dt} s", a.controller);
            let dp = (ma.overshoot_mm.unwrap() - mb.overshoot_mm.unwrap()).abs();
            assert!(dp < 5e-3, "{} {axis}: overshoot differs by {dp} mm", a.controller);
            assert!((ma.steady_state_error_mm.unwrap() - mb.steady_state_error_mm.unwrap()).abs() < 5e-3);
        }
    }
}

/// The joint warm start is off by default because rapier 0.36 discards it: with it on,
/// every encoder figure is the same to the bit and the physics platform moves by round-off only.
#[test]
fn the_joint_warm_start_changes_no_result() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper_disturbance.toml");
    let run = |warmstart| {
        let mut s = Scenario::load(&path).unwrap();
        s.physics.warmstart = warmstart;
        let (report, frames) = common::run_with_frames(s);
        // the figures on the encoders (the physics ones differ by round-off, checked
        // below: the platform's position, and the gear's torque, which reads the arm)
        let mut joints: Vec<_> = report.results.iter().flat_map(|c| c.metrics.joints.clone()).collect();
        let gear: Vec<[f64; 2]> = joints.iter().map(|j| [j.peak_gear_torque_nm, j.rms_gear_torque_nm]).collect();
        for j in &mut joints {
            (j.peak_gear_torque_nm, j.rms_gear_torque_nm, j.gear_peak_over_intermittent, j.gear_rms_over_continuous) =
                (0.0, 0.0, None, None);
        }
        let axes: Vec<_> = report.results.iter().map(|c| &c.metrics.axes).collect();
        ((serde_json::to_string(&(axes, joints)).unwrap(), gear), frames)
    };
    let (on, off) = (run(true), run(false));
    assert_eq!(on.0 .0, off.0 .0);
    for (a, b) in on.0 .1.iter().zip(&off.0 .1) {
        for k in 0..2 {
            assert!((a[k] - b[k]).abs() <= 1e-9 * b[k].abs(), "the gear's load by round-off only: {a:?} vs {b:?}");
        }
    }
    let mut gap: f64 = 0.0;
    for (a, b) in on.1.iter().zip(&off.1) {
        assert!(a.iter().zip(b).all(|(x, y)| x.theta == y.theta), "the encoders read the same");
        for (x, y) in a.iter().zip(b) {
            gap = (0..3).fold(gap, |g, k| g.max((x.physics_position[k] - y.physics_position[k]).abs()));
        }
    }
    assert!(gap < 1e-12, "physics platform gap {gap} m");
}
