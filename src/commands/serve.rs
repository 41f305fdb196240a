//! `delta-twin serve`: the twin as a machine on the wire. The scenario gives the machine
//! (model, plant, drivetrain, sensors) and its drives' controller; a PLC commands it over
//! OPC UA. The loop runs on its own thread, paced by the wall clock or in lockstep.

use std::io::BufRead;
use std::net::IpAddr;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use delta_twin_core::config::Scenario;
use delta_twin_core::motion::GroupSettings;
use delta_twin_core::sim::realtime::LoopFigures;
use delta_twin_core::sim::{prepare, Machine, MachineSettings};
use delta_twin_core::{Error, Result};
use delta_twin_serve::{Clock, OpcUaOptions, Users};
use serde::Serialize;

#[derive(clap::Args, Debug)]
pub struct ServeArgs {
    /// The machine's scenario (its trajectory is not used; the PLC sends the motion).
    pub scenario: Option<PathBuf>,
    /// The drives' controller kind (default: the scenario's first in `compare`).
    #[arg(long)]
    pub controller: Option<String>,
    /// Simulated seconds per wall-clock second.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Simulated time advances only when a client calls AxesGroup.Step(n).
    #[arg(long)]
    pub lockstep: bool,
    /// The address the OPC UA server listens on.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    #[arg(long, default_value_t = 4840)]
    pub port: u16,
    /// The users file (TOML: name, role observer|operator, password_argon2).
    #[arg(long)]
    pub users: Option<PathBuf>,
    /// The PKI folder: own/ and private/ (made on first start), trusted/ and rejected/.
    #[arg(long, default_value = "pki")]
    pub pki: PathBuf,
    /// Also offer an endpoint without security (loopback only; anonymous may read).
    #[arg(long)]
    pub allow_unsecured: bool,
    /// Stop the machine (GroupErrorStop) when the commanding client calls no
    /// AxesGroup.Heartbeat for this long (simulated seconds).
    #[arg(long)]
    pub heartbeat_timeout_s: Option<f64>,
    /// Cyclic UDP process data on this port: a controller on the wire sends the motor
    /// voltages in place of the scenario's controller (the layout: docs/commissioning.md).
    #[arg(long)]
    pub process_data_port: Option<u16>,
    /// The address the process data binds to (loopback unless told otherwise).
    #[arg(long, default_value = "127.0.0.1")]
    pub process_data_host: String,
    /// No process data for this long (simulated seconds) stops the machine (ErrorID 3).
    #[arg(long, default_value_t = 0.05)]
    pub process_data_timeout_s: f64,
    /// The loop thread's SCHED_FIFO priority on the wall clock, with its memory locked and
    /// a core of its own (0: normal scheduling). Each is tried; the summary says what was had.
    #[arg(long, default_value_t = 80)]
    pub rt_priority: i32,
    /// Serve for this many wall-clock seconds, then stop (default: until Ctrl-C).
    #[arg(long)]
    pub for_s: Option<f64>,
    /// Read a password on standard input and print its Argon2id hash for a users file.
    #[arg(long)]
    pub hash_password: bool,
    /// Trust a client's certificate (DER or PEM): file it in the PKI folder's trusted/, then exit.
    #[arg(long, value_name = "CERT")]
    pub trust: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
    /// The live view: the mechanism and the signals, sampled off the loop at 50 Hz.
    #[command(flatten)]
    pub recording: super::run::RerunArgs,
}

#[derive(Debug, Serialize)]
struct Summary {
    scenario: String,
    controller: String,
    clock: String,
    simulated_s: f64,
    wall_s: f64,
    final_state: String,
    error_id: u16,
    figures: LoopFigures,
    realtime: delta_twin_serve::realtime_thread::RealtimeSetup,
}

pub fn run(args: ServeArgs) -> Result<()> {
    if args.hash_password {
        let mut line = String::new();
        std::io::stdin().lock().read_line(&mut line).map_err(|e| Error::Input(format!("standard input: {e}")))?;
        let hash = delta_twin_serve::hash_password(line.trim_end_matches(['\r', '\n'])).map_err(Error::Runtime)?;
        println!("{hash}");
        return Ok(());
    }
    if let Some(cert) = &args.trust {
        let filed = delta_twin_serve::trust_certificate(&args.pki, cert).map_err(Error::Input)?;
        println!("trusted {} as {}", cert.display(), filed.display());
        return Ok(());
    }
    let path = args.scenario.clone().ok_or_else(|| Error::Input("serve needs a SCENARIO".into()))?;
    if !(args.speed > 0.0) || !args.speed.is_finite() {
        return Err(Error::Input(format!("--speed: must be finite and > 0, got {}", args.speed)));
    }
    if let Some(h) = args.heartbeat_timeout_s.filter(|h| !(*h > 0.0) || !h.is_finite()) {
        return Err(Error::Input(format!("--heartbeat-timeout-s: must be finite and > 0, got {h}")));
    }
    let host: IpAddr = args.host.parse().map_err(|_| Error::Input(format!("--host: {:?} is not an IP address", args.host)))?;
    if args.allow_unsecured && !host.is_loopback() {
        return Err(Error::Input(format!("--allow-unsecured: the unsecured endpoint binds to loopback only, not {host}")));
    }
    if !(args.process_data_timeout_s > 0.0) || !args.process_data_timeout_s.is_finite() {
        return Err(Error::Input(format!("--process-data-timeout-s: must be finite and > 0, got {}", args.process_data_timeout_s)));
    }
    let process_data = match args.process_data_port {
        Some(port) => {
            let pd_host: IpAddr = args
                .process_data_host
                .parse()
                .map_err(|_| Error::Input(format!("--process-data-host: {:?} is not an IP address", args.process_data_host)))?;
            let socket = std::net::UdpSocket::bind((pd_host, port))
                .map_err(|e| Error::Input(format!("--process-data-port: {pd_host}:{port}: {e}")))?;
            if pd_host.is_loopback() {
                eprintln!("UDP process data on {pd_host}:{port} (loopback only; --process-data-host to reach it from another machine)");
            } else {
                eprintln!("warning: UDP process data on {pd_host}:{port}, reachable from the network and unauthenticated: anyone who can send to it drives the motors");
            }
            Some(socket)
        }
        None => None,
    };
    let users = match &args.users {
        Some(p) => Users::load(p).map_err(Error::Input)?,
        None => Users::default(),
    };
    if users.is_empty() && !args.allow_unsecured {
        eprintln!("warning: no --users file: nobody can log in, so nobody can command the machine");
    }
    if args.allow_unsecured {
        eprintln!("warning: an unsecured endpoint is open on {host}:{} (anonymous clients may read, never write or call)", args.port);
    }
    let mut scenario = Scenario::load_with(&path, crate::cli::registry())?;
    let model: &'static _ = Box::leak(Box::new(prepare(&mut scenario)?));
    let controller = args
        .controller
        .clone()
        .or_else(|| scenario.compare.first().cloned())
        .ok_or_else(|| Error::Input("the scenario names no controller".into()))?;
    let scenario: &'static Scenario = Box::leak(Box::new(scenario));
    let external = process_data.is_some();
    let settings = MachineSettings {
        heartbeat_timeout_s: args.heartbeat_timeout_s,
        process_data_timeout_s: external.then_some(args.process_data_timeout_s),
        group: GroupSettings::default(),
    };
    let clock = if args.lockstep { Clock::Lockstep } else { Clock::Paced { speed: args.speed } };

    // the loop's thread builds the machine, hands back the servers' end of the link, and steps
    let (link_tx, link_rx) = std::sync::mpsc::channel();
    let name = controller.clone();
    let lockstep = args.lockstep;
    let rt_priority = args.rt_priority;
    let loop_thread = std::thread::Builder::new()
        .name("machine".into())
        .spawn(move || -> std::result::Result<(LoopFigures, f64, String, u16), String> {
            let mut machine = Machine::new(model, scenario, &name, settings, external).map_err(|e| e.to_string())?;
            let (link, end) = delta_twin_serve::link(machine.state(), lockstep);
            let setup = if lockstep { Default::default() } else { delta_twin_serve::realtime_thread::make_realtime(rt_priority) };
            let _ = link_tx.send((link, setup));
            let figures = delta_twin_serve::run_loop(&mut machine, clock, end)?;
            let s = machine.state();
            Ok((figures, s.t_s, s.group.state.name().to_string(), s.group.error_id))
        })
        .map_err(|e| Error::Runtime(format!("the machine's thread: {e}")))?;
    let (link, realtime) = match link_rx.recv() {
        Ok((l, setup)) => (std::sync::Arc::new(l), setup),
        Err(_) => {
            let reason = loop_thread.join().ok().and_then(|r| r.err()).unwrap_or_else(|| "the machine did not start".into());
            return Err(Error::Runtime(reason));
        }
    };
    let started = Instant::now();
    let realtime_core = realtime.core;
    let live = match args.recording.target() {
        Some(target) => Some(live_view(link.clone(), model, scenario, target)?),
        None => None,
    };
    if let Some(core) = realtime_core {
        delta_twin_serve::realtime_thread::keep_off(core);
    }
    let udp_thread = process_data.map(|socket| {
        let link = link.clone();
        std::thread::Builder::new().name("process-data".into()).spawn(move || {
            if let Some(core) = realtime_core {
                delta_twin_serve::realtime_thread::keep_off(core);
            }
            delta_twin_serve::process_data::serve(link, socket)
        })
    });
    let udp_thread = udp_thread.transpose().map_err(|e| Error::Runtime(format!("the process data's thread: {e}")))?;
    let options =
        OpcUaOptions { host: host.to_string(), port: args.port, pki_dir: args.pki.clone(), users, allow_unsecured: args.allow_unsecured };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .on_thread_start(move || {
            if let Some(core) = realtime_core {
                delta_twin_serve::realtime_thread::keep_off(core);
            }
        })
        .enable_all()
        .build()
        .map_err(|e| Error::Runtime(e.to_string()))?;
    let served = runtime.block_on(async {
        let (server, handle) = delta_twin_serve::build_opcua(link.clone(), &options)?;
        eprintln!(
            "serving {} ({controller}) on opc.tcp://{host}:{}/ , {}",
            path.display(),
            args.port,
            if args.lockstep { "lockstep: AxesGroup.Step(n) advances time".to_string() } else { format!("{}x real time", args.speed) }
        );
        let stop_after = args.for_s.map(Duration::from_secs_f64);
        let speed = args.speed;
        let watcher = {
            let handle = handle.clone();
            let link = link.clone();
            tokio::spawn(async move {
                let mut logged = 0;
                let (mut overruns, mut checked) = (0u64, Instant::now());
                loop {
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    // a twin that falls behind says so, every 5 s while it does
                    if !lockstep && checked.elapsed() >= Duration::from_secs(5) {
                        let f = link.state().figures;
                        if f.overruns > overruns {
                            eprintln!(
                                "warning: {} overruns in the last {:.0} s (worst {:.1} periods late); achieved speed {:.3}x of {speed}x",
                                f.overruns - overruns,
                                checked.elapsed().as_secs_f64(),
                                f.worst_overrun_periods,
                                f.achieved_speed
                            );
                        }
                        (overruns, checked) = (f.overruns, Instant::now());
                    }
                    let (events, next) = link.events_since(logged);
                    for e in &events {
                        if e.is_trip() {
                            eprintln!("t = {:.3} s: GroupErrorStop, ErrorID {}: {}", e.t_s, e.error_id, e.text());
                        } else {
                            eprintln!("t = {:.3} s: {}", e.t_s, e.text());
                        }
                    }
                    logged = next;
                    let over = stop_after.is_some_and(|d| started.elapsed() >= d);
                    if over || crate::interrupt::token().is_cancelled() || link.stop.load(Ordering::Relaxed) {
                        handle.cancel();
                        break;
                    }
                }
            })
        };
        let result = server.run().await.map_err(|e| format!("the OPC UA server: {e}"));
        watcher.abort();
        result
    });
    link.stop.store(true, Ordering::Relaxed);
    if let Some(t) = udp_thread {
        t.join()
            .map_err(|_| Error::Runtime("the process data's thread panicked".into()))?
            .map_err(|e| Error::Runtime(format!("the process data: {e}")))?;
    }
    if let Some(view) = live {
        view.join().map_err(|_| Error::Runtime("the live view's thread panicked".into()))??;
    }
    let ended = loop_thread.join().map_err(|_| Error::Runtime("the machine's thread panicked".into()))?;
    served.map_err(Error::Runtime)?;
    let (figures, simulated_s, final_state, error_id) = ended.map_err(Error::Runtime)?;
    let summary = Summary {
        scenario: path.display().to_string(),
        controller: args.controller.unwrap_or_default(),
        clock: if args.lockstep { "lockstep".into() } else { format!("paced at {}x", args.speed) },
        simulated_s,
        wall_s: started.elapsed().as_secs_f64(),
        final_state,
        error_id,
        figures,
        realtime,
    };
    if args.json {
        crate::cli::print_json(&summary);
    } else {
        print_summary(&summary);
    }
    if crate::interrupt::token().is_cancelled() {
        return Err(Error::Cancelled(format!("serve stopped after {simulated_s:.3} simulated s")));
    }
    Ok(())
}

fn print_summary(s: &Summary) {
    println!(
        "served {} for {:.3} s simulated in {:.3} s wall ({}); final state {}",
        s.scenario, s.simulated_s, s.wall_s, s.clock, s.final_state
    );
    let r = &s.realtime;
    if !s.clock.starts_with("lockstep") {
        println!(
            "loop thread: {}, memory {}, {}",
            r.fifo_priority.map_or("normal scheduling (SCHED_FIFO refused)".into(), |p| format!("SCHED_FIFO {p}")),
            if r.memory_locked { "locked" } else { "not locked" },
            r.core.map_or("a shared core".into(), |c| format!("core {c} alone"))
        );
    }
    let f = &s.figures;
    if f.periods > 0 {
        if f.overruns > 0 {
            println!("{}", behind_line(f.overruns, f.achieved_speed, s.clock.trim_start_matches("paced at ")));
        }
        println!(
            "loop: {} periods, {} overruns (worst {:.2} periods), jitter p50/p99/max {:.0}/{:.0}/{:.0} µs, compute p50/p99/max {:.0}/{:.0}/{:.0} µs, achieved speed {:.3}x",
            f.periods, f.overruns, f.worst_overrun_periods, f.jitter_p50_us, f.jitter_p99_us, f.jitter_max_us, f.compute_p50_us, f.compute_p99_us, f.compute_max_us, f.achieved_speed
        );
    }
}

/// What the summary says when periods overran: the count in words, and the speed to
/// the digit it differs from the one asked for (a run at 0.9996x of 1x is not "1.000x").
fn behind_line(overruns: u64, achieved: f64, asked: &str) -> String {
    let times = if overruns == 1 { "once".to_string() } else { format!("{overruns} times") };
    let target: f64 = asked.trim_end_matches('x').parse().unwrap_or(f64::NAN);
    let digits = (3..=9).find(|d| format!("{achieved:.d$}", d = *d) != format!("{target:.d$}", d = *d)).unwrap_or(9);
    format!("the twin fell behind {times}: it ran at {achieved:.digits$}x of the {asked} asked for")
}

/// The live view: a thread off the loop samples the published state at 50 Hz and feeds
/// it to the Rerun observer `run` uses, so the viewer shows the same mechanism and plots.
fn live_view(
    link: std::sync::Arc<delta_twin_serve::MachineLink>,
    model: &'static delta_twin_core::DeltaModel,
    scenario: &'static Scenario,
    target: crate::recording::RerunTarget,
) -> Result<std::thread::JoinHandle<Result<()>>> {
    let rec = crate::recording::open(&target, &format!("serve {}", scenario.display_name()), &["machine"])?;
    if let Some(lamp) = &scenario.lamp {
        crate::recording::log_lamp(&rec, model, lamp)?;
    }
    std::thread::Builder::new()
        .name("live-view".into())
        .spawn(move || {
            let mut observer = crate::recording::RerunObserver::new(&rec, "machine", 50.0, 50.0, 50.0);
            let mut last = u64::MAX;
            while !link.stop.load(Ordering::Relaxed) {
                let state = link.state();
                if state.sample != last && state.sample > 0 {
                    last = state.sample;
                    observer.observe_served(model, &state);
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            observer.flush();
            drop(observer);
            crate::recording::finish(rec, &target)
        })
        .map_err(|e| Error::Runtime(format!("the live view's thread: {e}")))
}

#[cfg(test)]
mod tests {
    use super::behind_line;

    #[test]
    fn the_overrun_line_counts_in_words_and_shows_the_digit_that_differs() {
        assert_eq!(behind_line(1, 0.99996, "1x"), "the twin fell behind once: it ran at 0.99996x of the 1x asked for");
        assert_eq!(behind_line(3, 0.875, "1x"), "the twin fell behind 3 times: it ran at 0.875x of the 1x asked for");
    }
}
