//! What a training run is asked for: the algorithm choice (one or all, with its CLI names)
//! and the training parameters, checked once into [`ValidTrainParams`].

use super::*;

/// Which algorithms `train` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlgoChoice {
    /// One algorithm.
    One(Algorithm),
    /// Every algorithm (baseline included when its features exist); the best by mean
    /// grouped-CV balanced accuracy is kept (ties to the earlier one in [`Algorithm::ALL`]).
    All,
}

/// Every choice, in help order: each algorithm of [`Algorithm::ALL`], then `all`.
pub(super) const ALGO_CHOICES: [AlgoChoice; Algorithm::ALL.len() + 1] = {
    let mut out = [AlgoChoice::All; Algorithm::ALL.len() + 1];
    let mut i = 0;
    while i < Algorithm::ALL.len() {
        out[i] = AlgoChoice::One(Algorithm::ALL[i]);
        i += 1;
    }
    out
};

/// The CLI names: an algorithm's [`Algorithm::name`], or `all`.
impl clap::ValueEnum for AlgoChoice {
    fn value_variants<'a>() -> &'a [Self] {
        &ALGO_CHOICES
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(match self {
            AlgoChoice::One(a) => a.name(),
            AlgoChoice::All => "all",
        }))
    }
}

impl std::str::FromStr for AlgoChoice {
    type Err = ClassifyError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "all" {
            Ok(AlgoChoice::All)
        } else {
            s.parse().map(AlgoChoice::One).map_err(|_| {
                ClassifyError::Params(format!(
                    "unknown algorithm `{s}` (expected all, {})",
                    Algorithm::ALL.map(|a| a.name()).join(", ")
                ))
            })
        }
    }
}

/// Training parameters (unchecked); [`TrainParams::validate`] is the way to use them.
#[derive(Debug, Clone)]
pub struct TrainParams {
    /// Algorithm(s).
    pub algo: AlgoChoice,
    /// Grouped CV folds (≥ 2).
    pub folds: usize,
    /// Seed for splits and backends.
    pub seed: u64,
    /// Test fraction of the grouped hold-out (0, 0.5].
    pub holdout_fraction: f64,
    /// Feature names and classes of the baseline rule.
    pub baseline: BaselineParams,
    /// Model inputs: `None` = every feature of the dataset; listed names the dataset lacks
    /// are skipped (none present: every feature).
    pub features: Option<Vec<String>>,
}

impl Default for TrainParams {
    fn default() -> Self {
        TrainParams {
            algo: AlgoChoice::One(Algorithm::Rf),
            folds: 5,
            seed: 42,
            holdout_fraction: 0.2,
            baseline: BaselineParams::default(),
            features: None,
        }
    }
}

/// Checked [`TrainParams`].
#[derive(Debug, Clone)]
pub struct ValidTrainParams(TrainParams);

impl TrainParams {
    /// Check the constraints: `folds ≥ 2`, `0 < holdout_fraction ≤ 0.5`.
    pub fn validate(self) -> Result<ValidTrainParams, ClassifyError> {
        if self.folds < 2 {
            return Err(ClassifyError::Params(format!(
                "folds must be >= 2, got {}",
                self.folds
            )));
        }
        if !(self.holdout_fraction > 0.0 && self.holdout_fraction <= 0.5) {
            return Err(ClassifyError::Params(format!(
                "holdout_fraction must be in (0, 0.5], got {}",
                self.holdout_fraction
            )));
        }
        Ok(ValidTrainParams(self))
    }
}

impl ValidTrainParams {
    /// The checked parameters.
    pub fn get(&self) -> &TrainParams {
        &self.0
    }
}
