//! `run --log`: a run written as a machine log (`delta_twin_core::sim::LogRecorder`), one
//! file per controller. The log streams to an anonymous temporary file while the run goes
//! (memory stays flat) and is then written atomically.

use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use super::atomic::write_atomically;
use delta_twin_core::config::Scenario;
use delta_twin_core::plant::DeltaPlant;
use delta_twin_core::sim::{Frame, LogRecorder, Observer};
use delta_twin_core::DeltaModel;
use delta_twin_core::{Error, Result};

/// One controller's log, streamed to an anonymous temporary file until `finish`.
pub struct MachineLogRows(LogRecorder<BufWriter<File>>);

impl MachineLogRows {
    pub fn new(model: &DeltaModel, scenario: &Scenario) -> Result<Self> {
        // the model by its absolute path: the log may be read from anywhere
        let model_path = std::fs::canonicalize(scenario.model_path()).unwrap_or_else(|_| scenario.model_path());
        let file = tempfile::tempfile().map_err(|e| Error::Runtime(format!("log buffer: {e}")))?;
        Ok(MachineLogRows(LogRecorder::new(model, scenario, &model_path.display().to_string(), BufWriter::new(file))))
    }

    /// Writes the log to `dest`, atomically.
    pub fn finish(self, dest: &Path) -> Result<()> {
        let fail = |e: std::io::Error| Error::Write { file: dest.into(), reason: e.to_string() };
        let mut rows = self.0.finish().map_err(fail)?.into_inner().map_err(|e| fail(e.into_error()))?;
        rows.rewind().map_err(fail)?;
        write_atomically(dest, |tmp| {
            let mut out = BufWriter::new(File::create(tmp).map_err(fail)?);
            std::io::copy(&mut rows, &mut out).map_err(fail)?;
            out.flush().map_err(fail)
        })
    }
}

impl Observer for MachineLogRows {
    fn observe(&mut self, model: &DeltaModel, plant: &dyn DeltaPlant, frame: &Frame) {
        self.0.observe(model, plant, frame);
    }
}

/// Where controller `kind`'s log goes: `dest` itself for a single controller, else
/// `dest` with `-kind` before its extension.
pub fn path_for(dest: &Path, kind: &str, controllers: usize) -> PathBuf {
    if controllers <= 1 {
        return dest.to_path_buf();
    }
    let stem = dest.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let name = match dest.extension() {
        Some(e) => format!("{stem}-{kind}.{}", e.to_string_lossy()),
        None => format!("{stem}-{kind}"),
    };
    dest.with_file_name(name)
}
