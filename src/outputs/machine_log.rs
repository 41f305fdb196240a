//! `run --log`: a run written as a machine log (`delta_twin_core::machine_log`), one
//! file per controller. Rows stream to an anonymous temporary file while the run goes
//! (memory stays flat); the header and the rows are then written atomically.

use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use super::atomic::write_atomically;
use delta_twin_core::config::Scenario;
use delta_twin_core::machine_log::LogWriter;
use delta_twin_core::plant::DeltaPlant;
use delta_twin_core::sim::{Frame, Observer};
use delta_twin_core::DeltaModel;
use delta_twin_core::{Error, Result};

pub struct MachineLogRows {
    writer: LogWriter,
    header: String,
    line: String,
    out: BufWriter<File>,
    error: Option<std::io::Error>,
}

impl MachineLogRows {
    pub fn new(model: &DeltaModel, scenario: &Scenario) -> Result<Self> {
        let writer = LogWriter::new(model, &scenario.sensors.fitted());
        // the model by its absolute path: the log may be read from anywhere
        let model_path = std::fs::canonicalize(scenario.model_path()).unwrap_or_else(|_| scenario.model_path());
        let header = writer.header(&model_path.display().to_string(), scenario.control.rate_hz);
        let file = tempfile::tempfile().map_err(|e| Error::Runtime(format!("log buffer: {e}")))?;
        Ok(MachineLogRows { writer, header, line: String::new(), out: BufWriter::new(file), error: None })
    }

    /// Writes the header and the rows to `dest`, atomically.
    pub fn finish(self, dest: &Path) -> Result<()> {
        let fail = |e: std::io::Error| Error::Write { file: dest.into(), reason: e.to_string() };
        if let Some(e) = self.error {
            return Err(fail(e));
        }
        let mut rows = self.out.into_inner().map_err(|e| fail(e.into_error()))?;
        rows.rewind().map_err(fail)?;
        write_atomically(dest, |tmp| {
            let mut out = BufWriter::new(File::create(tmp).map_err(fail)?);
            out.write_all(self.header.as_bytes()).map_err(fail)?;
            std::io::copy(&mut rows, &mut out).map_err(fail)?;
            out.flush().map_err(fail)
        })
    }
}

impl Observer for MachineLogRows {
    fn observe(&mut self, _: &DeltaModel, _: &dyn DeltaPlant, frame: &Frame) {
        if self.error.is_some() {
            return;
        }
        self.line.clear();
        self.writer.row(&frame.log_row(), &mut self.line);
        self.error = self.out.write_all(self.line.as_bytes()).err();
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
