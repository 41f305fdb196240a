//! `tune`: reproducible from its seed and independent of the job count, failed runs
//! priced and never fatal, bad [tuning] tables named by key, and the shipped tune file
//! giving a complete set of outputs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn delta_twin(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_delta-twin")).args(args).current_dir(root()).output().unwrap()
}

/// A quick tune file: the paper's step shortened to 1 s, tuning on itself.
fn quick_tune(dir: &Path, search: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/tune_paper.toml"))
        .unwrap()
        .replace("duration_s = 3.0", "duration_s = 1.0")
        .replace("name = \"tune_paper\"", &format!("name = \"quick\"\nmodel = {:?}", root().join("models/delta.urdf")))
        .replace("scenarios = [\"paper_step.toml\", \"paper_disturbance.toml\", \"paper_sine.toml\"]", "")
        .replace("search_physics = { substeps = 2, pgs_iterations = 1 }", search);
    let p = dir.join("quick.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn tune(file: &Path, controller: &str, out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["tune", file.to_str().unwrap(), "--controller", controller, "--out", out.to_str().unwrap(), "--json"];
    args.extend_from_slice(extra);
    let o = delta_twin(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn the_same_seed_gives_the_same_history_on_one_job_or_two() {
    let dir = tempfile::tempdir().unwrap();
    let file = quick_tune(dir.path(), "search_physics = { substeps = 2, pgs_iterations = 1 }");
    let (a, b, c) = (dir.path().join("a/pid"), dir.path().join("b/pid"), dir.path().join("c/pid"));
    let v = tune(&file, "pid", &a, &["--budget", "16", "--jobs", "1"]);
    tune(&file, "pid", &b, &["--budget", "16", "--jobs", "2"]);
    tune(&file, "pid", &c, &["--budget", "16", "--jobs", "2", "--seed", "2"]);
    let read = |d: &Path| std::fs::read_to_string(d.join("history.csv")).unwrap();
    assert_eq!(read(&a), read(&b), "history.csv, --jobs 1 vs 2");
    assert_ne!(read(&a), read(&c), "another seed searches elsewhere");
    assert_eq!(read(&a).lines().count() - 1, 16);
    for f in ["best.toml", "convergence.png", "convergence.svg", "comparison.md", "tune.json"] {
        assert!(a.join(f).is_file(), "{f}");
    }
    // best.toml is a plain scenario of the tuned controller that `run` replays to the
    // metrics the tune reports for it, to the bit
    let best: toml::Table = toml::from_str(&std::fs::read_to_string(a.join("best.toml")).unwrap()).unwrap();
    assert!(best["controller"]["pid"]["kp"].as_float().is_some());
    let o = delta_twin(&["run", a.join("best.toml").to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let replay: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let results = replay["results"].as_array().unwrap();
    assert_eq!(results.len(), 1, "the tuned controller alone");
    assert_eq!(results[0]["controller"], "pid");
    let expected = v["tune"]["best_metrics"].as_object().expect("the tune records what best.toml replays to");
    for (key, value) in expected {
        assert_eq!(&results[0][key], value, "{key}");
    }
    assert!(expected.contains_key("physics_axes") && expected.contains_key("joints"));
}

#[test]
fn the_model_based_controllers_tune_from_their_declarations_the_same_on_any_job_count() {
    let dir = tempfile::tempdir().unwrap();
    let file = quick_tune(dir.path(), "search_physics = { substeps = 2, pgs_iterations = 1 }");
    for (controller, params) in [("computed_torque", 4), ("adrc", 3)] {
        let (a, b) = (dir.path().join(format!("a/{controller}")), dir.path().join(format!("b/{controller}")));
        let v = tune(&file, controller, &a, &["--budget", "8", "--jobs", "1"]);
        tune(&file, controller, &b, &["--budget", "8", "--jobs", "2"]);
        let read = |d: &Path| std::fs::read_to_string(d.join("history.csv")).unwrap();
        assert_eq!(read(&a), read(&b), "{controller}: history.csv, --jobs 1 vs 2");
        assert_eq!(read(&a).lines().count() - 1, 8);
        // no [tuning.<name>] table: every declared parameter, within its declared bounds,
        // listed in the kind's declared order, and history.csv's columns with them
        let declared: Vec<&str> =
            delta_twin_core::control::Registry::builtin().get(controller).unwrap().tunables.iter().map(|t| t.name).collect();
        let listed: Vec<&str> = v["tune"]["parameters"].as_array().unwrap().iter().map(|p| p.as_str().unwrap()).collect();
        assert_eq!(listed.len(), params, "{controller}: {listed:?}");
        assert_eq!(listed, declared, "{controller}");
        let header = read(&a).lines().next().unwrap().to_string();
        assert_eq!(header, format!("evaluation,generation,{},cost", declared.join(",")), "{controller}");
        let best: toml::Table = toml::from_str(&std::fs::read_to_string(a.join("best.toml")).unwrap()).unwrap();
        assert_eq!(best["compare"].as_array().unwrap()[0].as_str(), Some(controller));
        assert!(best["controller"][controller].as_table().is_some_and(|t| t.len() >= params), "{best:?}");
    }
}

#[test]
fn a_run_the_watchdog_stops_is_priced_not_fatal() {
    let dir = tempfile::tempdir().unwrap();
    // one substep opens the loops past the watchdog's 1 mm within milliseconds
    let file = quick_tune(dir.path(), "search_physics = { substeps = 1, pgs_iterations = 1 }");
    let v = tune(&file, "pid", &dir.path().join("pid"), &["--budget", "8"]);
    let history = std::fs::read_to_string(dir.path().join("pid/history.csv")).unwrap();
    let costs: Vec<f64> = history.lines().skip(1).map(|l| l.rsplit(',').next().unwrap().parse().unwrap()).collect();
    assert_eq!(costs.len(), 8);
    assert!(costs.iter().all(|c| *c >= 1.0e6), "every search run failed and paid the penalty: {costs:?}");
    // re-run at the scenario's own physics, the finalist is a real, finite cost
    let final_cost = v["tune"]["best_final_cost"].as_f64().unwrap();
    assert!(final_cost < 1.0e6 && final_cost > 0.0, "{final_cost}");
}

#[test]
fn a_search_that_finds_nothing_better_hands_back_the_start() {
    let dir = tempfile::tempdir().unwrap();
    // bounds that hold only gains far too stiff for the step (every run trips a limit and
    // pays the penalty): every candidate is worse than the file's own kp = 80
    let file = quick_tune(dir.path(), "search_physics = { substeps = 2, pgs_iterations = 1 }");
    let text = std::fs::read_to_string(&file).unwrap().replacen(
        "kp = { bounds = [20.0, 1000.0], scale = \"log\" }",
        "kp = { bounds = [3000.0, 6000.0], scale = \"log\" }",
        1,
    );
    std::fs::write(&file, text).unwrap();
    let v = tune(&file, "pid", &dir.path().join("pid"), &["--budget", "8"]);
    let t = &v["tune"];
    let history = std::fs::read_to_string(dir.path().join("pid/history.csv")).unwrap();
    let costs: Vec<f64> = history.lines().skip(1).map(|l| l.rsplit(',').next().unwrap().parse().unwrap()).collect();
    let start = t["start_cost"].as_f64().unwrap();
    assert!(costs.iter().all(|c| *c > start), "every candidate worse than the start {start}: {costs:?}");
    assert_eq!(t["best_is_start"], true);
    assert_eq!(t["best_final_cost"].as_f64(), Some(start));
    assert_eq!(t["best_values"], t["start_values"]);
    assert_eq!(t["start_values"][0].as_f64(), Some(80.0), "the file's own kp, not its clamp to the bounds");
    let best: toml::Table = toml::from_str(&std::fs::read_to_string(dir.path().join("pid/best.toml")).unwrap()).unwrap();
    assert_eq!(best["controller"]["pid"]["kp"].as_float(), Some(80.0));
}

#[test]
fn candidates_the_kind_refuses_are_counted_and_named() {
    let dir = tempfile::tempdir().unwrap();
    let file = quick_tune(dir.path(), "search_physics = { substeps = 2, pgs_iterations = 1 }");
    // ADRC's check wants the observer faster than the loop: bounds that overlap, the
    // loop's mostly above the observer's, make the search propose both orders
    let text = std::fs::read_to_string(&file).unwrap()
        + "\n[tuning.adrc]\ncontroller_bandwidth_hz = { bounds = [15.0, 40.0], scale = \"log\" }\n\
           observer_bandwidth_hz = { bounds = [5.0, 20.0], scale = \"log\" }\n";
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("adrc");
    let o =
        delta_twin(&["tune", file.to_str().unwrap(), "--controller", "adrc", "--out", out.to_str().unwrap(), "--budget", "8", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    // the refused ones are those whose loop bandwidth is not below the observer's
    let refused = history
        .lines()
        .skip(1)
        .filter(|l| {
            let f: Vec<f64> = l.split(',').skip(2).map(|x| x.parse().unwrap()).collect();
            f[0] >= f[1]
        })
        .count();
    assert!(refused > 0, "the bounds were meant to provoke refusals:\n{history}");
    assert_eq!(v["tune"]["refused_candidates"].as_u64(), Some(refused as u64));
    let first = v["tune"]["first_refusal"].as_str().unwrap();
    assert!(first.starts_with("controller.adrc.controller_bandwidth_hz:"), "{first}");
    let stderr = String::from_utf8_lossy(&o.stderr);
    let evaluated = history.lines().count() - 1;
    assert!(stderr.contains(&format!("warning: {refused} of {evaluated} candidates were refused")), "{stderr}");
}

/// (file under tests/fixtures/bad_tune, controller, text the message must contain)
const BAD: &[(&str, &str, &[&str])] = &[
    ("bounds_reversed.toml", "pid", &["tuning.pid.kp", "lo < hi"]),
    ("unknown_parameter.toml", "pid", &["tuning.pid.ke", "not a parameter of pid"]),
    ("log_of_zero.toml", "fuzzy_pid", &["tuning.fuzzy_pid.dkd_scale", "log scale"]),
    ("negative_weight.toml", "pid", &["tuning.cost.overshoot_weight", ">= 0"]),
    ("bad_search_physics.toml", "pid", &["tuning.search_physics.substeps", "1..=64"]),
    ("no_tuning.toml", "pid", &["key `tuning`", "[tuning]"]),
];

#[test]
fn bad_tuning_tables_exit_2_naming_the_key() {
    for (file, controller, needles) in BAD {
        let path = root().join("tests/fixtures/bad_tune").join(file);
        let o = delta_twin(&["tune", path.to_str().unwrap(), "--controller", controller, "--budget", "8", "--out", "/nonexistent/never"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(file), "{file}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{file}: `{err}` lacks `{n}`");
        }
    }
    let o = delta_twin(&["tune", "scenarios/tune_paper.toml", "--controller", "pid", "--budget", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--budget"));
}

#[test]
fn report_adds_the_tuned_controllers_it_finds() {
    let dir = tempfile::tempdir().unwrap();
    let tuned = dir.path().join("out/tune/pid");
    std::fs::create_dir_all(&tuned).unwrap();
    std::fs::write(tuned.join("best.toml"), "[controller.pid]\nkp = 300.0\nki = 50.0\nkd = 10.0\nderivative_filter_s = 0.002\n").unwrap();
    std::fs::write(tuned.join("tune.json"), "{\"budget\": 123}").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_delta-twin")).args(["report", "--out", "rep"]).current_dir(dir.path()).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.path().join("rep/report.md")).unwrap();
    let section = md.split("## Tuned at equal budget").nth(1).expect("the section");
    assert!(section.contains("| pid (tuned, 123 evaluations) |"), "{section}");
    assert!(section.contains("| fuzzy_pid (shipped) |"));
    // the stiffer tuned PID rejects the load better than the shipped K0
    let peak =
        |label: &str| -> f64 { section.lines().find(|l| l.starts_with(label)).unwrap().split('|').nth(5).unwrap().trim().parse().unwrap() };
    assert!(peak("| pid (tuned") < peak("| pid (shipped"), "{section}");
}

/// The comparison table carries this tune's row wherever `--out` puts it (it was read
/// from `<parent>/<controller>/best.toml`, so only a folder named after the controller had it).
#[test]
fn comparison_md_has_the_tuned_row_for_any_out_folder() {
    let dir = tempfile::tempdir().unwrap();
    let file = quick_tune(dir.path(), "search_physics = { substeps = 2, pgs_iterations = 1 }");
    let out = dir.path().join("my_first_try");
    let v = tune(&file, "pid", &out, &["--budget", "8"]);
    let table = std::fs::read_to_string(out.join("comparison.md")).unwrap();
    assert!(table.contains("| pid (tuned) |"), "{table}");
    let labels: Vec<&str> = v["tune"]["comparison"].as_array().unwrap().iter().map(|r| r["label"].as_str().unwrap()).collect();
    assert_eq!(labels.iter().filter(|l| **l == "pid (tuned)").count(), 1, "{labels:?}");
}

#[test]
fn a_budget_below_one_generation_names_the_minimum() {
    let o = delta_twin(&["tune", "scenarios/tune_paper.toml", "--controller", "pid", "--budget", "3", "--out", "/nonexistent/never"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("budget of 3") && err.contains("the smallest budget is 8"), "{err}");
}
