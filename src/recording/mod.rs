//! Rerun recordings of runs (the `rerun` feature): the sink that logs each controller's
//! run, and the layout the recording opens with.

#[cfg(feature = "rerun")]
mod layout;
#[cfg(feature = "rerun")]
mod sink;

#[cfg(feature = "rerun")]
pub use sink::{default_recording, finish, log_lamp, open, GhostMachine, RerunObserver, RerunTarget, VIEWER_INSTALL_HINT};
#[cfg(not(feature = "rerun"))]
mod disabled;
#[cfg(not(feature = "rerun"))]
pub use disabled::{default_recording, finish, log_lamp, open, GhostMachine, RerunObserver, RerunTarget, VIEWER_INSTALL_HINT};
