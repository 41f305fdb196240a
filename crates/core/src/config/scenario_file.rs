//! A scenario together with its file: the parsed scenario, the file's own TOML table
//! (so that studies can write variants of it back as plain scenarios), and errors
//! located at the key they name.

use std::path::{Path, PathBuf};

use super::scenario::Scenario;
use super::toml_error::{locate_in, toml_error};
use crate::control::Registry;
use crate::error::{Error, Result};

pub struct ScenarioFile {
    pub scenario: Scenario,
    pub document: toml::Table,
    path: PathBuf,
    text: String,
}

impl ScenarioFile {
    pub fn load(path: &Path) -> Result<Self> {
        Self::load_with(path, &Registry::builtin())
    }

    /// With the controller kinds of `registry` (yours beside the built-in ones).
    pub fn load_with(path: &Path, registry: &Registry) -> Result<Self> {
        let scenario = Scenario::load_with(path, registry)?;
        let text = crate::read_text(path)?;
        let document = toml::from_str(&text).map_err(|e| toml_error(path, &text, e))?;
        Ok(ScenarioFile { scenario, document, path: path.into(), text })
    }

    /// A bad value at `key` of this file, with the line and column of the key's value.
    pub fn bad(&self, key: String, reason: String) -> Error {
        self.located(Error::Scenario { file: self.path.clone(), location: String::new(), key, reason })
    }

    /// Adds the location of the key an error names, when it names one in this file.
    pub fn located(&self, e: Error) -> Error {
        locate_in(e, &self.text)
    }

    /// The file's table with `edit` applied and the model (and its calibration) by
    /// absolute path (so the written scenario runs from any folder), as TOML text.
    pub fn variant(&self, model: &Path, edit: impl FnOnce(&mut toml::Table) -> Result<()>) -> Result<String> {
        let mut doc = self.document.clone();
        edit(&mut doc)?;
        let absolute = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf()).display().to_string();
        doc.insert("model".into(), toml::Value::String(absolute(model)));
        if let Some(c) = self.scenario.calibration_path() {
            doc.insert("model_calibration".into(), toml::Value::String(absolute(&c)));
        }
        // the identified machines it names, wherever the variant is written
        let dir = self.scenario.source.parent().unwrap_or(Path::new("."));
        for key in ["machine", "nominal_machine"] {
            if let Some(p) = doc.get(key).and_then(|v| v.as_str()).map(|p| absolute(&dir.join(p))) {
                doc.insert(key.into(), toml::Value::String(p));
            }
        }
        toml::to_string(&doc).map_err(|e| Error::Runtime(e.to_string()))
    }
}
