//! Diagnosis of a measured left-bearing displacement signal: severity with class
//! probabilities, motion form, the strongest evidence against the healthy range of the
//! training data, shaft-vibration zone, warnings.
//!
//! ```text
//! signal.csv ─load→ Signal ─extract→ FeatureVector ─model→ probabilities
//!                                         └──── ReferenceRanges → evidence, range warnings
//! ```
//!
//! Shaft-vibration zones follow ISO 7919-3 (industrial machines, relative shaft
//! displacement S_pp in µm, n in rev/min): A/B = 4800/√n, B/C = 9000/√n, C/D = 13200/√n.

use crate::classify::{gate_probabilities, RobustEvidence, ROBUST_EVIDENCE_SCORE};

mod baseline;
mod diagnoser;
use crate::dataset::Severity;
use crate::features::{Feature, FeatureConfig, FeatureExtractor, FeatureVector};
use crate::signal::{MotionForm, ProbeFrame, Signal, SpeedSource};
pub use baseline::{
    diagnose_against, Baseline, BaselineSummary, PAIR_LOOSE_THRESHOLD, PAIR_SPEED_TOLERANCE,
};
pub use diagnoser::{
    check_pair_model, default_pair_model, Context, Diagnoser, PAIR_MODEL_BYTES, PAIR_MODEL_HINT,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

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

/// A severity model: the diagnose stage needs only names and probabilities.
pub trait SeverityModel {
    /// Ordered feature names the model expects.
    fn feature_names(&self) -> Vec<String>;
    /// Class probabilities `(label, p)` for one feature vector in that order (NaN = absent).
    fn probabilities(
        &self,
        features: &[f64],
    ) -> Result<Vec<(String, f64)>, crate::classify::ClassifyError>;
    /// Short description (algorithm, provenance) for reports.
    fn describe(&self) -> String;
}

/// Per-feature reference statistics of the training data.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ReferenceRanges {
    /// Feature-set version they were computed for.
    pub feature_set_version: u32,
    /// Speed range of the training data (rev/min).
    pub rpm: (f64, f64),
    /// Per feature: healthy (tight) 5th, 50th, 95th percentiles and the overall min, max.
    pub features: BTreeMap<String, FeatureRange>,
}

/// Reference statistics of one feature.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FeatureRange {
    /// Tight-class 5th percentile.
    pub healthy_p5: f64,
    /// Tight-class median.
    pub healthy_p50: f64,
    /// Tight-class 95th percentile.
    pub healthy_p95: f64,
    /// Smallest value in the training data.
    pub min: f64,
    /// Largest value in the training data.
    pub max: f64,
}

/// Linear-interpolated quantile of sorted values (NaN when empty).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let i = pos.floor() as usize;
    let f = pos - pos.floor();
    let a = sorted.get(i).copied().unwrap_or(f64::NAN);
    let b = sorted.get(i + 1).copied().unwrap_or(a);
    a * (1.0 - f) + b * f
}

impl ReferenceRanges {
    /// From a dataset directory (`features.csv`, `labels.csv`, `manifest.json`), read by
    /// [`crate::classify::Dataset::load`]: rows are joined by `id` (any order), and a
    /// missing or duplicate id is an error naming the file and line. Non-finite feature
    /// values and unknown speeds are left out of the statistics.
    pub fn from_dataset(dir: &std::path::Path) -> Result<Self, DiagnoseError> {
        let data = crate::classify::Dataset::load(dir).map_err(DiagnoseError::Dataset)?;
        Ok(Self::from_data(&data))
    }

    /// From an in-memory dataset: healthy = tight-class 5th/50th/95th percentiles, overall
    /// min/max per feature, the speed range; non-finite values and unknown speeds are
    /// left out.
    pub fn from_data(data: &crate::classify::Dataset) -> Self {
        let mut rpm = (f64::INFINITY, f64::NEG_INFINITY);
        for r in data.rpm.iter().filter(|r| r.is_finite()) {
            rpm = (rpm.0.min(*r), rpm.1.max(*r));
        }
        let mut features = BTreeMap::new();
        for (k, name) in data.feature_names.iter().enumerate() {
            let col = data.features.column(k);
            let mut all: Vec<f64> = col.iter().copied().filter(|v| v.is_finite()).collect();
            let mut healthy: Vec<f64> = col
                .iter()
                .zip(&data.labels)
                .filter(|(v, l)| v.is_finite() && **l == Severity::Tight)
                .map(|(v, _)| *v)
                .collect();
            all.sort_by(f64::total_cmp);
            healthy.sort_by(f64::total_cmp);
            features.insert(
                name.clone(),
                FeatureRange {
                    healthy_p5: quantile(&healthy, 0.05),
                    healthy_p50: quantile(&healthy, 0.5),
                    healthy_p95: quantile(&healthy, 0.95),
                    min: all.first().copied().unwrap_or(f64::NAN),
                    max: all.last().copied().unwrap_or(f64::NAN),
                },
            );
        }
        Self {
            feature_set_version: data.feature_set_version,
            rpm,
            features,
        }
    }
}

/// Options of a diagnosis.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DiagnoseParams {
    /// Vertical channel name (default: `y`, `<x>_y`, or the only channel).
    pub y: Option<String>,
    /// Horizontal channel name (optional).
    pub z: Option<String>,
    /// Speed (rev/min) if known.
    pub rpm: Option<f64>,
    /// Analyse only the last N revolutions.
    pub last_revs: Option<usize>,
    /// The rotor's spin sense relative to the channels.
    pub spin: SpinSense,
    /// Where the two probes point ([`ProbeFrame`]); `None` = vertical (`y`) and horizontal
    /// (`z`), as the training machines. The record is rotated into that frame before
    /// anything else.
    pub probe_frame: Option<ProbeFrame>,
}

/// The rotor's spin sense relative to the y (vertical) and z (horizontal) channels. The
/// training machines turn from +y towards +z.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum SpinSense {
    /// Unknown: a loose or suspect reading of a backward-whirling record (1X ellipse
    /// b/a ≥ 0.2) is also read mirrored, and withdrawn when the mirror image is tight.
    #[default]
    Auto,
    /// From +y towards +z, as the training machines: a backward 1X whirl is taken as it
    /// stands (a looseness cue).
    YToZ,
    /// From +z towards +y: z is negated before the analysis.
    ZToY,
}

/// Speeds (rev/min) a diagnosis accepts: slower machines give too few revolutions per
/// record, faster ones are beyond every rotor the model was trained on by a wide margin.
pub const RPM_RANGE: std::ops::RangeInclusive<f64> = 100.0..=30000.0;

/// Checked [`DiagnoseParams`], the only form the diagnosis functions accept (linfa's
/// `Params → check() → ValidParams` pattern): made by [`DiagnoseParams::validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidDiagnoseParams(DiagnoseParams);

impl ValidDiagnoseParams {
    /// The checked parameters.
    pub fn params(&self) -> &DiagnoseParams {
        &self.0
    }
}

impl std::ops::Deref for ValidDiagnoseParams {
    type Target = DiagnoseParams;
    fn deref(&self) -> &DiagnoseParams {
        &self.0
    }
}

impl Default for ValidDiagnoseParams {
    /// The default parameters (no speed, no window), valid by construction.
    fn default() -> Self {
        ValidDiagnoseParams(DiagnoseParams::default())
    }
}

impl DiagnoseParams {
    /// Check the parameters: `rpm` in [`RPM_RANGE`], `last_revs` ≥ 1.
    pub fn validate(self) -> Result<ValidDiagnoseParams, DiagnoseError> {
        if let Some(r) = self.rpm {
            if !(r.is_finite() && RPM_RANGE.contains(&r)) {
                return Err(DiagnoseError::Input(format!(
                    "rpm must be in {}–{} rev/min, got {r}",
                    RPM_RANGE.start(),
                    RPM_RANGE.end()
                )));
            }
        }
        if self.last_revs == Some(0) {
            return Err(DiagnoseError::Input("last_revs must be ≥ 1".into()));
        }
        Ok(ValidDiagnoseParams(self))
    }
}

/// One piece of evidence.
#[derive(Debug, Clone, Serialize)]
pub struct Evidence {
    /// Feature name.
    pub feature: String,
    /// Value.
    pub value: f64,
    /// Healthy range (tight-class 5–95 %) of the training data.
    pub healthy_range: (f64, f64),
    /// How far outside the healthy range, in healthy widths (≤ 0 inside).
    pub score: f64,
    /// Plain-language statement.
    pub message: String,
}

/// ISO 7919-3-style zone of the vertical p-p.
#[derive(Debug, Clone, Serialize)]
pub struct Zone {
    /// `A` (new machine) … `D` (damage likely).
    pub zone: char,
    /// Boundaries A/B, B/C, C/D (µm p-p) at this speed.
    pub limits_um: [f64; 3],
}

/// −log₁₀ p above which the non-1X lines are called significant (p < 0.001: on a linear
/// machine with white measurement noise, one record in a thousand exceeds it).
pub const NONLINEARITY_SIGNIFICANT: f64 = 3.0;

/// The training-free nonlinearity test of the record (see [`crate::features`], module
/// `lines`): a linear rotor under unbalance answers at 1X only.
#[derive(Debug, Clone, Serialize)]
pub struct Nonlinearity {
    /// −log₁₀ p of the line test on y (capped at 300).
    pub score: f64,
    /// −log₁₀ p on z, when z exists.
    pub score_z: Option<f64>,
    /// Whether the non-1X lines of y or z are significant: score ≥ 3 **and** a content of
    /// at least [`crate::classify::MIN_EVIDENCE_RATIO`] of 1X (−60 dB) in that channel.
    /// Weaker lines are beyond a measurement chain's dynamic range; in a noise-free
    /// simulation (a residual transient, integration round-off) the test alone flags them.
    pub significant: bool,
    /// The test's score reaches 3 but only on lines below −60 dB of 1X (the numerical
    /// floor of a noise-free record): reported, not counted as significant.
    pub below_dynamic_range: bool,
    /// Noise-corrected non-1X content of y relative to 1X.
    pub nl_ratio: f64,
    /// … of which the integer harmonics 2X–6X.
    pub harmonic_ratio: f64,
    /// … of which the fractional (sub-harmonic) lines.
    pub fractional_ratio: f64,
    /// The confounder-proof subsets of the test (fractional lines, 3X…6X) and whether
    /// they give evidence of a nonlinearity: without it the looseness odds are gated
    /// ([`crate::classify::gate_probabilities`]).
    pub robust: RobustEvidence,
}

/// The maintenance action of a severity class.
pub fn action_of(severity: Severity) -> &'static str {
    match severity {
        Severity::Tight => "none: no looseness indicated",
        Severity::Slight => {
            "monitor: trend the vibration, check the bolt torque at the next routine stop"
        }
        Severity::Moderate => "plan: retighten the pedestal bolts at the next planned stop",
        Severity::Severe => "act: retighten now and inspect the foundation and bolts",
    }
}

/// The action when the class reads tight but P(loose) ≥ ½ (a suspect record).
pub const SUSPECT_ACTION: &str =
    "monitor: looseness suspected, not confirmed; re-measure and trend, or compare with a baseline record";

/// A speed source as its kind alone (`given`, `tacho`, `estimated`); the confidence of an
/// estimate is the report's `rpm_confidence`.
fn serialize_speed_kind<S: serde::Serializer>(src: &SpeedSource, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(src.kind())
}

/// The diagnosis.
#[derive(Debug, Clone, Serialize)]
pub struct DiagnosisReport {
    /// Most probable severity class.
    pub severity: Severity,
    /// The maintenance action of that class.
    pub action: String,
    /// Class probabilities, tight → severe (so in the JSON too).
    pub probabilities: BTreeMap<Severity, f64>,
    /// P(loose) = 1 − P(tight), behind the evidence gate.
    pub loose_probability: f64,
    /// P(loose) of the model alone, before the evidence gate.
    pub model_loose_probability: f64,
    /// The training-free nonlinearity test.
    pub nonlinearity: Nonlinearity,
    /// The comparison with a baseline record, when one was given (the change in words;
    /// the verdict is the baseline model's, [`DiagnosisReport::baseline_model`]).
    pub baseline: Option<crate::monitor::BaselineComparison>,
    /// The baseline model's reading, when baselines were given.
    pub baseline_model: Option<baseline::BaselineSummary>,
    /// What this reading can and cannot tell, as data.
    pub limits: Limits,
    /// Motion form.
    pub motion_form: MotionForm,
    /// Speed (rev/min).
    pub rpm: f64,
    /// Where the speed came from (serialised as its kind: `given`, `tacho` or `estimated`).
    #[serde(serialize_with = "serialize_speed_kind")]
    pub rpm_source: SpeedSource,
    /// Confidence of an estimated speed.
    pub rpm_confidence: Option<f64>,
    /// Peak-to-peak of the vertical channel (µm).
    pub pp_um: f64,
    /// Vibration zone.
    pub zone: Zone,
    /// Feature values by name (null = absent).
    pub features: BTreeMap<String, Option<f64>>,
    /// The strongest evidence, most telling first (up to 5).
    pub evidence: Vec<Evidence>,
    /// Warnings.
    pub warnings: Vec<String>,
    /// Channels used.
    pub channels: Vec<String>,
    /// Revolutions analysed.
    pub revolutions: usize,
    /// Model description.
    pub model: String,
}

/// What one reading can and cannot tell. A pedestal floating in its clearance moves
/// linearly, like a healthy machine on a softer support: one record without confounder-proof
/// lines cannot exclude it, a baseline of the same machine can.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Limits {
    /// Whether a pedestal floating in its clearance is excluded (or already evident): the
    /// record shows confounder-proof lines, or a baseline was compared.
    pub floating_pedestal_excluded: bool,
    /// Why, in one sentence.
    pub reason: String,
    /// What would settle it, most telling first (empty when nothing is open).
    pub would_settle: Vec<String>,
}

impl Limits {
    /// The limits of a reading of class `severity`, with or without confounder-proof lines
    /// and a baseline.
    /// `baselines` is the number of baseline records compared (0: a one-record reading).
    pub fn of(severity: Severity, lines: bool, baselines: usize) -> Self {
        if baselines > 0 {
            return Limits {
                floating_pedestal_excluded: true,
                reason: format!(
                    "read against {} baseline record(s) of this machine: a floating pedestal changes the 1X response against its baseline",
                    baselines
                ),
                would_settle: Vec::new(),
            };
        }
        if lines {
            return Limits {
                floating_pedestal_excluded: true,
                reason: "the record shows confounder-proof lines (fractional or 3X–6X): the support is nonlinear".into(),
                would_settle: Vec::new(),
            };
        }
        Limits {
            floating_pedestal_excluded: false,
            reason: format!(
                "one linear record (no fractional or 3X–6X line){}: a pedestal floating in its clearance responds linearly too, like a healthy machine on a softer support",
                if severity == Severity::Tight { "" } else { " read as loose on its 1X, 2X and orbit shape" }
            ),
            would_settle: vec![
                "a baseline record of this machine when it was tight (--baseline)".into(),
                "a second record at another speed, where the pedestal may touch".into(),
                "a pedestal-to-foundation displacement or a casing sensor on the pedestal".into(),
            ],
        }
    }
}

/// ISO 7919-3 zone boundaries (µm p-p) at n rev/min: 4800, 9000, 13200 over √n.
pub fn zone_of(pp_um: f64, rpm: f64) -> Zone {
    let s = rpm.max(1.0).sqrt();
    let limits_um = [4800.0 / s, 9000.0 / s, 13200.0 / s];
    let zone = if pp_um < limits_um[0] {
        'A'
    } else if pp_um < limits_um[1] {
        'B'
    } else if pp_um < limits_um[2] {
        'C'
    } else {
        'D'
    };
    Zone { zone, limits_um }
}

/// Looseness indicators: (feature, message template with `{v}`), larger = looser.
const INDICATORS: &[(Feature, &str)] = &[
    (
        Feature::NlRatio,
        "non-1X lines at {v} of 1X (noise-corrected; a linear rotor shows none)",
    ),
    (
        Feature::Family2,
        "X/2 family at {v} of 1X: subharmonic of order 2",
    ),
    (
        Feature::Family3,
        "X/3 family at {v} of 1X: subharmonic of order 3",
    ),
    (
        Feature::Family4,
        "X/4 family at {v} of 1X: subharmonic of order 4",
    ),
    (
        Feature::Family5,
        "X/5 family at {v} of 1X: subharmonic of order 5",
    ),
    (
        Feature::Family6,
        "X/6 family at {v} of 1X: subharmonic of order 6",
    ),
    (
        Feature::HarmonicRatio,
        "harmonics 2X–6X at {v} of 1X (noise-corrected)",
    ),
    (
        Feature::TruncationIndex,
        "waveform truncated near troughs, index {v}",
    ),
    (
        Feature::YzDistortionDb,
        "vertical waveform {v} dB more distorted than horizontal",
    ),
    (Feature::Ratio3x, "3X at {v} of 1X"),
    (Feature::OrbitLoops, "orbit: inner loops {v} per revolution"),
    (Feature::OrbitFigure8, "orbit '8'-shape indicator {v}"),
    (
        Feature::SpectralEntropy,
        "spectral entropy {v} (lines spread over many orders)",
    ),
    (Feature::ZeroOneK, "0–1 test K = {v} (chaotic above 0.5)"),
];

/// Diagnose a signal with a model and the training data's reference ranges.
pub fn diagnose(
    signal: &Signal,
    model: &dyn SeverityModel,
    ranges: &ReferenceRanges,
    params: &ValidDiagnoseParams,
) -> Result<DiagnosisReport, DiagnoseError> {
    let mut ex = extractor(params)?;
    let (signal, fv) = prepared_features(&mut ex, signal, params)?;
    let first = report(&signal, &fv, model, ranges, None)?;
    let first = match ex.speed_alternative() {
        Some((alt_hz, ratio))
            if ratio >= ALTERNATIVE_SPEED_MIN_SCORE && first.severity != Severity::Tight =>
        {
            second_reading(&mut ex, &signal, first, alt_hz, model, ranges)?
        }
        _ => first,
    };
    // Only a record without confounder-proof lines is read another way: a healthy machine
    // is linear, and a loose one that shows fractional or 3X–6X lines keeps its verdict.
    let reads_loose = |r: &DiagnosisReport| {
        (r.severity != Severity::Tight || r.loose_probability >= 0.5)
            && !r.nonlinearity.robust.present
    };
    let first = if params.spin == SpinSense::Auto {
        let backward = first
            .feature(Feature::OrbitPrecession)
            .is_some_and(|p| p < 0.0)
            && first
                .feature(Feature::OrbitEllipticity)
                .is_some_and(|e| e >= MIRROR_MIN_ELLIPTICITY);
        if backward && reads_loose(&first) {
            mirror_reading(&mut ex, &signal, first, model, ranges)?
        } else {
            first
        }
    } else {
        first
    };
    if params.probe_frame.is_none() && first.channels.len() == 2 && reads_loose(&first) {
        frame_reading(&mut ex, &signal, first, model, ranges, params.spin)
    } else {
        Ok(first)
    }
}

/// The probe frames an unknown frame is also read in: API 670 X/Y probes, 45° either side
/// of the vertical, in both orders. (45°, −45°) taken as (0°, 90°) is a reflection: it
/// reverses the whirl sense, so it is tried only when the spin sense is unknown.
pub const UNKNOWN_FRAME_CANDIDATES: [ProbeFrame; 2] = [
    ProbeFrame::API_670,
    ProbeFrame {
        first_deg: -45.0,
        second_deg: 45.0,
    },
];

/// The proper rotations by ±45° (the whirl sense kept): the candidates when the spin sense
/// is given.
pub const UNKNOWN_FRAME_ROTATIONS: [ProbeFrame; 2] = [
    ProbeFrame {
        first_deg: -45.0,
        second_deg: 45.0,
    },
    ProbeFrame {
        first_deg: 45.0,
        second_deg: 135.0,
    },
];

/// A record whose probe frame was not given, taken as vertical/horizontal, that reads loose
/// or suspect without confounder-proof lines: read it with the probes at ±45°
/// ([`UNKNOWN_FRAME_CANDIDATES`]; [`UNKNOWN_FRAME_ROTATIONS`] when the spin sense is given)
/// too, and keep the first such reading that is tight with a
/// lower P(loose). The cues such a verdict rests on (the vertical channel's truncation and
/// distortion against the horizontal, the orbit's inclination) belong to the frame; a healthy
/// machine measured by API 670 probes read as vertical/horizontal shows them (13.7 % false
/// alarms on the held-out pairs re-expressed at ±45°, `examples/context_study.rs`). Only a
/// loose or suspect verdict is ever withdrawn; give `--probe-angles` to read one frame only.
fn frame_reading(
    ex: &mut FeatureExtractor,
    signal: &Signal,
    first: DiagnosisReport,
    model: &dyn SeverityModel,
    ranges: &ReferenceRanges,
    spin: SpinSense,
) -> Result<DiagnosisReport, DiagnoseError> {
    let index = |n: &String| signal.channels().iter().position(|c| &c.name == n);
    let (Some(y), Some(z)) = (index(&first.channels[0]), index(&first.channels[1])) else {
        return Ok(first);
    };
    let mut first = first;
    let candidates = if spin == SpinSense::Auto {
        UNKNOWN_FRAME_CANDIDATES
    } else {
        UNKNOWN_FRAME_ROTATIONS
    };
    for frame in candidates {
        let Ok(rotated) = frame.rotate(signal, y, z) else {
            continue;
        };
        let before = first.loose_probability;
        first = keep_if_tight(ex, &rotated, first, model, ranges, |first, _| {
            format!(
                "probe frame unknown: read with {} vertical and {} horizontal the record is {} (P(loose) {:.2}) on frame-dependent cues only (no fractional or 3X–6X line); read as probes at {:.0}°/{:.0}° from vertical (API 670) it shows no looseness, which is reported; give --probe-angles to read one frame only",
                first.channels[0], first.channels[1], first.severity, first.loose_probability, frame.first_deg, frame.second_deg
            )
        })?;
        if first.loose_probability < before {
            break;
        }
    }
    Ok(first)
}

/// Least 1X ellipticity b/a for [`diagnose`] to read a backward-whirling record mirrored.
/// With the training machines' spin sense a backward 1X whirl comes with a thin ellipse
/// (median b/a 0.05 on the training spec, 90 % below 0.25), while a healthy machine of the
/// other spin sense shows its forward ellipse backward (63 % above 0.3). Chosen on every
/// 10th record of the training spec (`examples/diagnose_survey.rs --negate y`): 0.15, 0.2
/// and 0.3 gave 4.7, 4.7 and 5.5 % false alarms mirrored (7.5 % without the rule) at a
/// loose recall of 74.6, 74.7 and 74.9 % as recorded (74.9 % without).
pub const MIRROR_MIN_ELLIPTICITY: f64 = 0.2;

/// A record whose 1X orbit whirls backward (from +z towards +y), without confounder-proof
/// lines, that reads loose or suspect (P(loose) ≥ ½): read it mirrored too (z negated, as
/// for a rotor spinning the other way or a horizontal probe counted the other way), and keep
/// the mirrored reading when it is tight with a lower P(loose).
///
/// The training machines spin from +y towards +z, where a backward 1X whirl is a looseness
/// cue (a soft vertical support puts the speed between the two criticals). On a machine of
/// the other spin sense that cue fires on healthy records: 4–13 % false alarms on the
/// held-out families mirrored, before this re-reading (`reports/detection/`, "Spin sense").
/// Only a loose or suspect verdict is ever withdrawn.
fn mirror_reading(
    ex: &mut FeatureExtractor,
    signal: &Signal,
    first: DiagnosisReport,
    model: &dyn SeverityModel,
    ranges: &ReferenceRanges,
) -> Result<DiagnosisReport, DiagnoseError> {
    let Some(z_name) = first.channels.get(1).cloned() else {
        return Ok(first);
    };
    let Some(z) = signal.channels().iter().position(|c| c.name == z_name) else {
        return Ok(first);
    };
    // At the speed the first reading used (the estimator's, or its runner-up's).
    let speed = signal
        .speed()
        .copied()
        .unwrap_or(crate::signal::RotorSpeed::unreferenced(
            first.rpm / 60.0,
            signal.t0_s(),
            first.rpm_source,
        ));
    let mirrored = mirror_channel(signal, z)?
        .without_speed()
        .with_speed(speed)?;
    keep_if_tight(ex, &mirrored, first, model, ranges, |first, _| {
        let (y, z) = (&first.channels[0], &z_name);
        format!(
            "spin sense: the 1X orbit whirls from +{z} towards +{y}; read as it stands the record is {} (P(loose) {:.2}), read with {z} mirrored (a rotor spinning from +{y} towards +{z}, as the training machines do) it shows no looseness, which is reported; if the rotor does spin from +{y} towards +{z}, the backward whirl itself points to a soft support: give --spin y-to-z, or check with --baseline",
            first.severity, first.loose_probability,
        )
    })
}

/// Least score ratio of the estimator's runner-up speed (at an integer ratio of the chosen
/// one) for [`diagnose`] to read the record at that speed too. Chosen on 2,000 records of
/// the training spec (`examples/diagnose_survey.rs`, `reports/detection/`): 0.1, 0.3 and 0.5
/// gave loose-vs-healthy 0.865, 0.861 and 0.862 against 0.837 without the second reading.
pub const ALTERNATIVE_SPEED_MIN_SCORE: f64 = 0.1;

/// An estimated speed that the spectrum cannot tell from an integer multiple or fraction
/// of it (a healthy machine's strong 2X read as its 1X makes the true 1X look like an X/2
/// subharmonic): when the record reads loose at the chosen speed, read it at the
/// alternative too, and keep the alternative when it reads tight there with a lower
/// P(loose). Only a *loose* verdict is ever withdrawn this way, never a tight one.
fn second_reading(
    ex: &mut FeatureExtractor,
    signal: &Signal,
    first: DiagnosisReport,
    alt_hz: f64,
    model: &dyn SeverityModel,
    ranges: &ReferenceRanges,
) -> Result<DiagnosisReport, DiagnoseError> {
    let speed = crate::signal::RotorSpeed::unreferenced(alt_hz, signal.t0_s(), first.rpm_source);
    let Ok(alt_signal) = signal.clone().with_speed(speed) else {
        return Ok(first);
    };
    // The alternative may be unreadable (too few revolutions, undersampled): keep the first.
    keep_if_tight(ex, &alt_signal, first, model, ranges, |first, second| {
        format!(
            "speed ambiguous: the spectrum fits {:.0} and {:.0} rev/min; at {:.0} the record reads {} (P(loose) {:.2}), at {:.0} it shows no looseness, which is reported; give --rpm or a tacho column to settle it",
            first.rpm, second.rpm, first.rpm, first.severity, first.loose_probability, second.rpm
        )
    })
}

/// The second reading shared by the speed and spin-sense re-readings: read `alt` (the
/// record taken another way) and report it, with the warning `why(first, second)` in
/// front, when it is tight with a lower P(loose) than `first`; else keep `first`. A record
/// whose features cannot be extracted that way keeps `first`. Only a loose or suspect
/// verdict is ever withdrawn.
fn keep_if_tight(
    ex: &mut FeatureExtractor,
    alt: &Signal,
    first: DiagnosisReport,
    model: &dyn SeverityModel,
    ranges: &ReferenceRanges,
    why: impl FnOnce(&DiagnosisReport, &DiagnosisReport) -> String,
) -> Result<DiagnosisReport, DiagnoseError> {
    let Ok(fv) = ex.extract(alt) else {
        return Ok(first);
    };
    let mut second = report(alt, &fv, model, ranges, None)?;
    if second.severity == Severity::Tight && second.loose_probability < first.loose_probability {
        let warning = why(&first, &second);
        second.warnings.insert(0, warning);
        Ok(second)
    } else {
        Ok(first)
    }
}

/// The feature extractor of a diagnosis (channels and speed from `params`).
fn extractor(params: &ValidDiagnoseParams) -> Result<FeatureExtractor, DiagnoseError> {
    let cfg = FeatureConfig {
        y_channel: params.y.clone(),
        z_channel: params.z.clone(),
        speed_hz: params.rpm.map(|r| r / 60.0),
        ..FeatureConfig::default()
    };
    Ok(FeatureExtractor::new(cfg)?)
}

/// The analysed part of a record (`last_revs`), checked, and its features.
fn prepared_features(
    ex: &mut FeatureExtractor,
    signal: &Signal,
    params: &ValidDiagnoseParams,
) -> Result<(Signal, FeatureVector), DiagnoseError> {
    let signal = match params.last_revs {
        Some(n) => last_revolutions(signal, n, params.rpm)?,
        None => signal.clone(),
    };
    check_signal(&signal, params.y.as_deref())?;
    let signal = with_frame(signal, ex.config(), params.probe_frame)?;
    let signal = with_spin(signal, ex.config(), params.spin)?;
    let fv = ex.extract(&signal)?;
    Ok((signal, fv))
}

/// `signal` rotated from the probe frame into vertical/horizontal ([`ProbeFrame::rotate`]):
/// the channels that `cfg` selects as y and z take the vertical and horizontal displacement
/// they measure. A frame other than (0°, 90°) needs both channels.
pub fn with_frame(
    signal: Signal,
    cfg: &FeatureConfig,
    frame: Option<ProbeFrame>,
) -> Result<Signal, DiagnoseError> {
    let Some(frame) = frame.filter(|f| !f.is_vertical_horizontal()) else {
        return Ok(signal);
    };
    match crate::features::channel_indices(&signal, cfg)? {
        (y, Some(z)) if cfg.use_z => Ok(frame.rotate(&signal, y, z)?),
        _ => Err(DiagnoseError::Input(format!(
            "probe angles {},{}: rotating into vertical/horizontal needs two probe channels, the record has one (a single probe off the vertical cannot be rotated)",
            frame.first_deg, frame.second_deg
        ))),
    }
}

/// `signal` in the training machines' spin sense: with [`SpinSense::ZToY`] the horizontal
/// channel that `cfg` selects ([`crate::features::channel_indices`], the one the features
/// will read) negated; otherwise, or without a horizontal channel, unchanged.
pub fn with_spin(
    signal: Signal,
    cfg: &FeatureConfig,
    spin: SpinSense,
) -> Result<Signal, DiagnoseError> {
    if spin != SpinSense::ZToY {
        return Ok(signal);
    }
    match crate::features::channel_indices(&signal, cfg)? {
        (_, Some(z)) => mirror_channel(&signal, z),
        (_, None) => Ok(signal),
    }
}

/// `signal` with channel `index` negated (the mirror image of the orbit), speed kept.
fn mirror_channel(signal: &Signal, index: usize) -> Result<Signal, DiagnoseError> {
    let channels = signal
        .channels()
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut c = c.clone();
            if i == index {
                c.samples_m.iter_mut().for_each(|v| *v = -*v);
            }
            c
        })
        .collect();
    let mirrored = Signal::new(signal.fs_hz(), signal.t0_s(), channels)?;
    Ok(match signal.speed() {
        Some(s) => mirrored.with_speed(*s)?,
        None => mirrored,
    })
}

/// Refuse a constant (e.g. all-zero) or absurd (> 10 cm) displacement record.
fn check_signal(signal: &Signal, y: Option<&str>) -> Result<(), DiagnoseError> {
    for c in signal.channels() {
        if y.is_some_and(|n| n != c.name) {
            continue;
        }
        let (lo, hi) = c
            .samples_m
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if hi - lo <= 0.0 {
            return Err(DiagnoseError::Input(format!(
                "channel `{}` is constant ({} m): no vibration to diagnose (sensor disconnected?)",
                c.name, lo
            )));
        }
        if hi.abs().max(lo.abs()) > 0.1 {
            return Err(DiagnoseError::NotDisplacement {
                channel: c.name.clone(),
                max_m: hi.abs().max(lo.abs()),
            });
        }
    }
    Ok(())
}

fn last_revolutions(signal: &Signal, n: usize, rpm: Option<f64>) -> Result<Signal, DiagnoseError> {
    let speed = rpm
        .map(|r| r / 60.0)
        .or_else(|| signal.speed().map(|s| s.speed_hz))
        .ok_or_else(|| {
            DiagnoseError::Param(crate::error::ParamError::new(
                "last_revs",
                "a cut to the last revolutions",
                "needs a known speed (a given speed or a tacho column)",
            ))
        })?;
    // One revolution more than asked: the angle grid starts at a strobe (θ ≡ 0 relative
    // to the angle origin), which can fall up to a revolution into the cut, and the
    // analysis then takes the last N whole revolutions.
    let keep = (((n + 1) as f64 / speed) * signal.fs_hz()).ceil() as usize + 1;
    if keep >= signal.len() {
        return Ok(signal.clone());
    }
    let start = signal.len() - keep;
    let chans = signal
        .channels()
        .iter()
        .map(|c| {
            crate::signal::Channel::from_metres(
                c.name.clone(),
                c.unit,
                c.samples_m[start..].to_vec(),
            )
        })
        .collect();
    let s = Signal::new(
        signal.fs_hz(),
        signal.t0_s() + start as f64 / signal.fs_hz(),
        chans,
    )?;
    match signal.speed() {
        Some(sp) => Ok(s.with_speed(*sp)?),
        None => Ok(s),
    }
}

fn fmt_value(v: f64) -> String {
    if v.abs() >= 100.0 || v == v.round() {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

/// Report one reading of a record. Its class probabilities come from one of two sources,
/// the only difference between the one-record and the baseline reading: without
/// `against`, the one-record model behind the physics evidence gate (no confounder-proof
/// nonlinearity → loose odds × λ); with it, the baseline model's probabilities, which
/// read the same evidence and the change against the baseline as inputs.
fn report(
    signal: &Signal,
    fv: &FeatureVector,
    model: &dyn SeverityModel,
    ranges: &ReferenceRanges,
    against: Option<baseline::BaselineReading>,
) -> Result<DiagnosisReport, DiagnoseError> {
    let names = model.feature_names();
    let values: Vec<f64> = names
        .iter()
        .map(|n| fv.by_name(n).flatten().unwrap_or(f64::NAN))
        .collect();
    let mut probs = model
        .probabilities(&values)
        .map_err(DiagnoseError::Classifier)?;
    let robust = RobustEvidence::from_features(|f| fv.get(f));
    let tight = probs.iter().position(|(c, _)| c == "tight");
    let model_loose_probability = 1.0 - tight.map_or(0.0, |t| probs[t].1);
    let evidence_present = against.is_some() || robust.present;
    match &against {
        Some(b) => probs = b.probabilities.clone(),
        None => {
            if let Some(tight) = tight {
                let mut p: Vec<f64> = probs.iter().map(|(_, p)| *p).collect();
                gate_probabilities(&mut p, tight, &robust);
                for ((_, q), v) in probs.iter_mut().zip(p) {
                    *q = v;
                }
            }
        }
    }
    let tight = probs.iter().position(|(c, _)| c == "tight");
    if probs.is_empty() {
        return Err(DiagnoseError::Model(
            "the model gave no class probabilities".into(),
        ));
    }
    // One record: the arg-max (it detects better than a P(loose) threshold there); against a
    // baseline: loose at P(loose) ≥ τ (the baseline model's calibrated odds, τ chosen on the
    // training families, see PAIR_LOOSE_THRESHOLD).
    let p: Vec<f64> = probs.iter().map(|(_, q)| *q).collect();
    let best_index = match &against {
        Some(_) => crate::classify::decide_at(&p, tight, PAIR_LOOSE_THRESHOLD),
        None => crate::classify::argmax(p.iter()),
    };
    let best = probs[best_index.min(probs.len() - 1)].0.as_str();
    let severity = Severity::from_name(best).ok_or_else(|| {
        DiagnoseError::Model(format!(
            "the model's class `{best}` is not a severity (expected {})",
            Severity::NAMES.join(", ")
        ))
    })?;
    let probabilities = probs
        .iter()
        .map(|(c, p)| {
            Severity::from_name(c).map(|s| (s, *p)).ok_or_else(|| {
                DiagnoseError::Model(format!(
                    "the model's class `{c}` is not a severity (expected {})",
                    Severity::NAMES.join(", ")
                ))
            })
        })
        .collect::<Result<BTreeMap<_, _>, _>>()?;
    let rpm = fv.speed.rpm();
    let rpm_source = fv.speed.source;
    let rpm_confidence = rpm_source.confidence();
    let pp_um = fv.get(Feature::PeakToPeak).unwrap_or(f64::NAN) * 1e6;
    let mut evidence: Vec<Evidence> = INDICATORS
        .iter()
        .filter_map(|(f, msg)| {
            let name = f.name();
            let v = fv.get(*f)?;
            let r = ranges.features.get(name)?;
            let width = (r.healthy_p95 - r.healthy_p5)
                .abs()
                .max(1e-12 * r.healthy_p95.abs().max(1e-300));
            let score = (v - r.healthy_p95) / width;
            Some(Evidence {
                feature: name.to_string(),
                value: v,
                healthy_range: (r.healthy_p5, r.healthy_p95),
                score,
                message: msg.replace("{v}", &fmt_value(v)),
            })
        })
        .collect();
    evidence.sort_by(|a, b| b.score.total_cmp(&a.score));
    evidence.truncate(5);
    let mut warnings = Vec::new();
    if fv.revolutions < 20 {
        warnings.push(format!(
            "record too short: {} revolutions analysed (≥ 20 needed to resolve subharmonics up to X/12)",
            fv.revolutions
        ));
    }
    if let Some(c) = rpm_confidence {
        if c < 0.6 {
            // The search stops where a revolution would have fewer samples than the order
            // analysis needs; a faster machine can only be read at a harmonic below that.
            let ceiling_rpm =
                60.0 * signal.fs_hz() / crate::signal::order::MIN_SAMPLES_PER_REV as f64;
            warnings.push(format!("speed uncertain: estimated {rpm:.0} rev/min with confidence {c:.2} (this sampling rate allows speeds up to {ceiling_rpm:.0} rev/min, {} samples per revolution); give --rpm or a tacho column", crate::signal::order::MIN_SAMPLES_PER_REV));
        }
    }
    if fv.z_channel.is_none() {
        warnings
            .push("no horizontal channel: orbit features unavailable (y-only diagnosis)".into());
    }
    if let Some(ch) = signal.channels().iter().find(|c| c.name == fv.y_channel) {
        let frac = clipped_fraction(&ch.samples_m);
        if frac > 0.01 {
            warnings.push(format!(
                "sensor clipped or saturated: {:.1} % of samples sit at the extreme value",
                frac * 100.0
            ));
        }
    }
    if ranges.rpm.0.is_finite() && (rpm < ranges.rpm.0 * 0.97 || rpm > ranges.rpm.1 * 1.03) {
        warnings.push(format!(
            "speed {rpm:.0} rev/min is outside the training range {:.0}–{:.0} rev/min",
            ranges.rpm.0, ranges.rpm.1
        ));
    }
    let outside: Vec<String> = names
        .iter()
        .zip(&values)
        .filter(|(n, v)| {
            v.is_finite()
                && ranges.features.get(*n).is_some_and(|r| {
                    let pad = 0.1 * (r.max - r.min).abs();
                    **v < r.min - pad || **v > r.max + pad
                })
        })
        .map(|(n, _)| n.clone())
        .collect();
    if !outside.is_empty() {
        warnings.push(format!("out of the training range: {}", outside.join(", ")));
    }
    let get = |f: Feature| fv.get(f);
    let score = get(Feature::NlScore).unwrap_or(0.0);
    let score_z = get(Feature::NlScoreZ);
    let nl_ratio_z = get(Feature::NlRatioZ).unwrap_or(0.0);
    let flagged = |sc: f64| sc >= NONLINEARITY_SIGNIFICANT;
    let strong = |r: f64| r >= crate::classify::MIN_EVIDENCE_RATIO;
    let by_test = flagged(score) || score_z.is_some_and(flagged);
    let significant = (flagged(score) && strong(get(Feature::NlRatio).unwrap_or(0.0)))
        || (score_z.is_some_and(flagged) && strong(nl_ratio_z));
    let nonlinearity = Nonlinearity {
        score,
        score_z,
        significant,
        below_dynamic_range: by_test && !significant,
        nl_ratio: get(Feature::NlRatio).unwrap_or(0.0),
        harmonic_ratio: get(Feature::HarmonicRatio).unwrap_or(0.0),
        fractional_ratio: get(Feature::FractionalRatio).unwrap_or(0.0),
        robust,
    };
    let loose_probability = 1.0 - tight.map_or(0.0, |t| probs[t].1);
    if let Some(b) = &against {
        warnings.extend(b.warnings.iter().cloned());
    }
    if severity != Severity::Tight && !evidence_present {
        warnings.push(
            "no fractional or 3X–6X line: the looseness call rests on the 1X, 2X and orbit shape \
             only (a pedestal floating in its clearance is linear); confirm with a baseline record \
             or a pedestal-to-foundation measurement"
                .into(),
        );
    } else if against.is_none()
        && severity == Severity::Tight
        && !nonlinearity.robust.present
        && model_loose_probability > 0.5
    {
        warnings.push(format!(
            "a linear record: no fractional or 3X–6X line, so the looseness odds were lowered \
             (model alone: P(loose) {:.0} %); a pedestal floating in its clearance also responds linearly — \
             compare with a baseline record of this machine when it was tight",
            model_loose_probability * 100.0
        ));
    }
    let suspect = severity == Severity::Tight && loose_probability >= 0.5;
    let limits = Limits::of(
        severity,
        nonlinearity.robust.present,
        against.as_ref().map_or(0, |b| b.summary.baselines),
    );
    if suspect {
        // The arg-max reads tight although P(loose) ≥ ½: the loose share is spread over
        // the severities (the arg-max detects better than a P(loose) threshold, measured).
        warnings.push(format!(
            "suspect: P(loose) {:.0} % is spread over the loose classes, none of them more \
             probable than tight ({:.0} %); re-measure, or compare with a baseline record",
            loose_probability * 100.0,
            (1.0 - loose_probability) * 100.0
        ));
    }
    let action = if suspect {
        SUSPECT_ACTION
    } else {
        action_of(severity)
    };
    Ok(DiagnosisReport {
        action: action.to_string(),
        severity,
        loose_probability,
        model_loose_probability,
        nonlinearity,
        baseline: against.as_ref().map(|b| b.comparison.clone()),
        baseline_model: against.map(|b| b.summary),
        limits,
        probabilities,
        motion_form: fv.motion_form(),
        rpm,
        rpm_source,
        rpm_confidence,
        pp_um,
        zone: zone_of(pp_um, rpm),
        features: fv.iter().map(|(n, v)| (n.to_string(), v)).collect(),
        evidence,
        warnings,
        channels: std::iter::once(fv.y_channel.clone())
            .chain(fv.z_channel.clone())
            .collect(),
        revolutions: fv.revolutions,
        model: model.describe(),
    })
}

/// Fraction of samples within 1e-6·p-p of the maximum or the minimum, beyond the 2 samples a
/// smooth waveform has there per period (a clipped sensor sits on its rail).
pub fn clipped_fraction(x: &[f64]) -> f64 {
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let tol = 1e-6 * (hi - lo);
    if hi.is_nan() || lo.is_nan() || hi <= lo {
        return 0.0;
    }
    let at = x
        .iter()
        .filter(|&&v| v >= hi - tol || v <= lo + tol)
        .count();
    at as f64 / x.len() as f64
}

impl DiagnosisReport {
    /// The reported value of feature `f`, `None` when absent.
    pub fn feature(&self, f: Feature) -> Option<f64> {
        self.features.get(f.name()).copied().flatten()
    }

    /// Plain text (µm, rev/min).
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "severity: {}", self.severity.name().to_uppercase());
        let probs: Vec<String> = self
            .probabilities
            .iter()
            .map(|(c, p)| format!("{c} {:.0} %", p * 100.0))
            .collect();
        let _ = writeln!(s, "probabilities: {}", probs.join(", "));
        let _ = writeln!(
            s,
            "loose: {:.0} %; action: {}",
            self.loose_probability * 100.0,
            self.action
        );
        let nl = &self.nonlinearity;
        let _ = writeln!(
            s,
            "nonlinearity test (training-free): {} — non-1X lines {:.3} of 1X (harmonics {:.3}, sub-harmonics {:.3}), −log10 p = {:.1}{}",
            if nl.significant {
                "SIGNIFICANT"
            } else if nl.below_dynamic_range {
                "not significant (lines detectable only below −60 dB of 1X, the floor of a noise-free record)"
            } else {
                "not significant"
            },
            nl.nl_ratio,
            nl.harmonic_ratio,
            nl.fractional_ratio,
            nl.score,
            nl.score_z.map_or(String::new(), |z| format!(" (z: {z:.1})"))
        );
        let _ = writeln!(
            s,
            "confounder-proof lines (fractional k/n; 3X–6X): {} — −log10 p = {:.1}; {:.1} (evidence at ≥ {:.0})",
            if nl.robust.present { "EVIDENCE" } else { "none" },
            nl.robust.fractional_score,
            nl.robust.upper_harmonic_score,
            ROBUST_EVIDENCE_SCORE
        );
        if let Some(m) = &self.baseline_model {
            let each: Vec<String> = m
                .baseline_rpm
                .iter()
                .zip(&m.loose_probability_each)
                .map(|(r, p)| format!("{:.0} % against the baseline at {r:.0} rev/min", p * 100.0))
                .collect();
            let _ = writeln!(
                s,
                "baseline model: P(loose) {:.0} % ({}; loose at ≥ {:.0} %)",
                self.loose_probability * 100.0,
                each.join(", "),
                PAIR_LOOSE_THRESHOLD * 100.0
            );
        }
        if let Some(b) = &self.baseline {
            let _ = writeln!(
                s,
                "what changed since the baseline: {}",
                if b.findings.is_empty() {
                    "no 1X amplitude, y/z ratio or orbit change beyond the monitor's thresholds (×1.3, 15°, 0.15), no new lines".to_string()
                } else {
                    b.findings.join("; ")
                }
            );
        }
        if !self.limits.floating_pedestal_excluded {
            let _ = writeln!(
                s,
                "not excluded: a pedestal floating in its clearance (one linear record cannot tell it); would settle it: {}",
                self.limits.would_settle.join("; ")
            );
        }
        // A healthy rotor in steady state moves period-1; an aperiodic form on a record that
        // reads tight most often comes from a transient or a speed change inside it (a
        // start-up left in the record reads "chaos" or "QP" at 1500 and 6000 rev/min).
        let aperiodic = matches!(
            self.motion_form,
            MotionForm::QuasiPeriodic | MotionForm::Chaotic
        );
        let hint = if aperiodic && self.severity == Severity::Tight {
            " (on a record that reads tight: most often a transient or a speed change in the record, not looseness; analyse its steady part, e.g. --last-revs 60 with the speed given)"
        } else {
            ""
        };
        let _ = writeln!(s, "motion form: {}{hint}", self.motion_form);
        let src = match self.rpm_confidence {
            Some(c) => format!("estimated from the spectrum, confidence {c:.2}"),
            None => self.rpm_source.kind().to_string(),
        };
        let _ = writeln!(
            s,
            "speed: {:.0} rev/min ({src}); {} revolutions analysed",
            self.rpm, self.revolutions
        );
        let _ = writeln!(
            s,
            "vibration: {:.1} µm p-p, zone {} (ISO 7919-3 limits at this speed: A/B {:.0}, B/C {:.0}, C/D {:.0} µm)",
            self.pp_um, self.zone.zone, self.zone.limits_um[0], self.zone.limits_um[1], self.zone.limits_um[2]
        );
        let _ = writeln!(
            s,
            "evidence (healthy range = 5–95 % of tight machines in the training data):"
        );
        for e in &self.evidence {
            let _ = writeln!(
                s,
                "  - {}  [healthy {} … {}]{}",
                e.message,
                fmt_value(e.healthy_range.0),
                fmt_value(e.healthy_range.1),
                if e.score > 0.0 { "  ← outside" } else { "" }
            );
        }
        for w in &self.warnings {
            let _ = writeln!(s, "warning: {w}");
        }
        let _ = writeln!(s, "model: {}", self.model);
        s
    }
}

/// The figure of a diagnosed signal (paper layout; spectrum lines at k·X/n of the dominant
/// subharmonic order marked).
pub fn figure(
    signal: &Signal,
    report: &DiagnosisReport,
) -> Result<crate::plot::ResponseFigure, DiagnoseError> {
    let y = signal
        .channels()
        .iter()
        .find(|c| Some(&c.name) == report.channels.first())
        .ok_or_else(|| DiagnoseError::Input("vertical channel not found".into()))?;
    let z = report
        .channels
        .get(1)
        .and_then(|n| signal.channels().iter().find(|c| &c.name == n));
    let fs = signal.fs_hz();
    let f_rot = report.rpm / 60.0;
    // Show the last ~20 revolutions of the waveform and orbit.
    let keep = ((20.0 / f_rot.max(1e-9)) * fs).ceil() as usize;
    let start = y.samples_m.len().saturating_sub(keep.max(16));
    let n_sub = report
        .feature(Feature::DominantSub)
        .unwrap_or(1.0)
        .round()
        .max(1.0) as usize;
    let marks = (1..=5 * n_sub).map(|k| k as f64 / n_sub as f64).collect();
    Ok(crate::plot::ResponseFigure {
        title: format!(
            "{} — {} ({:.0} %), {}",
            report.channels.join(", "),
            report.severity,
            report
                .probabilities
                .get(&report.severity)
                .copied()
                .unwrap_or(0.0)
                * 100.0,
            report.motion_form
        ),
        t: (start..y.samples_m.len())
            .map(|j| signal.t0_s() + j as f64 / fs)
            .collect(),
        y_um: y.samples_m[start..].iter().map(|v| v * 1e6).collect(),
        z_um: z.map(|z| z.samples_m[start..].iter().map(|v| v * 1e6).collect()),
        spectrum: crate::signal::spectrum::line_spectrum(&y.samples_m, fs, f_rot)
            .into_iter()
            .map(|(f, a)| (f, a * 1e6))
            .collect(),
        rpm: report.rpm,
        marks,
    })
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A self-contained HTML page (inline SVG) an engineer can mail to a colleague.
pub fn html_report(
    signal: &Signal,
    report: &DiagnosisReport,
    source: &str,
) -> Result<String, DiagnoseError> {
    use std::fmt::Write;
    let fig = figure(signal, report)?;
    let svg = crate::plot::to_svg_string(&fig, (900, 1000))?;
    let mut bars = String::from(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="420" height="130" font-family="sans-serif" font-size="13">"#,
    );
    for (i, s) in Severity::ALL.into_iter().enumerate() {
        let c = s.name();
        let p = report.probabilities.get(&s).copied().unwrap_or(0.0);
        let y = 8 + i as i32 * 30;
        let color = ["#2e7d32", "#f9a825", "#ef6c00", "#c62828"][i];
        let _ = write!(
            bars,
            r#"<text x="0" y="{}">{c}</text><rect x="80" y="{y}" width="{:.1}" height="20" fill="{color}"/><text x="{:.1}" y="{}">{:.0} %</text>"#,
            y + 15,
            300.0 * p,
            86.0 + 300.0 * p,
            y + 15,
            p * 100.0
        );
    }
    bars.push_str("</svg>");
    let mut h = String::new();
    let _ = write!(
        h,
        r#"<!DOCTYPE html><html><head><meta charset="utf-8"><title>rotordx diagnosis — {src}</title>
<style>body{{font-family:sans-serif;max-width:960px;margin:2em auto;color:#222}}td,th{{padding:2px 10px;text-align:left}}.warn{{color:#b71c1c}}</style></head><body>
<h1>Pedestal looseness diagnosis</h1><p>Signal: <code>{src}</code> — rotordx {ver}</p>
<h2>Severity: {sev}</h2>{bars}
<p>Motion form: <b>{form}</b>. Speed: {rpm:.0} rev/min ({rs}). Vertical vibration {pp:.1} µm p-p, zone {zone} (ISO 7919-3 limits A/B {a:.0}, B/C {b:.0}, C/D {c:.0} µm).</p>
<h2>Evidence</h2><table><tr><th>evidence</th><th>healthy range (5–95 % of tight machines)</th></tr>"#,
        src = esc(source),
        ver = env!("CARGO_PKG_VERSION"),
        sev = esc(report.severity.name()),
        form = esc(&report.motion_form.to_string()),
        rpm = report.rpm,
        rs = esc(report.rpm_source.kind()),
        pp = report.pp_um,
        zone = report.zone.zone,
        a = report.zone.limits_um[0],
        b = report.zone.limits_um[1],
        c = report.zone.limits_um[2],
    );
    for e in &report.evidence {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{} … {}</td></tr>",
            esc(&e.message),
            fmt_value(e.healthy_range.0),
            fmt_value(e.healthy_range.1)
        );
    }
    h.push_str("</table>");
    let nl = &report.nonlinearity;
    let _ = write!(
        h,
        "<h2>Looseness</h2><p>P(loose) {:.0} % (model alone {:.0} %). Action: {}.</p>\
<p>Line test (training-free): {} (−log<sub>10</sub> p = {:.1}); confounder-proof lines \
(fractional; 3X–6X): {} (−log<sub>10</sub> p = {:.1}; {:.1}).</p>",
        report.loose_probability * 100.0,
        report.model_loose_probability * 100.0,
        esc(&report.action),
        if nl.significant {
            "significant"
        } else if nl.below_dynamic_range {
            "not significant (lines only below −60 dB of 1X)"
        } else {
            "not significant"
        },
        nl.score,
        if nl.robust.present {
            "evidence"
        } else {
            "none"
        },
        nl.robust.fractional_score,
        nl.robust.upper_harmonic_score
    );
    if let Some(b) = &report.baseline {
        let _ = write!(
            h,
            "<p>Baseline comparison: <b>{}</b>{}</p>",
            if b.changed { "changed" } else { "unchanged" },
            esc(&if b.findings.is_empty() {
                String::new()
            } else {
                format!(" — {}", b.findings.join("; "))
            })
        );
    }
    for w in &report.warnings {
        let _ = write!(h, "<p class=\"warn\">Warning: {}</p>", esc(w));
    }
    let _ = write!(
        h,
        "<h2>Waveform, spectrum, orbit</h2>{svg}<p>Model: {}</p></body></html>",
        esc(&report.model)
    );
    Ok(h)
}

impl SeverityModel for crate::classify::ModelArtifact {
    fn feature_names(&self) -> Vec<String> {
        self.feature_names.clone()
    }

    fn probabilities(
        &self,
        features: &[f64],
    ) -> Result<Vec<(String, f64)>, crate::classify::ClassifyError> {
        self.predict(features).map(|p| p.probabilities)
    }

    fn describe(&self) -> String {
        format!(
            "{:?} trained on {} signals from {} machines (rotordx {}, feature set {})",
            self.algorithm,
            self.provenance.n_train,
            self.provenance.n_groups,
            self.provenance.rotordx_version,
            self.feature_set_version
        )
    }
}

/// The bytes of the shipped default model, embedded in the binary.
pub const DEFAULT_MODEL_BYTES: &[u8] = include_bytes!("../../models/classifiers/default.rdxm");

/// The shipped default model (`models/classifiers/default.rdxm`, the compact binary form),
/// embedded in the binary.
pub fn default_model() -> Result<crate::classify::ModelArtifact, DiagnoseError> {
    let m = crate::classify::ModelArtifact::from_trusted_bytes(
        DEFAULT_MODEL_BYTES,
        "embedded default model",
    )
    .map_err(DiagnoseError::Classifier)?;
    check_model(&m)?;
    Ok(m)
}

/// The training data's reference ranges for the default model.
pub fn default_ranges() -> Result<ReferenceRanges, DiagnoseError> {
    const TEXT: &str = include_str!("../../models/classifiers/default.ranges.json");
    serde_json::from_str(TEXT).map_err(DiagnoseError::EmbeddedRanges)
}

/// A model must expect exactly the running extractor's features (names, order, version).
pub fn check_model(m: &crate::classify::ModelArtifact) -> Result<(), DiagnoseError> {
    let names: Vec<&str> = crate::features::definitions()
        .iter()
        .map(|d| d.name)
        .collect();
    if m.feature_set_version != crate::features::FEATURE_SET_VERSION {
        return Err(DiagnoseError::Model(format!(
            "model was trained on feature set {}, this rotordx extracts feature set {}",
            m.feature_set_version,
            crate::features::FEATURE_SET_VERSION
        )));
    }
    // A model may use a subset of the features (the shape features), in any order; every
    // one it names must be one this extractor computes.
    if let Some(missing) = m
        .feature_names
        .iter()
        .find(|n| !names.contains(&n.as_str()))
    {
        return Err(DiagnoseError::Model(format!(
            "model expects feature `{missing}`, which feature set {} does not have",
            crate::features::FEATURE_SET_VERSION
        )));
    }
    Ok(())
}
