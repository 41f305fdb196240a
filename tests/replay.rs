//! The machine log and the digital shadow: the twin writes its runs as a machine log
//! (`run --log`), reads them back, and a replay against the plant that wrote them
//! agrees to the bit; against another plant it shows where they part.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_delta-twin"))
}

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("replay").join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper step with the PID alone, both encoders fitted when `both`, and `extra`
/// appended (a `[plant]`, say).
fn step_scenario(dir: &Path, name: &str, both: bool, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(common::root().join("scenarios/paper_step.toml")).unwrap();
    let text = text.replace("compare = [\"pid\", \"fuzzy_pid\"]", "compare = [\"pid\"]").replace(
        "name = \"paper_step\"",
        &format!("name = \"paper_step\"\nmodel = \"{}\"", common::root().join("models/delta.urdf").display()),
    );
    let text = if both { text.replace("[sensors]\n", "[sensors]\nencoders = [\"motor\", \"arm\"]\n") } else { text };
    let path = dir.join(name);
    std::fs::write(&path, format!("{text}\n{extra}")).unwrap();
    path
}

fn replay_json(log: &Path, scenario: &Path, drive: &str) -> serde_json::Value {
    let out = bin().arg("replay").arg(log).arg("--scenario").arg(scenario).args(["--drive", drive, "--json"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn largest(report: &serde_json::Value, quantity: &str) -> f64 {
    let p = report["partings"].as_array().unwrap().iter().find(|p| p["quantity"].as_str().unwrap().starts_with(quantity)).unwrap();
    p["axes"].as_array().unwrap().iter().map(|a| a["max"].as_f64().unwrap()).fold(0.0, f64::max)
}

#[test]
fn a_replay_of_the_twins_own_log_agrees_to_the_bit_and_another_plant_parts() {
    let d = dir("own");
    let scenario = step_scenario(&d, "step.toml", true, "");
    let log = d.join("step.csv");
    let run = bin().arg("run").arg(&scenario).arg("--log").arg(&log).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.starts_with("# format = \"delta-twin machine log 1\""), "{}", &text[..200]);
    assert_eq!(text.lines().filter(|l| !l.starts_with('#')).count(), 1 + 3001, "a header row and a row per sample");

    // closed loop (the logged references through the PID) and open loop (the logged voltages)
    for drive in ["reference", "voltage"] {
        let r = replay_json(&log, &scenario, drive);
        assert_eq!(r["samples"], 3001);
        for q in ["motor encoder", "current"] {
            assert_eq!(largest(&r, q), 0.0, "{drive}: {q} parts from its own log");
        }
        // the arm encoder's noise makes its counts fractional: decimal counts read back
        // within an ulp of the reading (the twin's own frames are equal to the bit, below)
        assert!(largest(&r, "arm encoder") < 1e-12, "{drive}");
    }
    // the logged currents held by an ideal current loop: the current inside a sample is not
    // logged, so it follows within the integrator's error (0.26° measured), not to the bit
    let r = replay_json(&log, &scenario, "current");
    let current_replay = largest(&r, "motor encoder");
    assert!(current_replay > 0.0 && current_replay < 0.5, "{current_replay}°");

    // the same log against a heavier machine: the twin parts from it, and says when
    let heavier = step_scenario(&d, "heavier.toml", true, "[plant]\nunknown_payload_kg = 1.0\n");
    let r = replay_json(&log, &heavier, "reference");
    let apart = largest(&r, "arm encoder");
    assert!(apart > 0.01, "a 1 kg payload moves the arms by {apart}°");
    let parts = r["partings"][1]["axes"][0]["parts_at_s"].as_f64().expect("it parts");
    assert!(parts < 0.5, "parts at {parts} s");

    // a figure and a recording with the logged machine as a ghost
    let out = bin()
        .arg("replay")
        .arg(&log)
        .arg("--scenario")
        .arg(&heavier)
        .arg("--plots")
        .arg(d.join("plots"))
        .arg("--rerun")
        .arg(d.join("replay.rrd"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::metadata(d.join("plots/replay.png")).unwrap().len() > 10_000);
    assert!(std::fs::metadata(d.join("replay.rrd")).unwrap().len() > 10_000);
}

/// In the library: every frame of the replay equals the run's, to the bit.
#[test]
fn the_replayed_frames_are_the_runs_to_the_bit() {
    use delta_twin_core::config::Scenario;
    use delta_twin_core::machine_log::{LogWriter, MachineLog};
    use delta_twin_core::sim::{prepare, replay, Frame, ReplayDrive};
    let d = dir("frames");
    let path = step_scenario(&d, "step.toml", true, "[plant]\nbacklash_scale = 1.5\ncoulomb_friction_scale = 1.2\n");
    let scenario = Scenario::load(&path).unwrap();
    let (_, frames) = common::run_with_frames(scenario.clone());
    let mut s = scenario;
    let model = prepare(&mut s).unwrap();
    let writer = LogWriter::new(&model, &s.sensors.fitted());
    let mut text = writer.header(&common::root().join("models/delta.urdf").display().to_string(), 1000.0);
    frames[0].iter().for_each(|f| writer.row(&f.log_row(), &mut text));
    let log_path = d.join("step.csv");
    std::fs::write(&log_path, text).unwrap();
    let log = MachineLog::load(&log_path, None).unwrap();
    for drive in [ReplayDrive::Reference, ReplayDrive::Voltage] {
        let mut replayed: Vec<Frame> = Vec::new();
        replay(&model, &s, &log, drive, &mut replayed).unwrap();
        assert_eq!(replayed.len(), frames[0].len());
        let bits = |f: &Frame| [f.theta, f.arm_theta, f.motor_theta, f.current, f.voltage, f.physics_position].map(|v| v.map(f64::to_bits));
        for (a, b) in frames[0].iter().zip(&replayed) {
            assert_eq!(bits(a), bits(b), "{drive:?} at t = {}", a.t);
        }
    }
}

/// A drive's own export, read through a sidecar: its own column names, degrees and
/// milliseconds, mapped to the log's.
#[test]
fn a_drive_export_reads_through_a_column_mapping() {
    let d = dir("export");
    let scenario = step_scenario(&d, "step.toml", false, "");
    let log = d.join("step.csv");
    assert!(bin().arg("run").arg(&scenario).arg("--log").arg(&log).status().unwrap().success());
    // rewrite it as a drive would: no header lines, other names, ms and degrees
    let text = std::fs::read_to_string(&log).unwrap();
    let mut rows = text.lines().filter(|l| !l.starts_with('#'));
    let names: Vec<&str> = rows.next().unwrap().split(',').collect();
    let keep = ["t_s", "motor_counts_1", "motor_counts_2", "motor_counts_3", "voltage_v_1", "voltage_v_2", "voltage_v_3"];
    let idx: Vec<usize> = keep.iter().map(|k| names.iter().position(|n| n == k).unwrap()).collect();
    let mut export = String::from("\"Time [ms]\",Pos1,Pos2,Pos3,\"U1 [V]\",\"U2 [V]\",\"U3 [V]\"\n");
    for row in rows {
        let f: Vec<&str> = row.split(',').collect();
        let t: f64 = f[idx[0]].parse().unwrap();
        export.push_str(&format!("{},{}\n", t * 1e3, idx[1..].iter().map(|k| f[*k]).collect::<Vec<_>>().join(",")));
    }
    let exported = d.join("drive_export.csv");
    std::fs::write(&exported, export).unwrap();
    let map = d.join("drive_export.toml");
    std::fs::write(
        &map,
        format!(
            "model = \"{}\"\nsample_rate_hz = 1000\nencoders = [\"motor\"]\n[columns]\nt_s = {{ column = \"Time [ms]\", scale = 0.001 }}\n\
             motor_counts_1 = \"Pos1\"\nmotor_counts_2 = \"Pos2\"\nmotor_counts_3 = \"Pos3\"\n\
             voltage_v_1 = \"U1 [V]\"\nvoltage_v_2 = \"U2 [V]\"\nvoltage_v_3 = \"U3 [V]\"\n",
            common::root().join("models/delta.urdf").display()
        ),
    )
    .unwrap();
    let out = bin()
        .arg("replay")
        .arg(&exported)
        .arg("--map")
        .arg(&map)
        .arg("--scenario")
        .arg(&scenario)
        .args(["--drive", "voltage", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // ms × 0.001 is not always the twin's own t to the bit, but every sample is the same voltage
    assert_eq!(largest(&r, "motor encoder"), 0.0);
}

/// Each bad log exits 2, naming the file, the column and the row.
#[test]
fn bad_logs_are_refused_naming_the_column_and_the_row() {
    let d = dir("bad");
    let scenario = step_scenario(&d, "step.toml", true, "");
    let log = d.join("good.csv");
    assert!(bin().arg("run").arg(&scenario).arg("--log").arg(&log).status().unwrap().success());
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let head = lines.iter().take_while(|l| l.starts_with('#')).count();
    let names: Vec<&str> = lines[head].split(',').collect();
    let col = |n: &str| names.iter().position(|c| *c == n).unwrap();
    // edits of the good log: (what, the edit, what the message must say)
    type Edit<'a> = Box<dyn Fn(&mut Vec<Vec<String>>) + 'a>;
    let set = |row: usize, c: usize, v: &'static str| -> Edit<'static> {
        Box::new(move |rows: &mut Vec<Vec<String>>| rows[row][c] = v.to_string())
    };
    let missing = col("motor_counts_3");
    let cases: Vec<(&str, Edit<'_>, Vec<String>)> = vec![
        ("nan", set(100, col("current_a_2"), "NaN"), vec!["row 101".into(), "column `current_a_2`".into(), "not a finite number".into()]),
        ("empty", set(7, col("motor_counts_1"), ""), vec!["row 8".into(), "column `motor_counts_1`".into(), "is empty".into()]),
        ("back", set(50, col("t_s"), "0.01"), vec!["row 51".into(), "column `t_s`".into(), "must increase".into()]),
        (
            "arm_range",
            set(20, col("arm_counts_3"), "2000000"),
            vec!["row 21".into(), "column `arm_counts_3`".into(), "outside the encoder's range".into()],
        ),
        (
            "motor_range",
            set(30, col("motor_counts_2"), "3000000000"),
            vec!["row 31".into(), "column `motor_counts_2`".into(), "32-bit".into()],
        ),
        (
            "gap",
            Box::new(|rows: &mut Vec<Vec<String>>| {
                rows.drain(200..210);
            }),
            vec!["row 201".into(), "column `t_s`".into(), "a gap of 11.000 ms".into()],
        ),
        (
            "missing",
            Box::new(move |rows: &mut Vec<Vec<String>>| {
                for r in rows.iter_mut() {
                    r.remove(missing);
                }
            }),
            vec!["column `motor_counts_3`".into(), "is missing".into()],
        ),
    ];
    for (name, edit, says) in cases {
        let mut rows: Vec<Vec<String>> = lines[head + 1..].iter().map(|l| l.split(',').map(String::from).collect()).collect();
        let mut header: Vec<Vec<String>> = vec![names.iter().map(|s| s.to_string()).collect()];
        if name == "missing" {
            edit(&mut header);
        }
        edit(&mut rows);
        let body: Vec<String> = header.iter().chain(&rows).map(|r| r.join(",")).collect();
        let bad = d.join(format!("{name}.csv"));
        std::fs::write(&bad, format!("{}\n{}\n", lines[..head].join("\n"), body.join("\n"))).unwrap();
        let out = bin().arg("replay").arg(&bad).arg("--scenario").arg(&scenario).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(&format!("{name}.csv")), "{name}: {err}");
        for s in says {
            assert!(err.contains(&s), "{name}: `{s}` not in {err}");
        }
    }
    // a header whose rate disagrees with the samples
    let wrong = d.join("rate.csv");
    std::fs::write(&wrong, text.replace("# sample_rate_hz = 1000.0", "# sample_rate_hz = 500.0")).unwrap();
    let out = bin().arg("replay").arg(&wrong).arg("--scenario").arg(&scenario).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("column `t_s`") && err.contains("sample_rate_hz = 500 says 2.000000 ms"), "{err}");
    // a log cut while it was written: its last line short of fields names the first
    // column it lacks; a last number cut short, with no line end after it, is refused too
    let body = text.trim_end();
    let cut_row = d.join("cut_row.csv");
    let last_line = body.lines().last().unwrap();
    let keep = last_line.split(',').take(col("current_a_1")).collect::<Vec<_>>().join(",");
    std::fs::write(&cut_row, format!("{}{keep}\n", &body[..body.len() - last_line.len()])).unwrap();
    // cut inside its last field: the row has its fields, and no line end
    let cut_number = d.join("cut_number.csv");
    std::fs::write(&cut_number, body).unwrap();
    for (file, says) in [
        (&cut_row, vec!["column `current_a_1`", "is missing", "a line cut short"]),
        (&cut_number, vec!["no line end", "cut while it was written"]),
    ] {
        let out = bin().arg("replay").arg(file).arg("--scenario").arg(&scenario).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: {err}", file.display());
        assert!(!err.contains("<row>") && !err.contains("found record"), "the CSV library's words: {err}");
        for s in says {
            assert!(err.contains(s), "`{s}` not in {err}");
        }
    }
    // no header at all, and no sidecar
    let bare = d.join("bare.csv");
    std::fs::write(&bare, &text[text.find("t_s,").unwrap()..]).unwrap();
    let out = bin().arg("replay").arg(&bare).arg("--scenario").arg(&scenario).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("has no header") && err.contains("--map"), "{err}");
}
