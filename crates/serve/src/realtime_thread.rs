//! What the loop's thread asks of the operating system: a real-time scheduling class
//! (SCHED_FIFO, above every normal thread, so a busy server or client cannot preempt a
//! period), its memory locked (no page fault inside a period), and a core of its own
//! when there are two or more (the servers' threads keep off it). Each is tried and
//! reported; none is required: without them the loop runs, with more jitter.

use serde::Serialize;

#[derive(Debug, Clone, Default, Serialize)]
pub struct RealtimeSetup {
    /// The SCHED_FIFO priority obtained (None: normal scheduling).
    pub fifo_priority: Option<i32>,
    pub memory_locked: bool,
    /// The core the loop runs on alone (None: shared with the servers).
    pub core: Option<usize>,
}

/// Applies to the calling thread; `priority` 0 asks for nothing.
pub fn make_realtime(priority: i32) -> RealtimeSetup {
    let mut setup = RealtimeSetup::default();
    if priority <= 0 {
        return setup;
    }
    // SAFETY: plain system calls on this thread and process, with valid arguments
    unsafe {
        let param = libc::sched_param { sched_priority: priority };
        if libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) == 0 {
            setup.fifo_priority = Some(priority);
        }
        setup.memory_locked = libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) == 0;
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        if cores >= 2 {
            let last = cores - 1;
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(last, &mut set);
            if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0 {
                setup.core = Some(last);
            }
        }
    }
    setup
}

/// Keeps the calling thread (a server's) off the loop's core.
pub fn keep_off(core: usize) {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    // SAFETY: as above
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for c in (0..cores).filter(|c| *c != core) {
            libc::CPU_SET(c, &mut set);
        }
        let _ = libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
    }
}
