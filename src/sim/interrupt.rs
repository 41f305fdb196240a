//! A user's interrupt (SIGINT, SIGTERM) as a request to stop at the next control
//! sample, so that a run ends the way a watchdog stop does: outputs finished, results
//! printed. A second signal of either kind exits at once. signal-hook sets the flags
//! from the handler (async-signal-safe); the loops only read them.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static SIGNAL: AtomicUsize = AtomicUsize::new(0);

/// A stop the user asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    Interrupt,
    Terminate,
}

impl Signal {
    /// The shell convention: 128 + the signal number.
    pub fn exit_code(self) -> i32 {
        match self {
            Signal::Interrupt => 130,
            Signal::Terminate => 143,
        }
    }
}

/// Installs the handlers (once, from the binary; a library user may keep its own).
pub fn install() -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    for (sig, code) in [(SIGINT, 130), (SIGTERM, 143)] {
        // registered first, so it sees the flag as it was before this signal set it
        signal_hook::flag::register_conditional_shutdown(sig, code, &REQUESTED)?;
        signal_hook::flag::register_usize(sig, &SIGNAL, sig as usize)?;
        signal_hook::flag::register(sig, &REQUESTED)?;
    }
    Ok(())
}

/// The stop asked for so far, if any.
pub fn requested() -> Option<Signal> {
    if !REQUESTED.load(Ordering::Relaxed) {
        return None;
    }
    Some(if SIGNAL.load(Ordering::Relaxed) == signal_hook::consts::SIGTERM as usize { Signal::Terminate } else { Signal::Interrupt })
}

/// The message a run stopped by the user carries in its `aborted` field.
pub fn message(t_s: f64) -> String {
    format!("interrupted by the user at t = {t_s:.3} s")
}
