//! The errors of a diagnosis ([`DiagnoseError`]) and the hint its unit check gives: what
//! can go wrong reading a record, a model or its ranges, kept apart from the reading itself.

/// Errors of diagnosis.
#[derive(Debug, thiserror::Error)]
pub enum DiagnoseError {
    /// The signal cannot be analysed (too short, no speed, …): a user-input problem.
    #[error("{0}")]
    Input(String),
    /// A channel beyond 10 cm: not a shaft displacement, most likely a wrong unit.
    #[error("channel `{channel}` reaches {max_m:.3e} m: not a shaft displacement ({UNIT_HINT})")]
    NotDisplacement {
        /// The channel.
        channel: String,
        /// Its largest absolute value (m).
        max_m: f64,
    },
    /// A parameter that breaks its constraint (a front end names it its own way).
    #[error("{0}")]
    Param(#[source] crate::error::ParamError),
    /// The model failed.
    #[error("model: {0}")]
    Model(String),
    /// The reference dataset could not be read.
    #[error(transparent)]
    Dataset(crate::classify::ClassifyError),
    /// The record could not be cut or rebuilt (a signal constraint).
    #[error(transparent)]
    Signal(#[from] crate::signal::SignalError),
    /// Feature extraction failed on the record.
    #[error(transparent)]
    Features(#[from] crate::features::FeatureError),
    /// The baseline record failed.
    #[error("baseline: {0}")]
    Baseline(#[source] Box<DiagnoseError>),
    /// The figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// The classifier failed to load or predict.
    #[error("model: {0}")]
    Classifier(#[source] crate::classify::ClassifyError),
    /// The embedded reference ranges do not parse.
    #[error("model: embedded ranges: {0}")]
    EmbeddedRanges(#[source] serde_json::Error),
}

impl DiagnoseError {
    /// Whether the record, the options or an input file is at fault (else the model or
    /// the embedded data is).
    pub fn is_input(&self) -> bool {
        match self {
            DiagnoseError::Input(_)
            | DiagnoseError::NotDisplacement { .. }
            | DiagnoseError::Param(_)
            | DiagnoseError::Dataset(_)
            | DiagnoseError::Signal(_)
            | DiagnoseError::Features(_)
            | DiagnoseError::Plot(_) => true,
            DiagnoseError::Baseline(e) => e.is_input(),
            DiagnoseError::Model(_)
            | DiagnoseError::Classifier(_)
            | DiagnoseError::EmbeddedRanges(_) => false,
        }
    }
}

/// What [`DiagnoseError::NotDisplacement`] asks the caller to check (a front end names its
/// own option for the unit).
pub const UNIT_HINT: &str = "check the unit suffix or the unit given";
