//! The crate-level error: every stage's error converts into [`Error`] by `?`, and each
//! answers [`Error::is_input`] — bad user input or parameters (a front end's exit code 2)
//! against an internal failure (exit code 1).

/// Any rotordx stage error, with its source kept.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Rotor specification.
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// Finite-element assembly.
    #[error(transparent)]
    Assembly(#[from] crate::fe::AssemblyError),
    /// Linear algebra.
    #[error(transparent)]
    Linalg(#[from] crate::linalg::LinalgError),
    /// Eigen-analysis.
    #[error(transparent)]
    Modal(#[from] crate::modal::ModalError),
    /// Time integration.
    #[error(transparent)]
    Dynamics(#[from] crate::dynamics::DynamicsError),
    /// Signals and their files.
    #[error(transparent)]
    Signal(#[from] crate::signal::SignalError),
    /// Feature extraction.
    #[error(transparent)]
    Feature(#[from] crate::features::FeatureError),
    /// Dataset generation and storage.
    #[error(transparent)]
    Dataset(#[from] crate::dataset::DatasetError),
    /// The labels table of a dataset.
    #[error(transparent)]
    Labels(#[from] crate::dataset::LabelsError),
    /// Classifiers, datasets read for training, model artifacts.
    #[error(transparent)]
    Classify(#[from] crate::classify::ClassifyError),
    /// Diagnosis.
    #[error(transparent)]
    Diagnose(#[from] crate::diagnose::DiagnoseError),
    /// Windowed diagnosis of a long record.
    #[error(transparent)]
    Trend(#[from] crate::trend::TrendError),
    /// Inverse identification.
    #[error(transparent)]
    Identify(#[from] crate::identify::IdentifyError),
    /// Reproduction of the paper.
    #[error(transparent)]
    Reproduce(#[from] crate::reproduce::ReproduceError),
    /// Machine twins.
    #[error(transparent)]
    Twin(#[from] crate::twin::TwinError),
    /// Figures.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// Output files.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
}

impl Error {
    /// Whether the error is caused by the input (a file, a parameter, an option) rather
    /// than by a failure inside rotordx; each stage error decides for its own variants.
    pub fn is_input(&self) -> bool {
        match self {
            Error::Model(e) => e.is_input(),
            Error::Assembly(e) => e.is_input(),
            Error::Linalg(e) => e.is_input(),
            Error::Modal(e) => e.is_input(),
            Error::Dynamics(e) => e.is_input(),
            Error::Signal(e) => e.is_input(),
            Error::Feature(e) => e.is_input(),
            Error::Dataset(e) => e.is_input(),
            Error::Labels(e) => e.is_input(),
            Error::Classify(e) => e.is_input(),
            Error::Diagnose(e) => e.is_input(),
            Error::Trend(e) => e.is_input(),
            Error::Identify(e) => e.is_input(),
            Error::Reproduce(e) => e.is_input(),
            Error::Twin(e) => e.is_input(),
            Error::Plot(e) => e.is_input(),
            Error::Write(e) => e.is_input(),
        }
    }
}

/// The underlying error an error keeps as its [`source`](std::error::Error::source).
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

/// `message: cause` (or either alone when the other is empty or absent): the text of an
/// error that states what failed and keeps the cause as its source.
pub(crate) fn with_cause(message: &str, cause: Option<&Cause>) -> String {
    match (message.is_empty(), cause) {
        (_, None) => message.to_string(),
        (true, Some(c)) => c.to_string(),
        (false, Some(c)) => format!("{message}: {c}"),
    }
}

/// A parameter of a library call that breaks its constraint. `param` is the parameter's
/// name in the library (the field of its parameter struct), by which a front end finds
/// its own name for it (the CLI shows its option, `--windows`); the library's text says
/// `label` instead: `the window length must be > 0 s, got 0`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{label} {message}")]
pub struct ParamError {
    /// The parameter's field name (`window_s`, `rpm_range`).
    pub param: &'static str,
    /// The parameter in words, as the library's message names it.
    pub label: &'static str,
    /// The constraint and the value given (`must be > 0 s, got 0`).
    pub message: String,
}

impl ParamError {
    /// A parameter error.
    pub fn new(param: &'static str, label: &'static str, message: impl Into<String>) -> Self {
        ParamError {
            param,
            label,
            message: message.into(),
        }
    }
}

impl Error {
    /// The parameter error this error is or was caused by, if any.
    pub fn param_error(&self) -> Option<&ParamError> {
        let mut e: Option<&(dyn std::error::Error + 'static)> = Some(self);
        while let Some(x) = e {
            if let Some(p) = x.downcast_ref::<ParamError>() {
                return Some(p);
            }
            e = x.source();
        }
        None
    }
}

/// A name that is none of a type's spellings (the `FromStr` error of the enums with
/// command-line names; the message lists the names it takes).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct UnknownName(pub String);

impl From<String> for UnknownName {
    fn from(m: String) -> Self {
        UnknownName(m)
    }
}
