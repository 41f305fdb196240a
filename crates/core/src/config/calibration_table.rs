//! `[calibration]`: a measurement campaign on the twin and the parameters it identifies
//! (`delta-twin calibrate`, `study/calibration.rs`). The true machine is the file's
//! `[plant]`; the controller's side keeps the nominal model while it measures.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PoseSelection {
    /// Greedy D-optimal: each next pose the one that most raises log det(JᵀJ) of the
    /// scaled identification Jacobian, from the candidate grid.
    #[default]
    DOptimal,
    /// Drawn at random from the grid (seeded): the baseline D-optimal is judged against.
    Random,
}

/// Where the candidate poses lie: a grid in the work frame, kept where reachable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoseGrid {
    /// Half-width of the grid in x and y (mm).
    pub half_width_mm: f64,
    /// Lowest and highest z (mm, work frame: 0 is home, z up).
    #[serde(deserialize_with = "crate::fixed_array::exact")]
    pub z_mm: [f64; 2],
    pub step_mm: f64,
}

impl Default for PoseGrid {
    fn default() -> Self {
        PoseGrid { half_width_mm: 200.0, z_mm: [-150.0, 50.0], step_mm: 50.0 }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrationSection {
    /// Poses measured for the identification.
    pub poses: usize,
    pub pose_selection: PoseSelection,
    /// Or the poses themselves (work frame, mm); then `poses` and `pose_selection` are unused.
    #[serde(default, deserialize_with = "crate::fixed_array::exact_list_option")]
    pub poses_mm: Option<Vec<[f64; 3]>>,
    /// Poses measured to judge the result, never used to identify it.
    pub validation_poses: usize,
    /// The laser tracker's noise, 1σ per axis (mm). Its registration to the base frame
    /// is taken as exact (a registered tracker's frame error is a separate campaign).
    pub tracker_noise_mm: f64,
    pub seed: u64,
    /// The parameters to identify: `[plant]` keys (all three arms) or `key[i]` (arm i).
    pub parameters: Vec<String>,
    pub grid: PoseGrid,
    /// Each pose: reached in `move_s`, then held `dwell_s` and measured at its end.
    pub move_s: f64,
    pub dwell_s: f64,
    /// What `calibrate --plants` adds on each plant.
    pub study: CalibrationStudy,
}

/// `[calibration.study]`: for `calibrate --plants`, the same campaign identified again
/// from its first `poses` and read by trackers of other noise, and scenarios (the
/// paper's experiments) run on each plant with the nominal and the calibrated model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrationStudy {
    pub poses: Vec<usize>,
    pub tracker_noise_mm: Vec<f64>,
    /// Scenario files (relative to this file), run on each plant's machine: its
    /// `[plant]` and `[sensors]` replace theirs.
    pub experiments: Vec<std::path::PathBuf>,
}

/// The keys `calibrate` can identify: the geometric errors and the homing offsets.
pub const CALIBRATION_KEYS: [&str; 9] = [
    "upper_arm_length_error_mm",
    "rod_a_length_error_mm",
    "rod_b_length_error_mm",
    "shoulder_radius_error_mm",
    "shoulder_angle_error_deg",
    "shoulder_height_error_mm",
    "shoulder_tilt_error_deg",
    "platform_joint_radius_error_mm",
    "encoder_offset_counts",
];

impl Default for CalibrationSection {
    fn default() -> Self {
        CalibrationSection {
            poses: 30,
            pose_selection: PoseSelection::DOptimal,
            poses_mm: None,
            validation_poses: 40,
            tracker_noise_mm: 0.01,
            seed: 1,
            parameters: CALIBRATION_KEYS.iter().map(|k| k.to_string()).collect(),
            grid: PoseGrid::default(),
            move_s: 0.4,
            dwell_s: 0.6,
            study: CalibrationStudy::default(),
        }
    }
}
