//! A design file (`delta-twin model new DESIGN.toml`): a Delta's geometry, parts and
//! drivetrain by catalogue name (`robot::design`), read with errors that name the file,
//! the line and the key.

use std::path::Path;

use super::{locate_in, toml_error};
use crate::error::{Error, Result};
use crate::robot::design::{Design, Resolved};

/// A design as read, and checked.
#[derive(Debug, Clone)]
pub struct DesignFile {
    pub design: Design,
    pub resolved: Resolved,
}

impl DesignFile {
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::input_file::read_text_at_most(path, crate::input_file::MAX_DESIGN_BYTES)?;
        Self::from_text(path, &text)
    }

    pub fn from_text(path: &Path, text: &str) -> Result<Self> {
        let de = toml::de::Deserializer::parse(text).map_err(|e| toml_error(path, text, e))?;
        let design: Design = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = e.path().to_string();
            let inner = e.into_inner();
            match toml_error(path, text, inner) {
                Error::Scenario { file, location, key: found, reason } => {
                    Error::Scenario { file, location, key: if key == "." || key.is_empty() { found } else { key }, reason }
                }
                other => other,
            }
        })?;
        let resolved = design.resolve().map_err(|e| {
            locate_in(Error::Scenario { file: path.to_path_buf(), location: String::new(), key: e.key, reason: e.reason }, text)
        })?;
        Ok(DesignFile { design, resolved })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    #[test]
    fn the_shipped_design_writes_the_shipped_urdf() {
        let d = DesignFile::load(&root().join("models/delta.design.toml")).unwrap();
        let text = crate::robot::design::urdf_text(&d.resolved, &d.design.description, "`delta-twin model new` from delta.design.toml");
        let shipped = std::fs::read_to_string(root().join("models/delta.urdf")).unwrap();
        for (k, (a, b)) in text.lines().zip(shipped.lines()).enumerate() {
            assert_eq!(a, b, "line {}", k + 1);
        }
        assert_eq!(text.lines().count(), shipped.lines().count());
    }
}
