//! A user's interrupt: the binary is started on a long run, sent SIGINT (or SIGTERM)
//! mid-run, and must finish its outputs: a Rerun recording with its footer, a CSV of
//! the frames simulated so far, the results with `aborted`, and exit 130 (143).

use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn has_footer(path: &Path) -> bool {
    let file = std::fs::File::open(path).unwrap();
    futures::executor::block_on(re_log_encoding::read_rrd_footer(&file)).unwrap().is_some()
}

/// Every message of the recording decodes.
fn decodes(path: &Path) -> usize {
    let file = BufReader::new(std::fs::File::open(path).unwrap());
    re_log_encoding::DecoderApp::decode_lazy(file).inspect(|m| assert!(m.is_ok(), "the recording decodes")).count()
}

/// Starts a 60 s paper step with CSV, recording and JSON, sends `signal` once the
/// CSV rows are being produced (about a second in), and returns (exit code, JSON, dir).
fn interrupted_run(signal: &str) -> (i32, serde_json::Value, tempfile::TempDir) {
    let (code, stdout, _, dir) = interrupted(signal, true);
    let json = serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("no JSON ({e}): {stdout}"));
    (code, json, dir)
}

/// The same run, with `--json` or with the printed table: (exit code, stdout, stderr, dir).
fn interrupted(signal: &str, json: bool) -> (i32, String, String, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("scenarios/paper_step.toml")).unwrap().replace("duration_s = 3.0", "duration_s = 60.0");
    let scenario = dir.path().join("long.toml");
    std::fs::write(&scenario, text).unwrap();
    let (csv, rrd) = (dir.path().join("long.csv"), dir.path().join("long.rrd"));
    let child = Command::new(env!("CARGO_BIN_EXE_delta-twin"))
        .args(["run", scenario.to_str().unwrap(), "--csv", csv.to_str().unwrap(), "--rerun", rrd.to_str().unwrap()])
        .args(json.then_some("--json"))
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // the recording file appears once the run has started; give it a second of simulation
    let started = Instant::now();
    while !rrd.exists() && started.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(1000));
    let sent = Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout).to_string(), String::from_utf8_lossy(&out.stderr).to_string());
    (out.status.code().unwrap_or(-1), stdout, stderr, dir)
}

#[test]
fn sigint_finishes_the_recording_and_the_csv_and_exits_130() {
    let (code, json, dir) = interrupted_run("-INT");
    assert_eq!(code, 130);
    let results = json["results"].as_array().unwrap();
    assert_eq!(results.len(), 2);
    let mut stopped_at = Vec::new();
    for r in results {
        let aborted = r["aborted"].as_str().unwrap_or_else(|| panic!("not marked aborted: {r}"));
        let t: f64 = aborted.strip_prefix("interrupted by the user at t = ").and_then(|s| s.strip_suffix(" s")).unwrap().parse().unwrap();
        assert!(t > 0.0 && t < 60.0, "stopped at {t} s");
        stopped_at.push(t);
    }
    let rrd = dir.path().join("long.rrd");
    assert!(has_footer(&rrd), "the recording has its footer");
    assert!(decodes(&rrd) > 10);
    // the CSV holds every frame up to the stop, at 200 Hz: one row per 5 ms per controller
    let csv = std::fs::read_to_string(dir.path().join("long.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    for (name, t_stop) in ["pid", "fuzzy_pid"].iter().zip(&stopped_at) {
        let times: Vec<f64> =
            rows.iter().filter(|r| r.split(',').next() == Some(name)).map(|r| r.split(',').nth(1).unwrap().parse().unwrap()).collect();
        let samples = (t_stop / 0.001).round() as usize;
        let expected = samples / 5 + 1;
        assert_eq!(times.len(), expected, "{name}: {} rows for a stop at {t_stop} s", times.len());
        assert_eq!(times[0], 0.0);
    }
}

#[test]
fn the_printed_table_says_where_an_interrupted_run_stopped() {
    let (code, stdout, stderr, _dir) = interrupted("-INT", false);
    assert_eq!(code, 130, "{stderr}");
    let header = stdout.lines().find(|l| l.contains("per controller")).unwrap_or_else(|| panic!("no table header: {stdout}"));
    assert!(header.contains("60 s asked per controller; pid stopped at t = "), "{header}");
    assert!(header.contains("fuzzy_pid stopped at t = ") && !header.contains("simulated per controller"), "{header}");
    // an interrupt is not reported as an error
    assert!(stderr.contains("interrupted: ") && !stderr.contains("error:"), "{stderr}");
}

#[test]
fn sigterm_stops_the_same_way_with_exit_143() {
    let (code, json, dir) = interrupted_run("-TERM");
    assert_eq!(code, 143);
    assert!(json["results"][0]["aborted"].as_str().unwrap().starts_with("interrupted by the user at t = "));
    assert!(has_footer(&dir.path().join("long.rrd")));
}

#[test]
fn sigint_during_a_sweep_keeps_the_finished_samples_marked_partial() {
    let dir = tempfile::tempdir().unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_delta-twin"))
        .args([
            "sweep",
            "scenarios/robustness_disturbance.toml",
            "--samples",
            "200",
            "--jobs",
            "2",
            "--out",
            dir.path().to_str().unwrap(),
            "--json",
        ])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(2500));
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["partial"], true);
    let finished = summary["finished_samples"].as_u64().unwrap();
    assert!((1..200).contains(&finished), "{finished} samples finished");
    let rows = std::fs::read_to_string(dir.path().join("samples.csv")).unwrap().lines().count() - 1;
    assert_eq!(rows as u64, 2 * finished, "one row per finished sample and controller");
    assert!(std::fs::read_to_string(dir.path().join("report.md")).unwrap().contains("PARTIAL"));
}

/// `calibrate` started on a campaign (or a study of one per plant), sent `signal` after
/// `after`; returns the exit code and stderr.
fn interrupted_calibrate(args: &[&str], signal: &str, after: Duration, twice: bool) -> (i32, String) {
    let child = Command::new(env!("CARGO_BIN_EXE_delta-twin"))
        .arg("calibrate")
        .args(args)
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    for _ in 0..if twice { 2 } else { 1 } {
        assert!(Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap().success());
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn calibrate_stops_at_the_next_pose_on_sigint_or_sigterm_and_writes_nothing_unfinished() {
    let dir = tempfile::tempdir().unwrap();
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let out = dir.path().join(signal);
        let started = Instant::now();
        let (got, err) = interrupted_calibrate(
            &["scenarios/calibration.toml", "--out", out.to_str().unwrap()],
            signal,
            Duration::from_millis(1500),
            false,
        );
        assert_eq!(got, code, "{err}");
        assert!(started.elapsed() < Duration::from_secs(3), "stopped at once: {:?}", started.elapsed());
        assert!(err.contains("the campaign after") && err.contains("nothing identified"), "{err}");
        assert!(!out.join("calibration.toml").exists(), "no calibration from a campaign cut short");
    }
}

/// A study without its experiments (the campaign alone on each plant), so that plants
/// finish every few seconds.
fn quick_calibration_study(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/calibration.toml")).unwrap();
    let text: String = text.lines().filter(|l| !l.starts_with("experiments = ")).map(|l| format!("{l}\n")).collect();
    let file = dir.join("study.toml");
    std::fs::write(&file, format!("model = {:?}\n{text}", root().join("models/delta.urdf").display().to_string())).unwrap();
    file
}

#[test]
fn sigint_during_a_calibration_study_keeps_the_finished_plants_marked_partial() {
    let dir = tempfile::tempdir().unwrap();
    let file = quick_calibration_study(dir.path());
    let out = dir.path().join("plants");
    // about 2 s a plant on a free core: 40 take far longer than the 15 s given, even when
    // the other tests of this file share the two cores
    let args = ["--plants", "40", "--jobs", "2", "--out", out.to_str().unwrap()];
    let (code, err) = interrupted_calibrate(&[&[file.to_str().unwrap()][..], &args].concat(), "-INT", Duration::from_secs(15), false);
    assert_eq!(code, 130, "{err}");
    assert!(err.contains("finished plants are written, marked partial"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("plants.json")).unwrap()).unwrap();
    assert_eq!(v["partial"], true);
    let plants = v["plants"].as_array().unwrap();
    assert!((1..40).contains(&plants.len()), "{} plants finished", plants.len());
    assert!(plants.iter().all(|p| p["failure"].is_null() && p["after"]["rms_mm"].as_f64().unwrap() < 0.05), "finished plants are whole");
    assert!(out.join("study.png").is_file(), "the figures of the plants done");
    // a second signal exits at once; what is in the folder is whole
    let again = dir.path().join("again");
    let args = ["--plants", "20", "--jobs", "2", "--out", again.to_str().unwrap()];
    let (code, _) = interrupted_calibrate(&[&[file.to_str().unwrap()][..], &args].concat(), "-INT", Duration::from_secs(2), true);
    assert_eq!(code, 130);
    if let Ok(text) = std::fs::read_to_string(again.join("plants.json")) {
        serde_json::from_str::<serde_json::Value>(&text).expect("a whole plants.json");
    }
}
