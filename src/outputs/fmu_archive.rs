//! The `.fmu` archive (FMI 2.0, section 2.3): `modelDescription.xml`, the FMU crate's
//! shared library in `binaries/linux64/`, and `resources/` with the URDF and the plant
//! settings it runs.

use std::io::Write;
use std::path::{Path, PathBuf};

use delta_twin_core::fmi::{model_description, resources, MODEL_IDENTIFIER, PLATFORM, VARIABLES};
use delta_twin_core::plant::PlantSettings;
use delta_twin_core::{Error, Result};

/// The FMU crate's library, built by `cargo build --release -p delta-twin-fmu`, beside
/// this binary.
pub fn default_library() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let lib = exe.parent()?.join(format!("lib{MODEL_IDENTIFIER}.so"));
    lib.is_file().then_some(lib)
}

/// What was packed, for the command's report.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FmuSummary {
    pub fmu: PathBuf,
    pub fmi_version: &'static str,
    pub model_identifier: &'static str,
    pub platform: &'static str,
    pub physics_dt_s: f64,
    pub variables: usize,
    pub bytes: u64,
}

/// Writes the archive to `out` (atomically: a failed export leaves an older one alone).
pub fn write_fmu(model: &Path, calibration: Option<&Path>, settings: &PlantSettings, library: &Path, out: &Path) -> Result<FmuSummary> {
    let mut files: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), model_description(settings).into_bytes()),
        (
            format!("binaries/{PLATFORM}/{MODEL_IDENTIFIER}.so"),
            std::fs::read(library).map_err(|e| Error::Read { file: library.to_path_buf(), reason: e.to_string() })?,
        ),
    ];
    files.extend(resources(model, calibration, settings)?.into_iter().map(|(name, bytes)| (format!("resources/{name}"), bytes)));
    crate::outputs::atomic::write_atomically(out, |tmp| {
        let fail = |e: &dyn std::fmt::Display| Error::Write { file: out.to_path_buf(), reason: e.to_string() };
        let file = std::fs::File::create(tmp).map_err(|e| fail(&e))?;
        let mut zip = zip::ZipWriter::new(file);
        let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated).unix_permissions(0o644);
        for (name, bytes) in &files {
            zip.start_file(name.as_str(), options).map_err(|e| fail(&e))?;
            zip.write_all(bytes).map_err(|e| fail(&e))?;
        }
        zip.finish().map_err(|e| fail(&e))?;
        Ok(())
    })?;
    let variables = VARIABLES.len();
    Ok(FmuSummary {
        fmu: out.to_path_buf(),
        fmi_version: "2.0",
        model_identifier: MODEL_IDENTIFIER,
        platform: PLATFORM,
        physics_dt_s: settings.physics.dt_s,
        variables,
        bytes: std::fs::metadata(out).map(|m| m.len()).unwrap_or(0),
    })
}
