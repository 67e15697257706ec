//! Grouped, stratified splits: a group (simulated machine) is never on both sides.
//!
//! ```text
//! 1. per group g: label histogram h_g (over its signals)
//! 2. groups shuffled with SplitMix64(seed), then stably sorted by size, largest first
//! 3. each group goes to the fold f minimising the increase of Σ_c (n_fc − N_c/k)²,
//!    ties to the smaller fold, then the lower index (greedy, as StratifiedGroupKFold)
//! ```
//!
//! # References
//! scikit-learn `StratifiedGroupKFold` (greedy assignment of groups to folds by label
//! distribution).

use super::{ClassifyError, SplitMix64};
use std::collections::BTreeMap;

/// One fold: row indices on each side (ascending).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fold {
    /// Training rows.
    pub train: Vec<usize>,
    /// Test rows.
    pub test: Vec<usize>,
}

/// Grouped stratified k-fold over rows with `labels` (indices `< n_classes`) and `groups`.
///
/// Fails when there are fewer distinct groups than `k` or `k < 2`.
pub fn grouped_stratified_kfold(
    labels: &[usize],
    groups: &[u64],
    n_classes: usize,
    k: usize,
    seed: u64,
) -> Result<Vec<Fold>, ClassifyError> {
    if k < 2 {
        return Err(ClassifyError::Params(format!(
            "folds must be >= 2, got {k}"
        )));
    }
    if labels.len() != groups.len() {
        return Err(ClassifyError::Params(format!(
            "{} labels but {} groups",
            labels.len(),
            groups.len()
        )));
    }
    let n_classes = n_classes.max(labels.iter().map(|&l| l + 1).max().unwrap_or(0));
    let mut hist: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
    for (&l, &g) in labels.iter().zip(groups) {
        hist.entry(g).or_insert_with(|| vec![0; n_classes])[l] += 1;
    }
    if hist.len() < k {
        return Err(ClassifyError::Params(format!(
            "{k} grouped folds need at least {k} distinct groups, the dataset has {}",
            hist.len()
        )));
    }
    let mut order: Vec<(u64, Vec<usize>)> = hist.into_iter().collect();
    SplitMix64::from_seed(seed).shuffle(&mut order);
    order.sort_by_key(|(_, h)| std::cmp::Reverse(h.iter().sum::<usize>()));

    let mut totals = vec![0usize; n_classes];
    for &l in labels {
        totals[l] += 1;
    }
    let target: Vec<f64> = totals.iter().map(|&t| t as f64 / k as f64).collect();
    let mut fold_counts = vec![vec![0usize; n_classes]; k];
    let mut fold_of: BTreeMap<u64, usize> = BTreeMap::new();
    for (g, h) in &order {
        let mut best = (f64::INFINITY, usize::MAX, 0usize);
        for (f, counts) in fold_counts.iter().enumerate() {
            // Marginal cost of adding the group to this fold.
            let cost: f64 = (0..n_classes)
                .map(|c| {
                    let before = counts[c] as f64 - target[c];
                    let after = (counts[c] + h[c]) as f64 - target[c];
                    after * after - before * before
                })
                .sum();
            let size: usize = counts.iter().sum();
            if cost < best.0 || (cost == best.0 && size < best.1) {
                best = (cost, size, f);
            }
        }
        let f = best.2;
        for c in 0..n_classes {
            fold_counts[f][c] += h[c];
        }
        fold_of.insert(*g, f);
    }
    let mut folds = vec![
        Fold {
            train: Vec::new(),
            test: Vec::new(),
        };
        k
    ];
    for (i, g) in groups.iter().enumerate() {
        let f = fold_of.get(g).copied().unwrap_or(0);
        for (j, fold) in folds.iter_mut().enumerate() {
            if j == f {
                fold.test.push(i);
            } else {
                fold.train.push(i);
            }
        }
    }
    if let Some(j) = folds.iter().position(|f| f.test.is_empty()) {
        return Err(ClassifyError::Params(format!(
            "grouped fold {j} is empty (groups too uneven for {k} folds)"
        )));
    }
    Ok(folds)
}

/// Grouped stratified hold-out with about `test_fraction` of the rows on the test side:
/// fold 0 of a grouped stratified `round(1/test_fraction)`-fold split.
pub fn grouped_holdout(
    labels: &[usize],
    groups: &[u64],
    n_classes: usize,
    test_fraction: f64,
    seed: u64,
) -> Result<Fold, ClassifyError> {
    if !(test_fraction > 0.0 && test_fraction <= 0.5) {
        return Err(ClassifyError::Params(format!(
            "test fraction must be in (0, 0.5], got {test_fraction}"
        )));
    }
    let k = (1.0 / test_fraction).round() as usize;
    let mut folds = grouped_stratified_kfold(labels, groups, n_classes, k, seed)?;
    Ok(folds.swap_remove(0))
}
