//! `delta-twin bench serve`: the real-time loop's figures, paced on the wall clock, in
//! one sitting: first the machine served alone (the baseline), then with a PLC client
//! running cleaning passes over OPC UA with a subscription at 10 ms. Each is a child
//! `delta-twin serve` of this binary; its own summary gives the loop's overruns, jitter
//! and compute time; its resident memory is read from /proc once a second.

use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use delta_twin_core::{Error, Result};

#[derive(Debug, Serialize)]
pub struct ServeRun {
    pub setting: &'static str,
    pub seconds: f64,
    pub client_passes: Option<u64>,
    pub client_notifications: Option<u64>,
    /// The child's `serve --json` summary (figures, realtime setup).
    pub summary: serde_json::Value,
    pub rss_start_mb: f64,
    pub rss_end_mb: f64,
    pub rss_max_mb: f64,
}

fn rss_mb(pid: u32) -> Option<f64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kb: f64 = status.lines().find(|l| l.starts_with("VmRSS:"))?.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn wait_listening(port: u16) -> Result<()> {
    let started = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        if started.elapsed() > Duration::from_secs(60) {
            return Err(Error::Runtime(format!("the served machine did not listen on {port}")));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(())
}

fn free_port() -> Result<u16> {
    std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).map_err(|e| Error::Runtime(e.to_string()))
}

/// One setting: serve for `seconds`, with the PLC client when `python` is given.
fn measure(dir: &Path, seconds: f64, python: Option<&Path>, setting: &'static str) -> Result<ServeRun> {
    let exe = std::env::current_exe().map_err(|e| Error::Runtime(e.to_string()))?;
    let scenarios = crate::cli::default_scenario().parent().map(Path::to_path_buf).unwrap_or_default();
    let scenarios = scenarios.canonicalize().map_err(|e| Error::Runtime(format!("{}: {e}", scenarios.display())))?;
    let scenario = scenarios.join("commissioning/cleaning_program.toml");
    let client_script = scenarios.parent().unwrap_or(Path::new(".")).join("clients/python/plc_cleaning_pass.py");
    let port = free_port()?;
    let server = Command::new(&exe)
        .arg("serve")
        .arg(&scenario)
        .args(["--users", "users.toml", "--pki", "pki", "--json", "--heartbeat-timeout-s", "1"])
        .args(["--port", &port.to_string(), "--for-s", &seconds.to_string()])
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(std::fs::File::create(dir.join("serve.log")).map_err(|e| Error::Runtime(e.to_string()))?)
        .spawn()
        .map_err(|e| Error::Runtime(format!("{}: {e}", exe.display())))?;
    wait_listening(port)
        .map_err(|e| Error::Runtime(format!("{e}: {}", std::fs::read_to_string(dir.join("serve.log")).unwrap_or_default().trim())))?;
    let pid = server.id();
    let client: Option<Child> = match python {
        Some(py) => Some(
            Command::new(py)
                .arg(&client_script)
                .arg(format!("opc.tcp://127.0.0.1:{port}/"))
                .args(["--cert", "plc.der", "--key", "plc.pem", "--password", "bench-secret", "--passes", "0", "--subscribe-ms", "10"])
                .current_dir(dir)
                .stdout(Stdio::piped())
                .stderr(Stdio::null())
                .spawn()
                .map_err(|e| Error::Runtime(format!("{}: {e}", py.display())))?,
        ),
        None => None,
    };
    // memory once a second; the start after 10 s of warm-up (the first sessions' buffers)
    let started = Instant::now();
    let (mut start, mut end, mut max) = (None, 0.0f64, 0.0f64);
    while let Some(mb) = rss_mb(pid) {
        if started.elapsed() >= Duration::from_secs(10) && start.is_none() {
            start = Some(mb);
        }
        end = mb;
        max = max.max(mb);
        std::thread::sleep(Duration::from_secs(1));
    }
    let out = server.wait_with_output().map_err(|e| Error::Runtime(e.to_string()))?;
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null);
    let (mut passes, mut notifications) = (None, None);
    if let Some(c) = client {
        let out = c.wait_with_output().map_err(|e| Error::Runtime(e.to_string()))?;
        // the client ends when the server does; its last count is printed on stdout only if it finished a pass loop
        let text = String::from_utf8_lossy(&out.stdout);
        if let Some(v) = text.lines().last().and_then(|l| serde_json::from_str::<serde_json::Value>(l).ok()) {
            passes = v["passes"].as_u64();
            notifications = v["notifications"].as_u64();
        }
    }
    Ok(ServeRun {
        setting,
        seconds,
        client_passes: passes,
        client_notifications: notifications,
        summary,
        rss_start_mb: start.unwrap_or(end),
        rss_end_mb: end,
        rss_max_mb: max,
    })
}

pub fn run(seconds: f64, python: PathBuf, json: bool) -> Result<()> {
    let dir = tempfile::tempdir().map_err(|e| Error::Runtime(e.to_string()))?;
    let hash = delta_twin_serve::hash_password("bench-secret").map_err(Error::Runtime)?;
    std::fs::write(
        dir.path().join("users.toml"),
        format!("[[users]]\nname = \"plc\"\nrole = \"operator\"\npassword_argon2 = \"{hash}\"\n"),
    )
    .map_err(|e| Error::Runtime(e.to_string()))?;
    // the client's certificate, made by asyncua, trusted explicitly
    let make = "import asyncio; from pathlib import Path; from asyncua.crypto.cert_gen import setup_self_signed_certificate; from cryptography.x509.oid import ExtendedKeyUsageOID; asyncio.run(setup_self_signed_certificate(Path('plc.pem'), Path('plc.der'), 'urn:delta-twin:plc-example', 'localhost', [ExtendedKeyUsageOID.CLIENT_AUTH], {'commonName': 'bench-plc'}))";
    let made = Command::new(&python)
        .args(["-c", make])
        .current_dir(dir.path())
        .status()
        .map_err(|e| Error::Input(format!("--python {}: {e}", python.display())))?;
    if !made.success() {
        return Err(Error::Input(format!("--python {}: needs asyncua (pip install asyncua)", python.display())));
    }
    delta_twin_serve::trust_certificate(&dir.path().join("pki"), &dir.path().join("plc.der")).map_err(Error::Runtime)?;
    let alone = measure(dir.path(), seconds, None, "served alone")?;
    let client = measure(dir.path(), seconds, Some(&python), "a PLC client, 10 ms subscription")?;
    let runs = [alone, client];
    if json {
        crate::cli::print_json(&runs);
    } else {
        println!("bench serve: {seconds} s each, paced at 1x, 1 ms control period");
        println!(
            "{:<36}{:>10}{:>10}{:>10}{:>10}{:>12}{:>12}{:>11}{:>10}",
            "setting", "overruns", "worst", "jit p50", "jit p99", "jit max", "compute p99", "RSS start", "growth"
        );
        for r in &runs {
            let f = &r.summary["figures"];
            println!(
                "{:<36}{:>10}{:>10.2}{:>8.0}us{:>8.0}us{:>10.0}us{:>10.0}us{:>9.1}MB{:>8.1}MB",
                r.setting,
                f["overruns"],
                f["worst_overrun_periods"].as_f64().unwrap_or(f64::NAN),
                f["jitter_p50_us"].as_f64().unwrap_or(f64::NAN),
                f["jitter_p99_us"].as_f64().unwrap_or(f64::NAN),
                f["jitter_max_us"].as_f64().unwrap_or(f64::NAN),
                f["compute_p99_us"].as_f64().unwrap_or(f64::NAN),
                r.rss_start_mb,
                r.rss_end_mb - r.rss_start_mb
            );
        }
    }
    Ok(())
}
