//! Without the `rerun` feature the tool records nothing, and asking for a recording is
//! bad input that says how to get the feature.

use std::path::{Path, PathBuf};

use delta_twin_core::plant::{DeltaPlant, LampSpec};
use delta_twin_core::sim::{Frame, Observer};
use delta_twin_core::{DeltaModel, Error, Result};

/// Where a recording would go.
#[derive(Debug, Clone, PartialEq)]
pub enum RerunTarget {
    Save(PathBuf),
    Spawn,
    Connect(Option<String>),
}

pub const VIEWER_INSTALL_HINT: &str =
    "this delta-twin was built without the `rerun` feature; rebuild it with `cargo build --release --features rerun`";

/// Never made: `open` refuses.
pub enum Recording {}

pub fn open(_: &RerunTarget, _: &str, _: &[&str]) -> Result<Recording> {
    Err(Error::Input(format!("a Rerun recording was asked for, but {VIEWER_INSTALL_HINT}")))
}

pub fn log_lamp(rec: &Recording, _: &DeltaModel, _: &LampSpec) -> Result<()> {
    match *rec {}
}

pub fn finish(rec: Recording, _: &RerunTarget) -> Result<()> {
    match rec {}
}

/// Never made either: it would need a recording.
pub enum RerunObserver {}

impl RerunObserver {
    pub fn new(rec: &Recording, _: &str, _: f64, _: f64, _: f64) -> Self {
        match *rec {}
    }

    pub fn flush(&mut self) {
        match *self {}
    }

    pub fn observe_served(&mut self, _: &DeltaModel, _: &delta_twin_core::sim::MachineState) {
        match *self {}
    }

    pub fn error(&self) -> Option<&str> {
        match *self {}
    }
}

impl Observer for RerunObserver {
    fn observe(&mut self, _: &DeltaModel, _: &dyn DeltaPlant, _: &Frame) {
        match *self {}
    }
}

pub fn default_recording(scenario_name: &str) -> PathBuf {
    Path::new("out").join(format!("{scenario_name}.rrd"))
}

/// Never made either.
pub enum GhostMachine {}

impl GhostMachine {
    pub fn new(rec: &Recording, _: &str, _: f64, _: f64) -> Self {
        match *rec {}
    }

    pub fn observe(&mut self, _: &DeltaModel, _: f64, _: &[f64; 3]) {
        match *self {}
    }

    pub fn error(&self) -> Option<&str> {
        match *self {}
    }
}
