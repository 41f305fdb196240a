//! Ordinary least squares with the statistics identification reports: each
//! parameter's standard error, their correlations, and the regressor's condition
//! number, on columns scaled to unit norm so that units do not decide it. Solved by
//! SVD, which shows a rank-deficient regressor (parameters the data cannot tell apart)
//! instead of failing.
//!
//! Rows pushed with their time block ([`Rows::push_at`], blocks of [`BLOCK_S`]) get the
//! cluster-robust covariance (YᵀY)⁻¹ (Σ_b s_b s_bᵀ) (YᵀY)⁻¹, s_b = Σ over block b of
//! r_k Y_k (K.-Y. Liang and S. L. Zeger, "Longitudinal data analysis using generalized
//! linear models", Biometrika 73(1), 1986; in time, the batch means of time-series
//! analysis). A log's residuals are not white: the filter correlates neighbouring rows
//! and what the model leaves out drifts with the motion, so σ̂² (YᵀY)⁻¹ (σ̂² the
//! residual variance over n − p), which other rows keep, read the hidden machine's
//! errors as 1.36 of their standard errors over twelve noise draws (3.3 % of them past
//! 3, against 0.27 % for normal errors; docs/twin-your-machine.md).

use nalgebra::{DMatrix, DVector};

/// The time blocks of the cluster-robust standard errors (s): past the filter's memory
/// (a 40 Hz low-pass forgets in tens of milliseconds) and the loop's settling, short
/// enough for a few hundred blocks in an experiment.
pub const BLOCK_S: f64 = 1.0;

/// The block of a sample `k` of a log sampled every `dt_s`.
pub fn block_of(k: usize, dt_s: f64) -> usize {
    (k as f64 * dt_s / BLOCK_S) as usize
}

/// Rows of a regression y = Y p, built row by row.
#[derive(Debug, Clone, Default)]
pub struct Rows {
    pub columns: usize,
    values: Vec<f64>,
    targets: Vec<f64>,
    /// Each row's time block, when every row was pushed with one.
    blocks: Vec<usize>,
}

impl Rows {
    pub fn new(columns: usize) -> Self {
        Rows { columns, values: Vec::new(), targets: Vec::new(), blocks: Vec::new() }
    }

    /// A row whose residual is independent of every other's.
    pub fn push(&mut self, row: &[f64], target: f64) {
        debug_assert!(row.len() == self.columns && self.blocks.is_empty());
        self.values.extend_from_slice(row);
        self.targets.push(target);
    }

    /// A row of time block `block` (`block_of`): residuals may correlate within a block.
    pub fn push_at(&mut self, block: usize, row: &[f64], target: f64) {
        debug_assert!(row.len() == self.columns && self.blocks.len() == self.targets.len());
        self.values.extend_from_slice(row);
        self.targets.push(target);
        self.blocks.push(block);
    }

    pub fn len(&self) -> usize {
        self.targets.len()
    }

    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }

    fn matrix(&self) -> (DMatrix<f64>, DVector<f64>) {
        (DMatrix::from_row_slice(self.len(), self.columns, &self.values), DVector::from_column_slice(&self.targets))
    }
}

#[derive(Debug, Clone)]
pub struct Fit {
    pub params: Vec<f64>,
    pub std_errors: Vec<f64>,
    /// Correlation of each pair of parameters.
    pub correlation: DMatrix<f64>,
    /// The residuals' RMS (the target's unit).
    pub rms: f64,
    /// The scaled regressor's condition number (largest over smallest singular value).
    pub condition: f64,
    pub rows: usize,
}

/// The condition number of `rows`' regressor, its columns scaled to unit norm.
pub fn condition(rows: &Rows) -> f64 {
    let (y, _) = rows.matrix();
    let (scaled, _) = unit_columns(y);
    let s = scaled.singular_values();
    let (max, min) = (s.max(), s.min());
    if min > 0.0 {
        max / min
    } else {
        f64::INFINITY
    }
}

fn unit_columns(mut y: DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let norms: Vec<f64> = (0..y.ncols()).map(|j| y.column(j).norm().max(1e-300)).collect();
    for (j, n) in norms.iter().enumerate() {
        y.column_mut(j).unscale_mut(*n);
    }
    (y, norms)
}

/// Σ_b s_b s_bᵀ · B/(B − 1), s_b = Σ_{k in block b} r_k x_k (x_k row k of `x`, B the
/// blocks with a score): the middle of the cluster-robust sandwich. None with fewer
/// than two blocks, which say nothing of the spread.
pub fn block_scatter(x: &DMatrix<f64>, r: &[f64], blocks: &[usize]) -> Option<DMatrix<f64>> {
    let p = x.ncols();
    let count = blocks.iter().max().map_or(0, |m| m + 1);
    let mut scores = DMatrix::<f64>::zeros(count, p);
    for (k, (&b, &rk)) in blocks.iter().zip(r).enumerate() {
        for c in 0..p {
            scores[(b, c)] += rk * x[(k, c)];
        }
    }
    let used = (0..count).filter(|&b| scores.row(b).iter().any(|v| *v != 0.0)).count() as f64;
    (used >= 2.0).then(|| scores.transpose() * &scores * (used / (used - 1.0)))
}

/// The least-squares fit, or None with fewer rows than parameters.
pub fn solve(rows: &Rows) -> Option<Fit> {
    let p = rows.columns;
    if rows.len() <= p {
        return None;
    }
    let (y, target) = rows.matrix();
    let (scaled, norms) = unit_columns(y);
    let svd = scaled.clone().svd(true, true);
    let s = &svd.singular_values;
    let (max, min) = (s.max(), s.min());
    let tolerance = max * 1e-12;
    let (u, v_t) = (svd.u.as_ref()?, svd.v_t.as_ref()?);
    // x = V Σ⁻¹ Uᵀ y on the scaled columns, then unscaled
    let uty = u.transpose() * &target;
    let mut x = DVector::zeros(p);
    let mut cov = DMatrix::zeros(p, p);
    for k in 0..s.len() {
        if s[k] > tolerance {
            let vk = v_t.row(k).transpose();
            x += &vk * (uty[k] / s[k]);
            cov += &vk * vk.transpose() / (s[k] * s[k]);
        }
    }
    let residual = &target - &scaled * &x;
    let cov = match rows.blocks.len() == rows.len() && !rows.blocks.is_empty() {
        true => &cov * block_scatter(&scaled, residual.as_slice(), &rows.blocks)? * &cov,
        false => cov * (residual.norm_squared() / (rows.len() - p) as f64),
    };
    let params: Vec<f64> = (0..p).map(|j| x[j] / norms[j]).collect();
    let std_errors: Vec<f64> = (0..p).map(|j| cov[(j, j)].sqrt() / norms[j]).collect();
    let correlation = DMatrix::from_fn(p, p, |a, b| cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt());
    Some(Fit {
        params,
        std_errors,
        correlation,
        rms: (residual.norm_squared() / rows.len() as f64).sqrt(),
        condition: if min > 0.0 { max / min } else { f64::INFINITY },
        rows: rows.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_recovers_a_line_and_its_standard_errors() {
        let mut rows = Rows::new(2);
        let mut state = 1u64;
        let mut noise = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.2
        };
        for k in 0..2000 {
            let x = k as f64 / 100.0;
            rows.push(&[x, 1.0], 3.0 * x - 2.0 + noise());
        }
        let fit = solve(&rows).unwrap();
        assert!((fit.params[0] - 3.0).abs() < 4.0 * fit.std_errors[0], "{:?}", fit.params);
        assert!((fit.params[1] + 2.0).abs() < 4.0 * fit.std_errors[1], "{:?}", fit.params);
        // uniform noise of ±0.1: σ = 0.2/√12
        assert!((fit.rms - 0.2 / 12f64.sqrt()).abs() < 0.005, "{}", fit.rms);
    }

    /// A mean (one column of ones) whose noise comes in runs of 25 equal draws: the rows
    /// pushed with their blocks read the mean's error as the 80 runs' (σ/√80), the
    /// textbook formula as 2000 draws' (σ/√2000), five times too small.
    #[test]
    fn rows_in_blocks_count_a_run_of_equal_residuals_once() {
        let mut state = 3u64;
        let mut draw = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let (mut white, mut blocked) = (Rows::new(1), Rows::new(1));
        let mut run = 0.0;
        for k in 0..2000 {
            if k % 25 == 0 {
                run = draw();
            }
            white.push(&[1.0], run);
            blocked.push_at(block_of(k / 25, BLOCK_S), &[1.0], run);
        }
        let (a, b) = (solve(&white).unwrap(), solve(&blocked).unwrap());
        assert_eq!(a.params[0].to_bits(), b.params[0].to_bits(), "the blocks change the errors, not the fit");
        let ratio = b.std_errors[0] / a.std_errors[0];
        assert!((ratio / 5.0 - 1.0).abs() < 0.1, "{ratio}");
    }
}
