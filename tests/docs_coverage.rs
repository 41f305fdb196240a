//! The guide has every key: each table's keys are asked of the scenario loader itself
//! (serde names every field a table accepts when it meets one it does not), so a key
//! added to a config type without a line in docs/guide.md fails here, and so does a key
//! whose line is removed. The same for the FMU's variables and docs/fmu.md.

use std::path::PathBuf;

use delta_twin_core::config::Scenario;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Where a probe key goes: a table (created when the file lacks it), or a replacement
/// for the `[trajectory]` table.
enum At {
    Table(&'static str),
    Trajectory(&'static str),
    Disturbance,
    ProgramStep,
}

const PROBE: &str = "zz_not_a_key";

/// The keys a table accepts, from the loader's answer to a key it does not.
fn keys_at(at: &At) -> Vec<String> {
    let base = std::fs::read_to_string(root().join("scenarios/paper_step.toml")).unwrap();
    let text = match at {
        At::Table("") => format!("{PROBE} = 0\n{base}"),
        At::Table(table) => {
            let header = format!("\n[{table}]\n");
            match base.find(&header) {
                Some(i) => format!("{}{header}{PROBE} = 0\n{}", &base[..i], &base[i + header.len()..]),
                None => format!("{base}{header}{PROBE} = 0\n"),
            }
        }
        At::Trajectory(kind) => {
            let start = base.find("\n[trajectory]\n").unwrap();
            let end = base[start + 1..].find("\n[").map_or(base.len(), |e| start + 1 + e);
            format!("{}\n[trajectory]\nkind = \"{kind}\"\n{PROBE} = 0\n{}", &base[..start], &base[end..])
        }
        At::Disturbance => format!("{base}\n[[disturbances]]\nkind = \"joint_torque\"\nshape = \"step\"\n{PROBE} = 0\n"),
        At::ProgramStep => {
            let start = base.find("\n[trajectory]\n").unwrap();
            let end = base[start + 1..].find("\n[").map_or(base.len(), |e| start + 1 + e);
            let step = format!("[[trajectory.steps]]\nat_s = 0.0\nblock = \"enable\"\n{PROBE} = 0\n");
            format!("{}\n[trajectory]\nkind = \"program\"\n{step}{}", &base[..start], &base[end..])
        }
    };
    let e = Scenario::parse(&text, &root().join("scenarios/probe.toml")).expect_err("the probe key is refused").to_string();
    assert!(e.contains(&format!("unknown field `{PROBE}`")), "{e}");
    let expected = e.split_once("expected").map(|(_, rest)| rest).unwrap_or_else(|| panic!("no key list in: {e}"));
    let keys: Vec<String> = expected.split('`').skip(1).step_by(2).map(str::to_string).collect();
    assert!(!keys.is_empty(), "{e}");
    keys
}

const TABLES: &[At] = &[
    At::Table(""),
    At::Table("physics"),
    At::Table("control"),
    At::Table("sensors"),
    At::Table("plant"),
    At::Table("outputs"),
    At::Table("lamp"),
    At::Table("controller.pid"),
    At::Table("controller.fuzzy_pid"),
    At::Table("controller.computed_torque"),
    At::Table("controller.adrc"),
    At::Table("calibration"),
    At::Table("calibration.grid"),
    At::Table("calibration.study"),
    At::Table("tuning.cost"),
    At::Table("goals.x"),
    At::Table("uncertainty.unknown_payload_kg"),
    At::Table("uncertainty.unknown_payload_kg.normal"),
    At::Trajectory("step"),
    At::Trajectory("sine"),
    At::Trajectory("min_jerk"),
    At::Trajectory("waypoints"),
    At::Trajectory("cleaning_pass"),
    At::Trajectory("program"),
    At::Trajectory("excitation"),
    At::ProgramStep,
    At::Disturbance,
];

/// A key is documented when the page names it in backticks, writes it as `key =`, or
/// heads its table (`[key]`).
fn documented(page: &str, key: &str) -> bool {
    page.contains(&format!("`{key}`"))
        || page.contains(&format!("{key} ="))
        || page.contains(&format!("`[{key}]`"))
        || page.contains(&format!("`[[{key}]]`"))
}

#[test]
fn the_guide_documents_every_key_the_loader_accepts() {
    let guide = std::fs::read_to_string(root().join("docs/guide.md")).unwrap();
    let mut missing = Vec::new();
    let mut count = 0;
    for at in TABLES {
        let table = match at {
            At::Table(t) => t.to_string(),
            At::Trajectory(k) => format!("trajectory (kind {k})"),
            At::Disturbance => "disturbances".into(),
            At::ProgramStep => "trajectory.steps".into(),
        };
        for key in keys_at(at) {
            count += 1;
            if !documented(&guide, &key) {
                missing.push(format!("[{table}] {key}"));
            }
        }
    }
    eprintln!("{count} keys in {} tables, each found in docs/guide.md", TABLES.len());
    assert!(count > 120, "only {count} keys found: the probe lost tables");
    assert!(missing.is_empty(), "docs/guide.md lacks {} keys: {missing:?}", missing.len());
}

#[test]
fn the_probe_would_see_a_key_removed_from_the_guide() {
    let guide = std::fs::read_to_string(root().join("docs/guide.md")).unwrap();
    let plant = keys_at(&At::Table("plant"));
    assert!(plant.iter().any(|k| k == "static_friction_scale"), "{plant:?}");
    let without = guide.replace("`static_friction_scale`", "static friction").replace("static_friction_scale =", "");
    assert!(documented(&guide, "static_friction_scale") && !documented(&without, "static_friction_scale"));
}

/// `theta2_deg` is documented as itself or in the page's `theta1_deg..3` shorthand.
fn fmu_documented(page: &str, name: &str) -> bool {
    if page.contains(&format!("`{name}`")) {
        return true;
    }
    name.char_indices().filter(|(_, c)| ['1', '2', '3'].contains(c)).any(|(i, _)| {
        let first = format!("{}1{}", &name[..i], &name[i + 1..]);
        page.contains(&format!("`{first}..3`"))
    })
}

#[test]
fn the_fmu_page_documents_every_variable() {
    let page = std::fs::read_to_string(root().join("docs/fmu.md")).unwrap();
    let missing: Vec<&str> = delta_twin_core::fmi::VARIABLES.iter().map(|v| v.name).filter(|n| !fmu_documented(&page, n)).collect();
    assert!(delta_twin_core::fmi::VARIABLES.len() > 50);
    assert!(missing.is_empty(), "docs/fmu.md lacks {missing:?}");
    assert!(!fmu_documented(&page.replace("`motor_theta1_deg..3`", "the motor angles"), "motor_theta2_deg"));
}
