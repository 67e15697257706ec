//! # Classifiers: from a labelled [`Dataset`] to a [`ModelArtifact`], evaluated honestly
//!
//! ```text
//! dataset dir ─Dataset::load→ Dataset ─train(TrainParams)→ ModelArtifact ─write→ FILE.json
//! ModelArtifact + Dataset ─evaluate→ Metrics (confusion, calibration, per-SNR / per-speed accuracy)
//! ModelArtifact + &[f64] ─predict→ Prediction (one signal, for `diagnose`)
//! ```
//!
//! ## Conventions
//! * **Labels** are the looseness severities in the fixed order of [`SEVERITIES`]
//!   (`tight, slight, moderate, severe`); a label is its index in `label_names`.
//! * **Features** are standardised by a [`Scaler`] fitted on the training split only:
//!   `z = (x − μ)/σ` with μ, σ over the finite training values (σ = 1 where σ = 0). An
//!   absent feature (`NaN`, e.g. z-direction features of a y-only signal) is imputed with
//!   the training mean, i.e. `z = 0`.
//! * **Splits are grouped**: a `group` (one simulated machine) is never shared between the
//!   training and the test side ([`grouped_stratified_kfold`], [`grouped_holdout`]).
//! * **Determinism**: every random choice is seeded from the user's `seed`; outputs use
//!   ordered containers only, so the same data and seed give identical predictions and
//!   identical artifact bytes.
//!
//! ## Backends
//! Behind the one [`Classifier`] trait: smartcore 0.7 (random forest, k-NN, decision tree,
//! Gaussian naive Bayes) and linfa 0.8 (multinomial logistic regression, one-vs-all SVM,
//! decision tree), plus the public looseness rule as a [`BaselineRule`]. Deliberately not
//! used: smartcore's SVC (panics in `predict` after a serde round trip, its multi-class form
//! does not serialise) and linfa-ensemble's random forest (no serde; vote ties broken
//! through a `HashMap`, so predictions change between calls).

mod artifact;
mod baseline;
mod boost;
mod dataset;
mod evidence;
mod figures;
mod metrics;
mod models;
mod rng;
mod scaler;
mod split;
mod train;

pub use crate::dataset::Manifest;
pub use artifact::{
    FeatureMismatch, ModelArtifact, Prediction, Provenance, ARTIFACT_FORMAT_VERSION,
    MAX_ARTIFACT_BYTES,
};
pub use baseline::{BaselineParams, BaselineRule};
pub use boost::{BoostError, GbtKind, GbtModel, GbtParams, TreeEnsemble};
pub use dataset::{Dataset, SEVERITIES};
pub use evidence::{
    baseline_gate, gate_probabilities, gate_probabilities_with, scale_loose_odds, DetectionScore,
    RobustEvidence, EVIDENCE_FEATURES, MIN_EVIDENCE_RATIO, NO_EVIDENCE_ODDS, ROBUST_EVIDENCE_SCORE,
};
pub use figures::{ConfusionFigure, ReliabilityFigure};
pub use metrics::{BinAccuracy, ClassMetrics, ConfusionMatrix, Metrics, ReliabilityBin, ECE_BINS};
pub use models::{
    argmax, decide_at, Algorithm, Classifier, FitContext, FittedModel, NaiveBayes, OneVsAllSvm,
    KNN_K, RF_TREES,
};
pub use rng::SplitMix64;
pub use scaler::Scaler;
pub use split::{grouped_holdout, grouped_stratified_kfold, Fold};
pub use train::{
    cross_validate, evaluate, evaluate_detection, evaluate_dir, fit_artifact, loose_vs_tight,
    train, train_dir, AlgoChoice, AlgoScore, CvSummary, EvaluateParams, EvaluationReport,
    FamilyScore, TrainParams, TrainReport, ValidTrainParams,
};

/// Everything that can go wrong in the classifier stage.
#[derive(Debug, thiserror::Error)]
pub enum ClassifyError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// File path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A dataset file is malformed at a known place.
    #[error("{path}:{line}:{column}: {}", crate::error::with_cause(.message, .cause.as_ref()))]
    Parse {
        /// File path.
        path: String,
        /// 1-based line number.
        line: u64,
        /// 1-based column number (field index for CSV).
        column: u64,
        /// What is wrong (empty when the parser's error says it).
        message: String,
        /// The parser's error, when there is one.
        #[source]
        cause: Option<crate::error::Cause>,
    },
    /// A dataset is inconsistent as a whole (sizes, names, checksums).
    #[error("dataset {path}: {}", crate::error::with_cause(.message, .cause.as_ref()))]
    Dataset {
        /// Dataset directory or `<memory>`.
        path: String,
        /// What is wrong.
        message: String,
        /// The underlying error, when there is one.
        #[source]
        cause: Option<crate::error::Cause>,
    },
    /// Invalid parameters (the constraint and the value).
    #[error("invalid parameter: {0}")]
    Params(String),
    /// An artifact is malformed, of an unknown version, or fails its checksum.
    #[error("model artifact {origin}: {}", crate::error::with_cause(.message, .cause.as_ref()))]
    Artifact {
        /// File path or `<memory>`.
        origin: String,
        /// What is wrong.
        message: String,
        /// The underlying error, when there is one.
        #[source]
        cause: Option<crate::error::Cause>,
    },
    /// The artifact's feature names differ from the running feature extractor's.
    #[error("{0}")]
    Features(#[from] FeatureMismatch),
    /// A backend failed to fit or predict.
    #[error("{algorithm}: {}", crate::error::with_cause(.message, .cause.as_ref()))]
    Backend {
        /// Algorithm name.
        algorithm: &'static str,
        /// What failed (may be empty when the cause says it all).
        message: String,
        /// The backend's error, when there is one.
        #[source]
        cause: Option<crate::error::Cause>,
    },
    /// Writing an output file failed.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
    /// Drawing a figure failed.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
}

impl ClassifyError {
    /// Whether the error is caused by user input (files, parameters) rather than by a
    /// backend or the file system on output. The CLI maps this to exit code 2.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            ClassifyError::Read { .. }
                | ClassifyError::Parse { .. }
                | ClassifyError::Dataset { .. }
                | ClassifyError::Params(_)
                | ClassifyError::Artifact { .. }
                | ClassifyError::Features(_)
        )
    }
}

pub use crate::dataset::sha256_hex;

/// SHA-256 of `bytes` as `sha256:<64 lowercase hex digits>`: [`sha256_hex`] with the tag
/// that model artifacts use for their own checksum and for the training manifest's.
pub fn sha256_tagged(bytes: &[u8]) -> String {
    format!("sha256:{}", sha256_hex(bytes))
}
