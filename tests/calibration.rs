//! `calibrate`: a laser-tracker campaign on a machine built about a millimetre off its
//! drawing identifies its errors to the tracker's noise, names what position data
//! cannot tell apart, and bad `[calibration]` input is named by key.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn calibrate(file: &std::path::Path, out: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_delta-twin"))
        .args(["calibrate", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--json"])
        .current_dir(root())
        .output()
        .unwrap()
}

#[test]
fn the_shipped_campaign_takes_a_millimetre_to_the_trackers_noise() {
    let dir = tempfile::tempdir().unwrap();
    let o = calibrate(&root().join("scenarios/calibration.toml"), dir.path());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = &v["calibration"];
    let (before, after) = (c["before"]["rms_mm"].as_f64().unwrap(), c["after"]["rms_mm"].as_f64().unwrap());
    eprintln!("validation RMS {before:.4} -> {after:.4} mm, max {} -> {}", c["before"]["max_mm"], c["after"]["max_mm"]);
    assert!(c["before"]["max_mm"].as_f64().unwrap() > 0.8, "the machine is about a millimetre off: {before}");
    assert!(c["poses"].as_u64().unwrap() <= 40);
    assert_eq!(c["tracker_noise_mm"].as_f64(), Some(0.01));
    assert!(after <= 0.05, "after calibration {after} mm RMS");
    // every identified parameter within 3 standard errors of the truth of what it identifies
    for p in c["identification"]["identified"].as_array().unwrap() {
        let (value, se, truth) =
            (p["value"].as_f64().unwrap(), p["standard_error"].as_f64().unwrap(), p["identified_truth"].as_f64().unwrap());
        assert!((value - truth).abs() <= 3.0 * se, "{}: {value} ± {se}, truth {truth}", p["name"]);
    }
    // position data cannot tell a shoulder's radius from its platform joints': merged
    let merged = c["identifiability"]["merged"].as_array().unwrap();
    assert_eq!(merged.len(), 3, "{merged:?}");
    for m in merged {
        assert!(m[0].as_str().unwrap().starts_with("platform_joint_radius_error_mm"));
        assert!(m[1][0][0].as_str().unwrap().starts_with("shoulder_radius_error_mm"));
        assert!((m[1][0][1].as_f64().unwrap() + 1.0).abs() < 1e-3, "{m:?}");
    }
    for f in ["calibration.toml", "report.md", "error_map.png", "error_map.svg", "singular_values.png", "singular_values.svg"] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    // the calibration as the controller's model: the same step on the same machine
    // ends where it was sent, on the physics, not where the nominal FK believes
    let step = |calibration: Option<&std::path::Path>| {
        let text = std::fs::read_to_string(root().join("scenarios/calibration.toml")).unwrap();
        let head = match calibration {
            Some(c) => format!("model_calibration = {:?}\n", c.display().to_string()),
            None => String::new(),
        };
        let file = dir.path().join(if calibration.is_some() { "calibrated.toml" } else { "nominal.toml" });
        let model = format!("model = {:?}\n", root().join("models/delta.urdf").display().to_string());
        std::fs::write(&file, format!("{head}{model}{text}")).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_delta-twin")).args(["run", file.to_str().unwrap(), "--json"]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let axes = &v["results"][0]["physics_axes"];
        ["x", "y", "z"].map(|a| axes[a]["steady_state_error_mm"].as_f64().unwrap())
    };
    let (nominal, calibrated) = (step(None), step(Some(&dir.path().join("calibration.toml"))));
    eprintln!("physics SSE (mm): nominal model {nominal:?}, calibrated model {calibrated:?}");
    assert!(nominal.iter().any(|e| e.abs() > 0.2), "the nominal model misses by tenths of a millimetre: {nominal:?}");
    assert!(calibrated.iter().all(|e| e.abs() <= 0.02), "the calibrated model reaches the target: {calibrated:?}");
}

#[test]
fn bad_calibration_tables_exit_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    for (file, needles) in [
        ("calibration_too_few_poses.toml", &["calibration.poses", "fewer than the 27 parameters"][..]),
        ("calibration_unreachable_pose.toml", &["calibration.poses_mm[2]", "unreachable"][..]),
        ("calibration_negative_noise.toml", &["calibration.tracker_noise_mm", ">= 0"][..]),
        ("calibration_unknown_parameter.toml", &["calibration.parameters[1]", "rod_c_length_error_mm"][..]),
        ("calibration_no_validation_poses.toml", &["line 72, column 20", "calibration.validation_poses", "at least 1"][..]),
    ] {
        let o = calibrate(&root().join("tests/fixtures/bad").join(file), &dir.path().join(file));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(file) && !err.contains("panicked"), "{file}: {err}");
        for n in needles {
            assert!(err.contains(n), "{file}: `{err}` lacks `{n}`");
        }
        assert!(!dir.path().join(file).exists(), "{file}: nothing written");
    }
}

#[test]
fn a_bad_study_table_exits_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let file = "tests/fixtures/bad/calibration_study_too_few_poses.toml";
    let o = Command::new(env!("CARGO_BIN_EXE_delta-twin"))
        .args(["calibrate", file, "--plants", "1", "--out", dir.path().join("s").to_str().unwrap()])
        .current_dir(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("calibration_study_too_few_poses.toml")
            && err.contains("calibration.study.poses[0]")
            && err.contains("fewer than the 27"),
        "{err}"
    );
    assert!(!dir.path().join("s").exists(), "nothing written");
}

#[test]
fn a_study_over_drawn_plants_does_not_depend_on_the_job_count() {
    let dir = tempfile::tempdir().unwrap();
    let run = |jobs: &str| {
        let out = dir.path().join(format!("jobs{jobs}"));
        let o = Command::new(env!("CARGO_BIN_EXE_delta-twin"))
            .args(["calibrate", "scenarios/calibration.toml", "--plants", "2", "--jobs", jobs, "--out", out.to_str().unwrap(), "--json"])
            .current_dir(root())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        (std::fs::read_to_string(out.join("plants.json")).unwrap(), v)
    };
    let ((one, v), (two, _)) = (run("1"), run("2"));
    assert_eq!(one, two, "plants.json, --jobs 1 vs 2");
    // drawn from the build tolerance, both plants calibrate to the tracker's noise
    assert_eq!(v["study"]["after_within_0_05_mm"].as_u64(), Some(2), "{v}");
    assert!(v["study"]["before_rms_mm"]["max"].as_f64().unwrap() > 0.2, "{v}");
    // a noisier tracker identifies a worse model from the same campaign
    let noise = v["study"]["by_tracker_noise_mm"].as_array().unwrap();
    let at = |k: usize| noise[k][1]["max"].as_f64().unwrap();
    assert!(at(0) < at(noise.len() - 1), "{noise:?}");
    // the paper's step on each plant: the calibrated model takes the physics to the
    // target where the nominal one misses it by the geometry's error
    let step = v["study"]["experiments"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["experiment"] == "paper_step" && e["controller"] == "fuzzy_pid")
        .unwrap();
    let (nominal, calibrated) = (step["nominal_sse_mm"]["max"].as_f64().unwrap(), step["calibrated_sse_mm"]["max"].as_f64().unwrap());
    eprintln!("paper step, fuzzy PID, |SSE| on the physics: nominal {nominal:.4} mm, calibrated {calibrated:.4} mm");
    assert!(nominal > 0.2 && calibrated < 0.05, "{step}");
}

/// The shipped campaign's file with `edit` applied, the model by absolute path.
fn variant(dir: &std::path::Path, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let text = edit(std::fs::read_to_string(root().join("scenarios/calibration.toml")).unwrap());
    let file = dir.join(name);
    std::fs::write(&file, format!("model = {:?}\n{text}", root().join("models/delta.urdf").display().to_string())).unwrap();
    file
}

/// A shoulder radius takes on its platform ball radius (position data cannot tell them
/// apart): on a plant with both errors it is judged against the sum it identifies, where
/// its own truth alone would put a sound estimate several standard errors off.
#[test]
fn a_merged_parameter_is_judged_against_the_quantity_it_identifies() {
    let dir = tempfile::tempdir().unwrap();
    let ball = "encoder_offset_counts = [150.0, -100.0, 60.0]";
    let file =
        variant(dir.path(), "both.toml", |t| t.replacen(ball, &format!("{ball}\nplatform_joint_radius_error_mm = [0.3, -0.25, 0.35]"), 1));
    let o = calibrate(&file, &dir.path().join("out"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let identified = v["calibration"]["identification"]["identified"].as_array().unwrap();
    let shoulders: Vec<&serde_json::Value> =
        identified.iter().filter(|p| p["name"].as_str().unwrap().starts_with("shoulder_radius_error_mm")).collect();
    assert_eq!(shoulders.len(), 3);
    for p in shoulders {
        let f = |k: &str| p[k].as_f64().unwrap();
        let (own, merged) = ((f("value") - f("truth")) / f("standard_error"), (f("value") - f("identified_truth")) / f("standard_error"));
        eprintln!("{}: {own:+.2} se from its own truth, {merged:+.2} se from the identified quantity's", p["name"]);
        assert!(merged.abs() <= 3.0, "{p}");
        assert!(own.abs() > 3.0, "its own truth alone misjudges it: {p}");
        // the shoulder radius minus the ball radius is what the data see (coefficient −1)
        let arm: usize = p["name"].as_str().unwrap().trim_end_matches(']').rsplit('[').next().unwrap().parse().unwrap();
        assert!((f("identified_truth") - f("truth") + [0.3, -0.25, 0.35][arm - 1]).abs() < 1e-3, "{p}");
    }
    let report = std::fs::read_to_string(dir.path().join("out/report.md")).unwrap();
    assert!(report.contains("identified quantity's truth"), "{report}");
}

/// Two parameters cannot explain a machine with rod, arm and shoulder errors: the fit
/// converges, but its residual lies far above the tracker's noise, and it says so.
#[test]
fn a_fit_that_cannot_explain_the_data_warns_that_parameters_are_missing() {
    let dir = tempfile::tempdir().unwrap();
    let file = variant(dir.path(), "subset.toml", |t| {
        t.replacen("[calibration]\n", "[calibration]\nparameters = [\"shoulder_radius_error_mm\", \"platform_joint_radius_error_mm\"]\n", 1)
    });
    let o = calibrate(&file, &dir.path().join("out"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let residual = v["calibration"]["identification"]["residual_rms_mm"].as_f64().unwrap();
    assert!(residual > 0.1, "{residual}");
    let warnings = v["calibration"]["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(err.contains("warning: the fit residual") && err.contains("misses some"), "{err}");
    // the full parameter set on the shipped machine fits to the noise, with no warning
    let o = calibrate(&root().join("scenarios/calibration.toml"), &dir.path().join("full"));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["calibration"]["warnings"].as_array().unwrap().len(), 0);
}
