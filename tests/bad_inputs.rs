//! Bad input, through the command line: exit code 2, a message that names the file
//! and the key or element, never a panic, and nothing written.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// (file under tests/fixtures/bad, text the message must contain)
const CASES: &[(&str, &[&str])] = &[
    ("empty.toml", &["empty.toml", "empty"]),
    ("garbage.toml", &["garbage.toml", "not UTF-8"]),
    ("invalid_toml.toml", &["invalid_toml.toml", "line 25", "controller.pid.kp"]),
    ("unknown_key.toml", &["unknown_key.toml", "line 7", "duraton", "unknown field"]),
    ("wrong_type.toml", &["wrong_type.toml", "controller.pid.kd", "invalid type"]),
    ("dt_zero.toml", &["dt_zero.toml", "physics.dt_s", "must be in (0, 0.02]"]),
    ("contact_step_zero.toml", &["contact_step_zero.toml", "physics.contact_step_s", "must be in [1e-6, 0.02]"]),
    ("negative_payload.toml", &["negative_payload.toml", "payload_kg", ">= 0"]),
    ("gain_nan.toml", &["gain_nan.toml", "controller.pid.ki", "finite"]),
    ("control_above_physics.toml", &["control_above_physics.toml", "control.rate_hz", "above the physics rate"]),
    ("duration_zero.toml", &["duration_zero.toml", "duration_s", "> 0"]),
    (
        "unreachable.toml",
        &["unreachable.toml", "trajectory", "unreachable at t = 0.000 s", "(0.000, 0.000, -1000.000) mm", "out of reach of arm"],
    ),
    ("missing_model.toml", &["no_such_model.urdf", "cannot read"]),
    ("fuzzy_table_hole.toml", &["fuzzy_table_hole.toml", "controller.fuzzy.rule_base.outputs.dkd.table[1][1]", "empty cell"]),
    ("fuzzy_short_row.toml", &["fuzzy_short_row.toml", "controller.fuzzy.rule_base.outputs.dkp.table[1]", "every cell must be filled"]),
    ("bad_disturbance_arm.toml", &["bad_disturbance_arm.toml", "disturbances[0].arms", "arm 4 does not exist"]),
    ("csv_over_scenario.toml", &["csv_over_scenario.toml", "outputs.csv", "would overwrite an input file"]),
    ("model_zero_resistance.toml", &["zero_resistance.urdf", "<motor>", "resistance_ohm", "must be > 0"]),
    ("model_malformed.toml", &["malformed.urdf", "XML"]),
    ("model_dangling_closure.toml", &["dangling_closure.urdf", "<loop_joint name=\"wrist_ball_1a\">", "unknown link `platfrom`"]),
    ("model_far_closure.toml", &["far_closure.urdf", "<loop_joint name=\"wrist_ball_1a\">", "mm apart at the zero pose"]),
    ("model_negative_inertia.toml", &["negative_inertia.urdf", "<link name=\"platform\"> <inertial>", "not positive definite"]),
    // each bad trajectory value at its own key, line and column
    (
        "trajectory_short_target.toml",
        &["trajectory_short_target.toml", "line 43, column 13", "key `trajectory.target_mm`", "expected an array of length 3"],
    ),
    (
        "trajectory_long_target.toml",
        &["trajectory_long_target.toml", "line 43, column 13", "key `trajectory.target_mm`", "length 3", "found 4"],
    ),
    (
        "trajectory_minimal_short_target.toml",
        &["trajectory_minimal_short_target.toml", "line 12, column 13", "key `trajectory.target_mm`", "length 3"],
    ),
    ("trajectory_at_s_string.toml", &["trajectory_at_s_string.toml", "line 44, column 8", "key `trajectory.at_s`", "invalid type"]),
    (
        "trajectory_unknown_field.toml",
        &["trajectory_unknown_field.toml", "line 45, column 1", "key `trajectory.foo`", "unknown field `foo`"],
    ),
    (
        "trajectory_unknown_kind.toml",
        &["trajectory_unknown_kind.toml", "line 42, column 8", "key `trajectory.kind`", "unknown variant `stepp`"],
    ),
    (
        "trajectory_sine_short_amplitude.toml",
        &["trajectory_sine_short_amplitude.toml", "line 43, column 16", "key `trajectory.amplitude_mm`", "length 3"],
    ),
    (
        "trajectory_waypoints_short_point.toml",
        &["trajectory_waypoints_short_point.toml", "line 43", "key `trajectory.points_mm`", "length 3"],
    ),
    (
        "trajectory_cleaning_pass_string_radius.toml",
        &["trajectory_cleaning_pass_string_radius.toml", "line 36, column 13", "key `trajectory.radius_mm`", "invalid type"],
    ),
    // range checks point at the value too
    ("duration_negative_located.toml", &["duration_negative_located.toml", "line 6, column 14", "key `duration_s`", "must be > 0"]),
    ("compare_twice.toml", &["compare_twice.toml", "line 8, column 11", "key `compare`", "`pid` is listed twice"]),
    // the dynamics' keys
    (
        "feedforward_unknown_model.toml",
        &["feedforward_unknown_model.toml", "line 17, column 15", "key `control.feedforward`", "\"statics\", \"dynamics\", \"none\""],
    ),
    ("engine_unknown.toml", &["engine_unknown.toml", "line 13, column 10", "key `physics.engine`", "unknown variant `mujoco`"]),
    // the controllers' registry: kinds, names, their parameters
    (
        "controller_unknown_kind.toml",
        &[
            "controller_unknown_kind.toml",
            "line 56, column 8",
            "key `controller.mine.kind`",
            "unknown controller kind `lqr`",
            "computed_torque, adrc",
        ],
    ),
    ("controller_unknown_name.toml", &["controller_unknown_name.toml", "key `compare`", "`sliding_mode` is neither a controller kind"]),
    ("controller_missing_kp.toml", &["controller_missing_kp.toml", "key `controller.pid.kp`", "missing field `kp`"]),
    (
        "computed_torque_zero_bandwidth.toml",
        &[
            "computed_torque_zero_bandwidth.toml",
            "line 56, column 16",
            "key `controller.computed_torque.bandwidth_hz`",
            "must be a finite number > 0",
        ],
    ),
    (
        "adrc_controller_above_observer.toml",
        &["adrc_controller_above_observer.toml", "key `controller.adrc.controller_bandwidth_hz`", "must be below observer_bandwidth_hz"],
    ),
    ("geometry_error_too_large.toml", &["geometry_error_too_large.toml", "key `plant.rod_a_length_error_mm`", "within ±20"]),
    ("adrc_unknown_key.toml", &["adrc_unknown_key.toml", "line 57", "key `controller.fast.observer_bandwith_hz`", "unknown field"]),
    ("model_calibration_missing.toml", &["no_such_calibration.toml", "cannot read"]),
    (
        "model_calibration_foreign_key.toml",
        &["foreign_key.calibration.toml", "key `identified`", "calibrate does not identify", "encoder_offset_counts"],
    ),
    ("model_calibration_unknown_key.toml", &["unknown_key.calibration.toml", "rod_c_length_error_mm", "unknown field"]),
    (
        "model_calibration_wrong_encoders.toml",
        &[
            "model_calibration_wrong_encoders.toml",
            "line 2, column 21",
            "key `model_calibration`",
            "good.calibration.toml",
            "identified on Arm encoders",
        ],
    ),
    // arrays of the wrong length, per-arm values in the user's words
    (
        "payload_offset_four_elements.toml",
        &["payload_offset_four_elements.toml", "line 54, column 29", "key `plant.unknown_payload_offset_mm`", "length 3", "found 4"],
    ),
    (
        "per_arm_two_elements.toml",
        &[
            "per_arm_two_elements.toml",
            "line 54, column 24",
            "key `plant.gear_stiffness_scale`",
            "array of 3 numbers (one per arm); found an array of 2",
        ],
    ),
    (
        "per_arm_string.toml",
        &["per_arm_string.toml", "key `plant.gear_stiffness_scale`", "a number (all three arms), or an array of 3 numbers"],
    ),
    // checks that need the model, located at their key
    (
        "backlash_beyond_play_limit.toml",
        &["backlash_beyond_play_limit.toml", "line 54, column 18", "key `plant.backlash_scale`", "0.2 rad"],
    ),
    (
        "static_friction_below_coulomb.toml",
        &["static_friction_below_coulomb.toml", "line 54, column 25", "key `plant.static_friction_scale`", "below the Coulomb level"],
    ),
    (
        "computed_torque_above_nyquist.toml",
        &["computed_torque_above_nyquist.toml", "line 48, column 16", "key `controller.computed_torque.bandwidth_hz`", "Nyquist"],
    ),
    (
        "ideal_drivetrain_with_backlash.toml",
        &[
            "ideal_drivetrain_with_backlash.toml",
            "line 55, column 18",
            "key `plant.backlash_scale`",
            "no effect with drivetrain = \"ideal\"",
        ],
    ),
    (
        "arm_encoder_missing.toml",
        &["arm_encoder_missing.toml", "line 48, column 20", "key `sensors.encoder_location`", "needs an <arm_encoder>"],
    ),
    // inputs that are not regular files are refused at once, not read without end
    ("model_calibration_device.toml", &["/dev/zero", "not a regular file"]),
    ("model_device.toml", &["/dev/urandom", "not a regular file"]),
    // a motion program: a bad block, a bad limit, a target the group refuses
    ("program_unknown_block.toml", &["program_unknown_block.toml", "line 26", "trajectory.steps.block", "unknown variant `move_absolut`"]),
    ("program_bad_limit.toml", &["program_bad_limit.toml", "trajectory.steps[1].velocity_mm_per_s", "must be finite and > 0"]),
    ("program_unreachable.toml", &["program_unreachable.toml", "trajectory.steps[1]", "refused at t = 0.010 s", "leaves the workspace"]),
];

#[test]
fn every_bad_file_exits_2_with_a_message_naming_it() {
    assert!(CASES.len() >= 20);
    for (file, needles) in CASES {
        let path = root().join("tests/fixtures/bad").join(file);
        let out = Command::new(env!("CARGO_BIN_EXE_delta-twin"))
            .args(["run", path.to_str().unwrap(), "--json"])
            .current_dir(root())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {err}");
        assert!(out.stdout.is_empty(), "{file}: nothing on stdout");
        assert!(!err.contains("panicked"), "{file}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{file}: `{err}` lacks `{n}`");
        }
    }
}

#[test]
fn a_missing_scenario_file() {
    let out =
        Command::new(env!("CARGO_BIN_EXE_delta-twin")).args(["run", "tests/fixtures/bad/nope.toml"]).current_dir(root()).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.toml: cannot read"));
}

#[test]
fn a_failed_run_leaves_an_older_good_output_alone() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("good.csv");
    std::fs::write(&csv, "older good result\n").unwrap();
    let bad = root().join("tests/fixtures/bad/unreachable.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_delta-twin"))
        .args(["run", bad.to_str().unwrap(), "--csv", csv.to_str().unwrap()])
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), "older good result\n");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left behind");
}

#[test]
fn the_same_scenario_gives_byte_identical_csv() {
    let dir = tempfile::tempdir().unwrap();
    let mut texts = Vec::new();
    for k in 0..2 {
        let csv = dir.path().join(format!("run{k}.csv"));
        let s = root().join("scenarios/paper_step.toml");
        let out = Command::new(env!("CARGO_BIN_EXE_delta-twin"))
            .args(["run", s.to_str().unwrap(), "--csv", csv.to_str().unwrap()])
            .current_dir(root())
            .output()
            .unwrap();
        assert!(out.status.success());
        texts.push(std::fs::read(&csv).unwrap());
    }
    assert_eq!(texts[0], texts[1]);
}

/// A device named as an input (the scenario itself, its model, a calibration for `kin`)
/// is refused at once: exit 2 naming the path, within seconds, never an endless read.
#[test]
fn device_files_are_refused_at_once_not_read_without_end() {
    for args in [
        &["run", "/dev/zero"][..],
        &["run", "tests/fixtures/bad/model_calibration_device.toml"],
        &["kin", "fk", "--calibration", "/dev/urandom", "--", "10", "20", "30"],
        &["calibrate", "/dev/zero"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_delta-twin"))
            .args(args)
            .current_dir(root())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let started = std::time::Instant::now();
        while child.try_wait().unwrap().is_none() {
            if started.elapsed() > std::time::Duration::from_secs(10) {
                child.kill().unwrap();
                panic!("{args:?}: still reading after 10 s");
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("/dev/") && err.contains("not a regular file"), "{args:?}: {err}");
    }
}
