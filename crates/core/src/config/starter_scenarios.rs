//! The starter scenarios `model new` writes beside a new model: the paper's step, its
//! load disturbance and the cleaning pass, each the shipped scenario made to the new
//! machine's size:
//!
//! - **lengths** (the step's target, the pass's lamp, stand-off, clearance and circle,
//!   the lamp's body) scale with the reach, upper arm plus forearm, against the shipped
//!   1150 mm, so the motions keep their place in the workspace;
//! - **loads** (the joint disturbance torque) scale with the gearhead's continuous
//!   rating, a platform force with that over the reach;
//! - **gains** (PID and the fuzzy PID's output scale) scale so that the loop's stiffness
//!   over the joint's inertia, its natural frequency, stays the shipped one: a gain in
//!   V/rad makes N η K_t / R times itself in N m/rad at the output;
//! - **the step** (the step's and the disturbance's target) is cut further where the
//!   design's shoulders are slower than the shipped machine's: `model new` runs the
//!   starters and shrinks the step until no arm passes 83 % of the design's speed limit
//!   (`step`, 1 where none does);
//! - **the solver** is the one the search picked for this model (`study::solver_search`).
//!
//! Paths name the new model relative to where the scenarios are written.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::plant::PhysicsConfig;

/// The templates, as shipped.
pub const STARTERS: [(&str, &str); 3] = [
    ("step", include_str!("../../../../scenarios/paper_step.toml")),
    ("disturbance", include_str!("../../../../scenarios/paper_disturbance.toml")),
    ("cleaning_pass", include_str!("../../../../scenarios/cleaning_pass.toml")),
];

/// How the shipped machine's scenarios become the new one's.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct StarterScale {
    pub length: f64,
    pub torque: f64,
    pub gains: f64,
    /// The step's target beyond `length` (1 unless the design's speed limit cuts it).
    pub step: f64,
}

fn scale_number(v: &mut toml::Value, by: f64) {
    match v {
        toml::Value::Float(f) => *f *= by,
        toml::Value::Integer(i) => *v = toml::Value::Float(*i as f64 * by),
        toml::Value::Array(a) => a.iter_mut().for_each(|x| scale_number(x, by)),
        _ => {}
    }
}

fn scale_keys(table: Option<&mut toml::Value>, keys: &[&str], by: f64) {
    if let Some(t) = table.and_then(|t| t.as_table_mut()) {
        for k in keys {
            if let Some(v) = t.get_mut(*k) {
                scale_number(v, by);
            }
        }
    }
}

/// The starter `kind` (one of [`STARTERS`]) for a model at `model_path` (as the
/// scenario names it), scaled by `scale`, on the solver `physics`.
pub fn starter_scenario(kind: &str, model_path: &str, model_name: &str, scale: StarterScale, physics: &PhysicsConfig) -> Result<String> {
    let (_, text) = STARTERS.iter().find(|(k, _)| *k == kind).ok_or_else(|| Error::Runtime(format!("no starter scenario `{kind}`")))?;
    let mut doc: toml::Table = toml::from_str(text).map_err(|e| Error::Runtime(format!("the {kind} template: {e}")))?;
    doc.insert("model".into(), toml::Value::String(model_path.into()));
    doc.insert("name".into(), toml::Value::String(format!("{model_name}_{kind}")));
    scale_keys(
        doc.get_mut("trajectory"),
        &["target_mm", "lamp_mm", "standoff_mm", "clearance_above_mm", "radius_mm", "amplitude_mm"],
        scale.length,
    );
    if scale.step != 1.0 {
        scale_keys(doc.get_mut("trajectory"), &["target_mm"], scale.step);
    }
    scale_keys(doc.get_mut("lamp"), &["centre_mm", "radius_mm", "height_mm"], scale.length);
    if let Some(c) = doc.get_mut("controller").and_then(|c| c.as_table_mut()) {
        scale_keys(c.get_mut("pid"), &["kp", "ki", "kd"], scale.gains);
        scale_keys(c.get_mut("fuzzy_pid"), &["kp", "ki", "kd"], scale.gains);
        scale_keys(c.get_mut("fuzzy"), &["output_scale"], scale.gains);
    }
    if let Some(ds) = doc.get_mut("disturbances").and_then(|d| d.as_array_mut()) {
        for d in ds {
            scale_keys(Some(d), &["torque_nm"], scale.torque);
            scale_keys(Some(d), &["force_n"], scale.torque / scale.length);
        }
    }
    // the searched keys; the rest of [physics] stays at its defaults
    let table = doc.entry("physics").or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let Some(t) = table.as_table_mut() {
        t.insert("dt_s".into(), toml::Value::Float(physics.dt_s));
        t.insert("substeps".into(), toml::Value::Integer(physics.substeps as i64));
        t.insert("pgs_iterations".into(), toml::Value::Integer(physics.pgs_iterations as i64));
    }
    let description = doc.get("description").and_then(|d| d.as_str()).unwrap_or_default().to_string();
    let header = format!(
        "# The shipped {kind} scenario made to {model_name} by `delta-twin model new`: lengths x{:.4}, loads x{:.4}, gains x{:.4},\n\
         # on the solver setting the search picked for this model (docs/your-own-delta.md).\n{}# {description}\n",
        scale.length,
        scale.torque,
        scale.gains,
        if scale.step != 1.0 && doc.get("trajectory").and_then(|t| t.get("target_mm")).is_some() {
            format!("# The step's target is cut a further x{:.4}, so that no arm passes 83 % of the design's speed limit.\n", scale.step)
        } else {
            String::new()
        }
    );
    Ok(format!("{header}{}", toml::to_string(&doc).map_err(|e| Error::Runtime(e.to_string()))?))
}
