//! The log's columns, by canonical name: one per quantity and axis (`current_a_2`), the
//! unit in the name. A sidecar's `[columns]` maps a canonical name to the file's own
//! column with a scale and an offset: value = raw × scale + offset.

use serde::{Deserialize, Serialize};

/// The time column (s).
pub const TIME: &str = "t_s";
/// The nozzle valve (0 closed, 1 open).
pub const JET: &str = "jet";

/// Per-axis quantities: `{stem}_{1,2,3}`.
pub const MOTOR_COUNTS: &str = "motor_counts";
pub const MOTOR_RAD: &str = "motor_rad";
pub const ARM_COUNTS: &str = "arm_counts";
pub const ARM_RAD: &str = "arm_rad";
pub const CURRENT: &str = "current_a";
pub const VOLTAGE: &str = "voltage_v";
pub const REFERENCE: &str = "reference_rad";
pub const REFERENCE_RATE: &str = "reference_rate_rad_s";
pub const REFERENCE_ACCELERATION: &str = "reference_acc_rad_s2";
pub const PER_AXIS: [&str; 9] =
    [MOTOR_COUNTS, MOTOR_RAD, ARM_COUNTS, ARM_RAD, CURRENT, VOLTAGE, REFERENCE, REFERENCE_RATE, REFERENCE_ACCELERATION];

/// The work-frame reference: position (m), velocity (m/s), acceleration (m/s²).
pub const WORK_REFERENCE: [[&str; 3]; 3] = [
    ["reference_x_m", "reference_y_m", "reference_z_m"],
    ["reference_velocity_x_m_s", "reference_velocity_y_m_s", "reference_velocity_z_m_s"],
    ["reference_acceleration_x_m_s2", "reference_acceleration_y_m_s2", "reference_acceleration_z_m_s2"],
];

/// What the arm's absolute encoder reports: a single turn, 0 ≤ counts < counts per rev,
/// the zero at θ = 0 (an arm above the base plane reads just under a full turn).
pub const ARM_COUNTS_RANGE_NOTE: &str = "an absolute single-turn count, 0 <= counts < counts_per_rev";

/// The three columns of a per-axis stem.
pub fn axes(stem: &str) -> [String; 3] {
    [1, 2, 3].map(|i| format!("{stem}_{i}"))
}

/// Every canonical column name.
pub fn all() -> Vec<String> {
    let mut names = vec![TIME.to_string(), JET.to_string()];
    names.extend(PER_AXIS.iter().flat_map(|s| axes(s)));
    names.extend(WORK_REFERENCE.iter().flatten().map(|s| s.to_string()));
    names
}

/// Where a canonical column comes from in a drive's export.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ColumnSource {
    /// The file's column of that name, as it is.
    Named(String),
    /// The file's column, scaled and offset: a position in degrees reads with
    /// `scale = 0.017453292519943295`, a time in ms with `scale = 0.001`.
    Scaled {
        column: String,
        #[serde(default = "one")]
        scale: f64,
        #[serde(default)]
        offset: f64,
    },
}

fn one() -> f64 {
    1.0
}

impl ColumnSource {
    pub fn column(&self) -> &str {
        match self {
            ColumnSource::Named(c) | ColumnSource::Scaled { column: c, .. } => c,
        }
    }

    /// (scale, offset).
    pub fn transform(&self) -> (f64, f64) {
        match self {
            ColumnSource::Named(_) => (1.0, 0.0),
            ColumnSource::Scaled { scale, offset, .. } => (*scale, *offset),
        }
    }
}
