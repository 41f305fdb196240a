//! The derivatives the regressions need, from sampled signals: a zero-phase low-pass
//! (a second-order Butterworth run forward and backward, so the filtered signal is not
//! delayed) and central differences. Filtering every signal of an equation with the
//! same filter keeps the equation, which is linear in its parameters, intact: the
//! "parallel filtering" of M. Gautier, "Dynamic identification of robots with power
//! model", ICRA 1997, and of Swevers et al. 1997.

/// A second-order Butterworth low-pass, run forward then backward.
#[derive(Debug, Clone, Copy)]
pub struct ZeroPhaseLowPass {
    b: [f64; 3],
    a: [f64; 2],
}

impl ZeroPhaseLowPass {
    /// Cut off at `cutoff_hz` (−3 dB each way, −6 dB both) for samples at `sample_hz`:
    /// the bilinear transform with the cutoff prewarped.
    pub fn new(cutoff_hz: f64, sample_hz: f64) -> Self {
        let k = (std::f64::consts::PI * cutoff_hz / sample_hz).tan();
        let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
        let b0 = k * k * norm;
        ZeroPhaseLowPass { b: [b0, 2.0 * b0, b0], a: [2.0 * (k * k - 1.0) * norm, (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm] }
    }

    fn pass(&self, x: impl Iterator<Item = f64>) -> Vec<f64> {
        let mut out = Vec::new();
        let (mut x1, mut x2, mut y1, mut y2) = (f64::NAN, 0.0, 0.0, 0.0);
        for v in x {
            if x1.is_nan() {
                // start in steady state at the first value (unit DC gain)
                (x1, x2, y1, y2) = (v, v, v, v);
            }
            let y = self.b[0] * v + self.b[1] * x1 + self.b[2] * x2 - self.a[0] * y1 - self.a[1] * y2;
            (x2, x1, y2, y1) = (x1, v, y1, y);
            out.push(y);
        }
        out
    }

    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        let forward = self.pass(x.iter().copied());
        let mut back = self.pass(forward.iter().rev().copied());
        back.reverse();
        back
    }
}

/// Central differences at spacing `dt` (one-sided at the ends).
pub fn derivative(x: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            (x[b] - x[a]) / ((b - a).max(1) as f64 * dt)
        })
        .collect()
}

/// Second differences at spacing `dt`, (x₊ − 2x + x₋)/dt²: the acceleration averaged
/// over the two samples either side with a triangle's weights (the ends repeat their
/// neighbours').
pub fn second_derivative(x: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    if n < 3 {
        return vec![0.0; n];
    }
    (0..n)
        .map(|k| {
            let k = k.clamp(1, n - 2);
            (x[k + 1] - 2.0 * x[k] + x[k - 1]) / (dt * dt)
        })
        .collect()
}

/// Three-point smoothing with weights (w, 1 − 2w, w): a kernel's variance grows by 2w
/// samples², which is how signals averaged over different spans are brought to one
/// span (`measurements.rs`). The ends are kept.
pub fn widen(x: &[f64], w: f64) -> Vec<f64> {
    let n = x.len();
    (0..n).map(|k| if k == 0 || k + 1 >= n { x[k] } else { w * (x[k - 1] + x[k + 1]) + (1.0 - 2.0 * w) * x[k] }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_passes_slow_signals_undelayed_and_stops_fast_ones() {
        let f = ZeroPhaseLowPass::new(20.0, 1000.0);
        let slow: Vec<f64> = (0..4000).map(|k| (std::f64::consts::TAU * 2.0 * k as f64 * 1e-3).sin()).collect();
        let fast: Vec<f64> = (0..4000).map(|k| (std::f64::consts::TAU * 200.0 * k as f64 * 1e-3).sin()).collect();
        let (s, q) = (f.apply(&slow), f.apply(&fast));
        let worst = (500..3500).map(|k| (s[k] - slow[k]).abs()).fold(0.0, f64::max);
        assert!(worst < 2e-3, "a 2 Hz sine moves by {worst}");
        let left = (500..3500).map(|k| q[k].abs()).fold(0.0, f64::max);
        assert!(left < 1e-3, "a 200 Hz sine keeps {left}");
    }

    /// At the gear's 28 Hz ring the widened angle, the central difference's rate, the
    /// widened second difference and a box mean over two samples (the torque's) scale a
    /// sine alike; unwidened, the angle and the acceleration part from it by (ωh)²/6.
    #[test]
    fn the_widened_signals_share_the_torques_span() {
        let (h, w) = (1e-3, std::f64::consts::TAU * 28.0);
        let x: Vec<f64> = (0..200).map(|k| (w * k as f64 * h).sin()).collect();
        let box_gain = (w * h).sin() / (w * h);
        let k = 100;
        let truth = (w * k as f64 * h).sin();
        let angle = widen(&x, 1.0 / 6.0)[k] / truth;
        let acceleration = widen(&second_derivative(&x, h), 1.0 / 12.0)[k] / (-w * w * truth);
        let rate = derivative(&x, h)[k] / (w * (w * k as f64 * h).cos());
        for (name, gain) in [("angle", angle), ("acceleration", acceleration), ("rate", rate)] {
            assert!((gain / box_gain - 1.0).abs() < 2e-5, "{name}: {gain} against {box_gain}");
        }
        let point = second_derivative(&x, h)[k] / (-w * w * truth);
        assert!((point / box_gain - 1.0).abs() > 2e-3, "the triangle alone: {point}");
        assert!((1.0 / box_gain - 1.0).abs() > 4e-3, "a point value against the box: {box_gain}");
    }
}
