//! The tables a study reads from a scenario file, as plain data: `[uncertainty]`
//! (what to draw) and `[goals]` (what to judge). `run` parses them and leaves them be;
//! `study/` gives them meaning and checks them against the `[plant]` keys and the
//! metrics.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalSpec {
    pub mean: f64,
    pub sd: f64,
    #[serde(default)]
    pub clip: Option<[f64; 2]>,
}

/// One `[uncertainty]` key's entry as written in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertainKeySpec {
    #[serde(default)]
    pub uniform: Option<[f64; 2]>,
    #[serde(default)]
    pub normal: Option<NormalSpec>,
    /// Draw each arm on its own (only for keys that take one value per arm).
    #[serde(default)]
    pub per_arm: bool,
}

pub type UncertaintySection = BTreeMap<String, UncertainKeySpec>;

/// A bound on one metric.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    #[serde(default)]
    pub max: Option<f64>,
    #[serde(default)]
    pub min: Option<f64>,
    #[serde(default)]
    pub max_abs: Option<f64>,
}

pub type GoalsSection = BTreeMap<String, Goal>;
