//! Results that must not move: on the ideal drivetrain (`[plant] drivetrain = "ideal"`:
//! the rigid, play-free gear and smoothed Coulomb friction of the twin before the
//! drivetrain) and that release's solver (4 × 8), the shipped scenarios' metrics against
//! the values the recorded-frames code computed on the same physics
//! (`tests/fixtures/golden/*.json`, written by that release's `run --json`) and the CSV
//! byte for byte (FNV-1a fingerprints of that release's files); and a `[plant]` table
//! that deviates in nothing changes nothing. (Today's default solver, 4 × 10 for the
//! catalogue drivetrain's harder impacts, moves them by its own error: docs/drivetrain.md.)

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn run_json(scenario: &Path, extra: &[&str]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_delta-twin"))
        .arg("run")
        .arg(scenario)
        .arg("--json")
        .args(extra)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Per controller, every field but the timings.
fn metrics(report: &serde_json::Value) -> serde_json::Map<String, serde_json::Value> {
    report["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let mut r = r.as_object().unwrap().clone();
            for k in ["wall_s", "physics_wall_s", "physics_steps"] {
                r.remove(k);
            }
            let name = r.remove("controller").unwrap().as_str().unwrap().to_string();
            (name, serde_json::Value::Object(r))
        })
        .collect()
}

/// A copy of a shipped scenario on the ideal drivetrain, in `dir`; with that release's
/// solver (4 substeps × 8 PGS iterations) when `old_solver`, else with today's default.
fn on_ideal_drivetrain(name: &str, dir: &Path, old_solver: bool) -> PathBuf {
    let path = root().join(format!("scenarios/{name}.toml"));
    let mut doc: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
    doc.insert("model".into(), toml::Value::String(root().join("models/delta.urdf").to_string_lossy().into()));
    let mut set = |table: &str, key: &str, value: toml::Value| {
        let t = doc.entry(table).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t.as_table_mut().unwrap().insert(key.into(), value);
    };
    set("plant", "drivetrain", toml::Value::String("ideal".into()));
    if old_solver {
        set("physics", "pgs_iterations", toml::Value::Integer(8));
    }
    let copy = dir.join(format!("{name}_{old_solver}.toml"));
    std::fs::write(&copy, toml::to_string(&doc).unwrap()).unwrap();
    copy
}

/// Every leaf of `golden` is in `now` at the same place, with the same value.
fn assert_holds(golden: &serde_json::Value, now: &serde_json::Value, at: &str) {
    match golden {
        serde_json::Value::Object(fields) => fields.iter().for_each(|(k, v)| assert_holds(v, &now[k], &format!("{at}.{k}"))),
        serde_json::Value::Array(items) => {
            assert_eq!(now.as_array().map(Vec::len), Some(items.len()), "{at}");
            items.iter().enumerate().for_each(|(i, v)| assert_holds(v, &now[i], &format!("{at}[{i}]")));
        }
        leaf => assert_eq!(now, leaf, "{at}"),
    }
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3))
}

#[test]
fn the_shipped_scenarios_keep_their_metrics_to_the_bit_on_the_ideal_drivetrain() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["paper_step", "paper_disturbance", "paper_sine", "cleaning_pass"] {
        let golden: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(root().join(format!("tests/fixtures/golden/{name}.json"))).unwrap()).unwrap();
        let now = metrics(&run_json(&on_ideal_drivetrain(name, dir.path(), true), &[]));
        // every figure the release reported, to the bit (newer keys may sit beside them)
        for (controller, fields) in golden.as_object().unwrap() {
            assert_holds(fields, &now[controller], &format!("{name}: {controller}"));
        }
    }
}

/// The four controllers side by side on the drivetrain as built, at today's solver,
/// against the metrics this release wrote (`golden/controllers_disturbance.json`,
/// re-written when the converging gear coupling became the default; the figures before
/// it are beside the new in docs/controllers.md): the model-based controllers are held
/// to the bit like the paper's two.
#[test]
fn the_four_controllers_keep_their_metrics_to_the_bit() {
    let golden: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("tests/fixtures/golden/controllers_disturbance.json")).unwrap()).unwrap();
    let now = metrics(&run_json(&root().join("scenarios/controllers_disturbance.toml"), &[]));
    assert_eq!(golden.as_object().unwrap().len(), 4);
    for (controller, fields) in golden.as_object().unwrap() {
        assert_holds(fields, &now[controller], &format!("controllers_disturbance: {controller}"));
    }
}

/// The columns of that release's CSV, before the drivetrain's and the commands.
const PREVIOUS_COLUMNS: usize = 39;

#[test]
fn the_csv_is_byte_for_byte_the_same_on_the_ideal_drivetrain() {
    let dir = tempfile::tempdir().unwrap();
    for (name, len, hash) in [("paper_step", 470_595, 0x1b2e_69eb_0793_1201u64), ("paper_disturbance", 627_426, 0x3615_c3e0_f906_9e2b)] {
        let csv = dir.path().join(format!("{name}.csv"));
        run_json(&on_ideal_drivetrain(name, dir.path(), true), &["--csv", csv.to_str().unwrap()]);
        // the previous columns, byte for byte; the drivetrain's and the commands are new
        let text = std::fs::read_to_string(&csv).unwrap();
        let previous: String =
            text.lines().map(|l| format!("{}\n", l.split(',').take(PREVIOUS_COLUMNS).collect::<Vec<_>>().join(","))).collect();
        let bytes = previous.into_bytes();
        assert_eq!((bytes.len(), fnv1a(&bytes)), (len, hash), "{name}");
        // then the commands, and the controllers' own signals by name (the fuzzy PID's ΔK)
        let header = text.lines().next().unwrap();
        assert!(
            header.starts_with("controller,")
                && header.contains(",voltage_cmd1_v,voltage_cmd2_v,voltage_cmd3_v,mean_torque1_nm,mean_torque2_nm,mean_torque3_nm,dkp1,"),
            "{header}"
        );
        assert!(header.ends_with(",dkd3"), "{header}");
    }
}

#[test]
fn a_plant_table_that_deviates_in_nothing_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("scenarios/paper_disturbance.toml")).unwrap();
    let identity =
        "\n[plant]\nunknown_payload_kg = 0.0\nupper_arm_mass_scale = [1.0, 1.0, 1.0]\nrod_mass_scale = 1.0\nplatform_mass_scale = 1.0\n\
coulomb_friction_scale = 1.0\nviscous_damping_scale = 1.0\nwinding_resistance_scale = 1.0\ntorque_constant_scale = 1.0\n\
gearhead_efficiency_scale = 1.0\nencoder_offset_counts = [0.0, 0.0, 0.0]\nencoder_noise_counts = 0.0\nmeasurement_delay_samples = 0\n";
    let path = dir.path().join("identity.toml");
    std::fs::write(
        &path,
        format!("{text}{identity}").replace(
            "name = \"paper_disturbance\"",
            &format!("name = \"paper_disturbance\"\nmodel = {:?}", root().join("models/delta.urdf")),
        ),
    )
    .unwrap();
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    let with = run_json(&path, &["--csv", a.to_str().unwrap()]);
    let without = run_json(&root().join("scenarios/paper_disturbance.toml"), &["--csv", b.to_str().unwrap()]);
    assert_eq!(metrics(&with), metrics(&without));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

/// `torque{i}_nm` is the motor's torque at the last physics step's end; `mean_torque{i}_nm`
/// its mean over the control period. Through a rigid gear the motor's torque is held over
/// the period and the two are one; under the multirate coupling of the catalogue's gear
/// the windings' sub-steps move it within the period, and the two part (by up to
/// 1.08 N m on arm 2 at the paper step's impacts).
#[test]
fn the_csv_carries_the_mean_motor_torque_over_each_period() {
    let dir = tempfile::tempdir().unwrap();
    // the rows after t = 0 (where no period has ended yet: the torque column reads 0, the
    // mean the holding torque the motors start with)
    let columns = |csv: &Path| -> Vec<(f64, f64)> {
        let text = std::fs::read_to_string(csv).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let (at, mean) =
            (header.iter().position(|c| *c == "torque2_nm").unwrap(), header.iter().position(|c| *c == "mean_torque2_nm").unwrap());
        text.lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|f| f[1].parse::<f64>().unwrap() > 0.0)
            .map(|f| (f[at].parse().unwrap(), f[mean].parse().unwrap()))
            .collect()
    };
    let ideal = dir.path().join("ideal.csv");
    run_json(&on_ideal_drivetrain("paper_step", dir.path(), false), &["--csv", ideal.to_str().unwrap()]);
    assert!(columns(&ideal).iter().all(|(a, m)| (a - m).abs() < 1e-6), "a rigid gear holds the torque over the period");
    let catalogue = dir.path().join("catalogue.csv");
    run_json(&root().join("scenarios/paper_step.toml"), &["--csv", catalogue.to_str().unwrap()]);
    let worst = columns(&catalogue).iter().map(|(a, m)| (a - m).abs()).fold(0.0, f64::max);
    eprintln!("largest |torque2 - mean_torque2| on the catalogue's drivetrain: {worst} N m");
    assert!(worst > 0.01, "the windings' sub-steps move the torque within a period: {worst}");
}
