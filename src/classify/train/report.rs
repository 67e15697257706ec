//! What a training run reports: the cross-validation summary and the score of each
//! algorithm, per-family scores, and the report's plain-text rendering.

use super::*;

/// Grouped cross-validation summary (std is the sample std over folds, n − 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CvSummary {
    /// Folds.
    pub folds: u64,
    /// Mean balanced accuracy.
    pub balanced_accuracy_mean: f64,
    /// Std of balanced accuracy.
    pub balanced_accuracy_std: f64,
    /// Mean macro-F1.
    pub macro_f1_mean: f64,
    /// Mean accuracy.
    pub accuracy_mean: f64,
    /// Mean expected calibration error.
    pub ece_mean: f64,
}

/// One row of the comparison table (timings are measured, never stored in artifacts).
#[derive(Debug, Clone)]
pub struct AlgoScore {
    /// Algorithm.
    pub algorithm: Algorithm,
    /// Grouped CV summary.
    pub cv: CvSummary,
    /// Mean fit time per fold (s).
    pub fit_s: f64,
    /// Single-signal prediction time of the final model (µs, mean over ≤ 200 signals).
    pub predict_us: f64,
    /// Artifact size of the final model (bytes).
    pub model_bytes: usize,
}

/// What `train` produced.
#[derive(Debug)]
pub struct TrainReport {
    /// One row per algorithm that ran.
    pub scores: Vec<AlgoScore>,
    /// Algorithms skipped, with the reason (e.g. the baseline without its features).
    pub skipped: Vec<(Algorithm, String)>,
    /// The kept model, fitted on the whole dataset.
    pub artifact: ModelArtifact,
    /// The kept algorithm on the grouped hold-out (fit on the rest).
    pub holdout: Metrics,
    /// Leave-one-family-out: per held-out rotor family, the kept algorithm fitted on the
    /// other families (empty for a single-family dataset).
    pub lofo: Vec<FamilyScore>,
    /// The detection view ([`evaluate_detection`]) of the pooled leave-one-family-out
    /// predictions: the metrics behind the shipped gate and the detector table.
    pub lofo_detection: Option<(Metrics, Vec<crate::classify::DetectionScore>)>,
    /// Temperature calibration of a boosted model on out-of-fold scores: (T, NLL before,
    /// NLL after); `None` for other algorithms.
    pub calibration: Option<(f64, f64, f64)>,
    /// Where the artifact was written, if it was.
    pub out: Option<PathBuf>,
}

/// One held-out family of the leave-one-family-out evaluation.
#[derive(Debug, Clone)]
pub struct FamilyScore {
    /// The family held out.
    pub family: String,
    /// Metrics of the model fitted without it.
    pub metrics: Metrics,
    /// Loose-vs-tight balanced accuracy (class 0 against the rest).
    pub loose_balanced_accuracy: f64,
    /// Fraction of tight signals called loose.
    pub false_alarm_rate: f64,
}

/// Loose-vs-tight view of a confusion matrix whose class 0 is `tight`:
/// (balanced accuracy, false-alarm rate) with
/// `specificity = C₀₀ / Σ_j C₀ⱼ`, `sensitivity = Σ_{i>0} Σ_{j>0} Cᵢⱼ / Σ_{i>0} Σ_j Cᵢⱼ`.
pub fn loose_vs_tight(m: &Metrics) -> (f64, f64) {
    let c = &m.confusion.counts;
    let row = |i: usize| c.get(i).map_or(0, |r| r.iter().sum::<u64>());
    let tight = row(0);
    let spec = c.first().and_then(|r| r.first()).copied().unwrap_or(0) as f64 / tight.max(1) as f64;
    let (mut pos, mut hit) = (0u64, 0u64);
    for (i, r) in c.iter().enumerate().skip(1) {
        pos += row(i);
        hit += r.iter().skip(1).sum::<u64>();
    }
    let sens = hit as f64 / pos.max(1) as f64;
    (0.5 * (spec + sens), 1.0 - spec)
}

impl std::fmt::Display for TrainReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{:<11} {:>17} {:>9} {:>9} {:>13} {:>11}",
            "algorithm", "bal.acc (±std)", "macro-F1", "fit s", "predict µs", "size"
        )?;
        for s in &self.scores {
            writeln!(
                f,
                "{:<11} {:>8.4} ± {:<6.4} {:>9.4} {:>9.3} {:>13.1} {:>11}",
                s.algorithm.name(),
                s.cv.balanced_accuracy_mean,
                s.cv.balanced_accuracy_std,
                s.cv.macro_f1_mean,
                s.fit_s,
                s.predict_us,
                human_bytes(s.model_bytes)
            )?;
        }
        for (a, why) in &self.skipped {
            writeln!(f, "{:<11} skipped: {why}", a.name())?;
        }
        writeln!(
            f,
            "\nkept: {} ({} grouped folds, seed {})",
            self.artifact.algorithm,
            self.artifact.provenance.cv.as_ref().map_or(0, |c| c.folds),
            self.artifact.provenance.seed
        )?;
        if let Some((t, before, after)) = self.calibration {
            writeln!(
                f,
                "temperature calibration on out-of-fold scores of held-out machines: T = {t:.3}, NLL {before:.4} → {after:.4}"
            )?;
        }
        writeln!(f, "\ngrouped hold-out of the kept algorithm:")?;
        write!(f, "{}", self.holdout.to_text())?;
        let (b, fa) = loose_vs_tight(&self.holdout);
        writeln!(
            f,
            "loose vs tight: balanced accuracy {b:.4}, false alarms {:.1} %",
            100.0 * fa
        )?;
        if !self.lofo.is_empty() {
            writeln!(
                f,
                "\nleave-one-family-out (fit on the other families, test on the one held out):"
            )?;
            writeln!(
                f,
                "{:<18} {:>7} {:>9} {:>8} {:>11} {:>13}",
                "family", "signals", "bal.acc", "ECE", "loose bal.", "false alarm"
            )?;
            for s in &self.lofo {
                writeln!(
                    f,
                    "{:<18} {:>7} {:>9.4} {:>8.4} {:>11.4} {:>12.1} %",
                    s.family,
                    s.metrics.n,
                    s.metrics.balanced_accuracy,
                    s.metrics.ece,
                    s.loose_balanced_accuracy,
                    100.0 * s.false_alarm_rate
                )?;
            }
            let n = self.lofo.len() as f64;
            writeln!(
                f,
                "{:<18} {:>7} {:>9.4} {:>8.4} {:>11.4} {:>12.1} %",
                "mean",
                "",
                self.lofo
                    .iter()
                    .map(|s| s.metrics.balanced_accuracy)
                    .sum::<f64>()
                    / n,
                self.lofo.iter().map(|s| s.metrics.ece).sum::<f64>() / n,
                self.lofo
                    .iter()
                    .map(|s| s.loose_balanced_accuracy)
                    .sum::<f64>()
                    / n,
                100.0 * self.lofo.iter().map(|s| s.false_alarm_rate).sum::<f64>() / n
            )?;
        }
        if let Some((gated, scores)) = &self.lofo_detection {
            write_detection(f, "leave-one-family-out, pooled", gated, scores)?;
        }
        if let Some(p) = &self.out {
            writeln!(f, "\nwrote {}", p.display())?;
        }
        Ok(())
    }
}

pub(super) fn human_bytes(b: usize) -> String {
    if b >= 1 << 20 {
        format!("{:.1} MiB", b as f64 / (1 << 20) as f64)
    } else if b >= 1 << 10 {
        format!("{:.1} KiB", b as f64 / 1024.0)
    } else {
        format!("{b} B")
    }
}
