//! An excitation experiment for identification: a periodic Fourier series of the
//! platform's position, then slow reversals.
//!
//! The Fourier part follows J. Swevers, C. Ganseman, D. B. Tükel, J. De Schutter and
//! H. Van Brussel, "Optimal robot excitation and identification", IEEE Trans. Robotics
//! and Automation 13(5), 1997: a finite sum of harmonics of one base frequency, so the
//! data are periodic (periods average the noise, and the derivatives follow exactly from
//! the coefficients), with coefficients chosen to make the regressor well conditioned
//! (`study::identify`). The harmonics are of the platform position, not of the joint
//! angles as on a serial arm: a parallel robot's workspace is the place to stay inside,
//! and the joint motion follows through IK. A min-jerk window fades the sum in and out,
//! so the experiment starts and ends at rest at home.
//!
//! The reversals then move the platform slowly along z, x and y and back, dwelling at
//! each end: at these rates the joints cross zero speed slowly, so the shoulders' static
//! friction and Stribeck dip show, which fast harmonics never dwell on.
//!
//! The sweeps last make the same strokes, longer, at a few faster speeds. A Fourier
//! series' joint speed spends most of its time near its peaks, so its |θ̇| is nearly
//! proportional to sgn θ̇ and the viscous and Coulomb levels trade against each other
//! (correlation −0.9 on the 32-period series); strokes at speeds well above the
//! Stribeck velocity and well below the series' peaks pin the Coulomb level, as the
//! constant-speed friction maps of B. Armstrong-Hélouvry ("Control of machines with
//! friction", Kluwer 1991, ch. 3) do.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::profile::min_jerk;
use super::trajectory::ReferenceSample;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExcitationSpec {
    /// The series' base frequency (Hz): one period is 1 / f.
    pub base_frequency_hz: f64,
    /// Whole periods of the series.
    pub periods: u32,
    /// Harmonic l's sine and cosine amplitudes per axis (mm), l = 1, 2, …: the
    /// position is Σ a_l sin(lωt) + b_l (1 − cos(lωt)), which starts at home.
    #[serde(deserialize_with = "crate::fixed_array::exact_list")]
    pub sine_mm: Vec<[f64; 3]>,
    #[serde(deserialize_with = "crate::fixed_array::exact_list")]
    pub cosine_mm: Vec<[f64; 3]>,
    /// The fade-in and fade-out windows (s).
    pub fade_s: f64,
    /// The reversals' stroke from home (mm) and their peak speed (mm/s).
    pub reversal_mm: f64,
    pub reversal_speed_mm_s: f64,
    /// The rest at each end of a stroke (s).
    pub dwell_s: f64,
    /// The sweeps' stroke from home (mm) and their peak speeds (mm/s), one round of
    /// strokes along z, x and y at each; none by default.
    #[serde(default)]
    pub sweep_mm: f64,
    #[serde(default)]
    pub sweep_speeds_mm_s: Vec<f64>,
}

impl ExcitationSpec {
    fn omega(&self) -> f64 {
        std::f64::consts::TAU * self.base_frequency_hz
    }

    /// The Fourier part's length (s).
    pub fn series_s(&self) -> f64 {
        self.periods as f64 / self.base_frequency_hz
    }

    /// The strokes after the series, (from home in mm, peak speed in mm/s): the
    /// reversals', then each sweep's.
    fn strokes(&self) -> Vec<(f64, f64)> {
        let sweeps = self.sweep_speeds_mm_s.iter().map(|&v| (self.sweep_mm, v));
        std::iter::once((self.reversal_mm, self.reversal_speed_mm_s)).chain(sweeps).collect()
    }

    /// The legs after the series: for each stroke, along z, x and y, home → +stroke →
    /// −stroke → home, each leg a min-jerk move (which peaks at 1.875 × its mean speed).
    fn legs(&self) -> Vec<(Vector3<f64>, Vector3<f64>, f64)> {
        let mut legs = Vec::new();
        for (stroke_mm, speed_mm_s) in self.strokes() {
            let a = stroke_mm * 1e-3;
            for axis in [Vector3::z(), Vector3::x(), Vector3::y()] {
                let ends = [Vector3::zeros(), axis * a, -axis * a, Vector3::zeros()];
                for w in ends.windows(2) {
                    legs.push((w[0], w[1], 1.875 * ((w[1] - w[0]).norm() * 1e3) / speed_mm_s));
                }
            }
        }
        legs
    }

    /// The whole experiment's length (s).
    pub fn duration_s(&self) -> f64 {
        self.series_s() + self.legs().iter().map(|l| l.2 + self.dwell_s).sum::<f64>()
    }

    /// The harmonic sum and its first two derivatives at t (m, m/s, m/s²).
    fn series(&self, t: f64) -> [Vector3<f64>; 3] {
        let w = self.omega();
        let mut out = [Vector3::zeros(); 3];
        for (k, (a, b)) in self.sine_mm.iter().zip(&self.cosine_mm).enumerate() {
            let lw = (k + 1) as f64 * w;
            let (s, c) = (lw * t).sin_cos();
            let (a, b) = (Vector3::from(*a) * 1e-3, Vector3::from(*b) * 1e-3);
            out[0] += a * s + b * (1.0 - c);
            out[1] += (a * c + b * s) * lw;
            out[2] += (-a * s + b * c) * (lw * lw);
        }
        out
    }

    pub fn sample(&self, t: f64) -> ReferenceSample {
        let end = self.series_s();
        if t < end {
            // a window rising over the first fade and falling over the last
            let f = self.fade_s;
            let (rise, fall) = (min_jerk((t / f).min(1.0)), min_jerk(((end - t) / f).min(1.0)));
            let (w, dw, ddw) = (rise.0 * fall.0, rise.1 / f * fall.0 - rise.0 * fall.1 / f, {
                rise.2 / (f * f) * fall.0 - 2.0 * rise.1 * fall.1 / (f * f) + rise.0 * fall.2 / (f * f)
            });
            let [p, v, a] = self.series(t);
            return ReferenceSample { position: p * w, velocity: v * w + p * dw, acceleration: a * w + v * (2.0 * dw) + p * ddw };
        }
        let mut t0 = end;
        for (from, to, d) in self.legs() {
            if t < t0 + d {
                let (s, v, a) = min_jerk((t - t0) / d);
                let delta = to - from;
                return ReferenceSample { position: from + delta * s, velocity: delta * (v / d), acceleration: delta * (a / (d * d)) };
            }
            t0 += d;
            if t < t0 + self.dwell_s {
                return ReferenceSample { position: to, velocity: Vector3::zeros(), acceleration: Vector3::zeros() };
            }
            t0 += self.dwell_s;
        }
        ReferenceSample { position: Vector3::zeros(), velocity: Vector3::zeros(), acceleration: Vector3::zeros() }
    }

    /// Checks the parameters; returns (key, reason) for the first bad one.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |k: &str, r: String| Err((k.to_string(), r));
        if !(self.base_frequency_hz > 0.0 && self.base_frequency_hz.is_finite()) {
            return bad("base_frequency_hz", format!("{} must be > 0", self.base_frequency_hz));
        }
        if self.periods == 0 {
            return bad("periods", "must be at least 1".into());
        }
        if self.sine_mm.is_empty() || self.sine_mm.len() != self.cosine_mm.len() {
            return bad("cosine_mm", "needs as many harmonics as sine_mm (at least one)".into());
        }
        if !self.sine_mm.iter().chain(&self.cosine_mm).flatten().all(|v| v.is_finite()) {
            return bad("sine_mm", "every amplitude must be finite".into());
        }
        if !(self.fade_s > 0.0 && 2.0 * self.fade_s <= self.series_s()) {
            return bad("fade_s", format!("{} must be > 0 and at most half the series ({} s)", self.fade_s, self.series_s()));
        }
        if !(self.reversal_mm >= 0.0 && self.reversal_mm.is_finite()) {
            return bad("reversal_mm", format!("{} must be >= 0", self.reversal_mm));
        }
        if !(self.reversal_speed_mm_s > 0.0 && self.reversal_speed_mm_s.is_finite()) {
            return bad("reversal_speed_mm_s", format!("{} must be > 0", self.reversal_speed_mm_s));
        }
        if !(self.dwell_s >= 0.0 && self.dwell_s.is_finite()) {
            return bad("dwell_s", format!("{} must be >= 0", self.dwell_s));
        }
        if !(self.sweep_mm >= 0.0 && self.sweep_mm.is_finite()) {
            return bad("sweep_mm", format!("{} must be >= 0", self.sweep_mm));
        }
        if let Some(v) = self.sweep_speeds_mm_s.iter().find(|v| !(**v > 0.0 && v.is_finite())) {
            return bad("sweep_speeds_mm_s", format!("{v} must be > 0"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(sweep_speeds_mm_s: Vec<f64>) -> ExcitationSpec {
        ExcitationSpec {
            base_frequency_hz: 0.5,
            periods: 2,
            sine_mm: vec![[10.0, 0.0, 0.0]],
            cosine_mm: vec![[0.0, 5.0, 0.0]],
            fade_s: 0.5,
            reversal_mm: 10.0,
            reversal_speed_mm_s: 5.0,
            dwell_s: 0.5,
            sweep_mm: 40.0,
            sweep_speeds_mm_s,
        }
    }

    /// Each sweep adds one round of strokes (40, 80, 40 mm along z, x and y) at its peak
    /// speed, after the reversals, and ends at rest at home.
    #[test]
    fn the_sweeps_follow_the_reversals_at_their_speeds() {
        let (none, two) = (spec(Vec::new()), spec(vec![50.0, 100.0]));
        // a min-jerk leg of d at peak speed v lasts 1.875 d / v
        let round = |v: f64| 3.0 * (1.875 * (40.0 + 80.0 + 40.0) / v + 3.0 * 0.5);
        assert!((two.duration_s() - none.duration_s() - round(50.0) - round(100.0)).abs() < 1e-9);
        let peak = |from: f64, to: f64| {
            let n = 20_000;
            (0..=n).map(|k| two.sample(from + (to - from) * k as f64 / n as f64).velocity.norm()).fold(0.0, f64::max)
        };
        let start = none.duration_s();
        assert!((peak(start, start + round(50.0)) * 1e3 - 50.0).abs() < 0.01);
        assert!((peak(start + round(50.0), two.duration_s()) * 1e3 - 100.0).abs() < 0.01);
        let end = two.sample(two.duration_s() + 1.0);
        assert_eq!((end.position.norm(), end.velocity.norm()), (0.0, 0.0));
        assert_eq!(spec(vec![0.0]).validate().unwrap_err().0, "sweep_speeds_mm_s");
    }
}
