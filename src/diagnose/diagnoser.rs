//! The front door of diagnosis: a checked [`Diagnoser`] (models and reference ranges that
//! fit the running feature extractor) and the [`Context`] of a record (what the user knows
//! about the machine). The CLI, `trend`, the Python package and a Rust caller all go through
//! it, so none of them can skip a check another makes.

use super::{
    baseline::{against, diagnose_against_stored, Readers},
    check_model, default_model, default_ranges, diagnose, Baseline, DiagnoseError, DiagnoseParams,
    DiagnosisReport, ReferenceRanges, ValidDiagnoseParams,
};
use crate::classify::ModelArtifact;
use crate::signal::{check_default_vertical, Signal};

/// What the user knows about the machine and the record: channels, speed, spin sense, probe
/// frame ([`DiagnoseParams`], checked), and baseline records of the machine when it was tight.
#[derive(Debug, Clone, Default)]
pub struct Context {
    /// The record's options, checked.
    pub params: ValidDiagnoseParams,
    /// Baseline records (none: a one-record reading).
    pub baselines: Vec<Baseline>,
}

impl Context {
    /// A context from unchecked options ([`DiagnoseParams::validate`]).
    pub fn new(params: DiagnoseParams) -> Result<Self, DiagnoseError> {
        Ok(Self {
            params: params.validate()?,
            baselines: Vec::new(),
        })
    }

    /// The context with one more baseline record (its speed in rev/min when known).
    pub fn with_baseline(
        mut self,
        signal: Signal,
        rpm: Option<f64>,
    ) -> Result<Self, DiagnoseError> {
        if let Some(r) = rpm {
            if !(r.is_finite() && super::RPM_RANGE.contains(&r)) {
                return Err(DiagnoseError::Input(format!(
                    "baseline rpm must be in {}–{} rev/min, got {r}",
                    super::RPM_RANGE.start(),
                    super::RPM_RANGE.end()
                )));
            }
        }
        self.baselines.push(Baseline { signal, rpm });
        Ok(self)
    }
}

/// A checked diagnosis: the one-record model with its reference ranges and the baseline
/// model, each known to fit the running feature extractor.
///
/// ```
/// use rotordx::diagnose::{Context, Diagnoser};
/// use rotordx::signal::{Channel, LengthUnit, Signal};
/// // 2 s of a 1X vibration at 50 Hz (3000 rev/min), 10 µm, sampled at 5120 Hz.
/// let y: Vec<f64> = (0..10240).map(|k| 10.0 * (std::f64::consts::TAU * 50.0 * k as f64 / 5120.0).cos()).collect();
/// let signal = Signal::new(5120.0, 0.0, vec![Channel::new("y", LengthUnit::Um, y)]).unwrap();
/// let context = Context::new(rotordx::diagnose::DiagnoseParams { rpm: Some(3000.0), ..Default::default() }).unwrap();
/// let report = Diagnoser::embedded().unwrap().diagnose(&signal, &context).unwrap();
/// assert_eq!(report.severity, rotordx::dataset::Severity::Tight);
/// ```
#[derive(Debug)]
pub struct Diagnoser {
    model: ModelArtifact,
    ranges: ReferenceRanges,
    pairs: ModelArtifact,
    /// The machine's own tight record and what it is (a calibrated twin's).
    stored: Option<(Baseline, String)>,
    /// Pool the one-record model with the baseline model in a baseline reading.
    pooled: bool,
}

impl Diagnoser {
    /// The shipped models (`models/classifiers/default.rdxm`, `pairs.rdxm`) and ranges.
    pub fn embedded() -> Result<Self, DiagnoseError> {
        Ok(Self {
            model: default_model()?,
            ranges: default_ranges()?,
            pairs: default_pair_model()?,
            stored: None,
            pooled: false,
        })
    }

    /// A one-record `model` with the reference `ranges` of its training data, and the
    /// shipped baseline model. Fails when the model does not fit the running extractor
    /// (feature set, names) or the ranges were computed for another feature set.
    pub fn new(model: ModelArtifact, ranges: ReferenceRanges) -> Result<Self, DiagnoseError> {
        check_model(&model)?;
        if ranges.feature_set_version != model.feature_set_version {
            return Err(DiagnoseError::Input(format!(
                "the reference ranges are of feature set {}, the model's is {}: compute them from the model's training data (`rotordx dataset ranges`)",
                ranges.feature_set_version, model.feature_set_version
            )));
        }
        Ok(Self {
            model,
            ranges,
            pairs: default_pair_model()?,
            stored: None,
            pooled: false,
        })
    }

    /// The diagnoser with the machine's own tight record (`what` names it in reports): a
    /// context without baselines is then read against it ([`diagnose_against_stored`]).
    pub fn with_stored_baseline(mut self, baseline: Baseline, what: impl Into<String>) -> Self {
        self.stored = Some((baseline, what.into()));
        self
    }

    /// The diagnoser whose baseline readings pool the one-record model with the baseline
    /// model ([`super::pool_probabilities`]), the class their arg-max: for a machine's own
    /// model (a twin), which knows the design the generic baseline model does not.
    pub fn pooling_with_baseline_model(mut self) -> Self {
        self.pooled = true;
        self
    }

    /// The stored tight record, if any.
    pub fn stored_baseline(&self) -> Option<&Baseline> {
        self.stored.as_ref().map(|(b, _)| b)
    }

    /// The diagnoser with another baseline model (`rotordx train --pairs`); it must read
    /// exactly [`crate::monitor::pair_feature_names`].
    pub fn with_pair_model(mut self, pairs: ModelArtifact) -> Result<Self, DiagnoseError> {
        check_pair_model(&pairs)?;
        self.pairs = pairs;
        Ok(self)
    }

    /// The one-record model.
    pub fn model(&self) -> &ModelArtifact {
        &self.model
    }

    /// The reference ranges.
    pub fn ranges(&self) -> &ReferenceRanges {
        &self.ranges
    }

    /// Diagnose `signal` in `context`: against its baselines with the baseline model when
    /// there are any ([`diagnose_against`]), else against the stored tight record when the
    /// diagnoser has one ([`diagnose_against_stored`]), else as one record ([`diagnose`]).
    /// Baselines in the context take the place of a stored one. Without a
    /// named vertical channel (`params.y`), a record (or baseline) whose default vertical
    /// channel is a horizontal one is refused
    /// ([`crate::signal::check_default_vertical`]).
    pub fn diagnose(
        &self,
        signal: &Signal,
        context: &Context,
    ) -> Result<DiagnosisReport, DiagnoseError> {
        if context.params.y.is_none() {
            check_default_vertical(signal)?;
            for b in &context.baselines {
                check_default_vertical(&b.signal)?;
            }
        }
        let readers = Readers {
            model: &self.model,
            ranges: &self.ranges,
            pairs: &self.pairs,
            pooled: self.pooled,
        };
        match (context.baselines.as_slice(), &self.stored) {
            ([], Some((b, what))) => {
                diagnose_against_stored(signal, (b, what), &readers, &context.params)
            }
            ([], None) => diagnose(signal, &self.model, &self.ranges, &context.params),
            (baselines, _) => against(signal, baselines, &readers, &context.params),
        }
    }
}

/// The shipped baseline model (`models/classifiers/pairs.rdxm`), embedded in the binary.
pub const PAIR_MODEL_BYTES: &[u8] = include_bytes!("../../models/classifiers/pairs.rdxm");

/// The shipped baseline model ([`PAIR_MODEL_BYTES`]), checked.
pub fn default_pair_model() -> Result<ModelArtifact, DiagnoseError> {
    let m = ModelArtifact::from_trusted_bytes(PAIR_MODEL_BYTES, "embedded baseline model")
        .map_err(DiagnoseError::Classifier)?;
    check_pair_model(&m)?;
    Ok(m)
}

/// How the refusal of a model that is no baseline model ends: what to train instead (a
/// front end names its own command for it).
pub const PAIR_MODEL_HINT: &str = "train one on a dataset of baseline pairs";

/// A baseline model must read exactly the pair features of this rotordx, in order.
pub fn check_pair_model(m: &ModelArtifact) -> Result<(), DiagnoseError> {
    let want = crate::monitor::pair_feature_names();
    if m.feature_set_version != crate::features::FEATURE_SET_VERSION || m.feature_names != want {
        return Err(DiagnoseError::Model(format!(
            "not a baseline model of this rotordx: it reads {} features of feature set {}, a baseline model reads the {} pair features of feature set {} ({})",
            m.feature_names.len(),
            m.feature_set_version,
            want.len(),
            crate::features::FEATURE_SET_VERSION,
            PAIR_MODEL_HINT
        )));
    }
    Ok(())
}
