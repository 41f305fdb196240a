//! `calibrate`'s figures: the position error over the workspace before and after, and
//! the identification Jacobian's singular values.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

use super::report::{both, Figure};
use delta_twin_core::study::calibration::ValidationPoint;
use delta_twin_core::Result;

struct ErrorMap<'a> {
    points: &'a [ValidationPoint],
}

/// The colour of an error on a white-to-red scale up to `max`.
fn heat(v: f64, max: f64) -> RGBColor {
    let u = (v / max).clamp(0.0, 1.0);
    RGBColor(255, (255.0 * (1.0 - u)) as u8, (255.0 * (1.0 - u) * 0.6) as u8)
}

impl Figure for ErrorMap<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::result::Result<(), String> {
        let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
        root.fill(&WHITE).map_err(e)?;
        let max = self.points.iter().map(|p| p.before_mm).fold(1e-6, f64::max);
        let span = self.points.iter().flat_map(|p| [p.pose_mm[0].abs(), p.pose_mm[1].abs()]).fold(50.0, f64::max) * 1.15;
        let halves = root.split_evenly((1, 2));
        for (area, (label, after)) in halves.iter().zip([("nominal model (before)", false), ("calibrated model (after)", true)]) {
            let mut chart = ChartBuilder::on(area)
                .caption(format!("position error, {label}: x-y, all heights"), ("sans-serif", 18))
                .margin(15)
                .x_label_area_size(35)
                .y_label_area_size(45)
                .build_cartesian_2d(-span..span, -span..span)
                .map_err(e)?;
            chart.configure_mesh().x_desc("x (mm)").y_desc("y (mm)").draw().map_err(e)?;
            chart
                .draw_series(self.points.iter().map(|p| {
                    let v = if after { p.after_mm } else { p.before_mm };
                    Circle::new((p.pose_mm[0], p.pose_mm[1]), 4 + (10.0 * v / max) as i32, heat(v, max).filled())
                }))
                .map_err(e)?;
            chart.draw_series(self.points.iter().map(|p| Circle::new((p.pose_mm[0], p.pose_mm[1]), 2, BLACK.filled()))).map_err(e)?;
        }
        root.draw(&Text::new(format!("colour and size: error, white 0 to red {max:.3} mm"), (20, 5), ("sans-serif", 14))).map_err(e)?;
        Ok(())
    }
}

pub fn error_map(dir: &Path, points: &[ValidationPoint]) -> Result<()> {
    both(dir, "error_map", (1300, 640), &ErrorMap { points })
}

struct Singular<'a> {
    values: &'a [f64],
}

impl Figure for Singular<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::result::Result<(), String> {
        let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
        root.fill(&WHITE).map_err(e)?;
        let logs: Vec<f64> = self.values.iter().map(|v| v.max(1e-16).log10()).collect();
        let lo = logs.iter().copied().fold(0.0, f64::min) - 0.5;
        let hi = logs.iter().copied().fold(f64::MIN, f64::max) + 0.5;
        let mut chart = ChartBuilder::on(root)
            .caption("singular values of the scaled identification Jacobian (log10)", ("sans-serif", 18))
            .margin(15)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(0.0..(logs.len() as f64 + 1.0), lo..hi)
            .map_err(e)?;
        chart.configure_mesh().x_desc("index").y_desc("log10 σ").draw().map_err(e)?;
        chart
            .draw_series(
                logs.iter()
                    .enumerate()
                    .map(|(k, v)| Rectangle::new([(k as f64 + 0.6, lo), (k as f64 + 1.4, *v)], RGBColor(31, 119, 180).filled())),
            )
            .map_err(e)?;
        // the rank threshold: 1e-6 of the largest
        let cut = logs.first().copied().unwrap_or(0.0) - 6.0;
        chart.draw_series(LineSeries::new([(0.0, cut), (logs.len() as f64 + 1.0, cut)], RED.stroke_width(2))).map_err(e)?;
        Ok(())
    }
}

pub fn singular_values(dir: &Path, values: &[f64]) -> Result<()> {
    both(dir, "singular_values", (900, 480), &Singular { values })
}

/// (x, median, 95th percentile) of one point of a study's curve.
type Quantiles = (f64, f64, f64);

/// `calibrate --plants`: the calibrated model's validation RMS over the plants against
/// the number of poses and against the tracker's noise (median and 95th percentile).
struct Study<'a> {
    summary: &'a delta_twin_core::study::calibration::StudySummary,
}

impl Figure for Study<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::result::Result<(), String> {
        let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
        root.fill(&WHITE).map_err(e)?;
        let halves = root.split_evenly((1, 2));
        let panels: [(&str, Vec<Quantiles>); 2] = [
            ("poses", self.summary.by_poses.iter().filter_map(|(n, s)| s.as_ref().map(|s| (*n as f64, s.p50, s.p95))).collect()),
            (
                "tracker noise, 1σ (mm)",
                self.summary.by_tracker_noise_mm.iter().filter_map(|(n, s)| s.as_ref().map(|s| (*n, s.p50, s.p95))).collect(),
            ),
        ];
        for (area, (label, points)) in halves.iter().zip(panels) {
            let points: Vec<Quantiles> = points.into_iter().filter(|p| p.1.is_finite() && p.2.is_finite()).collect();
            if points.is_empty() {
                continue;
            }
            let (x0, x1) = points.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
            let y1 = points.iter().map(|p| p.2).fold(0.0, f64::max) * 1.15;
            let pad = (x1 - x0).max(1e-3) * 0.05;
            let mut chart = ChartBuilder::on(area)
                .caption(format!("calibrated validation RMS over {} plants", self.summary.plants), ("sans-serif", 18))
                .margin(15)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d((x0 - pad)..(x1 + pad), 0.0..y1)
                .map_err(e)?;
            chart.configure_mesh().x_desc(label).y_desc("validation RMS (mm)").draw().map_err(e)?;
            for (name, pick, colour) in [("median", 1, BLUE), ("95th percentile", 2, RED)] {
                let line: Vec<(f64, f64)> = points.iter().map(|p| (p.0, if pick == 1 { p.1 } else { p.2 })).collect();
                chart
                    .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
                    .map_err(e)?
                    .label(name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
                chart.draw_series(line.iter().map(|p| Circle::new(*p, 4, colour.filled()))).map_err(e)?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .border_style(BLACK)
                .background_style(WHITE)
                .draw()
                .map_err(e)?;
        }
        Ok(())
    }
}

/// Each experiment's controller: the physics error with the nominal and with the
/// calibrated model (median, and the 95th percentile as a bar), on a log scale. The
/// error is the one that experiment is judged by: the end error after a step or a
/// load, the RMS tracking error on a moving reference.
struct Experiments<'a> {
    summary: &'a delta_twin_core::study::calibration::StudySummary,
}

impl Figure for Experiments<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::result::Result<(), String> {
        let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
        root.fill(&WHITE).map_err(e)?;
        let rows: Vec<(String, [(f64, f64); 2])> = self
            .summary
            .experiments
            .iter()
            .filter_map(|x| {
                let (n, c) = match (&x.nominal_tracking_rms_mm, &x.calibrated_tracking_rms_mm) {
                    (Some(n), Some(c)) => (n, c),
                    _ => (x.nominal_end_error_mm.as_ref()?, x.calibrated_end_error_mm.as_ref()?),
                };
                Some((format!("{} {}", x.experiment, x.controller), [(n.p50, n.p95), (c.p50, c.p95)]))
            })
            .collect();
        if rows.is_empty() {
            return Ok(());
        }
        let lo = rows.iter().flat_map(|r| r.1.iter().map(|v| v.0)).filter(|v| *v > 0.0).fold(1.0, f64::min) / 2.0;
        let hi = rows.iter().flat_map(|r| r.1.iter().map(|v| v.1)).fold(0.0, f64::max) * 2.0;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("the paper's experiments on {} plants: physics error, nominal vs calibrated model", self.summary.plants),
                ("sans-serif", 18),
            )
            .margin(15)
            .x_label_area_size(60)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..(rows.len() as f64 - 0.5), (lo..hi).log_scale())
            .map_err(e)?;
        let names: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
        chart
            .configure_mesh()
            .x_labels(rows.len())
            .x_label_formatter(&|x| names.get(x.round() as usize).cloned().unwrap_or_default())
            .y_desc("end error or tracking RMS (mm): median, bar to p95")
            .draw()
            .map_err(e)?;
        for (k, (name, colour)) in [("nominal model", RED), ("calibrated model", BLUE)].into_iter().enumerate() {
            let dx = if k == 0 { -0.12 } else { 0.12 };
            let points: Vec<(f64, f64, f64)> = rows.iter().enumerate().map(|(i, r)| (i as f64 + dx, r.1[k].0, r.1[k].1)).collect();
            chart.draw_series(points.iter().map(|p| PathElement::new(vec![(p.0, p.1), (p.0, p.2)], colour.stroke_width(2)))).map_err(e)?;
            chart
                .draw_series(points.iter().map(|p| Circle::new((p.0, p.1), 5, colour.filled())))
                .map_err(e)?
                .label(name)
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, colour.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .border_style(BLACK)
            .background_style(WHITE)
            .draw()
            .map_err(e)?;
        Ok(())
    }
}

pub fn study(dir: &Path, summary: &delta_twin_core::study::calibration::StudySummary) -> Result<()> {
    both(dir, "study", (1300, 560), &Study { summary })?;
    both(dir, "study_experiments", (1300, 560), &Experiments { summary })
}
