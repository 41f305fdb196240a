//! `sweep`: the shipped robustness study end to end, results independent of the job
//! count and of sharding, worst samples that `run` replays to the same metrics, bad
//! study tables named by key, and the controller's model kept apart from the plant's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn delta_twin(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_delta-twin")).args(args).current_dir(root()).output().unwrap()
}

fn ok_json(args: &[&str]) -> serde_json::Value {
    let out = delta_twin(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: no JSON ({e})"))
}

const STUDY: &str = "scenarios/robustness_disturbance.toml";

/// samples.csv as rows of named fields.
fn rows(csv: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines.map(|l| header.iter().map(|h| h.to_string()).zip(l.split(',').map(String::from)).collect()).collect()
}

#[test]
fn the_shipped_study_runs_40_samples_and_writes_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let v = ok_json(&["sweep", STUDY, "--samples", "40", "--jobs", "2", "--out", out, "--json"]);
    assert_eq!(v["finished_samples"], 40);
    assert_eq!(v["partial"], false);
    for c in ["pid", "fuzzy_pid"] {
        let rate = v["controllers"][c]["pass_rate"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&rate));
        assert_eq!(v["controllers"][c]["goal_pass_rates"].as_object().unwrap().len(), 9, "3 goals × 3 axes");
    }
    for f in [
        "samples.csv",
        "summary.json",
        "report.md",
        "boxplots.png",
        "boxplots.svg",
        "tornado_pid.png",
        "tornado_fuzzy_pid.svg",
        "worst_pid.toml",
        "worst_fuzzy_pid.toml",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} written");
    }
    let rows = rows(&dir.path().join("samples.csv"));
    assert_eq!(rows.len(), 80, "one row per sample and controller");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    let pid = &summary["controllers"]["pid"];
    for k in ["mean", "sd", "min", "p5", "p50", "p95", "max"] {
        assert!(pid["metrics"]["x.recovery_time_s"].get(k).is_some() || pid["metrics"]["x.peak_deviation_mm"].get(k).is_some(), "{k}");
    }
    assert!(pid["sensitivity"]["z.steady_state_error_mm"]["unknown_payload_kg"].is_number(), "Spearman ρ per metric and parameter");
    assert!(pid["strongest"]["unknown_payload_kg"].is_number());
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(md.contains("## Pass rates") && md.contains("## Sensitivity") && md.contains("## Verdict"));

    // the worst PID sample replays as a plain scenario with the same metrics, to the bit
    let worst = pid["worst_sample"].as_u64().unwrap().to_string();
    let row = rows.iter().find(|r| r["sample"] == worst && r["controller"] == "pid").unwrap();
    let replay = ok_json(&["run", dir.path().join("worst_pid.toml").to_str().unwrap(), "--json"]);
    let result = replay["results"].as_array().unwrap().iter().find(|r| r["controller"] == "pid").unwrap();
    for (column, path) in [
        ("x.recovery_time_s", ["physics_axes", "x", "recovery_time_s"]),
        ("z.steady_state_error_mm", ["physics_axes", "z", "steady_state_error_mm"]),
        ("fk.y.peak_deviation_mm", ["axes", "y", "peak_deviation_mm"]),
    ] {
        let v = &result[path[0]][path[1]][path[2]];
        let replayed = v.as_f64().map_or(String::new(), |x| format!("{x}"));
        assert_eq!(row[column], replayed, "{column}");
    }
    assert_eq!(row["joint2.peak_current_a"], format!("{}", result["joints"][1]["peak_current_a"].as_f64().unwrap()));
}

#[test]
fn results_do_not_depend_on_the_job_count_or_the_shards() {
    let dir = tempfile::tempdir().unwrap();
    let path = |p: &str| dir.path().join(p).to_str().unwrap().to_string();
    for (out, jobs) in [("one", "1"), ("two", "2")] {
        ok_json(&["sweep", STUDY, "--samples", "6", "--seed", "9", "--jobs", jobs, "--out", &path(out), "--json"]);
    }
    let read = |p: &str| std::fs::read(dir.path().join(p)).unwrap();
    assert_eq!(read("one/samples.csv"), read("two/samples.csv"), "samples.csv, --jobs 1 vs 2");
    assert_eq!(read("one/summary.json"), read("two/summary.json"));
    // three shards on one job each, then merged
    for k in 0..3 {
        ok_json(&[
            "sweep",
            STUDY,
            "--samples",
            "6",
            "--seed",
            "9",
            "--jobs",
            "1",
            "--shard",
            &format!("{k}/3"),
            "--out",
            &path("shards"),
            "--json",
        ]);
    }
    let merged = ok_json(&["sweep", "merge", &path("shards"), "--json"]);
    assert_eq!(merged["finished_samples"], 6);
    assert_eq!(read("one/samples.csv"), read("shards/samples.csv"), "merged samples.csv");
    assert_eq!(read("one/summary.json"), read("shards/summary.json"), "merged summary.json");
    // `--sample I` writes the same plant that the sweep ran
    ok_json(&["sweep", STUDY, "--samples", "6", "--seed", "9", "--sample", "4", "--out", &path("one"), "--json"]);
    let sample: toml::Table = toml::from_str(&std::fs::read_to_string(dir.path().join("one/sample_4.toml")).unwrap()).unwrap();
    let row = rows(&dir.path().join("one/samples.csv")).into_iter().find(|r| r["sample"] == "4").unwrap();
    let drawn: f64 = row["unknown_payload_kg"].parse().unwrap();
    assert_eq!(sample["plant"]["unknown_payload_kg"].as_float(), Some(drawn));
    assert!(sample.get("uncertainty").is_none());
}

#[test]
fn an_incomplete_set_of_shards_merges_as_partial() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    ok_json(&["sweep", STUDY, "--samples", "4", "--shard", "1/2", "--out", out, "--json"]);
    let merged = ok_json(&["sweep", "merge", out, "--json"]);
    assert_eq!((merged["finished_samples"].as_u64(), merged["partial"].as_bool()), (Some(2), Some(true)));
    assert!(std::fs::read_to_string(dir.path().join("report.md")).unwrap().contains("PARTIAL"));
}

/// (file under tests/fixtures/bad_study, text the message must contain)
const BAD: &[(&str, &[&str])] = &[
    ("uncertainty_lo_above_hi.toml", &["line 81", "uncertainty.unknown_payload_kg", "lo 1 > hi 0"]),
    ("uncertainty_negative_sd.toml", &["uncertainty.torque_constant_scale", "sd -0.02 < 0"]),
    ("uncertainty_unknown_key.toml", &["uncertainty.encoder_noise", "not a [plant] key"]),
    ("uncertainty_scale_not_positive.toml", &["uncertainty.winding_resistance_scale", "scale > 0"]),
    ("uncertainty_per_arm_on_shared_key.toml", &["uncertainty.supply_voltage_v", "per_arm"]),
    ("uncertainty_two_distributions.toml", &["uncertainty.unknown_payload_kg", "exactly one"]),
    ("goals_unknown_metric.toml", &["goals.settle_time_s", "not a metric"]),
    ("goals_no_bound.toml", &["goals.settling_time_s", "at least one of"]),
    ("plant_negative_payload.toml", &["line 81", "plant.unknown_payload_kg", ">= 0"]),
    ("plant_zero_scale.toml", &["plant.rod_mass_scale", "scale > 0"]),
    ("plant_unknown_key.toml", &["plant.friction_scale", "unknown field"]),
    ("plant_efficiency_above_one.toml", &["plant.gearhead_efficiency_scale", "exceeds an efficiency of 1"]),
    // an unclipped normal reaches scales ≤ 0: refused at load, never simulated
    (
        "uncertainty_unclipped_normal_on_a_scale.toml",
        &["line 85", "uncertainty.gear_stiffness_scale", "unclipped normal", "clip = [lo, hi]", "scale > 0"],
    ),
    ("uncertainty_uniform_three_bounds.toml", &["line 84", "uncertainty.winding_resistance_scale", "length 2", "found 3"]),
    ("uncertainty_clip_three_bounds.toml", &["line 84", "uncertainty.winding_resistance_scale", "length 2", "found 3"]),
    ("uncertainty_drivetrain.toml", &["line 85", "uncertainty.drivetrain", "uniform = [lo, hi]", "is not drawn"]),
    ("uncertainty_backlash_on_ideal_gear.toml", &["uncertainty.backlash_scale", "no effect with drivetrain = \"ideal\""]),
];

#[test]
fn bad_study_tables_exit_2_naming_the_file_and_the_key() {
    let dir = tempfile::tempdir().unwrap();
    for (file, needles) in BAD {
        let path = root().join("tests/fixtures/bad_study").join(file);
        let out = delta_twin(&["sweep", path.to_str().unwrap(), "--samples", "2", "--out", dir.path().to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(file), "{file}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{file}: `{err}` lacks `{n}`");
        }
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "nothing written");
    // `run` checks the [plant] table the same way
    let out = delta_twin(&["run", root().join("tests/fixtures/bad_study/plant_zero_scale.toml").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn shard_auto_reads_slurm_and_kubernetes_variables() {
    use delta_twin_core::study::sweep::Shard;
    let env = |vars: &'static [(&'static str, &'static str)]| move |k: &str| vars.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string());
    let slurm =
        Shard::parse("auto", env(&[("SLURM_ARRAY_TASK_ID", "5"), ("SLURM_ARRAY_TASK_MIN", "1"), ("SLURM_ARRAY_TASK_COUNT", "8")])).unwrap();
    assert_eq!((slurm.index, slurm.count), (4, 8));
    let k8s = Shard::parse("auto", env(&[("JOB_COMPLETION_INDEX", "2"), ("JOB_COMPLETIONS", "3")])).unwrap();
    assert_eq!((k8s.index, k8s.count), (2, 3));
    assert!(Shard::parse("auto", env(&[])).is_err());
    assert!(Shard::parse("3/3", env(&[])).is_err());
    assert_eq!(Shard::parse("1/4", env(&[])).unwrap().samples(10).collect::<Vec<_>>(), [1, 5, 9]);
}

/// The batch engines' own variables drive `--shard auto`: three "Kubernetes" pods and a
/// "Slurm" array that starts at 1 give the same files as one machine.
#[test]
fn shard_auto_under_kubernetes_and_slurm_variables_merges_to_the_unsharded_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = |p: &str| dir.path().join(p).to_str().unwrap().to_string();
    ok_json(&["sweep", STUDY, "--samples", "3", "--seed", "5", "--out", &path("one"), "--json"]);
    let shard = |out: &str, vars: &[(&str, String)]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_delta-twin"));
        c.args(["sweep", STUDY, "--samples", "3", "--seed", "5", "--jobs", "1", "--shard", "auto", "--out", &path(out), "--json"])
            .current_dir(root());
        for (k, v) in vars {
            c.env(k, v);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    for k in 0..3 {
        shard("k8s", &[("JOB_COMPLETION_INDEX", k.to_string()), ("JOB_COMPLETIONS", "3".into())]);
    }
    for id in 1..=2 {
        shard(
            "slurm",
            &[("SLURM_ARRAY_TASK_ID", id.to_string()), ("SLURM_ARRAY_TASK_MIN", "1".into()), ("SLURM_ARRAY_TASK_COUNT", "2".into())],
        );
    }
    for d in ["k8s", "slurm"] {
        ok_json(&["sweep", "merge", &path(d), "--json"]);
        for f in ["samples.csv", "summary.json"] {
            assert_eq!(
                std::fs::read(dir.path().join("one").join(f)).unwrap(),
                std::fs::read(dir.path().join(d).join(f)).unwrap(),
                "{d}: {f}"
            );
        }
    }
}

/// Every written sample replays, whatever the seed: the noise seed is a full 64-bit
/// draw, half of which TOML integers cannot hold. For 20 sweep seeds, each sample
/// written with `--sample I` (and each worst sample) runs with `run` and gives its
/// samples.csv row back, every column, to the bit.
#[test]
fn every_written_sample_replays_for_every_seed() {
    let study = root().join("tests/fixtures/studies/replay.toml");
    let study = study.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let samples = 3;
    let mut big_seeds = 0;
    for seed in 1..=20 {
        let out = dir.path().join(format!("seed{seed}"));
        let out_s = out.to_str().unwrap();
        let (seed_s, n) = (seed.to_string(), samples.to_string());
        ok_json(&["sweep", study, "--samples", &n, "--seed", &seed_s, "--out", out_s, "--json"]);
        let rows = rows(&out.join("samples.csv"));
        let mut files: Vec<(usize, PathBuf)> = Vec::new();
        for i in 0..samples {
            ok_json(&["sweep", study, "--samples", &n, "--seed", &seed_s, "--sample", &i.to_string(), "--out", out_s, "--json"]);
            files.push((i, out.join(format!("sample_{i}.toml"))));
        }
        let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        for c in ["pid", "fuzzy_pid"] {
            if let Some(w) = summary["controllers"][c]["worst_sample"].as_u64() {
                files.push((w as usize, out.join(format!("worst_{c}.toml"))));
            }
        }
        for (i, file) in files {
            let text = std::fs::read_to_string(&file).unwrap();
            big_seeds += usize::from(text.contains("seed = \"0x"));
            let replay = ok_json(&["run", file.to_str().unwrap(), "--json"]);
            for result in replay["results"].as_array().unwrap() {
                let controller = result["controller"].as_str().unwrap();
                let row = rows.iter().find(|r| r["sample"] == i.to_string() && r["controller"] == controller).unwrap();
                let mut checked = 0;
                for (column, written) in row {
                    let Some(replayed) = flat_metric(result, column) else { continue };
                    assert_eq!(written, &replayed, "seed {seed}, sample {i}, {controller}: {column} ({})", file.display());
                    checked += 1;
                }
                assert!(checked > 40, "{checked} columns compared");
            }
        }
    }
    // about half of all 64-bit seeds need the hex form; the test must have met some
    assert!(big_seeds > 10, "{big_seeds} written files carried a seed of 2^63 or more");
}

/// A sweep run on another engine than its file's (`--engine`) writes samples that
/// replay on that engine.
#[test]
fn a_sample_of_a_sweep_on_another_engine_replays_on_it() {
    let study = root().join("tests/fixtures/studies/replay.toml");
    let (study, dir) = (study.to_str().unwrap(), tempfile::tempdir().unwrap());
    let out = dir.path().to_str().unwrap();
    ok_json(&["sweep", study, "--samples", "2", "--seed", "3", "--engine", "rapier", "--out", out, "--json"]);
    ok_json(&["sweep", study, "--samples", "2", "--seed", "3", "--engine", "rapier", "--sample", "1", "--out", out, "--json"]);
    let file = dir.path().join("sample_1.toml");
    let written: toml::Table = toml::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(written["physics"]["engine"].as_str(), Some("rapier"));
    let rows = rows(&dir.path().join("samples.csv"));
    let replay = ok_json(&["run", file.to_str().unwrap(), "--json"]);
    for result in replay["results"].as_array().unwrap() {
        let row = rows.iter().find(|r| r["sample"] == "1" && r["controller"] == result["controller"].as_str().unwrap()).unwrap();
        assert!(!row["max_closure_error_mm"].is_empty(), "a closure residual: rapier ran");
        assert_eq!(row["max_closure_error_mm"], flat_metric(result, "max_closure_error_mm").unwrap());
        assert_eq!(row["z.peak_deviation_mm"], flat_metric(result, "z.peak_deviation_mm").unwrap());
    }
}

/// A samples.csv metric column read from a `run --json` result: `x.*` on the physics,
/// `fk.x.*` on FK, `joint1.*`, and the run-wide figures; formatted as samples.csv does.
fn flat_metric(result: &serde_json::Value, column: &str) -> Option<String> {
    let parts: Vec<&str> = column.split('.').collect();
    let v = match parts.as_slice() {
        ["fk", axis, k] => &result["axes"][axis][k],
        [j, k] if j.starts_with("joint") => &result["joints"][j[5..].parse::<usize>().ok()? - 1][k],
        [axis, k] if ["x", "y", "z"].contains(axis) => &result["physics_axes"][axis][k],
        [k] if ["max_closure_error_mm", "min_clearance_mm"].contains(k) => &result[k],
        _ => return None,
    };
    Some(match v {
        serde_json::Value::Null => String::new(),
        v => format!("{}", v.as_f64()?),
    })
}

/// A plant drawn by a study passes the checks `run` puts a scenario's own through: the
/// runner refuses an impossible one, which a sweep records as a failed sample.
#[test]
fn the_runner_refuses_a_plant_that_run_would_refuse() {
    use delta_twin_core::config::Scenario;
    use delta_twin_core::plant::PerArm;
    use delta_twin_core::sim::{prepare, Runner};
    let mut s = Scenario::load(&root().join("scenarios/paper_step.toml")).unwrap();
    s.duration_s = 0.1;
    let model = prepare(&mut s).unwrap();
    s.plant.gear_stiffness_scale = PerArm::Shared(-0.796);
    let e = Runner::new(&model, &s).run_controller("pid", Vec::new()).unwrap_err().to_string();
    assert!(e.contains("plant.gear_stiffness_scale") && e.contains("must be a finite scale > 0"), "{e}");
}
