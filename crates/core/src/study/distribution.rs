//! The distributions a `[uncertainty]` key may draw from, as quantile functions: a
//! study draws u ∈ (0, 1) per dimension (Latin hypercube or plain random) and maps it
//! through the quantile, so both methods share one path.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, Normal};

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// Uniform on [lo, hi].
    Uniform([f64; 2]),
    /// Normal with a mean and standard deviation; `clip = [lo, hi]` truncates it (the
    /// draw comes from the normal restricted to [lo, hi], not piled up at the edges).
    Normal { mean: f64, sd: f64, clip: Option<[f64; 2]> },
}

impl Distribution {
    /// Checks the parameters; the reason names the bad one.
    pub fn validate(&self) -> Result<(), String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match self {
            Distribution::Uniform([lo, hi]) => {
                if !finite(&[*lo, *hi]) {
                    return Err("uniform bounds must be finite".into());
                }
                if lo > hi {
                    return Err(format!("uniform lo {lo} > hi {hi}"));
                }
            }
            Distribution::Normal { mean, sd, clip } => {
                if !finite(&[*mean, *sd]) {
                    return Err("normal mean and sd must be finite".into());
                }
                if *sd < 0.0 {
                    return Err(format!("normal sd {sd} < 0"));
                }
                if let Some([lo, hi]) = clip {
                    if !finite(&[*lo, *hi]) || lo > hi {
                        return Err(format!("clip [{lo}, {hi}] must be finite with lo <= hi"));
                    }
                }
            }
        }
        Ok(())
    }

    /// The value at probability u ∈ (0, 1).
    pub fn quantile(&self, u: f64) -> f64 {
        match self {
            Distribution::Uniform([lo, hi]) => lo + u * (hi - lo),
            Distribution::Normal { mean, sd, clip } => {
                if *sd == 0.0 {
                    return clip.map_or(*mean, |[lo, hi]| mean.clamp(lo, hi));
                }
                let n = Normal::new(*mean, *sd).expect("validated: sd > 0 and finite");
                let (a, b) = clip.map_or((0.0, 1.0), |[lo, hi]| (n.cdf(lo), n.cdf(hi)));
                n.inverse_cdf(a + u * (b - a))
            }
        }
    }

    /// The smallest and largest value it can give.
    pub fn range(&self) -> (f64, f64) {
        match self {
            Distribution::Uniform([lo, hi]) => (*lo, *hi),
            Distribution::Normal { clip: Some([lo, hi]), .. } => (*lo, *hi),
            Distribution::Normal { .. } => (f64::NEG_INFINITY, f64::INFINITY),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_the_uniform_and_the_normal() {
        assert_eq!(Distribution::Uniform([2.0, 4.0]).quantile(0.25), 2.5);
        let n = Distribution::Normal { mean: 1.0, sd: 0.1, clip: None };
        assert!((n.quantile(0.5) - 1.0).abs() < 1e-12);
        // the 97.5 % point of a normal is 1.959964 sd above the mean
        assert!((n.quantile(0.975) - 1.195_996_4).abs() < 1e-6);
        let clipped = Distribution::Normal { mean: 1.0, sd: 0.1, clip: Some([0.95, 1.05]) };
        for u in [0.0, 0.01, 0.5, 0.99, 1.0] {
            let v = clipped.quantile(u);
            assert!((0.95 - 1e-12..=1.05 + 1e-12).contains(&v), "{u} → {v}");
        }
    }

    /// A geometric key's normal clipped at the key's own range (±20 mm, ±5°) draws what
    /// the unclipped normal drew, to the bit: 75σ and more out, the tails hold no
    /// probability a double can represent (so scenarios/calibration.toml's plants stay).
    #[test]
    fn a_clip_far_out_on_the_tails_changes_no_draw() {
        for (sd, limit) in [(0.1, 20.0), (0.167, 20.0), (0.267, 20.0), (0.0556, 5.0)] {
            let open = Distribution::Normal { mean: 0.0, sd, clip: None };
            let clipped = Distribution::Normal { mean: 0.0, sd, clip: Some([-limit, limit]) };
            for k in 1..1000 {
                let u = k as f64 / 1000.0;
                assert_eq!(open.quantile(u).to_bits(), clipped.quantile(u).to_bits(), "sd {sd}, u {u}");
            }
        }
    }
}
