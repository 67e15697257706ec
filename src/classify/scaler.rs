//! Standardisation fitted on the training split only, with mean imputation of absent features.

use ndarray::{Array2, ArrayView2};
use serde::{Deserialize, Serialize};

/// Per-feature standardisation.
///
/// ```text
/// μ_j = mean of the finite training values of feature j   (0 if there are none)
/// σ_j = population std of the same values                 (1 if it is 0 or undefined)
/// z_j = (x_j − μ_j) / σ_j,   and z_j = 0 when x_j is NaN (absent ⇒ training mean)
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scaler {
    /// μ per feature.
    pub mean: Vec<f64>,
    /// σ per feature (never 0).
    pub std: Vec<f64>,
}

impl Scaler {
    /// Fit on the rows of `x` (the training split).
    pub fn fit(x: ArrayView2<f64>) -> Scaler {
        let mut mean = Vec::with_capacity(x.ncols());
        let mut std = Vec::with_capacity(x.ncols());
        for col in x.columns() {
            let vals: Vec<f64> = col.iter().copied().filter(|v| v.is_finite()).collect();
            if vals.is_empty() {
                mean.push(0.0);
                std.push(1.0);
                continue;
            }
            let n = vals.len() as f64;
            let mu = vals.iter().sum::<f64>() / n;
            let var = vals.iter().map(|v| (v - mu) * (v - mu)).sum::<f64>() / n;
            let s = var.sqrt();
            mean.push(mu);
            std.push(if s > 0.0 && s.is_finite() { s } else { 1.0 });
        }
        Scaler { mean, std }
    }

    /// Number of features.
    pub fn len(&self) -> usize {
        self.mean.len()
    }

    /// Whether the scaler has no features.
    pub fn is_empty(&self) -> bool {
        self.mean.is_empty()
    }

    /// Standardise one value of feature `j`.
    #[inline]
    pub fn z(&self, j: usize, x: f64) -> f64 {
        if x.is_finite() {
            (x - self.mean[j]) / self.std[j]
        } else {
            0.0
        }
    }

    /// Standardise a table (same column count as the fit; the caller checks it).
    pub fn transform(&self, x: ArrayView2<f64>) -> Array2<f64> {
        let mut out = x.to_owned();
        for mut row in out.rows_mut() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = self.z(j, *v);
            }
        }
        out
    }

    /// Standardise one signal's feature vector.
    pub fn transform_row(&self, x: &[f64]) -> Vec<f64> {
        x.iter().enumerate().map(|(j, &v)| self.z(j, v)).collect()
    }
}
