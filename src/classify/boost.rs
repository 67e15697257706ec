//! Gradient-boosted trees (trained by forust-ml) kept as a compact, flat ensemble that
//! predicts without the training crate and serialises small.
//!
//! Two ways of turning binary boosters into class probabilities over K ordered classes:
//! ```text
//! ordinal (cumulative):  F_k(x) → q_k = σ(F_k/T) = P(class > k),  k = 0 … K−2
//!                        q'_k = min_{i ≤ k} q_i   (monotone)
//!                        p_0 = 1 − q'_0,  p_k = q'_{k−1} − q'_k,  p_{K−1} = q'_{K−2}
//! one-vs-rest:           F_k(x) → s_k = σ(F_k/T),  p_k = s_k / Σ_i s_i,   k = 0 … K−1
//! ```
//! σ is the logistic function and T the temperature, fitted after training on
//! out-of-fold predictions of held-out machines ([`GbtModel::calibrate`]); T = 1 is the
//! uncalibrated model.
//!
//! Trees are stored as one node table per booster: for an inner node the split feature,
//! the threshold (x < threshold goes left, as in forust) and the child for a missing
//! value; for a leaf its weight. Predictions equal forust's own to round-off (tested).

/// A boosted-tree ensemble that cannot be fitted or does not hold together.
#[derive(Debug, thiserror::Error)]
pub enum BoostError {
    /// The ensemble's tables or the training data are inconsistent (what is wrong).
    #[error("{0}")]
    Invalid(String),
    /// forust could not grow a tree.
    #[error(transparent)]
    Forust(#[from] forust_ml::errors::ForustError),
    /// One booster of a model does not hold together.
    #[error("booster {index}: {source}")]
    Booster {
        /// Position of the booster.
        index: usize,
        /// What is wrong with it.
        source: Box<BoostError>,
    },
}

impl BoostError {
    fn invalid(message: impl Into<String>) -> Self {
        BoostError::Invalid(message.into())
    }
}

impl From<&str> for BoostError {
    fn from(m: &str) -> Self {
        BoostError::Invalid(m.to_string())
    }
}

use serde::{Deserialize, Serialize};

/// Settings of the boosters (forust-ml names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GbtParams {
    /// Boosting rounds.
    pub iterations: usize,
    /// Shrinkage η.
    pub learning_rate: f32,
    /// Depth limit.
    pub max_depth: usize,
    /// L2 penalty λ on leaf weights.
    pub l2: f32,
    /// Minimum hessian sum per leaf.
    pub min_leaf_weight: f32,
    /// Histogram bins per feature.
    pub nbins: u16,
}

impl Default for GbtParams {
    fn default() -> Self {
        GbtParams {
            iterations: 250,
            learning_rate: 0.08,
            max_depth: 5,
            l2: 1.0,
            min_leaf_weight: 8.0,
            nbins: 128,
        }
    }
}

/// Marks a leaf in [`TreeEnsemble::feature`].
const LEAF: u16 = u16::MAX;

/// A boosted ensemble: Σ over trees of the leaf each row reaches, plus the base score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TreeEnsemble {
    /// Initial score (log-odds).
    pub base_score: f64,
    /// Node index of each tree's root.
    pub roots: Vec<u32>,
    /// Split feature per node ([`u16::MAX`] for a leaf).
    pub feature: Vec<u16>,
    /// Threshold per inner node; weight per leaf.
    pub value: Vec<f64>,
    /// Left child (x < threshold).
    pub left: Vec<u32>,
    /// Right child.
    pub right: Vec<u32>,
    /// Child for a missing (NaN) value.
    pub missing: Vec<u32>,
}

/// `x` (rows × cols) in the column-major layout forust reads.
fn col_major(x: ndarray::ArrayView2<f64>) -> Vec<f64> {
    let (rows, cols) = x.dim();
    let mut out = Vec::with_capacity(rows * cols);
    for c in 0..cols {
        out.extend(x.column(c).iter().copied());
    }
    out
}

/// A forust booster with the tree settings of `params`, single-threaded (the trees then do
/// not depend on the thread count); the caller sets rounds, shrinkage and objective.
fn forust_booster(params: &GbtParams, seed: u64) -> forust_ml::GradientBooster {
    forust_ml::GradientBooster::default()
        .set_max_depth(params.max_depth)
        .set_l2(params.l2)
        .set_min_leaf_weight(params.min_leaf_weight)
        .set_nbins(params.nbins)
        .set_parallel(false)
        .set_seed(seed)
}

impl TreeEnsemble {
    /// No trees: the score is `base_score`.
    fn empty(base_score: f64) -> Self {
        TreeEnsemble {
            base_score,
            roots: Vec::new(),
            feature: Vec::new(),
            value: Vec::new(),
            left: Vec::new(),
            right: Vec::new(),
            missing: Vec::new(),
        }
    }

    /// Copy a fitted forust booster into the flat form.
    fn from_forust(b: &forust_ml::GradientBooster) -> Result<Self, BoostError> {
        let mut e = TreeEnsemble::empty(b.base_score);
        for tree in &b.trees {
            let offset = e.feature.len();
            // forust numbers nodes by `num`; map each to its position in this table.
            let mut pos = std::collections::BTreeMap::new();
            for (i, n) in tree.nodes.iter().enumerate() {
                pos.insert(n.num, offset + i);
            }
            let at = |num: usize| -> Result<u32, BoostError> {
                pos.get(&num).map(|&p| p as u32).ok_or_else(|| {
                    BoostError::invalid(format!("tree refers to missing node {num}"))
                })
            };
            e.roots.push(offset as u32);
            for n in &tree.nodes {
                if n.is_leaf {
                    e.feature.push(LEAF);
                    e.value.push(f64::from(n.weight_value));
                    e.left.push(0);
                    e.right.push(0);
                    e.missing.push(0);
                } else {
                    let f = u16::try_from(n.split_feature)
                        .ok()
                        .filter(|&f| f != LEAF)
                        .ok_or("too many features for the compact form")?;
                    e.feature.push(f);
                    e.value.push(n.split_value);
                    e.left.push(at(n.left_child)?);
                    e.right.push(at(n.right_child)?);
                    e.missing.push(at(n.missing_node)?);
                }
            }
        }
        Ok(e)
    }

    /// Raw score F(x) of one row (NaN = missing): the base score plus the leaf each tree
    /// leads to (a damaged tree adds nothing).
    pub fn score(&self, row: &[f64]) -> f64 {
        let mut s = self.base_score;
        for t in 0..self.roots.len() {
            if let Some(leaf) = self.leaf_of(t, row) {
                s += self.value.get(leaf).copied().unwrap_or(0.0);
            }
        }
        s
    }

    /// Check the table's shape (children in range, equal column lengths).
    pub fn check(&self, n_features: usize) -> Result<(), BoostError> {
        let n = self.feature.len();
        if [
            self.value.len(),
            self.left.len(),
            self.right.len(),
            self.missing.len(),
        ]
        .iter()
        .any(|&l| l != n)
        {
            return Err("node columns of different lengths".into());
        }
        if self.roots.iter().any(|&r| r as usize >= n) {
            return Err("a root outside the node table".into());
        }
        for i in 0..n {
            if self.feature[i] != LEAF {
                if self.feature[i] as usize >= n_features {
                    return Err(BoostError::invalid(format!(
                        "node {i} splits on feature {}",
                        self.feature[i]
                    )));
                }
                for c in [self.left[i], self.right[i], self.missing[i]] {
                    if c as usize >= n || c as usize == i {
                        return Err(BoostError::invalid(format!(
                            "node {i} has child {c} out of order"
                        )));
                    }
                }
            }
        }
        Ok(())
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.feature.len()
    }

    /// Node index of the leaf that `row` reaches in tree `t` (`None` for a damaged table):
    /// x < threshold goes left, NaN to the missing child; the walk is bounded, so a damaged
    /// table cannot loop forever.
    fn leaf_of(&self, t: usize, row: &[f64]) -> Option<usize> {
        let mut i = *self.roots.get(t)? as usize;
        for _ in 0..=self.feature.len() {
            let f = *self.feature.get(i)?;
            if f == LEAF {
                return Some(i);
            }
            let x = row.get(f as usize).copied().unwrap_or(f64::NAN);
            let v = *self.value.get(i)?;
            let next = if x.is_nan() {
                &self.missing
            } else if x < v {
                &self.left
            } else {
                &self.right
            };
            i = *next.get(i)? as usize;
        }
        None
    }

    /// Append the trees of `other` (its base score is not added).
    fn append(&mut self, other: &TreeEnsemble) {
        let offset = self.feature.len() as u32;
        self.roots.extend(other.roots.iter().map(|r| r + offset));
        self.feature.extend_from_slice(&other.feature);
        self.value.extend_from_slice(&other.value);
        for (dst, src) in [
            (&mut self.left, &other.left),
            (&mut self.right, &other.right),
            (&mut self.missing, &other.missing),
        ] {
            dst.extend(src.iter().map(|c| c + offset));
        }
    }

    /// Least-absolute-deviation boosting of a regression target (Friedman 2001,
    /// *LAD_TreeBoost*): it predicts the conditional **median**, which suits a bimodal target
    /// whose ambiguous rows a squared loss would place between the modes.
    /// ```text
    /// F₀ = median(y)
    /// round m:  r_i = y_i − F(x_i),  a tree is fitted (squared loss) to sign(r_i),
    ///           each leaf ℓ gets γ_ℓ = η · median{r_i : x_i ∈ ℓ},  F ← F + γ_leaf(x)
    /// ```
    /// `x` is rows × cols (NaN = missing); forust grows the trees (depth, λ, minimum rows
    /// per leaf and bins from `params`), single-threaded, so the model does not depend on
    /// the thread count.
    pub fn fit_lad(
        x: ndarray::ArrayView2<f64>,
        y: &[f64],
        params: &GbtParams,
        seed: u64,
    ) -> Result<TreeEnsemble, BoostError> {
        let (rows, cols) = x.dim();
        if rows == 0 || rows != y.len() || y.iter().any(|v| !v.is_finite()) {
            return Err(BoostError::invalid(format!(
                "cannot fit {rows} rows with {} finite targets",
                y.len()
            )));
        }
        let data = col_major(x);
        let m = forust_ml::Matrix::new(&data, rows, cols);
        let row_vecs: Vec<Vec<f64>> = (0..rows).map(|i| x.row(i).to_vec()).collect();
        let base = median(&mut y.to_vec());
        let mut f = vec![base; rows];
        let mut model = TreeEnsemble::empty(base);
        let mut leaf = vec![0usize; rows];
        for round in 0..params.iterations {
            let r: Vec<f64> = y.iter().zip(&f).map(|(y, f)| y - f).collect();
            let sign: Vec<f64> = r
                .iter()
                .map(|&v| if v == 0.0 { 0.0 } else { v.signum() })
                .collect();
            // One squared-loss tree on the signs; its leaf values are replaced below.
            let mut b = forust_booster(params, seed.wrapping_add(round as u64))
                .set_objective_type(forust_ml::objective::ObjectiveType::SquaredLoss)
                .set_iterations(1)
                .set_learning_rate(1.0)
                .set_base_score(0.0)
                .set_initialize_base_score(false);
            b.fit_unweighted(&m, &sign, None)?;
            let mut tree = TreeEnsemble::from_forust(&b)?;
            for (l, row) in leaf.iter_mut().zip(&row_vecs) {
                *l = tree.leaf_of(0, row).ok_or("a row reached no leaf")?;
            }
            // Leaf values: the shrunk median residual of the rows in the leaf (0 for a leaf
            // no training row reaches, such as a missing-value branch).
            for (v, &f) in tree.value.iter_mut().zip(&tree.feature) {
                if f == LEAF {
                    *v = 0.0;
                }
            }
            let mut by_leaf: std::collections::BTreeMap<usize, Vec<f64>> =
                std::collections::BTreeMap::new();
            for (&l, &ri) in leaf.iter().zip(&r) {
                by_leaf.entry(l).or_default().push(ri);
            }
            for (l, mut rs) in by_leaf {
                tree.value[l] = f64::from(params.learning_rate) * median(&mut rs);
            }
            for (fi, &l) in f.iter_mut().zip(&leaf) {
                *fi += tree.value[l];
            }
            model.append(&tree);
        }
        Ok(model)
    }
}

/// Median of `v` (the mean of the two middle values for an even count; 0 when empty).
fn median(v: &mut [f64]) -> f64 {
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// How the binary boosters make class probabilities (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GbtKind {
    /// Cumulative P(class > k) boosters.
    Ordinal,
    /// One booster per class.
    OneVsRest,
}

/// A fitted gradient-boosted classifier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GbtModel {
    /// Probability construction.
    pub kind: GbtKind,
    /// Number of classes K.
    pub n_classes: usize,
    /// Boosters: K − 1 (ordinal) or K (one-vs-rest).
    pub boosters: Vec<TreeEnsemble>,
    /// Temperature T dividing every raw score (1 = uncalibrated).
    pub temperature: f64,
    /// The settings it was trained with.
    pub params: GbtParams,
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

impl GbtModel {
    /// Fit on a feature table `x` (rows × cols, NaN = missing) with class labels `y` in
    /// `0..n_classes`. Single-threaded, so the trees do not depend on the thread count.
    pub fn fit(
        kind: GbtKind,
        x: ndarray::ArrayView2<f64>,
        y: &[usize],
        n_classes: usize,
        params: &GbtParams,
        seed: u64,
    ) -> Result<Self, BoostError> {
        let (rows, cols) = x.dim();
        if rows == 0 || rows != y.len() || n_classes < 2 {
            return Err(BoostError::invalid(format!(
                "cannot fit {n_classes} classes on {rows} rows with {} labels",
                y.len()
            )));
        }
        let data = col_major(x);
        let m = forust_ml::Matrix::new(&data, rows, cols);
        let targets: Vec<Vec<f64>> = match kind {
            GbtKind::Ordinal => (0..n_classes - 1)
                .map(|k| y.iter().map(|&l| f64::from(u8::from(l > k))).collect())
                .collect(),
            GbtKind::OneVsRest => (0..n_classes)
                .map(|k| y.iter().map(|&l| f64::from(u8::from(l == k))).collect())
                .collect(),
        };
        let mut boosters = Vec::with_capacity(targets.len());
        for (k, t) in targets.iter().enumerate() {
            let positives = t.iter().filter(|&&v| v > 0.5).count();
            if positives == 0 || positives == rows {
                return Err(BoostError::invalid(format!(
                    "booster {k}: the training rows hold one class only"
                )));
            }
            let mut b = forust_booster(params, seed.wrapping_add(k as u64))
                .set_iterations(params.iterations)
                .set_learning_rate(params.learning_rate);
            b.fit_unweighted(&m, t, None)?;
            boosters.push(TreeEnsemble::from_forust(&b)?);
        }
        Ok(GbtModel {
            kind,
            n_classes,
            boosters,
            temperature: 1.0,
            params: *params,
        })
    }

    /// Raw scores F_k(x) of one row (before the temperature).
    pub fn scores(&self, row: &[f64]) -> Vec<f64> {
        self.boosters.iter().map(|b| b.score(row)).collect()
    }

    /// Class probabilities from raw scores at temperature `t`.
    pub fn probabilities_from_scores(&self, scores: &[f64], t: f64) -> Vec<f64> {
        let k = self.n_classes;
        let mut p = vec![0.0; k];
        match self.kind {
            GbtKind::Ordinal => {
                let mut prev = 1.0f64;
                for (i, s) in scores.iter().enumerate().take(k - 1) {
                    let q = sigmoid(s / t).min(prev);
                    p[i] = prev - q;
                    prev = q;
                }
                p[k - 1] = prev;
            }
            GbtKind::OneVsRest => {
                for (pi, s) in p.iter_mut().zip(scores) {
                    *pi = sigmoid(s / t);
                }
                let total: f64 = p.iter().sum();
                if total > 0.0 {
                    p.iter_mut().for_each(|v| *v /= total);
                } else {
                    p.iter_mut().for_each(|v| *v = 1.0 / k as f64);
                }
            }
        }
        p
    }

    /// Class probabilities of one row.
    pub fn probabilities(&self, row: &[f64]) -> Vec<f64> {
        self.probabilities_from_scores(&self.scores(row), self.temperature)
    }

    /// Fit the temperature T on held-out raw scores and labels by minimising the mean
    /// negative log-likelihood over log T ∈ [ln 0.05, ln 20] (golden-section search).
    /// Returns the NLL before (T = 1) and after.
    pub fn calibrate(&mut self, scores: &[Vec<f64>], labels: &[usize]) -> (f64, f64) {
        let nll = |t: f64| {
            let s: f64 = scores
                .iter()
                .zip(labels)
                .map(|(sc, &l)| {
                    let p = self.probabilities_from_scores(sc, t);
                    -(p.get(l).copied().unwrap_or(0.0).max(1e-12)).ln()
                })
                .sum();
            s / labels.len().max(1) as f64
        };
        let before = nll(1.0);
        let (mut a, mut b) = (0.05f64.ln(), 20f64.ln());
        let g = (5f64.sqrt() - 1.0) / 2.0;
        let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
        let (mut fc, mut fd) = (nll(c.exp()), nll(d.exp()));
        for _ in 0..60 {
            if fc < fd {
                b = d;
                d = c;
                fd = fc;
                c = b - g * (b - a);
                fc = nll(c.exp());
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + g * (b - a);
                fd = nll(d.exp());
            }
        }
        let t = (0.5 * (a + b)).exp();
        let after = nll(t);
        if after < before {
            self.temperature = t;
            (before, after)
        } else {
            (before, before)
        }
    }

    /// Check every booster's table against `n_features` and the class count.
    pub fn check(&self, n_features: usize) -> Result<(), BoostError> {
        let want = match self.kind {
            GbtKind::Ordinal => self.n_classes.saturating_sub(1),
            GbtKind::OneVsRest => self.n_classes,
        };
        if self.n_classes < 2 || self.boosters.len() != want {
            return Err(BoostError::invalid(format!(
                "{} boosters for {} classes ({:?})",
                self.boosters.len(),
                self.n_classes,
                self.kind
            )));
        }
        if !(self.temperature.is_finite() && self.temperature > 0.0) {
            return Err(BoostError::invalid(format!(
                "temperature {} must be > 0",
                self.temperature
            )));
        }
        for (i, b) in self.boosters.iter().enumerate() {
            b.check(n_features).map_err(|e| BoostError::Booster {
                index: i,
                source: Box::new(e),
            })?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compact_ensemble_predicts_like_forust() {
        // Two informative features and one with missing values.
        let mut rng = crate::rng::Rng::new(7, 0, 0);
        let (rows, cols) = (400, 3);
        let mut x = ndarray::Array2::<f64>::zeros((rows, cols));
        let mut y = Vec::with_capacity(rows);
        for i in 0..rows {
            let a = rng.range(-1.0, 1.0);
            let b = rng.range(-1.0, 1.0);
            x[(i, 0)] = a;
            x[(i, 1)] = b;
            x[(i, 2)] = if i % 7 == 0 { f64::NAN } else { a + b };
            y.push(usize::from(a + 0.5 * b > 0.1));
        }
        let mut col_major = Vec::new();
        for c in 0..cols {
            col_major.extend(x.column(c).iter().copied());
        }
        let m = forust_ml::Matrix::new(&col_major, rows, cols);
        let t: Vec<f64> = y.iter().map(|&l| l as f64).collect();
        let mut b = forust_ml::GradientBooster::default()
            .set_iterations(30)
            .set_parallel(false);
        b.fit_unweighted(&m, &t, None).unwrap();
        let reference = b.predict(&m, false);
        let e = TreeEnsemble::from_forust(&b).unwrap();
        e.check(cols).unwrap();
        for (i, r) in reference.iter().enumerate() {
            let row: Vec<f64> = x.row(i).to_vec();
            assert!((e.score(&row) - r).abs() < 1e-9 * (1.0 + r.abs()));
        }
    }

    /// Reference: the definition of the median. With an uninformative feature no split
    /// helps, so LAD boosting predicts the sample median of y exactly; on a step with 20 %
    /// gross outliers it predicts the step (the median), where a mean would be pulled by
    /// the outliers (0.2 × 50 = 10 units).
    #[test]
    fn lad_boosting_predicts_the_conditional_median() {
        let params = GbtParams {
            iterations: 40,
            learning_rate: 0.5,
            max_depth: 3,
            min_leaf_weight: 5.0,
            ..GbtParams::default()
        };
        let y: Vec<f64> = (0..101).map(|i| ((i * 37) % 101) as f64).collect();
        let x = ndarray::Array2::<f64>::zeros((101, 1));
        let e = TreeEnsemble::fit_lad(x.view(), &y, &params, 1).unwrap();
        assert_eq!(e.score(&[0.0]), 50.0);
        let mut rng = crate::rng::Rng::new(3, 0, 0);
        let rows = 500;
        let mut x = ndarray::Array2::<f64>::zeros((rows, 1));
        let mut y = Vec::with_capacity(rows);
        for i in 0..rows {
            let a = rng.range(-1.0, 1.0);
            x[(i, 0)] = a;
            let step = if a > 0.0 { 1.0 } else { 0.0 };
            y.push(if i % 5 == 0 { step + 50.0 } else { step });
        }
        let e = TreeEnsemble::fit_lad(x.view(), &y, &params, 1).unwrap();
        e.check(1).unwrap();
        for a in [-0.8, -0.3, 0.3, 0.8] {
            let want = if a > 0.0 { 1.0 } else { 0.0 };
            assert!(
                (e.score(&[a]) - want).abs() < 0.05,
                "x = {a}: {}",
                e.score(&[a])
            );
        }
    }

    #[test]
    fn ordinal_probabilities_sum_to_one_and_stay_monotone() {
        let m = GbtModel {
            kind: GbtKind::Ordinal,
            n_classes: 4,
            boosters: vec![],
            temperature: 1.0,
            params: GbtParams::default(),
        };
        // Non-monotone raw scores (P(>1) > P(>0)) are clipped, never negative.
        let p = m.probabilities_from_scores(&[0.0, 2.0, -1.0], 1.0);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(p.iter().all(|&v| v >= 0.0));
        assert_eq!(p[1], 0.0);
    }
}
