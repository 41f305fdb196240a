//! The scenario `identify design` writes: the base scenario's machine and controller,
//! the excitation as its trajectory, both encoders fitted (the gear's twist is measured
//! across them), and nothing that is not the experiment (no disturbances, no lamp, no
//! goals or tuning). Its `[uncertainty]` stays: the spread `identify study` draws from.
//! Paths are rewritten relative to where the file is written, so it runs from there. Paths become absolute so the file runs from wherever it is written.

use std::path::Path;

use super::toml_error;
use crate::error::{Error, Result};
use crate::signals::ExcitationSpec;

/// `target` relative to the folder `from` (both made absolute), or `target` absolute
/// where they share no root.
fn relative_to(target: &Path, from: &Path) -> String {
    let (Ok(t), Ok(f)) = (std::fs::canonicalize(target), std::fs::canonicalize(from)) else { return target.display().to_string() };
    let common = t.components().zip(f.components()).take_while(|(a, b)| a == b).count();
    if common == 0 {
        return t.display().to_string();
    }
    let mut rel = std::path::PathBuf::new();
    f.components().skip(common).for_each(|_| rel.push(".."));
    t.components().skip(common).for_each(|c| rel.push(c));
    rel.display().to_string()
}

/// The experiment's scenario text, from the base scenario at `base` and the series
/// `spec`, to be written into the folder `out_dir`.
pub fn excitation_scenario(base: &Path, spec: &ExcitationSpec, out_dir: &Path) -> Result<String> {
    let text = crate::read_text(base)?;
    let mut doc: toml::Table = toml::from_str(&text).map_err(|e| toml_error(base, &text, e))?;
    let dir = base.parent().unwrap_or(Path::new("."));
    let model = doc.get("model").and_then(|v| v.as_str()).map(|m| dir.join(m));
    let model = model.unwrap_or_else(|| crate::model::DeltaModel::default_path_near(dir));
    doc.insert("model".into(), toml::Value::String(relative_to(&model, out_dir)));
    for key in ["model_calibration", "machine", "nominal_machine"] {
        if let Some(p) = doc.get(key).and_then(|v| v.as_str()).map(|p| relative_to(&dir.join(p), out_dir)) {
            doc.insert(key.into(), toml::Value::String(p));
        }
    }
    let name = doc.get("name").and_then(|v| v.as_str()).unwrap_or("scenario").to_string();
    doc.insert("name".into(), toml::Value::String(format!("{name}_excitation")));
    doc.insert(
        "description".into(),
        toml::Value::String("Identification experiment (identify design): a Fourier series, then slow reversals".into()),
    );
    doc.insert("duration_s".into(), toml::Value::Float((spec.duration_s() * 1000.0).ceil() / 1000.0));
    let first = doc.get("compare").and_then(|c| c.as_array()).and_then(|a| a.first().cloned());
    doc.insert("compare".into(), toml::Value::Array(vec![first.unwrap_or(toml::Value::String("pid".into()))]));
    for key in ["disturbances", "lamp", "goals", "tuning", "calibration"] {
        doc.remove(key);
    }
    let mut trajectory = match toml::Value::try_from(spec) {
        Ok(toml::Value::Table(t)) => t,
        _ => return Err(Error::Runtime("the excitation does not serialize".into())),
    };
    trajectory.insert("kind".into(), toml::Value::String("excitation".into()));
    doc.insert("trajectory".into(), toml::Value::Table(trajectory));
    let sensors = doc.entry("sensors").or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let Some(t) = sensors.as_table_mut() {
        t.insert("encoders".into(), toml::Value::Array(vec![toml::Value::String("motor".into()), toml::Value::String("arm".into())]));
    }
    let header = format!(
        "# An identification experiment written by `delta-twin identify design {}`.\n\
         # Run it on the machine (or the twin: `delta-twin run THIS --log LOG.csv`), then `identify LOG.csv --scenario THIS`.\n",
        base.display()
    );
    Ok(format!("{header}{}", toml::to_string(&doc).map_err(|e| Error::Runtime(e.to_string()))?))
}
