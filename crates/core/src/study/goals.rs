//! `[goals]`: the specification a study judges every run against. A key is a metric
//! that `run` reports, as its bare name (every axis or every joint; axis metrics are
//! judged on the physics platform, the truth) or as one flattened column
//! (`x.settling_time_s`, `fk.z.max_error_mm`, `joint2.peak_current_a`).
//!
//! ```toml
//! [goals]
//! recovery_time_s = { max = 0.25 }
//! steady_state_error_mm = { max_abs = 0.1 }
//! min_clearance_mm = { min = 5.0 }
//! ```

use serde::Serialize;
use std::collections::BTreeMap;

pub use crate::config::{Goal, GoalsSection};
use crate::sim::metrics::RunMetrics;

/// A run's metrics as flat columns: `x.*` on the physics (truth), `fk.x.*` on FK of
/// the encoders, `joint1.*`, and the run-wide figures.
pub fn flatten(m: &RunMetrics) -> BTreeMap<String, Option<f64>> {
    let mut out = BTreeMap::new();
    let value = |v: &serde_json::Value| v.as_f64();
    for (prefix, axes) in [("", &m.physics_axes), ("fk.", &m.axes)] {
        for (axis, a) in axes {
            if let serde_json::Value::Object(fields) = serde_json::to_value(a).unwrap_or_default() {
                // `never` says why a null is null; it is no column
                for (k, v) in fields.iter().filter(|(k, _)| k.as_str() != "never") {
                    out.insert(format!("{prefix}{axis}.{k}"), value(v));
                }
            }
            // FK's axes carry the physics RMS beside their own, left out of the JSON when
            // it does not apply: every sample has the column all the same
            if prefix == "fk." {
                out.entry(format!("fk.{axis}.physics_rms_error_mm")).or_insert(None);
            }
        }
    }
    for (i, j) in m.joints.iter().enumerate() {
        if let serde_json::Value::Object(fields) = serde_json::to_value(j).unwrap_or_default() {
            for (k, v) in &fields {
                out.insert(format!("joint{}.{k}", i + 1), value(v));
            }
        }
    }
    out.insert("max_closure_error_mm".into(), m.max_closure_error_mm);
    out.insert("min_clearance_mm".into(), m.min_clearance_mm);
    out
}

/// One goal on one column.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// The column it judges (a bare goal key covers several).
    pub name: String,
    pub column: String,
    pub goal: Goal,
}

/// The columns each goal applies to, or (key, reason) for a goal that names no metric
/// or has no bound. `columns` are the names `flatten` gives.
pub fn checks(goals: &GoalsSection, columns: &[String]) -> Result<Vec<Check>, (String, String)> {
    let mut out = Vec::new();
    for (key, goal) in goals {
        let bounds = [goal.max, goal.min, goal.max_abs];
        if bounds.iter().all(Option::is_none) {
            return Err((key.clone(), "needs at least one of `max`, `min`, `max_abs`".into()));
        }
        if let Some(b) = bounds.iter().flatten().find(|b| !b.is_finite()) {
            return Err((key.clone(), format!("bound {b} must be finite")));
        }
        if goal.max_abs.is_some_and(|b| b < 0.0) {
            return Err((key.clone(), "max_abs must be >= 0".into()));
        }
        let exact = columns.iter().any(|c| c == key);
        let matched: Vec<&String> = if exact {
            columns.iter().filter(|c| *c == key).collect()
        } else {
            // a bare name: the physics axes and the joints, not the FK copies
            columns.iter().filter(|c| !c.starts_with("fk.") && c.split_once('.').is_some_and(|(_, rest)| rest == key)).collect()
        };
        if matched.is_empty() {
            return Err((key.clone(), "is not a metric that `run` reports (see README, \"Studies\")".into()));
        }
        for c in matched {
            let name = c.clone();
            out.push(Check { name, column: c.clone(), goal: goal.clone() });
        }
    }
    Ok(out)
}

/// How far a value is from failing: ≤ 1 passes, > 1 fails, infinite when the metric
/// is missing (never settled, never recovered, not measured).
pub fn violation(goal: &Goal, value: Option<f64>) -> f64 {
    let Some(v) = value.filter(|v| v.is_finite()) else { return f64::INFINITY };
    // how far `small` is from exceeding `large`, as a ratio where one can be taken
    let ratio = |small: f64, large: f64| {
        if large > 0.0 {
            small / large
        } else if small <= large {
            0.0
        } else {
            f64::INFINITY
        }
    };
    [goal.max.map(|m| ratio(v, m)), goal.min.map(|m| ratio(m, v)), goal.max_abs.map(|m| ratio(v.abs(), m))]
        .into_iter()
        .flatten()
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn violations_scale_with_the_bound() {
        let max = Goal { max: Some(0.25), min: None, max_abs: None };
        assert_eq!(violation(&max, Some(0.125)), 0.5);
        assert!(violation(&max, Some(0.3)) > 1.0);
        assert_eq!(violation(&max, None), f64::INFINITY);
        let abs = Goal { max: None, min: None, max_abs: Some(0.1) };
        assert!((violation(&abs, Some(-0.05)) - 0.5).abs() < 1e-15);
        let min = Goal { max: None, min: Some(5.0), max_abs: None };
        assert_eq!(violation(&min, Some(10.0)), 0.5);
        assert!(violation(&min, Some(2.0)) > 1.0);
    }
}
