//! The physics evidence gate: a learned model may call a machine loose only on a
//! nonlinearity that the common confounders of a tight machine cannot make, unless it is
//! very sure.
//!
//! Why: a model trained on some rotor families learns family-specific cues (1X orbit
//! shape, y/z ratios) besides the nonlinearity itself, and on a machine it has never seen
//! those cues fire on healthy machines. The training-free line test does not depend on
//! the family; restricted to the *fractional* lines k/n (n ≥ 2) and the *upper harmonics*
//! 3X…6X it is also blind to 2X forcing (misalignment), bow and 1X/2X probe runout (see
//! [`crate::features`], module `lines`). When neither subset is significant, the model's
//! odds of looseness are multiplied by a fixed factor:
//! ```text
//! E      = (max(S_frac,y, S_frac,z) ≥ 5 ∧ max(NL_frac,y, NL_frac,z) ≥ 10⁻³)
//!        ∨ (max(S_upper,y, S_upper,z) ≥ 5 ∧ √Σ_{k=3..6} (A(k)/A(1))² ≥ 10⁻³)
//!          (S: −log₁₀ p of each subset; NL: line content relative to 1X)
//! odds'  = odds(loose) · λ   when E is false,  λ = 1/9            (P = 0.9 → 0.5)
//! P'(c)  = P(c) · λ / (P(tight) + λ·(1 − P(tight)))   for every loose class c
//! ```
//! λ is a conservative prior, not a fitted likelihood ratio. It was chosen on the pooled
//! leave-one-family-out predictions of the training families (`rotordx train` prints the
//! table for λ = 1/4, 1/9, 1/19, 1/49), never on the held-out `overhung_fan` family: it
//! removes the false alarms on clean healthy machines while a floating pedestal (linear,
//! no lines) still reads loose when the model is near certain.

use crate::features::Feature;

/// −log₁₀ p a confounder-proof line subset must reach to count as evidence of a
/// nonlinearity (p < 10⁻⁵ per subset and channel).
pub const ROBUST_EVIDENCE_SCORE: f64 = 5.0;

/// Smallest line content (amplitude relative to 1X) that counts as evidence: −60 dB.
/// Below it a line is beyond the dynamic range of a real measurement chain (and at the
/// numerical floor of a noise-free simulation, where the test alone would flag it).
pub const MIN_EVIDENCE_RATIO: f64 = 1e-3;

/// Odds factor λ on P(loose) when there is no robust evidence (P(loose) = 0.9 → 0.5).
pub const NO_EVIDENCE_ODDS: f64 = 1.0 / 9.0;

/// The features the gate reads (any may be absent, e.g. z on a y-only record): the four
/// scores, then the line contents relative to 1X.
pub const EVIDENCE_FEATURES: [Feature; 10] = [
    Feature::NlFracScore,
    Feature::NlUpperScore,
    Feature::NlFracScoreZ,
    Feature::NlUpperScoreZ,
    Feature::FractionalRatio,
    Feature::FractionalRatioZ,
    Feature::Ratio3x,
    Feature::Ratio4x,
    Feature::Ratio5x,
    Feature::Ratio6x,
];

/// The confounder-proof line scores of one record.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RobustEvidence {
    /// Largest −log₁₀ p of the fractional-line test over y and z.
    pub fractional_score: f64,
    /// Largest −log₁₀ p of the 3X…6X test over y and z.
    pub upper_harmonic_score: f64,
    /// Whether either reaches [`ROBUST_EVIDENCE_SCORE`] with a line content of at least
    /// [`MIN_EVIDENCE_RATIO`] of 1X (fractional: y or z; 3X–6X: √Σ A(k)²/A(1) of y).
    pub present: bool,
}

impl RobustEvidence {
    /// From feature values looked up by feature (absent or NaN values count as 0).
    pub fn from_features(get: impl Fn(Feature) -> Option<f64>) -> Self {
        let score = |f: Feature| get(f).filter(|v| v.is_finite()).unwrap_or(0.0);
        let fractional_score = score(EVIDENCE_FEATURES[0]).max(score(EVIDENCE_FEATURES[2]));
        let upper_harmonic_score = score(EVIDENCE_FEATURES[1]).max(score(EVIDENCE_FEATURES[3]));
        let fractional_content = score(EVIDENCE_FEATURES[4]).max(score(EVIDENCE_FEATURES[5]));
        let upper_content = EVIDENCE_FEATURES[6..]
            .iter()
            .map(|f| score(*f).powi(2))
            .sum::<f64>()
            .sqrt();
        let fractional =
            fractional_score >= ROBUST_EVIDENCE_SCORE && fractional_content >= MIN_EVIDENCE_RATIO;
        let upper =
            upper_harmonic_score >= ROBUST_EVIDENCE_SCORE && upper_content >= MIN_EVIDENCE_RATIO;
        RobustEvidence {
            fractional_score,
            upper_harmonic_score,
            present: fractional || upper,
        }
    }
}

/// Multiply the odds of looseness of one row of class probabilities by `factor`:
/// every loose class (all but `tight_index`) is weighted by `factor` and the row is
/// renormalised to its former sum, so the loose classes keep their proportions.
pub fn scale_loose_odds(probs: &mut [f64], tight_index: usize, factor: f64) {
    if tight_index >= probs.len() {
        return;
    }
    let total: f64 = probs.iter().sum();
    let p_tight = probs[tight_index];
    let denom = p_tight + factor * (total - p_tight);
    if denom <= 0.0 || !denom.is_finite() {
        return;
    }
    for (i, p) in probs.iter_mut().enumerate() {
        let w = if i == tight_index { 1.0 } else { factor };
        *p = *p * w * total / denom;
    }
}

/// Apply the gate to one row of class probabilities (`tight` at `tight_index`, the rest
/// loose classes): unchanged with evidence, loose odds × λ without.
pub fn gate_probabilities(probs: &mut [f64], tight_index: usize, evidence: &RobustEvidence) {
    gate_probabilities_with(probs, tight_index, evidence, NO_EVIDENCE_ODDS);
}

/// [`gate_probabilities`] with another odds factor λ (for the λ study).
pub fn gate_probabilities_with(
    probs: &mut [f64],
    tight_index: usize,
    evidence: &RobustEvidence,
    lambda: f64,
) {
    if !evidence.present {
        scale_loose_odds(probs, tight_index, lambda);
    }
}

/// With a baseline record of the same machine ([`crate::monitor`]), the comparison
/// replaces the record-only gate: a changed response multiplies the looseness odds by
/// 1/λ, an unchanged one by λ (lines the baseline already had are no new evidence).
pub fn baseline_gate(probs: &mut [f64], tight_index: usize, changed: bool) {
    let factor = if changed {
        1.0 / NO_EVIDENCE_ODDS
    } else {
        NO_EVIDENCE_ODDS
    };
    scale_loose_odds(probs, tight_index, factor);
}

/// How a detector does on machines whose true k_b1/k_b is known.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DetectionScore {
    /// Which detector.
    pub detector: String,
    /// Balanced accuracy of loose (k_b1/k_b < 0.5) against healthy (k_b1 = k_b).
    pub balanced_accuracy: f64,
    /// Share of healthy machines (k_b1 = k_b) called loose, without confounders.
    pub false_alarms_clean: f64,
    /// The same on healthy machines with a confounder (2X force, bow, runout, wander).
    pub false_alarms_confounded: f64,
    /// Healthy machines without / with confounders.
    pub healthy: (usize, usize),
    /// Share of loose machines (k_b1/k_b < 0.5) called loose.
    pub recall_loose: f64,
    /// Share of severe machines (k_b1/k_b < 0.01) called loose.
    pub recall_severe: f64,
}

impl DetectionScore {
    /// Score the loose calls `called[i]` against `kb1_ratio[i]` and `confounded[i]`
    /// (rows with 0.5 ≤ k_b1/k_b < 1 take part in neither side).
    pub fn compute(
        detector: &str,
        called: &[bool],
        kb1_ratio: &[f64],
        confounded: &[bool],
    ) -> Self {
        let share = |pick: &dyn Fn(usize) -> bool| {
            let (mut n, mut hit) = (0usize, 0usize);
            for (i, &c) in called.iter().enumerate() {
                if pick(i) {
                    n += 1;
                    hit += usize::from(c);
                }
            }
            (
                if n > 0 {
                    hit as f64 / n as f64
                } else {
                    f64::NAN
                },
                n,
            )
        };
        let healthy = |i: usize| kb1_ratio[i] == 1.0;
        let (fa_clean, n_clean) = share(&|i| healthy(i) && !confounded[i]);
        let (fa_conf, n_conf) = share(&|i| healthy(i) && confounded[i]);
        let (fa_all, _) = share(&healthy);
        let (recall_loose, _) = share(&|i| kb1_ratio[i] < 0.5);
        let (recall_severe, _) = share(&|i| kb1_ratio[i] < 0.01);
        DetectionScore {
            detector: detector.to_string(),
            balanced_accuracy: 0.5 * (1.0 - fa_all + recall_loose),
            false_alarms_clean: fa_clean,
            false_alarms_confounded: fa_conf,
            healthy: (n_clean, n_conf),
            recall_loose,
            recall_severe,
        }
    }

    /// The header of [`Self::row`].
    pub fn header() -> String {
        format!(
            "{:<32} {:>8} {:>16} {:>16} {:>8} {:>8}",
            "detector", "bal.acc", "FA clean (n)", "FA confd. (n)", "loose", "severe"
        )
    }

    /// One table row (percentages).
    pub fn row(&self) -> String {
        let pct = |v: f64| {
            if v.is_nan() {
                "–".to_string()
            } else {
                format!("{:.1} %", 100.0 * v)
            }
        };
        format!(
            "{:<32} {:>8.3} {:>16} {:>16} {:>8} {:>8}",
            self.detector,
            self.balanced_accuracy,
            format!("{} ({})", pct(self.false_alarms_clean), self.healthy.0),
            format!("{} ({})", pct(self.false_alarms_confounded), self.healthy.1),
            pct(self.recall_loose),
            pct(self.recall_severe)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gate_multiplies_the_loose_odds_by_lambda_without_evidence() {
        let none = RobustEvidence::from_features(|_| None);
        assert!(!none.present);
        let mut p = [0.05, 0.25, 0.30, 0.40];
        gate_probabilities(&mut p, 0, &none);
        let odds = (1.0 - p[0]) / p[0];
        assert!(
            (odds - 19.0 * NO_EVIDENCE_ODDS).abs() < 1e-12,
            "odds 19 → 19 λ: {odds}"
        );
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // The loose classes keep their proportions.
        assert!((p[3] / p[1] - 0.40 / 0.25).abs() < 1e-12);

        let strong = RobustEvidence::from_features(|f| match f {
            Feature::NlUpperScoreZ => Some(5.0),
            Feature::Ratio3x => Some(0.01),
            _ => None,
        });
        assert!(strong.present);
        // Significant but below −60 dB of 1X (a noise-free simulation's numerical floor).
        let tiny = RobustEvidence::from_features(|f| match f {
            Feature::NlFracScore => Some(300.0),
            Feature::FractionalRatio => Some(6e-6),
            _ => None,
        });
        assert!(!tiny.present);
        let mut q = [0.05, 0.25, 0.30, 0.40];
        gate_probabilities(&mut q, 0, &strong);
        assert_eq!(q, [0.05, 0.25, 0.30, 0.40]);
    }
}
