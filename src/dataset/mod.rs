//! Labelled datasets swept across the fault parameters: `rotordx generate`.
//!
//! Signal i depends only on (master seed, i): its machine variant on (seed, group), its fault
//! and operating point, measurement errors and noise on separate streams of (seed, i). So a
//! dataset is byte-identical whatever the thread count, and shards (`i mod N`) merge into
//! exactly the dataset a single run writes.
//!
//! On disk (`datasets/<name>/`, readable without rotordx):
//! ```text
//! spec.toml            the effective generation spec (after command-line overrides)
//! records/NNNNNN.json  one per signal: labels, parameters, features, signal checksum
//! signals/NNNNNN.npy   float64 [samples, channels] in metres (y, then z unless y-only)
//! labels.csv           id,group,severity,contact,motion_form,kb1_ratio,kb_n_m,delta1_m,cbl_ns_m,rpm,snr_db,y_only,family,
//!                      soft_fraction,contact_fraction,kb_eq_n_m,kb_eq_ratio,stiffness_loss,
//!                      misalignment_2x,bow_um,probe_runout_um,speed_wander
//! params.csv           id,fs_hz,record_s,unbalance_scale,unbalance_phase_rad,gain,dc_bias_um,runout_um,…
//! features.csv         id,<feature names in extractor order> (NaN = absent, e.g. orbit on y-only)
//! dataset.parquet      labels + params + features, one row per signal (`columnar`)
//! signals.arrow        npy signals only: every signal in one Arrow IPC file (`columnar`)
//! manifest.json        spec, seed, versions, counts, SHA-256 of every file — written last
//! ```
//! A `[confounders]` table (2X misalignment, bow, probe runout, speed wander, coloured noise,
//! pickup, quantisation; all off by default) is drawn and applied by `confound`, which also
//! turns the simulator's loose-link statistics into the physics labels.
//!
//! A file is written to a temporary name and renamed, a record only after its signal: a
//! killed run leaves nothing that a later run trusts but is truncated, and `generate` on an
//! existing directory verifies what is there and produces only what is missing.

mod columnar;
mod confound;
mod examples;
mod generate;
mod labels;
mod manifest;
mod refeature;
mod spec;
mod store;

pub use columnar::{signals_batch, signals_schema, DATASET_PARQUET, SIGNALS_ARROW};
pub use confound::{ConfounderPlan, ConfounderSpec, PhysicsLabels};
pub use examples::*;
pub use generate::*;
pub(crate) use labels::parse_f64;
pub use labels::{
    LabelRow, LabelsError, LabelsTable, CONFOUNDER_LABEL_COLUMNS, LABEL_COLUMNS,
    PHYSICS_LABEL_COLUMNS, REQUIRED_LABEL_COLUMNS,
};
pub use manifest::{read_manifest, Manifest};
pub use refeature::*;
pub use spec::*;
pub use store::*;

/// Errors of dataset generation and I/O.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// Bad spec (message names the file and key).
    #[error("{0}")]
    Spec(String),
    /// Model error.
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// Simulation error of a signal.
    #[error("signal {id}: {source}")]
    Simulation {
        /// Signal index.
        id: usize,
        /// Cause.
        source: crate::dynamics::DynamicsError,
    },
    /// Feature extraction error of a signal.
    #[error("signal {id}: features: {source}")]
    Features {
        /// Signal index.
        id: usize,
        /// Cause.
        source: crate::features::FeatureError,
    },
    /// A file that cannot be read or written.
    #[error("{path}: {source}")]
    Io {
        /// Path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A spec file that cannot be read.
    #[error("{path}: cannot read the spec: {source}")]
    ReadSpec {
        /// Path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A JSON file (manifest, record) that does not parse or serialise.
    #[error("{path}: {source}")]
    Json {
        /// Path.
        path: String,
        /// Cause.
        source: serde_json::Error,
    },
    /// Any other file content or encoding error (TOML, npy, Parquet, Arrow).
    #[error("{path}: {source}")]
    Format {
        /// Path.
        path: String,
        /// Cause.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A dataset that does not verify.
    #[error("{0}")]
    Corrupt(String),
    /// A spec file that does not parse or breaks a constraint (`origin` names the file).
    #[error("{origin}: {cause}")]
    SpecFile {
        /// The file (or `<…>` for embedded text).
        origin: String,
        /// The TOML error or the [`SpecError`].
        #[source]
        cause: crate::error::Cause,
    },
    /// The columnar tables could not be encoded (an Arrow or JSON error).
    #[error("{0}")]
    Encode(#[source] crate::error::Cause),
    /// Bad option.
    #[error("{0}")]
    Invalid(String),
    /// A parameter that breaks its constraint (a front end names it its own way).
    #[error("{0}")]
    Param(#[source] crate::error::ParamError),
    /// A signal count that breaks the spec's constraint (`rotordx generate --count`).
    #[error("{source}")]
    Count {
        /// The count given.
        count: usize,
        /// The constraint.
        source: SpecError,
    },
    /// The worker pool of the requested size could not be built.
    #[error("{0}")]
    Threads(#[source] rayon::ThreadPoolBuildError),
}

impl DatasetError {
    /// A bad spec, option, rotor, file or dataset is input; a simulation or feature
    /// failure of one generated signal is an internal failure.
    pub fn is_input(&self) -> bool {
        !matches!(
            self,
            DatasetError::Simulation { .. } | DatasetError::Features { .. }
        )
    }
}

impl DatasetError {
    /// A read or write failure of `path`.
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        DatasetError::Io {
            path: path.display().to_string(),
            source,
        }
    }

    /// A JSON file `path` that does not parse or serialise.
    pub(crate) fn json(path: &std::path::Path, source: serde_json::Error) -> Self {
        DatasetError::Json {
            path: path.display().to_string(),
            source,
        }
    }

    /// Any other content or encoding error of `path`.
    pub(crate) fn format(
        path: &std::path::Path,
        source: impl Into<Box<dyn std::error::Error + Send + Sync>>,
    ) -> Self {
        DatasetError::Format {
            path: path.display().to_string(),
            source: source.into(),
        }
    }
}

impl From<crate::io::WriteError> for DatasetError {
    fn from(e: crate::io::WriteError) -> Self {
        DatasetError::Io {
            path: e.path,
            source: e.source,
        }
    }
}

/// A generation-spec constraint that does not hold (the message names the key, the
/// constraint and the value).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct SpecError(pub String);

impl From<String> for SpecError {
    fn from(m: String) -> Self {
        SpecError(m)
    }
}

impl From<&str> for SpecError {
    fn from(m: &str) -> Self {
        SpecError(m.to_string())
    }
}

/// A `.npy` file this reader does not take (what is wrong, and the parser's error when
/// a number of the shape does not parse).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}{}", .cause.as_ref().map(|c| format!(": {c}")).unwrap_or_default())]
pub struct NpyError {
    /// What is wrong.
    pub message: String,
    /// The shape number that does not parse.
    #[source]
    pub cause: Option<std::num::ParseIntError>,
}

impl From<&str> for NpyError {
    fn from(m: &str) -> Self {
        NpyError {
            message: m.to_string(),
            cause: None,
        }
    }
}

impl From<String> for NpyError {
    fn from(message: String) -> Self {
        NpyError {
            message,
            cause: None,
        }
    }
}

/// Severity label from k_b1/k_b.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// k_b1/k_b ≥ 0.5.
    Tight,
    /// [0.05, 0.5).
    Slight,
    /// [0.01, 0.05).
    Moderate,
    /// < 0.01.
    Severe,
}

impl Severity {
    /// All classes in order.
    pub const ALL: [Severity; 4] = [
        Severity::Tight,
        Severity::Slight,
        Severity::Moderate,
        Severity::Severe,
    ];

    /// The class of a stiffness ratio.
    pub fn from_ratio(r: f64) -> Self {
        if r >= 0.5 {
            Severity::Tight
        } else if r >= 0.05 {
            Severity::Slight
        } else if r >= 0.01 {
            Severity::Moderate
        } else {
            Severity::Severe
        }
    }

    /// The lower-case names of [`Severity::ALL`], in order (the `severity` column of
    /// `labels.csv`, and the class names of a classifier in label-index order).
    pub const NAMES: [&'static str; 4] = [
        Severity::ALL[0].name(),
        Severity::ALL[1].name(),
        Severity::ALL[2].name(),
        Severity::ALL[3].name(),
    ];

    /// Lower-case name.
    pub const fn name(self) -> &'static str {
        match self {
            Severity::Tight => "tight",
            Severity::Slight => "slight",
            Severity::Moderate => "moderate",
            Severity::Severe => "severe",
        }
    }

    /// The class of a lower-case name, `None` for any other text.
    pub fn from_name(name: &str) -> Option<Self> {
        Severity::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Position in [`Severity::ALL`] (the label index).
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The lower-case name ([`Severity::name`]), padded as the format asks.
impl std::fmt::Display for Severity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}
