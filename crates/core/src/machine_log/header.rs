//! The log's header: which machine, at what rate, with which encoders, and how a
//! drive's own columns map to the log's (`[columns]`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::columns::{self, ColumnSource};
use crate::plant::EncoderLocation;

/// The format's name and version, which a header may state.
pub const FORMAT: &str = "delta-twin machine log 1";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogHeader {
    /// The format and its version (optional; checked when given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub format: Option<String>,
    /// The machine's model file (URDF), relative to the file this header is in.
    pub model: PathBuf,
    /// The drives' sample rate (Hz): every row is one sample.
    pub sample_rate_hz: f64,
    /// The encoders the log carries, by where they sit.
    pub encoders: Vec<EncoderLocation>,
    /// A drive's own column for a canonical one (canonical name = source).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub columns: BTreeMap<String, ColumnSource>,
}

impl LogHeader {
    /// The model's path, against the directory of the file that held this header.
    pub fn model_path(&self, header_file: &Path) -> PathBuf {
        header_file.parent().unwrap_or(Path::new(".")).join(&self.model)
    }

    /// Range checks; returns (key, reason) for the first bad value.
    pub fn validate(&self) -> Result<(), (String, String)> {
        if let Some(f) = self.format.as_ref().filter(|f| f.as_str() != FORMAT) {
            return Err(("format".into(), format!("\"{f}\" is not a format this twin reads (\"{FORMAT}\")")));
        }
        if !(self.sample_rate_hz > 0.0 && self.sample_rate_hz.is_finite() && self.sample_rate_hz <= 1e6) {
            return Err(("sample_rate_hz".into(), format!("{} must be a rate in (0, 1e6] Hz", self.sample_rate_hz)));
        }
        if self.encoders.is_empty() {
            return Err(("encoders".into(), "names no encoder; a log carries \"motor\", \"arm\" or both".into()));
        }
        if self.encoders.len() > 1 && self.encoders[0] == self.encoders[1] {
            return Err(("encoders".into(), "names the same encoder twice".into()));
        }
        let known = columns::all();
        if let Some(k) = self.columns.keys().find(|k| !known.contains(k)) {
            return Err((format!("columns.{k}"), format!("is not a column of the log format; it has {}", known.join(", "))));
        }
        if let Some((k, _)) = self.columns.iter().find(|(_, s)| {
            let (scale, offset) = s.transform();
            !(scale.is_finite() && scale != 0.0 && offset.is_finite())
        }) {
            return Err((format!("columns.{k}"), "needs a finite, non-zero scale and a finite offset".into()));
        }
        Ok(())
    }

    /// The file's column that carries canonical column `name`, and its (scale, offset).
    pub fn source(&self, name: &str) -> (String, (f64, f64)) {
        match self.columns.get(name) {
            Some(s) => (s.column().to_string(), s.transform()),
            None => (name.to_string(), (1.0, 0.0)),
        }
    }
}
