//! The report of a diagnosis ([`DiagnosisReport`]) and its parts: evidence, the ISO 7919-3
//! shaft-vibration zone, the nonlinearity summary, the action of each class. Types and
//! their accessors only; the text and HTML renderings live in `render`.

use super::*;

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
pub(super) fn serialize_speed_kind<S: serde::Serializer>(
    src: &SpeedSource,
    s: S,
) -> Result<S::Ok, S::Error> {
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

impl DiagnosisReport {
    /// The reported value of feature `f`, `None` when absent.
    pub fn feature(&self, f: Feature) -> Option<f64> {
        self.features.get(f.name()).copied().flatten()
    }
}
