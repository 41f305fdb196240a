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
}
