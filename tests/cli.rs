//! The command line: JSON shapes, negative positionals, exit codes.

mod common;

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_delta-twin")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = run(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?} printed no JSON ({e}): {out}"))
}

#[test]
fn kin_ik_accepts_negative_positionals_both_ways() {
    for args in [&["kin", "ik", "0", "0", "-650", "--json"][..], &["kin", "ik", "--json", "--", "0", "0", "-650"][..]] {
        let v = json(args);
        let t = v["theta_deg"].as_array().unwrap();
        assert_eq!(t.len(), 3);
        for x in t {
            assert!((x.as_f64().unwrap() - 4.062733).abs() < 1e-6);
        }
        assert!(v["condition_number"].as_f64().unwrap() > 1.0);
    }
}

#[test]
fn kin_fk_in_the_work_frame() {
    let v = json(&["kin", "fk", "--frame", "work", "--json", "--", "-1.4389195854733379", "35.07099987113633", "39.83004209216409"]);
    let p: Vec<f64> = v["position_mm"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!((p[0] - 200.0).abs() < 1e-6 && (p[1] - 150.0).abs() < 1e-6 && (p[2] + 100.0).abs() < 1e-6, "{p:?}");
}

/// `--calibration`: IK and FK of the calibrated machine (tests/fixtures/bad's good
/// file: rod errors and homing offsets), each the other's inverse, and off the drawn
/// Delta's by what the file says.
#[test]
fn kin_with_a_calibration_is_the_calibrated_machines() {
    let cal = "tests/fixtures/bad/good.calibration.toml";
    let (drawn, built) = (
        json(&["kin", "ik", "--frame", "work", "--json", "--", "200", "150", "-100"]),
        json(&["kin", "ik", "--frame", "work", "--json", "--calibration", cal, "--", "200", "150", "-100"]),
    );
    let angles = |v: &serde_json::Value| -> Vec<f64> { v["theta_deg"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
    let shift = angles(&drawn).iter().zip(angles(&built)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(shift > 0.01, "the calibration moves the IK: {shift} deg");
    let t: Vec<String> = angles(&built).iter().map(|x| x.to_string()).collect();
    let mut args = vec!["kin", "fk", "--frame", "work", "--json", "--calibration", cal, "--"];
    args.extend(t.iter().map(String::as_str));
    let p: Vec<f64> = json(&args)["position_mm"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!((p[0] - 200.0).abs() < 1e-6 && (p[1] - 150.0).abs() < 1e-6 && (p[2] + 100.0).abs() < 1e-6, "{p:?}");
    let (code, _, err) = run(&["kin", "ik", "--calibration", "tests/fixtures/bad/foreign_key.calibration.toml", "--", "0", "0", "-650"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("foreign_key.calibration.toml") && err.contains("identified"), "{err}");
}

#[test]
fn unreachable_target_exits_2_with_a_message() {
    let (code, _, err) = run(&["kin", "ik", "0", "0", "-2000"]);
    assert_eq!(code, 2);
    assert!(err.contains("out of reach of arm 1"), "{err}");
    let (code, _, err) = run(&["kin", "ik", "0", "0", "-650", "--model", "tests/fixtures/model/cycle.urdf"]);
    assert_eq!(code, 2);
    assert!(err.contains("cycle.urdf"), "{err}");
}

#[test]
fn fuzzy_eval_json() {
    let v = json(&["fuzzy", "eval", "--json", "--", "-0.3", "0.2"]);
    assert!((v["dkp"].as_f64().unwrap() - 0.4 / 1.4 * 0.01).abs() < 1e-12);
    assert!((v["dki"].as_f64().unwrap() - 0.9 / 1.4 * 0.01).abs() < 1e-12);
    assert!((v["dkd"].as_f64().unwrap() - 0.2 / 1.4 * 0.01).abs() < 1e-12);
    let (code, out, _) = run(&["fuzzy", "eval", "-0.3", "0.2"]);
    assert_eq!(code, 0);
    assert!(out.contains("dKp"));
}

#[test]
fn fuzzy_surface_writes_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["s.png", "s.svg"] {
        let p = dir.path().join(name);
        let (code, _, err) = run(&["fuzzy", "surface", "--out", p.to_str().unwrap(), "--grid", "15"]);
        assert_eq!(code, 0, "{err}");
        let bytes = std::fs::read(&p).unwrap();
        assert!(bytes.len() > 10_000);
        if name.ends_with("png") {
            assert_eq!(&bytes[1..4], b"PNG");
        } else {
            assert!(String::from_utf8_lossy(&bytes).contains("<svg"));
        }
    }
    let (code, _, _) = run(&["fuzzy", "surface", "--out", dir.path().join("s.bmpx").to_str().unwrap()]);
    assert_eq!(code, 2);
}

#[test]
fn report_writes_figures_and_markdown() {
    let dir = tempfile::tempdir().unwrap();
    let v = json(&["report", "--out", dir.path().to_str().unwrap(), "--json"]);
    assert_eq!(v["figures"].as_array().unwrap().len(), 10);
    for f in ["fig5_step.png", "fig6_disturbance.svg", "fig7_sine.png", "fig8_path3d.svg", "jet_reversal.png", "report.md"] {
        let len = std::fs::metadata(dir.path().join(f)).unwrap().len();
        assert!(len > 2_000, "{f} has {len} bytes");
    }
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    for section in
        ["## Step to (200, 150, −100) mm", "## Load disturbance", "## Sine tracking", "paper's literal ±0.01", "## The drivetrain as built"]
    {
        assert!(md.contains(section), "{section}");
    }
    // the model is named as the repository knows it, not by this machine's path
    assert!(md.contains("Model `models/delta.urdf`"), "{}", &md[..md.len().min(400)]);
    assert!(!md.contains(env!("CARGO_MANIFEST_DIR")), "an absolute path of this machine");
    // no temporary files are left behind
    assert!(std::fs::read_dir(dir.path()).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().contains(".tmp.")));
}

#[test]
fn main_command_without_arguments_runs_the_paper_step() {
    let (code, out, err) = run(&[]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("home theta = (4.062733, 4.062733, 4.062733) deg"), "{out}");
    assert!(out.contains("scenario paper_step") && out.contains("fuzzy_pid") && out.contains("x.settling_time_s"), "{out}");
}

#[test]
fn bench_reports_its_figures_and_takes_solver_overrides() {
    let v = json(&["bench", "--repeats", "1", "--json"]);
    for key in ["steps_per_second", "real_time_factor", "real_time_factor_rerun", "rerun_speed_ratio", "non_physics_share"] {
        assert!(v[key].as_f64().is_some_and(|x| x > 0.0 && x.is_finite()), "{key}: {}", v[key]);
    }
    assert_eq!(v["substeps"], 4);
    assert_eq!(v["pgs_iterations"], 10);
    assert_eq!(v["merge_fixed_links"], true);
    assert_eq!(v["stabilization_iterations"], 0);
    // the baseline plant runs beside the default in the same bench, to the same accuracy class
    assert!(v["baseline"]["real_time_factor"].as_f64().is_some_and(|x| x > 0.0));
    assert!(v["baseline"]["max_closure_error_mm"].as_f64().is_some_and(|c| c > 0.0 && c <= 0.01));
    // accuracy is a real outcome of the default solver, unlike the timings
    let closure = v["max_closure_error_mm"].as_f64().unwrap();
    assert!(closure > 0.0 && closure <= 0.01, "closure {closure} mm");
    let v = json(&["bench", "--repeats", "1", "--substeps", "2", "--pgs-iterations", "1", "--json"]);
    assert_eq!(v["substeps"], 2);
    assert!(v["max_closure_error_mm"].as_f64().unwrap() > closure, "fewer substeps, larger residual");
    let (code, _, err) = run(&["bench", "--substeps", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("--substeps"), "{err}");
    // one substep lets the closures open past the watchdog's 1 mm: no speed from a stopped run
    let (code, out, err) = run(&["bench", "--repeats", "1", "--substeps", "1", "--pgs-iterations", "1", "--json"]);
    assert_eq!(code, 1, "{out}");
    assert!(err.contains("watchdog") && err.contains("closure residual"), "{err}");
}

#[test]
fn export_fmu_refuses_bad_input_naming_it_and_leaves_an_older_fmu_alone() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("delta_twin.fmu");
    std::fs::write(&out, b"older").unwrap();
    let out_arg = out.to_str().unwrap();
    let (code, _, err) = run(&["export", "fmu", "--library", "/nonexistent/libdelta_twin.so", "--out", out_arg]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("/nonexistent/libdelta_twin.so: cannot read"), "{err}");
    let (code, _, err) = run(&["export", "fmu", "--scenario", "tests/fixtures/bad/unknown_key.toml", "--out", out_arg]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("unknown_key.toml"), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), b"older");
    // an output path that is a directory is bad input, named, for every writer
    let folder = dir.path().to_str().unwrap();
    let (code, _, err) = run(&["export", "fmu", "--out", folder]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(folder) && err.contains("is a directory"), "{err}");
    for flag in ["--csv", "--rerun"] {
        let (code, _, err) = run(&["run", "scenarios/paper_step.toml", flag, folder]);
        assert_eq!(code, 2, "{flag}: {err}");
        assert!(err.contains(folder) && err.contains("is a directory"), "{flag}: {err}");
    }
}

#[test]
fn bench_fmu_reports_both_paths() {
    let library = common::fmu_library();
    let v = json(&["bench", "fmu", "--repeats", "1", "--library", library.to_str().unwrap(), "--json"]);
    assert_eq!(v["steps"], 3000);
    for k in ["session_steps_per_s", "fmu_steps_per_s"] {
        assert!(v[k].as_f64().unwrap() > 0.0, "{v}");
    }
    assert!(v["fmu_overhead"].as_f64().unwrap().is_finite(), "{v}");
}

#[test]
fn bench_modes_refuse_flags_that_do_not_apply() {
    // the solver flags belong to the speed bench: with another mode they are refused, not ignored
    let (code, _, err) = run(&["bench", "--substeps", "2", "memory"]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = run(&["bench", "memory", "--substeps", "2"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--substeps"), "{err}");
    let (code, _, err) = run(&["bench", "tune", "--budget", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--budget"), "{err}");
}
