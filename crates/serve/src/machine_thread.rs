//! The real-time side: one thread owns the machine and steps it, paced by the monotonic
//! clock or, in lockstep, by the steps a client grants. Commands come in and answers go
//! out through bounded lock-free queues (rtrb); the state goes out through a triple
//! buffer. The thread takes no lock; a cycle without a command allocates nothing.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use delta_twin_core::motion::{ErrorId, GroupCommand, Refusal, RefusalKind};
use delta_twin_core::sim::realtime::{LoopFigures, Pacer};
use delta_twin_core::sim::{Machine, MachineState};

/// What a server asks of the machine.
#[derive(Debug, Clone, Copy)]
pub enum Request {
    Command(GroupCommand),
    Heartbeat,
    /// Lockstep: advance this many control samples, then answer.
    Step(u64),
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
    Stepped(u64),
}

/// A message the loop logs: a trip, with its time.
#[derive(Debug, Clone, Copy)]
pub struct Event {
    pub t_s: f64,
    pub error_id: u16,
    text: [u8; 200],
    len: usize,
}

impl Event {
    fn new(t_s: f64, error_id: u16, text: &str) -> Event {
        let mut buf = [0u8; 200];
        let n = text.len().min(buf.len());
        buf[..n].copy_from_slice(&text.as_bytes()[..n]);
        Event { t_s, error_id, text: buf, len: n }
    }

    pub fn text(&self) -> &str {
        std::str::from_utf8(&self.text[..self.len]).unwrap_or("")
    }
}

/// A request, and whether its sender waits for the answer.
#[derive(Debug, Clone, Copy)]
pub struct Envelope {
    request: Request,
    answer: bool,
}

/// The servers' end of the queues: any task may send; one asked request is in flight at
/// a time (the lock is the servers', never the loop's), and told ones get no answer.
pub struct MachineLink {
    requests: Mutex<(rtrb::Producer<Envelope>, rtrb::Consumer<Answer>)>,
    state: Mutex<triple_buffer::Output<MachineState>>,
    /// The trips the loop logged, drained by whoever reads first; the last one's text kept.
    events: Mutex<(rtrb::Consumer<Event>, Vec<Event>)>,
    pub stop: Arc<AtomicBool>,
    pub lockstep: bool,
}

impl MachineLink {
    /// Sends `request` and waits for the loop's answer (at most `timeout`).
    pub fn ask(&self, request: Request, timeout: Duration) -> Result<Answer, String> {
        let mut link = self.requests.lock().map_err(|_| "the machine's link is poisoned".to_string())?;
        let (tx, rx) = &mut *link;
        tx.push(Envelope { request, answer: true }).map_err(|_| "the machine's queue is full".to_string())?;
        let deadline = Instant::now() + timeout;
        loop {
            if let Ok(answer) = rx.pop() {
                return Ok(answer);
            }
            if Instant::now() > deadline || self.stop.load(Ordering::Relaxed) {
                return Err("the machine did not answer in time".into());
            }
            std::thread::sleep(Duration::from_micros(50));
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

    /// Every event logged so far, oldest first.
    pub fn events(&self) -> Vec<Event> {
        let mut guard = self.events.lock().unwrap_or_else(|e| e.into_inner());
        let (q, seen) = &mut *guard;
        while let Ok(e) = q.pop() {
            seen.push(e);
        }
        seen.clone()
    }

    /// Why the group is in GroupErrorStop ("" when it is not).
    pub fn error_text(&self) -> String {
        if self.state().error_id == 0 {
            return String::new();
        }
        self.events().last().map_or(String::new(), |e| e.text().to_string())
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
    let LoopEnd { mut requests, mut answers, mut state, mut events, stop } = link_end;
    let dt = machine.control_dt();
    let mut last_error = 0u16;
    let mut publish = |m: &Machine<'_>, events: &mut rtrb::Producer<Event>, last_error: &mut u16| {
        let s = m.state();
        if s.error_id != *last_error {
            *last_error = s.error_id;
            if s.error_id != 0 {
                let _ = events.push(Event::new(s.t_s, s.error_id, m.error_text()));
            }
        }
        state.write(s);
    };
    let step = |m: &mut Machine<'_>| m.step().map_err(|e| e.to_string());
    publish(machine, &mut events, &mut last_error);
    match clock {
        Clock::Lockstep => {
            while !stop.load(Ordering::Relaxed) {
                let Ok(Envelope { request, answer: wanted }) = requests.pop() else {
                    std::thread::sleep(Duration::from_micros(100));
                    continue;
                };
                let answer = match request {
                    Request::Step(n) => {
                        for _ in 0..n {
                            step(machine)?;
                        }
                        publish(machine, &mut events, &mut last_error);
                        Answer::Stepped(machine.state().sample)
                    }
                    other => handle(machine, other),
                };
                publish(machine, &mut events, &mut last_error);
                if wanted {
                    let _ = answers.push(answer);
                }
            }
            Ok(LoopFigures::default())
        }
        Clock::Paced { speed } => {
            let mut pacer = Pacer::new(dt, speed);
            while !stop.load(Ordering::Relaxed) {
                while let Ok(Envelope { request, answer: wanted }) = requests.pop() {
                    let answer = match request {
                        Request::Step(_) => Answer::Refused(Refusal::new(
                            RefusalKind::InvalidState,
                            "Step is for lockstep mode; this machine runs on the wall clock",
                        )),
                        other => handle(machine, other),
                    };
                    if wanted {
                        let _ = answers.push(answer);
                    }
                }
                step(machine)?;
                if machine.state().sample.is_multiple_of(100) {
                    machine.set_figures(pacer.figures());
                }
                publish(machine, &mut events, &mut last_error);
                pacer.wait();
            }
            Ok(pacer.figures())
        }
    }
}

fn handle(machine: &mut Machine<'_>, request: Request) -> Answer {
    match request {
        Request::Command(c) => match machine.command(&c) {
            Ok(id) => Answer::Accepted(id),
            Err(r) => Answer::Refused(r),
        },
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
        Request::Step(_) => Answer::Refused(Refusal::new(RefusalKind::InvalidState, "not here")),
    }
}

/// The loop's end of the queues.
pub struct LoopEnd {
    requests: rtrb::Consumer<Envelope>,
    answers: rtrb::Producer<Answer>,
    state: triple_buffer::Input<MachineState>,
    events: rtrb::Producer<Event>,
    stop: Arc<AtomicBool>,
}

/// The two ends, the state buffer seeded with `initial`.
pub fn link(initial: MachineState, lockstep: bool) -> (MachineLink, LoopEnd) {
    let (req_tx, req_rx) = rtrb::RingBuffer::new(256);
    let (ans_tx, ans_rx) = rtrb::RingBuffer::new(256);
    let (ev_tx, ev_rx) = rtrb::RingBuffer::new(64);
    let (input, output) = triple_buffer::triple_buffer(&initial);
    let stop = Arc::new(AtomicBool::new(false));
    (
        MachineLink {
            requests: Mutex::new((req_tx, ans_rx)),
            state: Mutex::new(output),
            events: Mutex::new((ev_rx, Vec::new())),
            stop: stop.clone(),
            lockstep,
        },
        LoopEnd { requests: req_rx, answers: ans_tx, state: input, events: ev_tx, stop },
    )
}
