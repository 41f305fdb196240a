//! The real-time side: one thread owns the machine and steps it, paced by the monotonic
//! clock or, in lockstep, by the steps a client grants. Commands come in and answers go
//! out through bounded lock-free queues (rtrb); the state goes out through a triple
//! buffer, and every 10 ms of simulated time a snapshot goes out for the subscriptions.
//! The thread takes no lock; a cycle without a command allocates nothing.
//!
//! A lockstep `Step` runs sample by sample with the command queue read between samples,
//! so an EmergencyStop (or a heartbeat, or a read) from another client is taken within
//! one control sample of the step that is running, never after it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use delta_twin_core::motion::{ErrorId, GroupCommand, Refusal};
use delta_twin_core::sim::realtime::{LoopFigures, Pacer};
use delta_twin_core::sim::{Machine, MachineState};

/// The most control samples one `Step` may grant (ten minutes at the default 1 ms): a
/// bigger one is refused, so no call holds a client for days.
pub const MAX_STEP_SAMPLES: u64 = 600_000;

/// The subscriptions' finest sampling, in simulated time: the loop sends a snapshot of
/// the state this often (ten control samples at the default 1 ms).
pub const SNAPSHOT_PERIOD_S: f64 = 0.010;

/// What a server asks of the machine.
#[derive(Debug, Clone, Copy)]
pub enum Request {
    Command(GroupCommand),
    Heartbeat,
    /// Process data from a controller on the wire.
    Voltages {
        voltage_v: [f64; 3],
        sequence: u32,
    },
    /// A watchdog outside the loop tripped.
    Trip(ErrorId),
}

#[derive(Debug, Clone)]
pub enum Answer {
    Accepted(u32),
    Refused(Refusal),
}

/// What the loop logs, with the simulated time: a trip (its ErrorID), a command taken
/// or refused. Fixed size, so the loop logs without allocating.
#[derive(Debug, Clone, Copy)]
pub struct Event {
    pub t_s: f64,
    /// The trip's ErrorID; 0 for a command.
    pub error_id: u16,
    text: [u8; 240],
    len: usize,
}

impl Event {
    fn new(t_s: f64, error_id: u16, parts: &[&str]) -> Event {
        let mut e = Event { t_s, error_id, text: [0; 240], len: 0 };
        for part in parts {
            for c in part.chars() {
                let mut b = [0u8; 4];
                let bytes = c.encode_utf8(&mut b).as_bytes();
                if e.len + bytes.len() > e.text.len() {
                    return e;
                }
                e.text[e.len..e.len + bytes.len()].copy_from_slice(bytes);
                e.len += bytes.len();
            }
        }
        e
    }

    pub fn text(&self) -> &str {
        std::str::from_utf8(&self.text[..self.len]).unwrap_or("")
    }

    pub fn is_trip(&self) -> bool {
        self.error_id != 0
    }
}

/// The events drained from the loop: the last few hundred, numbered, and the last trip.
struct EventLog {
    queue: rtrb::Consumer<Event>,
    recent: std::collections::VecDeque<Event>,
    /// How many events were ever drained (the next one's number).
    total: u64,
    last_trip: Option<Event>,
}

const RECENT_EVENTS: usize = 512;

/// A request, and whether its sender waits for the answer.
#[derive(Debug, Clone, Copy)]
pub struct Envelope {
    request: Request,
    answer: bool,
}

/// The servers' end of the queues: any task may send; one asked request is in flight at
/// a time (the lock is the servers', never the loop's), and told ones get no answer.
/// Steps have a queue of their own, so a long one never holds a command back.
pub struct MachineLink {
    requests: Mutex<(rtrb::Producer<Envelope>, rtrb::Consumer<Answer>)>,
    steps: Mutex<(rtrb::Producer<u64>, rtrb::Consumer<u64>)>,
    snapshots: Mutex<rtrb::Consumer<MachineState>>,
    state: Mutex<triple_buffer::Output<MachineState>>,
    events: Mutex<EventLog>,
    pub stop: Arc<AtomicBool>,
    pub lockstep: bool,
}

impl MachineLink {
    /// Sends `request` and waits for the loop's answer (at most `timeout`).
    pub fn ask(&self, request: Request, timeout: Duration) -> Result<Answer, String> {
        self.exchange(&self.requests, Envelope { request, answer: true }, timeout)
            .map_err(|e| e.unwrap_or_else(|| "the machine did not answer in time".into()))
    }

    /// Lockstep: advances `samples` control samples and answers with the sample reached
    /// (at most `timeout`; more than [`MAX_STEP_SAMPLES`] is refused).
    pub fn step(&self, samples: u64, timeout: Duration) -> Result<u64, String> {
        if !self.lockstep {
            return Err("Step is for lockstep mode; this machine runs on the wall clock".into());
        }
        if samples > MAX_STEP_SAMPLES {
            return Err(format!("Step({samples}) is more than the {MAX_STEP_SAMPLES} samples one call may grant"));
        }
        self.exchange(&self.steps, samples, timeout).map_err(|e| e.unwrap_or_else(|| "the machine did not finish the step in time".into()))
    }

    /// Pushes `item` on one of the lanes and waits for its answer: Err(Some) when it could
    /// not be sent, Err(None) when no answer came within `timeout` (or the loop stopped).
    fn exchange<T, A>(
        &self,
        lane: &Mutex<(rtrb::Producer<T>, rtrb::Consumer<A>)>,
        item: T,
        timeout: Duration,
    ) -> Result<A, Option<String>> {
        let mut lane = lane.lock().map_err(|_| Some("the machine's link is poisoned".to_string()))?;
        let (tx, rx) = &mut *lane;
        tx.push(item).map_err(|_| Some("the machine's queue is full".to_string()))?;
        let deadline = Instant::now() + timeout;
        loop {
            if let Ok(answer) = rx.pop() {
                return Ok(answer);
            }
            if Instant::now() > deadline || self.stop.load(Ordering::Relaxed) {
                return Err(None);
            }
            std::thread::sleep(Duration::from_micros(50));
        }
    }

    /// Hands each snapshot sent since the last call to `each`, oldest first.
    pub fn drain_snapshots(&self, mut each: impl FnMut(&MachineState)) {
        let mut queue = self.snapshots.lock().unwrap_or_else(|e| e.into_inner());
        while let Ok(s) = queue.pop() {
            each(&s);
        }
    }

    /// Sends without waiting (process data, heartbeats).
    pub fn tell(&self, request: Request) {
        if let Ok(mut link) = self.requests.lock() {
            let _ = link.0.push(Envelope { request, answer: false });
        }
    }

    /// The latest published state.
    pub fn state(&self) -> MachineState {
        let mut out = self.state.lock().unwrap_or_else(|e| e.into_inner());
        *out.read()
    }

    fn drain(log: &mut EventLog) {
        while let Ok(e) = log.queue.pop() {
            Self::keep(log, e);
        }
    }

    fn keep(log: &mut EventLog, e: Event) {
        if e.is_trip() {
            log.last_trip = Some(e);
        }
        if log.recent.len() == RECENT_EVENTS {
            log.recent.pop_front();
        }
        log.recent.push_back(e);
        log.total += 1;
    }

    /// The events numbered `from` on (those still kept), and the next number.
    pub fn events_since(&self, from: u64) -> (Vec<Event>, u64) {
        let mut log = self.events.lock().unwrap_or_else(|e| e.into_inner());
        Self::drain(&mut log);
        let first = log.total - log.recent.len() as u64;
        let skip = from.saturating_sub(first) as usize;
        (log.recent.iter().skip(skip).copied().collect(), log.total)
    }

    /// Logs what the server did outside the loop (a call refused before it reached the
    /// machine), at the latest state's time, among the loop's own events.
    pub fn note(&self, text: &str) {
        let t = self.state().t_s;
        let mut log = self.events.lock().unwrap_or_else(|e| e.into_inner());
        Self::drain(&mut log);
        Self::keep(&mut log, Event::new(t, 0, &[text]));
    }

    /// Why the group is in GroupErrorStop ("" when it is not).
    pub fn error_text(&self) -> String {
        if self.state().group.error_id == 0 {
            return String::new();
        }
        let mut log = self.events.lock().unwrap_or_else(|e| e.into_inner());
        Self::drain(&mut log);
        log.last_trip.map_or(String::new(), |e| e.text().to_string())
    }
}

/// How the loop is clocked.
#[derive(Debug, Clone, Copy)]
pub enum Clock {
    /// Paced by the wall clock at `speed` times real time.
    Paced { speed: f64 },
    /// Simulated time advances only by `Step` requests.
    Lockstep,
}

/// Runs `machine` on this thread until `stop`; returns the loop's figures.
pub fn run_loop(machine: &mut Machine<'_>, clock: Clock, link_end: LoopEnd) -> Result<LoopFigures, String> {
    let LoopEnd { mut requests, mut answers, mut steps, mut stepped, state, snapshots, mut events, stop } = link_end;
    let dt = machine.control_dt();
    let mut out =
        Publisher { state, snapshots, last_error: 0, last_snapshot: None, every: (SNAPSHOT_PERIOD_S / dt).round().max(1.0) as u64 };
    let step = |m: &mut Machine<'_>| m.step().map_err(|e| e.to_string());
    out.publish(machine, &mut events, true);
    // the commands waiting: each handled, its state published and sent on
    let mut take_requests = |m: &mut Machine<'_>, out: &mut Publisher, events: &mut rtrb::Producer<Event>| {
        let mut any = false;
        while let Ok(Envelope { request, answer: wanted }) = requests.pop() {
            let answer = handle(m, request, events);
            out.publish(m, events, true);
            if wanted {
                let _ = answers.push(answer);
            }
            any = true;
        }
        any
    };
    match clock {
        Clock::Lockstep => {
            let mut remaining = 0u64;
            while !stop.load(Ordering::Relaxed) {
                let mut busy = take_requests(machine, &mut out, &mut events);
                if remaining > 0 {
                    step(machine)?;
                    remaining -= 1;
                    out.publish(machine, &mut events, remaining == 0);
                    if remaining == 0 {
                        let _ = stepped.push(machine.state().sample);
                    }
                    busy = true;
                } else if let Ok(n) = steps.pop() {
                    remaining = n;
                    if n == 0 {
                        let _ = stepped.push(machine.state().sample);
                    }
                    busy = true;
                }
                if !busy {
                    std::thread::sleep(Duration::from_micros(100));
                }
            }
            Ok(LoopFigures::default())
        }
        Clock::Paced { speed } => {
            let mut pacer = Pacer::new(dt, speed);
            while !stop.load(Ordering::Relaxed) {
                take_requests(machine, &mut out, &mut events);
                // a step asked of a paced machine is answered where it stands
                while steps.pop().is_ok() {
                    let _ = stepped.push(machine.state().sample);
                }
                step(machine)?;
                if machine.state().sample.is_multiple_of(100) {
                    machine.set_figures(pacer.figures());
                }
                out.publish(machine, &mut events, false);
                pacer.wait();
            }
            Ok(pacer.figures())
        }
    }
}

/// Where the loop's state goes: the triple buffer at every sample, a trip to the event
/// log, and a snapshot for the subscriptions every `every` samples and whenever asked.
struct Publisher {
    state: triple_buffer::Input<MachineState>,
    snapshots: rtrb::Producer<MachineState>,
    last_error: u16,
    last_snapshot: Option<(u64, MachineState)>,
    every: u64,
}

impl Publisher {
    fn publish(&mut self, m: &Machine<'_>, events: &mut rtrb::Producer<Event>, snapshot: bool) {
        let s = m.state();
        if s.group.error_id != self.last_error {
            self.last_error = s.group.error_id;
            if s.group.error_id != 0 {
                let _ = events.push(Event::new(s.t_s, s.group.error_id, &[m.error_text()]));
            }
        }
        let changed = self.last_snapshot.is_none_or(|(sample, last)| sample != s.sample || last.group != s.group);
        if (snapshot || s.sample.is_multiple_of(self.every)) && changed {
            // a full queue (nobody draining) drops the snapshot; the loop never waits
            let _ = self.snapshots.push(s);
            self.last_snapshot = Some((s.sample, s));
        }
        self.state.write(s);
    }
}

fn handle(machine: &mut Machine<'_>, request: Request, events: &mut rtrb::Producer<Event>) -> Answer {
    match request {
        Request::Command(c) => {
            let t = machine.t();
            match machine.command(&c) {
                Ok(id) => {
                    let _ = events.push(Event::new(t, 0, &["took ", c.name()]));
                    Answer::Accepted(id)
                }
                Err(r) => {
                    let _ = events.push(Event::new(t, 0, &["refused ", c.name(), ": ", &r.reason]));
                    Answer::Refused(r)
                }
            }
        }
        Request::Heartbeat => {
            machine.heartbeat();
            Answer::Accepted(0)
        }
        Request::Voltages { voltage_v, sequence } => {
            machine.set_voltages(voltage_v, sequence);
            Answer::Accepted(sequence)
        }
        Request::Trip(id) => {
            machine.trip(id, format!("{id:?}"));
            Answer::Accepted(0)
        }
    }
}

/// The loop's end of the queues.
pub struct LoopEnd {
    requests: rtrb::Consumer<Envelope>,
    answers: rtrb::Producer<Answer>,
    steps: rtrb::Consumer<u64>,
    stepped: rtrb::Producer<u64>,
    state: triple_buffer::Input<MachineState>,
    snapshots: rtrb::Producer<MachineState>,
    events: rtrb::Producer<Event>,
    stop: Arc<AtomicBool>,
}

/// The two ends, the state buffer seeded with `initial`.
pub fn link(initial: MachineState, lockstep: bool) -> (MachineLink, LoopEnd) {
    let (req_tx, req_rx) = rtrb::RingBuffer::new(256);
    let (ans_tx, ans_rx) = rtrb::RingBuffer::new(256);
    let (ev_tx, ev_rx) = rtrb::RingBuffer::new(1024);
    let (step_tx, step_rx) = rtrb::RingBuffer::new(4);
    let (stepped_tx, stepped_rx) = rtrb::RingBuffer::new(4);
    // a minute of simulated time at the snapshot period, for a server that drains late
    let (snap_tx, snap_rx) = rtrb::RingBuffer::new(6000);
    let (input, output) = triple_buffer::triple_buffer(&initial);
    let stop = Arc::new(AtomicBool::new(false));
    (
        MachineLink {
            requests: Mutex::new((req_tx, ans_rx)),
            steps: Mutex::new((step_tx, stepped_rx)),
            snapshots: Mutex::new(snap_rx),
            state: Mutex::new(output),
            events: Mutex::new(EventLog {
                queue: ev_rx,
                recent: std::collections::VecDeque::with_capacity(RECENT_EVENTS),
                total: 0,
                last_trip: None,
            }),
            stop: stop.clone(),
            lockstep,
        },
        LoopEnd {
            requests: req_rx,
            answers: ans_tx,
            steps: step_rx,
            stepped: stepped_tx,
            state: input,
            snapshots: snap_tx,
            events: ev_tx,
            stop,
        },
    )
}
