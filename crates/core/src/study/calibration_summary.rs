//! `calibrate --plants` summarized: the spread over the plants of the validation
//! accuracy, of the accuracy at each pose count and tracker noise, and of each
//! experiment's physics errors with the nominal and the calibrated model.

use serde::Serialize;

use super::calibration::{Accuracy, PlantCalibration};
use super::summary::Stats;

/// The spread of the finite values among `values` (the sweep's `Stats`); None when none is.
fn spread(values: impl Iterator<Item = f64>) -> Option<Stats> {
    Stats::of(&values.filter(|x| x.is_finite()).collect::<Vec<f64>>())
}

/// What `--plants` prints and plots: the spreads over the plants.
#[derive(Debug, Clone, Serialize)]
pub struct StudySummary {
    pub plants: usize,
    pub failed: usize,
    pub before_rms_mm: Option<Stats>,
    pub after_rms_mm: Option<Stats>,
    pub after_within_0_05_mm: usize,
    pub by_poses: Vec<(usize, Option<Stats>)>,
    pub by_tracker_noise_mm: Vec<(f64, Option<Stats>)>,
    pub experiments: Vec<ExperimentSummary>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ExperimentSummary {
    pub experiment: String,
    pub controller: String,
    pub nominal_sse_mm: Option<Stats>,
    pub calibrated_sse_mm: Option<Stats>,
    pub nominal_end_error_mm: Option<Stats>,
    pub calibrated_end_error_mm: Option<Stats>,
    pub nominal_tracking_rms_mm: Option<Stats>,
    pub calibrated_tracking_rms_mm: Option<Stats>,
    pub failed_runs: usize,
}

impl StudySummary {
    /// The spreads over `plants` (failed plants left out and counted).
    pub fn of(plants: &[PlantCalibration]) -> StudySummary {
        let ok: Vec<&PlantCalibration> = plants.iter().filter(|p| p.failure.is_none()).collect();
        let rms = |f: fn(&PlantCalibration) -> Option<Accuracy>| spread(ok.iter().filter_map(|p| f(p).map(|a| a.rms_mm)));
        let first = ok.first();
        let by_poses = first.map_or(Vec::new(), |p| {
            (0..p.by_poses.len()).map(|k| (p.by_poses[k].0, spread(ok.iter().filter_map(|q| q.by_poses[k].1.map(|a| a.rms_mm))))).collect()
        });
        let by_tracker_noise_mm = first.map_or(Vec::new(), |p| {
            (0..p.by_tracker_noise.len())
                .map(|k| (p.by_tracker_noise[k].0, spread(ok.iter().filter_map(|q| q.by_tracker_noise[k].1.map(|a| a.rms_mm)))))
                .collect()
        });
        let experiments = first.map_or(Vec::new(), |p| {
            (0..p.experiments.len())
                .map(|k| {
                    let runs = || ok.iter().map(move |q| &q.experiments[k]);
                    ExperimentSummary {
                        experiment: p.experiments[k].experiment.clone(),
                        controller: p.experiments[k].controller.clone(),
                        nominal_sse_mm: spread(runs().filter_map(|r| r.nominal.sse_mm)),
                        calibrated_sse_mm: spread(runs().filter_map(|r| r.calibrated.sse_mm)),
                        nominal_end_error_mm: spread(runs().filter_map(|r| r.nominal.end_error_mm)),
                        calibrated_end_error_mm: spread(runs().filter_map(|r| r.calibrated.end_error_mm)),
                        nominal_tracking_rms_mm: spread(runs().filter_map(|r| r.nominal.tracking_rms_mm)),
                        calibrated_tracking_rms_mm: spread(runs().filter_map(|r| r.calibrated.tracking_rms_mm)),
                        failed_runs: runs().filter(|r| r.nominal.failure.is_some() || r.calibrated.failure.is_some()).count(),
                    }
                })
                .collect()
        });
        let after = rms(|p| p.after);
        StudySummary {
            plants: plants.len(),
            failed: plants.len() - ok.len(),
            before_rms_mm: rms(|p| p.before),
            after_within_0_05_mm: ok.iter().filter(|p| p.after.is_some_and(|a| a.rms_mm <= 0.05)).count(),
            after_rms_mm: after,
            by_poses,
            by_tracker_noise_mm,
            experiments,
        }
    }
}
