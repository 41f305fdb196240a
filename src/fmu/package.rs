//! The `.fmu` archive (FMI 2.0, section 2.3): `modelDescription.xml` written from the
//! one variable table, the shared library in `binaries/linux64/`, and `resources/`
//! with the URDF and the plant settings it runs.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::instance::{LOG_CALLS, LOG_ERROR};
use super::runtime::{MODEL_FILE, PLANT_FILE};
use super::variables::{guid, Causality, Kind, UNITS, VARIABLES};
use crate::error::{Error, Result};
use crate::sim::PlantSettings;

/// The model identifier: the library's file name in the archive and in the XML.
pub const MODEL_IDENTIFIER: &str = "delta_twin";
/// FMI 2.0's platform folder for 64-bit Linux.
pub const PLATFORM: &str = "linux64";

/// The cdylib built with the running binary: `cargo build` leaves it beside the
/// binary and in `deps/`, `cargo test` only in `deps/`; the newest copy wins.
pub fn default_library() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let dir = exe.parent()?;
    let candidates = [dir.join("libdelta_twin.so"), dir.join("deps").join("libdelta_twin.so")];
    candidates.into_iter().filter_map(|p| Some((std::fs::metadata(&p).ok()?.modified().ok()?, p))).max().map(|(_, p)| p)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// `modelDescription.xml`: every row of `VARIABLES`, its units, the outputs as the
/// model structure, and the co-simulation capabilities of the session.
pub fn model_description(settings: &PlantSettings) -> String {
    let dt = settings.physics.dt_s;
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="delta_twin" guid="{}" description="{}" version="{}" generationTool="delta-twin {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        guid(),
        escape("Three-arm Delta cleaning robot: rapier rigid-body physics with closed parallelogram loops, DC motors with current-limited drives, encoders. Inputs are held over each communication step, a whole multiple of the physics step."),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#
    );
    x.push_str("  <UnitDefinitions>\n");
    for (name, factor, [kg, m, s, a, rad]) in UNITS {
        let mut base = String::new();
        for (k, e) in [("kg", kg), ("m", m), ("s", s), ("A", a), ("rad", rad)] {
            if *e != 0 {
                let _ = write!(base, r#" {k}="{e}""#);
            }
        }
        if *factor != 1.0 {
            let _ = write!(base, r#" factor="{factor:e}""#);
        }
        let _ = writeln!(x, r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#, escape(name));
    }
    x.push_str("  </UnitDefinitions>\n");
    let _ = writeln!(
        x,
        r#"  <LogCategories>
    <Category name="{LOG_ERROR}" description="The reason of every error status: refused steps, watchdog stops, bad resources or parameters"/>
    <Category name="{LOG_CALLS}" description="Every FMI call"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="5" stepSize="{dt}"/>
  <ModelVariables>"#
    );
    for (vr, v) in VARIABLES.iter().enumerate() {
        let (causality, variability, initial) = match (v.causality, v.kind) {
            (Causality::Input, _) => ("input", "continuous", None),
            (Causality::Output, Kind::Real) => ("output", "continuous", Some("calculated")),
            (Causality::Output, _) => ("output", "discrete", Some("calculated")),
            (Causality::Parameter, _) => ("parameter", "fixed", Some("exact")),
        };
        let initial = initial.map(|i| format!(r#" initial="{i}""#)).unwrap_or_default();
        let _ = writeln!(x, r#"    <!-- {} -->"#, vr + 1);
        let _ = writeln!(x, r#"    <ScalarVariable name="{}" valueReference="{vr}" description="{}" causality="{causality}" variability="{variability}"{initial}>"#, v.name, escape(v.description));
        let start = match (v.causality, v.kind) {
            (Causality::Output, _) => String::new(),
            (_, Kind::Boolean) => format!(r#" start="{}""#, v.start != 0.0),
            (_, Kind::Integer) => format!(r#" start="{}""#, v.start as i32),
            (_, Kind::Real) => format!(r#" start="{}""#, v.start),
        };
        let unit = if v.unit.is_empty() { String::new() } else { format!(r#" unit="{}""#, escape(v.unit)) };
        let _ = writeln!(x, r#"      <{:?}{start}{unit}/>"#, v.kind);
        x.push_str("    </ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let outputs: Vec<usize> = VARIABLES.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output).map(|(i, _)| i + 1).collect();
    for list in ["Outputs", "InitialUnknowns"] {
        let _ = writeln!(x, "    <{list}>");
        for index in &outputs {
            let _ = writeln!(x, r#"      <Unknown index="{index}"/>"#);
        }
        let _ = writeln!(x, "    </{list}>");
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// The library without its DWARF (the release profile keeps line tables for perf,
/// 300 MB of them; the code is 6 MB), by binutils' `strip` where it is installed.
fn library_without_debug_info(library: &Path) -> Option<Vec<u8>> {
    let tmp = tempfile::NamedTempFile::new().ok()?;
    let ok = std::process::Command::new("strip").arg("--strip-debug").arg("-o").arg(tmp.path()).arg(library).stderr(std::process::Stdio::null()).status().ok()?.success();
    if ok { std::fs::read(tmp.path()).ok() } else { None }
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

fn read(p: &Path) -> Result<Vec<u8>> {
    std::fs::read(p).map_err(|e| Error::Read { file: p.to_path_buf(), reason: e.to_string() })
}

/// The files of `resources/` (name inside it, bytes): the model and the plant it runs.
pub fn resources(model: &Path, settings: &PlantSettings) -> Result<Vec<(String, Vec<u8>)>> {
    let plant = toml::to_string(settings).map_err(|e| Error::Runtime(format!("{PLANT_FILE}: {e}")))?;
    Ok(vec![
        (MODEL_FILE.into(), read(model)?),
        (PLANT_FILE.into(), format!("# the plant this FMU runs; FMU parameters apply on top (keys as in a scenario)\n{plant}").into_bytes()),
    ])
}

/// Writes the archive to `out` (atomically: a failed export leaves an older one alone).
pub fn write_fmu(model: &Path, settings: &PlantSettings, library: &Path, out: &Path) -> Result<FmuSummary> {
    let mut files: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), model_description(settings).into_bytes()),
        (format!("binaries/{PLATFORM}/{MODEL_IDENTIFIER}.so"), library_without_debug_info(library).map_or_else(|| read(library), Ok)?),
    ];
    files.extend(resources(model, settings)?.into_iter().map(|(name, bytes)| (format!("resources/{name}"), bytes)));
    crate::telemetry::atomic::write_atomically(out, |tmp| {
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
