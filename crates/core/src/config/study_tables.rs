//! The tables a study reads from a scenario file, as plain data: `[uncertainty]`
//! (what to draw) and `[goals]` (what to judge). `run` parses them and leaves them be;
//! `study/` gives them meaning and checks them against the `[plant]` keys and the
//! metrics.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table `{ mean, sd }`, with `clip = [lo, hi]` to truncate it")]
pub struct NormalSpec {
    pub mean: f64,
    pub sd: f64,
    #[serde(default, deserialize_with = "crate::fixed_array::exact_option")]
    pub clip: Option<[f64; 2]>,
}

/// One `[uncertainty]` key's entry as written in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a table with `uniform = [lo, hi]` or `normal = { mean, sd, clip = [lo, hi] }`, and `per_arm = true` to draw each arm on its own (a [plant] key that is not a number, such as `drivetrain`, is not drawn)"
)]
pub struct UncertainKeySpec {
    #[serde(default, deserialize_with = "crate::fixed_array::exact_option")]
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

/// How a tuned parameter is searched: between bounds, evenly in value or in its log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ParamScale {
    #[default]
    Linear,
    Log,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamSpec {
    #[serde(deserialize_with = "crate::fixed_array::exact")]
    pub bounds: [f64; 2],
    #[serde(default)]
    pub scale: ParamScale,
}

/// The cost every candidate is judged by: the ITAE of the work-frame tracking error on
/// the physics (mm·s², summed over the axes) plus weighted penalties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CostSpec {
    pub itae_weight: f64,
    /// Overshoot beyond this limit (% of the step, per axis) costs `overshoot_weight` per %.
    pub overshoot_limit_pct: f64,
    pub overshoot_weight: f64,
    /// Per second of voltage or current saturation, summed over the joints.
    pub saturation_weight: f64,
    /// Per ampere of peak current beyond the motor's continuous rating, per joint.
    pub current_weight: f64,
    /// Per second of recovery after the first disturbance beyond `recovery_limit_s`,
    /// per axis (a run that never recovers pays as if it recovered at the end).
    pub recovery_limit_s: f64,
    pub recovery_weight: f64,
    /// Per volt of RMS change of the voltage command from one control sample to the
    /// next, per joint: the price of gains that turn encoder steps into current steps
    /// the gear has to carry.
    pub chatter_weight: f64,
    /// Per N m of peak gear torque beyond the gearhead's intermittent rating, per joint:
    /// the price of slamming the play, which wears or breaks a real gearhead.
    pub gear_overload_weight: f64,
    /// What a run that did not finish (watchdog, lamp contact) costs, instead of its figures.
    pub failure_penalty: f64,
}

impl Default for CostSpec {
    fn default() -> Self {
        CostSpec {
            itae_weight: 1.0,
            overshoot_limit_pct: 1.0,
            overshoot_weight: 10.0,
            saturation_weight: 0.0,
            current_weight: 0.0,
            recovery_limit_s: 0.0,
            recovery_weight: 100.0,
            chatter_weight: 0.0,
            gear_overload_weight: 0.0,
            failure_penalty: 1.0e6,
        }
    }
}

/// Which figure of a robust set of plants is the cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RobustMeasure {
    #[default]
    Mean,
    /// The mean of the worst 10 % (conditional value at risk).
    Cvar10,
}

/// Solver settings for the search (the finalists are re-run at the scenarios' own).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchPhysics {
    pub substeps: usize,
    pub pgs_iterations: usize,
    /// The substeps at a gear's impact; by default `substeps` (a coarse search is coarse
    /// there too).
    #[serde(default)]
    pub impact_substeps: Option<usize>,
}

impl SearchPhysics {
    /// `physics` with the search's solver.
    pub fn apply(&self, physics: &mut crate::plant::PhysicsConfig) {
        (physics.substeps, physics.pgs_iterations) = (self.substeps, self.pgs_iterations);
        physics.impact_substeps = self.impact_substeps.unwrap_or(self.substeps);
    }
}

/// `[tuning]`: what `tune` may change, how it judges, and on what.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TuningSection {
    /// Scenario files whose costs add, relative to this file (default: this file alone).
    #[serde(default)]
    pub scenarios: Vec<std::path::PathBuf>,
    #[serde(default)]
    pub cost: CostSpec,
    #[serde(default)]
    pub search_physics: Option<SearchPhysics>,
    /// How many of the best candidates are re-run at the scenarios' own physics.
    #[serde(default = "three")]
    pub finalists: usize,
    #[serde(default)]
    pub robust_measure: RobustMeasure,
    /// `[tuning.<controller>]`: the free parameters of each controller, by the names its
    /// kind declares (`delta-twin tune --help` lists them).
    #[serde(flatten)]
    pub controllers: BTreeMap<String, BTreeMap<String, ParamSpec>>,
}

fn three() -> usize {
    3
}
