//! Ordinary least squares with the statistics identification reports: each
//! parameter's standard error from σ̂² (YᵀY)⁻¹ (σ̂² the residual variance over n − p),
//! their correlations, and the regressor's condition number, on columns scaled to unit
//! norm so that units do not decide it. Solved by SVD, which shows a rank-deficient
//! regressor (parameters the data cannot tell apart) instead of failing.

use nalgebra::{DMatrix, DVector};

/// Rows of a regression y = Y p, built row by row.
#[derive(Debug, Clone, Default)]
pub struct Rows {
    pub columns: usize,
    values: Vec<f64>,
    targets: Vec<f64>,
}

impl Rows {
    pub fn new(columns: usize) -> Self {
        Rows { columns, values: Vec::new(), targets: Vec::new() }
    }

    pub fn push(&mut self, row: &[f64], target: f64) {
        debug_assert_eq!(row.len(), self.columns);
        self.values.extend_from_slice(row);
        self.targets.push(target);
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
    let sigma2 = residual.norm_squared() / (rows.len() - p) as f64;
    let params: Vec<f64> = (0..p).map(|j| x[j] / norms[j]).collect();
    let std_errors: Vec<f64> = (0..p).map(|j| (sigma2 * cov[(j, j)]).sqrt() / norms[j]).collect();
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
}
