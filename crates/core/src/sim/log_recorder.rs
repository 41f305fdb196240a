//! A run written as a machine log as it goes (`machine_log`): the header, then one row per
//! control sample, into any `Write` (a file for `run --log`, memory for `identify study`).

use std::io::Write;

use super::frame::{Frame, Observer};
use crate::config::Scenario;
use crate::machine_log::LogWriter;
use crate::model::DeltaModel;
use crate::plant::DeltaPlant;

pub struct LogRecorder<W: Write> {
    writer: LogWriter,
    line: String,
    out: W,
    /// The first write that failed; the rest are skipped (a run never stops for its log).
    error: Option<std::io::Error>,
}

impl<W: Write> LogRecorder<W> {
    /// A log of `scenario`'s runs on `model`, its header naming the model as `model_path`.
    pub fn new(model: &DeltaModel, scenario: &Scenario, model_path: &str, mut out: W) -> Self {
        let writer = LogWriter::new(model, &scenario.sensors.fitted());
        let error = out.write_all(writer.header(model_path, scenario.control.rate_hz).as_bytes()).err();
        LogRecorder { writer, line: String::new(), out, error }
    }

    /// The output, or the first error writing it.
    pub fn finish(self) -> std::io::Result<W> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.out),
        }
    }
}

impl<W: Write> Observer for LogRecorder<W> {
    fn observe(&mut self, _: &DeltaModel, _: &dyn DeltaPlant, frame: &Frame) {
        if self.error.is_some() {
            return;
        }
        self.line.clear();
        self.writer.row(&frame.log_row(), &mut self.line);
        self.error = self.out.write_all(self.line.as_bytes()).err();
    }
}
