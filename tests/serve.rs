//! `delta-twin serve` on the wire, against independent client stacks from PyPI: asyncua
//! (pure Python) runs the cleaning pass as a PLC program and the security and fault
//! checks; o6 (open62541) browses, reads and moves. Every server here runs in lockstep
//! on a loopback port of its own and is killed when its test ends.

mod common;

use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use delta_twin_core::config::Scenario;

const ASYNCUA: &str = "asyncua==2.1.0";
const PROGRAM: &str = "scenarios/commissioning/cleaning_program.toml";

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_delta-twin")
}

fn python() -> PathBuf {
    common::python_with("asyncua-venv", &[ASYNCUA], "import asyncua")
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

fn hash(password: &str) -> String {
    let mut child = Command::new(bin()).args(["serve", "--hash-password"]).stdin(Stdio::piped()).stdout(Stdio::piped()).spawn().unwrap();
    use std::io::Write;
    child.stdin.take().unwrap().write_all(password.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout).unwrap().trim().to_string()
}

/// A served machine; killed on drop.
struct Server {
    child: Child,
    port: u16,
    /// The UDP process data's port, when served.
    udp: Option<u16>,
    dir: tempfile::TempDir,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Server {
    /// The cleaning program's machine in lockstep.
    fn start(extra: &[&str]) -> Server {
        Server::launch(PROGRAM, true, false, extra)
    }

    fn start_clocked(lockstep: bool, extra: &[&str]) -> Server {
        Server::launch(PROGRAM, lockstep, false, extra)
    }

    /// `scenario` served with two users (plc: operator, hmi: observer), on free ports.
    fn launch(scenario: &str, lockstep: bool, process_data: bool, extra: &[&str]) -> Server {
        let dir = tempfile::tempdir().unwrap();
        let users = format!(
            "[[users]]\nname = \"plc\"\nrole = \"operator\"\npassword_argon2 = \"{}\"\n\n[[users]]\nname = \"hmi\"\nrole = \"observer\"\npassword_argon2 = \"{}\"\n",
            hash("plc-secret"),
            hash("hmi-secret")
        );
        std::fs::write(dir.path().join("users.toml"), users).unwrap();
        let port = free_port();
        let udp = process_data.then(|| std::net::UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port());
        let mut command = Command::new(bin());
        command
            .args(["serve", &common::root().join(scenario).to_string_lossy(), "--users", "users.toml", "--pki", "pki"])
            .args(if lockstep { &["--lockstep"][..] } else { &[] })
            .args(["--port", &port.to_string(), "--for-s", "600"])
            .args(extra)
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(dir.path().join("serve.log")).unwrap());
        if let Some(udp) = udp {
            command.args(["--process-data-port", &udp.to_string()]);
        }
        let child = command.spawn().unwrap();
        let started = Instant::now();
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            let log = || std::fs::read_to_string(dir.path().join("serve.log")).unwrap_or_default();
            assert!(started.elapsed() < Duration::from_secs(60), "the server did not listen on {port}: {}", log());
            std::thread::sleep(Duration::from_millis(50));
        }
        Server { child, port, udp, dir }
    }

    fn url(&self) -> String {
        format!("opc.tcp://127.0.0.1:{}/", self.port)
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// A client certificate made by asyncua, trusted with `serve --trust`.
    fn trusted_certificate(&self, python: &Path, name: &str) -> (PathBuf, PathBuf) {
        let (cert, key) = certificate(python, self.dir.path(), name);
        let trust =
            Command::new(bin()).args(["serve", "--pki", "pki", "--trust"]).arg(&cert).current_dir(self.dir.path()).output().unwrap();
        assert!(trust.status.success(), "{}", String::from_utf8_lossy(&trust.stderr));
        (cert, key)
    }
}

fn certificate(python: &Path, folder: &Path, name: &str) -> (PathBuf, PathBuf) {
    let script = format!("import asyncio, sys; sys.path.insert(0, {:?}); from client_common import make_certificate; from pathlib import Path; asyncio.run(make_certificate(Path({:?}), {name:?}))", common::root().join("tests/serve").display().to_string(), folder.display().to_string());
    let out = Command::new(python).args(["-c", &script]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    (folder.join(format!("{name}.der")), folder.join(format!("{name}.pem")))
}

fn run_python(python: &Path, script: &str, args: &[&str]) -> serde_json::Value {
    let out = Command::new(python)
        .arg(common::root().join("tests/serve").join(script))
        .args(args)
        .current_dir(common::root().join("tests/serve"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{script}: {}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    serde_json::from_str(text.lines().last().unwrap_or_default()).unwrap_or_else(|e| panic!("{script}: {e}: {text}"))
}

#[test]
fn a_plc_runs_the_cleaning_pass_over_opc_ua_and_the_platform_moves_as_offline_to_the_bit() {
    let python = python();
    let server = Server::start(&[]);
    let (cert, key) = server.trusted_certificate(&python, "plc");
    let every = 50;
    let out = run_python(
        &python,
        "plc_cleaning_pass.py",
        &[
            &server.url(),
            &common::root().join(PROGRAM).to_string_lossy(),
            &cert.to_string_lossy(),
            &key.to_string_lossy(),
            "plc",
            "plc-secret",
            &every.to_string(),
        ],
    );
    assert_eq!(out["final_state"], "GroupStandby");
    assert_eq!(out["jet_open"], false);
    // the offline run of the same program, in process
    let s = Scenario::load(&common::root().join(PROGRAM)).unwrap();
    let (_, frames) = common::run_with_frames(s);
    let offline = &frames[0];
    let samples = out["samples"].as_array().unwrap();
    assert_eq!(samples.len(), offline.len().div_ceil(every), "one reading every {every} samples");
    for row in samples {
        let k = row[0].as_u64().unwrap() as usize;
        for i in 0..3 {
            let served = row[i + 1].as_f64().unwrap();
            let expected = offline[k].physics_position[i] * 1e3;
            assert_eq!(served.to_bits(), expected.to_bits(), "sample {k} axis {i}: {served} mm served against {expected} mm offline");
        }
    }
    // and it cleaned: down at the stand-off over the lamp
    assert!(out["min_z"].as_f64().unwrap() < -140.0, "{}", out["min_z"]);
}

fn security_outcomes(server: &Server, python: &Path) -> serde_json::Value {
    let (cert, key) = server.trusted_certificate(python, "plc");
    let (bad_cert, bad_key) = certificate(python, server.dir.path(), "stranger");
    let s = |p: &PathBuf| p.to_string_lossy().to_string();
    run_python(python, "security.py", &[&server.url(), &s(&cert), &s(&key), &s(&bad_cert), &s(&bad_key)])
}

#[test]
fn nobody_drives_the_machine_who_should_not() {
    let python = python();
    let server = Server::start(&[]);
    let out = security_outcomes(&server, &python);
    eprintln!("{out:#}");
    // only secured endpoints unless asked
    let endpoints: Vec<&str> = out["endpoints"].as_array().unwrap().iter().map(|e| e.as_str().unwrap()).collect();
    assert!(!endpoints.is_empty());
    assert!(endpoints.iter().all(|e| e.ends_with("/SignAndEncrypt")), "{endpoints:?}");
    assert!(endpoints.contains(&"Basic256Sha256/SignAndEncrypt"), "{endpoints:?}");
    assert_eq!(out["operator_reads"], "ok");
    assert_ne!(out["wrong_password"], "ok");
    assert_ne!(out["unknown_user"], "ok");
    assert_eq!(out["untrusted_certificate"], "BadCertificateUntrusted");
    assert!(server.path("pki/rejected").read_dir().unwrap().count() >= 1, "the stranger's certificate is kept for review");
    assert_eq!(out["observer"]["read"], "ok");
    assert_eq!(out["observer"]["call"], "BadUserAccessDenied");
    assert_ne!(out["observer"]["write"], "ok");
    assert_eq!(out["operator"]["call"], "ok");
    assert_eq!(out["operator"]["write"], "ok");
    assert_eq!(out["operator"]["jet_after_write"], true);
    // no anonymous session on the secured endpoints
    assert!(out["anonymous"].is_string(), "{}", out["anonymous"]);
}

#[test]
fn an_unsecured_endpoint_is_there_only_when_asked_and_anonymous_reads_only() {
    let python = python();
    let server = Server::start(&["--allow-unsecured"]);
    let out = security_outcomes(&server, &python);
    eprintln!("{out:#}");
    let endpoints: Vec<&str> = out["endpoints"].as_array().unwrap().iter().map(|e| e.as_str().unwrap()).collect();
    assert!(endpoints.contains(&"None/None_"), "{endpoints:?}");
    assert_eq!(out["anonymous"]["read"], "ok");
    assert_ne!(out["anonymous"]["call"], "ok");
    assert_ne!(out["anonymous"]["write"], "ok");
    // and it may not leave loopback
    let refused = Command::new(bin())
        .args(["serve", PROGRAM, "--allow-unsecured", "--host", "0.0.0.0"])
        .current_dir(common::root())
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("loopback only"), "{}", String::from_utf8_lossy(&refused.stderr));
}

/// `script MODE URL CERT KEY` as the plc user, with a certificate the server trusts.
fn as_plc(server: &Server, python: &Path, script: &str, mode: &str) -> serde_json::Value {
    let (cert, key) = server.trusted_certificate(python, "plc");
    run_python(python, script, &[mode, &server.url(), &cert.to_string_lossy(), &key.to_string_lossy()])
}

fn faults(server: &Server, python: &Path, mode: &str) -> serde_json::Value {
    as_plc(server, python, "faults.py", mode)
}

/// The emergency stop is IEC 60204-1 Category 1: the reference brakes at the stop
/// limits (5 m/s², 500 m/s³: 70 ms and 10.5 mm from 300 mm/s), then the drives go off
/// and the holding brakes hold (docs/commissioning.md gives the bounds checked here).
#[test]
fn an_emergency_stop_during_a_move_stops_the_platform_within_its_documented_time_and_distance() {
    let python = python();
    let server = Server::start(&[]);
    let out = faults(&server, &python, "estop");
    eprintln!("{out:#}");
    let v = out["speed_mm_s"].as_f64().unwrap();
    assert!((v + 300.0).abs() < 1.0, "cruising at {v} mm/s");
    let (t, d) = (out["stop_time_s"].as_f64().unwrap(), out["stop_distance_mm"].as_f64().unwrap());
    assert!(t <= 0.15, "standstill {t} s after the stop");
    assert!(d <= 15.0, "stopped {d} mm after the stop");
    assert!(d >= 5.0, "{d} mm: a Category 1 stop brakes on the path, it does not freeze");
    assert_eq!(out["state"], "GroupErrorStop");
    assert_eq!(out["error_id"], 1);
    assert_eq!(out["error_text"], "emergency stop");
    assert_eq!(out["emergency_stop"], true);
    assert_eq!(out["drives_on_after"], false);
    assert!(out["drift_with_brakes_mm"].as_f64().unwrap() < 0.5, "{}", out["drift_with_brakes_mm"]);
    // the drives go off at the reference's standstill (docs/commissioning.md gives the
    // platform's speed then and the sag before the brakes hold)
    assert!(out["drives_off_s"].as_f64().unwrap() <= t, "{out}");
    assert!(out["sag_after_drives_off_mm"].as_f64().unwrap() < 1.0, "{out}");
    assert_eq!(out["move_before_reset"]["status"], "BadInvalidState");
    assert_eq!(out["state_after_reset"], "GroupDisabled");
}

#[test]
fn commands_in_the_wrong_state_or_with_bad_values_are_refused_with_reasons() {
    let python = python();
    let server = Server::start(&[]);
    let out = faults(&server, &python, "refusals");
    eprintln!("{out:#}");
    let is = |k: &str, status: &str, words: &str| {
        assert_eq!(out[k]["status"], status, "{k}: {}", out[k]);
        assert!(out[k]["reason"].as_str().unwrap_or_default().contains(words), "{k}: {}", out[k]);
    };
    is("move_disabled", "BadInvalidState", "not allowed in GroupDisabled");
    is("home_disabled", "BadInvalidState", "MC_GroupHome is not allowed in GroupDisabled");
    is("unreachable", "BadOutOfRange", "leaves the workspace");
    // a bad value is refused as a bad state is: with its reason in LastRefusal
    is("nan", "BadInvalidArgument", "MC_MoveLinearAbsolute: X is NaN");
    is("zero_limit", "BadInvalidArgument", "Velocity must be finite and > 0");
    is("too_fast", "BadOutOfRange", "no-load");
    is("bad_buffer_mode", "BadOutOfRange", "BufferMode 7 is neither 0 (Aborting) nor 1 (Buffered)");
    // OPC UA Part 4 5.11.2: a call short of its declared arguments is BadArgumentsMissing
    is("no_buffer_mode", "BadArgumentsMissing", "missing BufferMode");
    is("jet_no_buffer_mode", "BadArgumentsMissing", "SetJet: 1 of its 2 arguments given; missing BufferMode");
    is("step_no_samples", "BadArgumentsMissing", "missing Samples");
    is("stop_nan", "BadInvalidArgument", "MC_GroupStop: Deceleration is NaN");
    is("step_huge", "BadOutOfRange", "Step: 4294967295 samples is more than the 600000 one call may grant");
    // and in the server's log
    let log = || std::fs::read_to_string(server.path("serve.log")).unwrap_or_default();
    let started = Instant::now();
    while !log().contains("refused MC_GroupStop: Deceleration is NaN") && started.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(50));
    }
    for words in [
        "refused MC_MoveLinearAbsolute: X is NaN",
        "refused SetJet: 1 of its 2 arguments given",
        "refused MC_GroupStop: Deceleration is NaN",
    ] {
        assert!(log().contains(words), "the log lacks {words:?}:\n{}", log());
    }
    is("home_moving", "BadInvalidState", "not allowed in GroupMoving");
    is("disable_moving", "BadInvalidState", "stop the group first");
    is("move_stopping", "BadInvalidState", "not allowed in GroupStopping");
    assert_eq!(out["state_after_stop"], "GroupStandby");
}

#[test]
fn a_thousand_malformed_calls_and_writes_leave_the_server_serving() {
    let python = python();
    let mut server = Server::start(&[]);
    let out = faults(&server, &python, "fuzz");
    eprintln!("{out:#}");
    let outcomes = out["outcomes"].as_object().unwrap();
    assert_eq!(outcomes.values().map(|v| v.as_u64().unwrap()).sum::<u64>(), 1000);
    assert!(outcomes.len() >= 4, "a spread of refusals: {outcomes:?}");
    assert!(out["state_after"].is_string());
    assert!(server.child.try_wait().unwrap().is_none(), "the server is still running");
    // and it still takes a PLC's session
    assert_eq!(faults(&server, &python, "refusals")["move_disabled"]["status"], "BadInvalidState");
}

/// On the wall clock: a commanding client killed mid-move stops sending heartbeats, and
/// the machine stops (GroupErrorStop, ErrorID 2) within the timeout and a stop.
#[test]
fn a_client_killed_mid_move_trips_the_heartbeat_stop() {
    use std::io::BufRead;
    let python = python();
    // a timeout a loaded CI machine cannot trip by stalling the commander
    let server = Server::start_clocked(false, &["--heartbeat-timeout-s", "1.0"]);
    let (cert, key) = server.trusted_certificate(&python, "plc");
    let mut commander = Command::new(&python)
        .arg(common::root().join("tests/serve/faults.py"))
        .args(["commander", &server.url(), &cert.to_string_lossy(), &key.to_string_lossy()])
        .current_dir(common::root().join("tests/serve"))
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(commander.stdout.as_mut().unwrap()).read_line(&mut line).unwrap();
    assert_eq!(line.trim(), "moving");
    let before = run_python(&python, "faults.py", &["observe", &server.url(), &cert.to_string_lossy(), &key.to_string_lossy()]);
    assert_eq!(before["GroupState"], "GroupMoving", "{before}");
    commander.kill().unwrap();
    commander.wait().unwrap();
    std::thread::sleep(Duration::from_millis(3000));
    let after = run_python(&python, "faults.py", &["observe", &server.url(), &cert.to_string_lossy(), &key.to_string_lossy()]);
    eprintln!("{before}\n{after}");
    assert_eq!(after["GroupState"], "GroupErrorStop", "{after}");
    assert_eq!(after["ErrorID"], 2);
    assert!(after["ErrorText"].as_str().unwrap().contains("heartbeat"), "{after}");
    assert_eq!(after["drives_on"], false);
}

/// A second, independent stack: open62541 through the o6 package.
#[test]
fn an_open62541_client_browses_the_model_reads_actual_position_and_moves() {
    let python = python();
    let o6 = common::python_with("o6-venv", &["o6==2.2.0"], "import o6");
    let server = Server::start(&[]);
    let (cert, key) = server.trusted_certificate(&python, "plc");
    let server_cert = server.path("pki/own/cert.der");
    let out =
        run_python(&o6, "o6_client.py", &[&server.url(), &cert.to_string_lossy(), &key.to_string_lossy(), &server_cert.to_string_lossy()]);
    eprintln!("{out:#}");
    let path: Vec<&str> = out["path"].as_array().unwrap().iter().map(|p| p.as_str().unwrap()).collect();
    assert_eq!(path, ["DeviceSet", "MotionDeviceSystem", "MotionDevices", "Delta", "Axes", "Axis1", "ParameterSet", "ActualPosition"]);
    for step in ["enable", "move", "step"] {
        assert_eq!(out["results"][step], "GOOD", "{step}");
    }
    let before = out["actual_position_before_deg"].as_f64().unwrap();
    let after = out["actual_position_after_deg"].as_f64().unwrap();
    assert!((before - 4.06).abs() < 0.05 && (after - before).abs() > 1.0, "{before} -> {after} deg");
    let p: Vec<f64> = out["platform_mm"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!((p[0] - 0.0).abs() < 0.5 && (p[1] - 30.0).abs() < 0.5 && (p[2] + 40.0).abs() < 0.5, "{p:?}");
    assert_eq!(out["state"], "GroupStandby");
}

/// A Python PID over the UDP process data reaches the paper step's target, and in
/// lockstep sees what the same PID sees through the FMU.
#[test]
fn a_python_pid_over_udp_process_data_reaches_the_paper_step_and_matches_the_fmu() {
    let server = Server::launch("scenarios/paper_step.toml", true, true, &[]);
    let udp = server.udp.unwrap();
    let scenario = common::root().join("scenarios/paper_step.toml");
    let out = Command::new("python3")
        .arg(common::root().join("clients/python/pid_step_udp.py"))
        .args(["--port", &udp.to_string(), "--delta-twin", bin(), "--json"])
        .output()
        .unwrap();
    drop(server);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let udp: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(udp["samples"], 3000);
    assert_eq!(udp["drives_on"], true);
    for i in 0..3 {
        let (got, want) = (udp["final_theta_deg"][i].as_f64().unwrap(), udp["theta_ref_deg"][i].as_f64().unwrap());
        // the motor encoder's resolution at the arm is 0.002 deg (2000 counts behind a 91:1 gear)
        assert!((got - want).abs() < 0.005, "arm {i}: {got} deg against the target's {want}");
    }
    // the FMU of the same scenario under the same PID (FMPy)
    let fmpy = common::python_with("fmpy-venv", &["fmpy==0.3.32"], "import fmpy, sys; sys.exit(fmpy.__version__ != '0.3.32')");
    let dir = tempfile::tempdir().unwrap();
    let fmu = dir.path().join("delta_twin.fmu");
    let export = Command::new(bin())
        .args(["export", "fmu", "--json", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(&fmu)
        .arg("--library")
        .arg(common::fmu_library())
        .output()
        .unwrap();
    assert!(export.status.success(), "{}", String::from_utf8_lossy(&export.stderr));
    let out = Command::new(fmpy)
        .arg(common::root().join("scenarios/fmu/pid_step.py"))
        .arg(&fmu)
        .args(["--delta-twin", bin(), "--json", "--trace"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let fmu: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (a, b) = (udp["trace_theta_rad"].as_array().unwrap(), fmu["trace_theta_rad"].as_array().unwrap());
    assert_eq!(a.len(), b.len());
    let mut worst = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        for i in 0..3 {
            worst = worst.max((x[i].as_f64().unwrap() - y[i].as_f64().unwrap()).abs());
        }
    }
    // the FMU reports degrees: the radians back differ from the twin's by an ulp at most
    eprintln!("UDP against FMU: worst encoder difference {worst:e} rad over {} samples", a.len());
    assert!(worst < 1e-12, "the UDP and FMU runs differ by {worst} rad");
}

#[test]
fn a_c_pid_over_udp_process_data_reaches_the_paper_step() {
    let dir = tempfile::tempdir().unwrap();
    let exe = dir.path().join("pid_step");
    let cc = Command::new("cc")
        .args(["-O2", "-Wall", "-Wextra", "-Werror", "-o"])
        .arg(&exe)
        .arg(common::root().join("clients/c/pid_step.c"))
        .arg("-lm")
        .output()
        .unwrap();
    assert!(cc.status.success(), "{}", String::from_utf8_lossy(&cc.stderr));
    let ik = Command::new(bin()).args(["kin", "ik", "200", "150", "-100", "--frame", "work", "--json"]).output().unwrap();
    let theta: serde_json::Value = serde_json::from_slice(&ik.stdout).unwrap();
    let server = Server::launch("scenarios/paper_step.toml", true, true, &[]);
    let args: Vec<String> = (0..3).map(|i| theta["theta_deg"][i].as_f64().unwrap().to_string()).collect();
    let out = Command::new(&exe).arg(server.udp.unwrap().to_string()).args(&args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["drives_on"], true);
    assert_eq!(r["t_s"], 3.0);
    for i in 0..3 {
        let (got, want) = (r["final_theta_deg"][i].as_f64().unwrap(), r["theta_ref_deg"][i].as_f64().unwrap());
        assert!((got - want).abs() < 0.005, "arm {i}: {got} against {want} deg");
    }
}

fn datagram(control: u16, sequence: u32, v: [f64; 3]) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend(0x4950_5444u32.to_le_bytes());
    b.extend(1u16.to_le_bytes());
    b.extend(control.to_le_bytes());
    b.extend(sequence.to_le_bytes());
    v.iter().for_each(|x| b.extend(x.to_le_bytes()));
    b
}

/// On the wall clock: the controller on the wire goes silent, and the machine stops
/// (GroupErrorStop, ErrorID 3, drives off) once the timeout passes; a bad datagram is
/// refused and applies nothing.
#[test]
fn silent_process_data_stops_the_machine_and_a_bad_datagram_is_refused() {
    // a timeout a loaded CI machine cannot trip by stalling this test's sender
    let server = Server::launch("scenarios/paper_step.toml", false, true, &["--process-data-timeout-s", "0.5"]);
    let socket = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let to = ("127.0.0.1", server.udp.unwrap());
    let mut answer = [0u8; 256];
    let mut exchange = |d: &[u8]| {
        socket.send_to(d, to).unwrap();
        let n = socket.recv(&mut answer).unwrap();
        assert_eq!(n, 128);
        let status = u16::from_le_bytes([answer[6], answer[7]]);
        let error = u16::from_le_bytes([answer[12], answer[13]]);
        (status, error, answer[14])
    };
    // enable, hold zero volts (the twin's own brakes are off now) for 0.2 s at ~1 kHz
    let (status, _, _) = exchange(&datagram(1, 1, [0.0; 3]));
    assert_eq!(status & 0b1000, 0, "on the wall clock, not lockstep");
    for k in 2..200 {
        exchange(&datagram(1, k, [0.0; 3]));
        std::thread::sleep(Duration::from_millis(1));
    }
    let (status, error, state) = exchange(&datagram(1, 200, [0.0; 3]));
    assert_eq!((status & 1, error, state), (1, 0, 1), "drives on, no error, GroupStandby");
    let (status, _, _) = exchange(&datagram(1, 201, [f64::NAN, 0.0, 0.0]));
    assert_eq!(status & 0b100, 0b100, "a NaN voltage is refused");
    // silence past the timeout
    std::thread::sleep(Duration::from_millis(1500));
    let (status, error, state) = exchange(&datagram(0, 202, [0.0; 3]));
    assert_eq!(error, 3, "ErrorID 3: process data timeout");
    assert_eq!(state, 5, "GroupErrorStop");
    assert_eq!(status & 0b11, 0b10, "drives off, error stop");
}

#[test]
fn bad_serve_input_exits_2_naming_the_file_the_key_and_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let users = dir.path().join("users.toml");
    std::fs::write(&users, "[[users]]\nname = \"plc\"\nrole = \"operator\"\npassword_argon2 = \"secret\"\n").unwrap();
    let program = common::root().join(PROGRAM);
    let cases: [(&[&str], &[&str]); 4] = [
        (&["--users", &users.to_string_lossy()], &["users.toml", "users[0].password_argon2", "not a PHC hash string"]),
        (&["--users", "/no/such/users.toml"], &["/no/such/users.toml", "cannot read"]),
        (&["--speed", "0"], &["--speed", "> 0"]),
        (&["--process-data-timeout-s", "NaN"], &["--process-data-timeout-s", "finite"]),
    ];
    for (args, words) in cases {
        let out = Command::new(bin()).arg("serve").arg(&program).args(args).current_dir(dir.path()).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        for w in words {
            assert!(err.contains(w), "{args:?}: {err} lacks {w:?}");
        }
    }
}

fn timing(server: &Server, python: &Path, mode: &str) -> serde_json::Value {
    as_plc(server, python, "timing.py", mode)
}

/// A 10 ms subscription gets a sample every 10 ms of simulated time, stamped with it, in
/// lockstep and on the wall clock (the library's own sampler stops at 100 ms).
#[test]
fn a_10_ms_subscription_delivers_a_sample_every_10_ms_of_simulated_time() {
    let python = python();
    for (lockstep, mode) in [(true, "subscribe_lockstep"), (false, "subscribe_clocked")] {
        let server = Server::start_clocked(lockstep, &[]);
        let out = timing(&server, &python, mode);
        eprintln!("{mode}: {out:#}");
        let per_s = out["per_simulated_second"].as_f64().unwrap();
        assert!(per_s >= 90.0, "{mode}: {per_s} notifications per simulated second");
        let gap = out["median_gap_s"].as_f64().unwrap();
        assert!((gap - 0.010).abs() < 1e-4, "{mode}: source timestamps {gap} s apart");
    }
}

/// Another client's long Step never holds an EmergencyStop back: the step runs on the
/// machine's thread, sample by sample, with the commands taken between samples.
#[test]
fn an_emergency_stop_is_answered_within_50_ms_while_another_client_steps_a_minute() {
    let python = python();
    let server = Server::start(&[]);
    let out = timing(&server, &python, "estop_in_step");
    eprintln!("{out:#}");
    assert_eq!(out["step_running_when_called"], true, "the step had finished before the calls: {out}");
    for k in ["heartbeat_s", "read_s", "estop_s"] {
        let t = out[k].as_f64().unwrap();
        assert!(t < 0.050, "{k}: answered after {t} s");
    }
    assert_eq!(out["state_after_estop"], "GroupErrorStop");
    assert!(
        out["sample_read_mid_step"].as_u64().unwrap() < out["step_reached"].as_u64().unwrap(),
        "a read mid-step sees the step under way"
    );
}
