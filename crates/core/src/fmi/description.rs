//! The FMU's description and resources: `modelDescription.xml` written from the one
//! variable table, and the files of `resources/` (the model and the plant it runs).
//! The C API (crates/fmu) and the archive (`delta-twin export fmu`) both use these.

use std::fmt::Write as _;
use std::path::Path;

use super::parameters::{CALIBRATION_FILE, MODEL_FILE, PLANT_FILE};
use super::variables::{guid, Causality, Kind, UNITS, VARIABLES};
use crate::error::{Error, Result};
use crate::plant::PlantSettings;

/// The model identifier: the library's file name in the archive and in the XML.
pub const MODEL_IDENTIFIER: &str = "delta_twin";
/// FMI 2.0's platform folder for 64-bit Linux.
pub const PLATFORM: &str = "linux64";
/// The log categories the instance reports under.
pub const LOG_ERROR: &str = "logStatusError";
pub const LOG_CALLS: &str = "logCalls";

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
        let _ = writeln!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{vr}" description="{}" causality="{causality}" variability="{variability}"{initial}>"#,
            v.name,
            escape(v.description)
        );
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

fn read(p: &Path) -> Result<Vec<u8>> {
    crate::read_bytes(p)
}

/// The files of `resources/` (name inside it, bytes): the model, the calibration its
/// FK outputs use (if any), and the plant it runs.
pub fn resources(model: &Path, calibration: Option<&Path>, settings: &PlantSettings) -> Result<Vec<(String, Vec<u8>)>> {
    let plant = toml::to_string(settings).map_err(|e| Error::Runtime(format!("{PLANT_FILE}: {e}")))?;
    let calibration = calibration.map(|c| read(c).map(|bytes| (CALIBRATION_FILE.to_string(), bytes))).transpose()?;
    Ok(calibration
        .into_iter()
        .chain([
            (MODEL_FILE.into(), read(model)?),
            (
                PLANT_FILE.into(),
                format!("# the plant this FMU runs; FMU parameters apply on top (keys as in a scenario)\n{plant}").into_bytes(),
            ),
        ])
        .collect())
}
