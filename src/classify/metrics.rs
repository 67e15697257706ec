//! Classification metrics, calibration and accuracy by operating condition.
//!
//! With `C[t][p]` the confusion counts (true class t, predicted p), `N` the rows and `K`
//! the classes with support (`Σ_p C[t][p] > 0`):
//! ```text
//! accuracy          = Σ_c C[c][c] / N
//! recall_c          = C[c][c] / Σ_p C[c][p]          precision_c = C[c][c] / Σ_t C[t][c]  (0 if 0/0)
//! F1_c              = 2·P_c·R_c / (P_c + R_c)        (0 if P_c + R_c = 0)
//! balanced accuracy = (1/K) Σ_{c with support} recall_c
//! macro-F1          = (1/K) Σ_{c with support} F1_c
//! ECE               = Σ_b |B_b|/N · |acc_b − conf_b|,  10 equal-width bins of the top
//!                     probability (conf), acc_b = accuracy of the rows in bin b
//! ```
//!
//! # References
//! Guo et al., "On Calibration of Modern Neural Networks", ICML 2017, eq. (3) (ECE);
//! Brodersen et al., "The balanced accuracy and its posterior distribution", ICPR 2010.

use ndarray::ArrayView2;
use serde::{Deserialize, Serialize};

/// Number of confidence bins of the ECE and the reliability plot.
pub const ECE_BINS: usize = 10;

/// SNR bin edges (dB): `< 10, 10–20, 20–30, 30–40, ≥ 40`, plus `clean` for `inf`.
const SNR_EDGES: [f64; 4] = [10.0, 20.0, 30.0, 40.0];
/// Number of equal-width speed bins over the evaluated range.
const RPM_BINS: usize = 5;

/// Confusion counts with their class names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfusionMatrix {
    /// Class names (rows = true, columns = predicted).
    pub labels: Vec<String>,
    /// `counts[true][predicted]`.
    pub counts: Vec<Vec<u64>>,
}

impl ConfusionMatrix {
    /// Aligned text table (`true \ predicted`).
    pub fn to_text(&self) -> String {
        let w = self
            .labels
            .iter()
            .map(|l| l.len())
            .max()
            .unwrap_or(4)
            .max(8);
        let mut s = format!("{:>w$} ", "true\\pred");
        for l in &self.labels {
            s.push_str(&format!(" {l:>w$}"));
        }
        s.push('\n');
        for (l, row) in self.labels.iter().zip(&self.counts) {
            s.push_str(&format!("{l:>w$} "));
            for c in row {
                s.push_str(&format!(" {c:>w$}"));
            }
            s.push('\n');
        }
        s
    }
}

/// Precision, recall, F1 and support of one class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassMetrics {
    /// Class name.
    pub label: String,
    /// True rows of this class.
    pub support: u64,
    /// Precision (0 when nothing was predicted as this class).
    pub precision: f64,
    /// Recall (0 without support).
    pub recall: f64,
    /// F1.
    pub f1: f64,
}

/// One confidence bin of the reliability diagram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReliabilityBin {
    /// Lower edge of the top-probability bin.
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Rows in the bin.
    pub count: u64,
    /// Accuracy of those rows (0 if empty).
    pub accuracy: f64,
    /// Mean top probability of those rows (0 if empty).
    pub confidence: f64,
}

/// Accuracy over the rows of one operating-condition bin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BinAccuracy {
    /// Bin name, e.g. `20–30 dB` or `3000–3600 rpm`.
    pub label: String,
    /// Rows.
    pub count: u64,
    /// Accuracy (0 if empty).
    pub accuracy: f64,
    /// Balanced accuracy within the bin (0 if empty).
    pub balanced_accuracy: f64,
}

/// All metrics of one evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Rows evaluated.
    pub n: u64,
    /// Accuracy.
    pub accuracy: f64,
    /// Balanced accuracy (mean per-class recall over classes with support).
    pub balanced_accuracy: f64,
    /// Macro-F1 (over classes with support).
    pub macro_f1: f64,
    /// Per-class metrics, label order.
    pub per_class: Vec<ClassMetrics>,
    /// Confusion matrix.
    pub confusion: ConfusionMatrix,
    /// Expected calibration error (10 bins).
    pub ece: f64,
    /// Reliability diagram bins.
    pub reliability: Vec<ReliabilityBin>,
    /// Accuracy per SNR bin.
    pub by_snr: Vec<BinAccuracy>,
    /// Accuracy per speed bin.
    pub by_rpm: Vec<BinAccuracy>,
}

fn safe_div(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else {
        0.0
    }
}

/// (accuracy, balanced accuracy, macro-F1, per-class, confusion) of `pred` against `truth`.
fn core(
    truth: &[usize],
    pred: &[usize],
    labels: &[String],
) -> (f64, f64, f64, Vec<ClassMetrics>, ConfusionMatrix) {
    let k = labels.len();
    let mut counts = vec![vec![0u64; k]; k];
    for (&t, &p) in truth.iter().zip(pred) {
        if t < k && p < k {
            counts[t][p] += 1;
        }
    }
    let n = truth.len() as f64;
    let correct: u64 = (0..k).map(|c| counts[c][c]).sum();
    let mut per_class = Vec::with_capacity(k);
    let (mut rec_sum, mut f1_sum, mut with_support) = (0.0, 0.0, 0usize);
    for c in 0..k {
        let support: u64 = counts[c].iter().sum();
        let predicted: u64 = (0..k).map(|t| counts[t][c]).sum();
        let tp = counts[c][c] as f64;
        let precision = safe_div(tp, predicted as f64);
        let recall = safe_div(tp, support as f64);
        let f1 = safe_div(2.0 * precision * recall, precision + recall);
        if support > 0 {
            rec_sum += recall;
            f1_sum += f1;
            with_support += 1;
        }
        per_class.push(ClassMetrics {
            label: labels[c].clone(),
            support,
            precision,
            recall,
            f1,
        });
    }
    let ws = with_support as f64;
    (
        safe_div(correct as f64, n),
        safe_div(rec_sum, ws),
        safe_div(f1_sum, ws),
        per_class,
        ConfusionMatrix {
            labels: labels.to_vec(),
            counts,
        },
    )
}

fn bin_accuracy(
    label: String,
    idx: &[usize],
    truth: &[usize],
    pred: &[usize],
    labels: &[String],
) -> BinAccuracy {
    let t: Vec<usize> = idx.iter().map(|&i| truth[i]).collect();
    let p: Vec<usize> = idx.iter().map(|&i| pred[i]).collect();
    let (acc, bal, ..) = core(&t, &p, labels);
    BinAccuracy {
        label,
        count: idx.len() as u64,
        accuracy: acc,
        balanced_accuracy: bal,
    }
}

impl Metrics {
    /// Compute every metric from the true labels, the probabilities (`n × n_classes`,
    /// predicted class = arg-max, ties to the lowest index) and the per-row SNR and speed.
    pub fn compute(
        truth: &[usize],
        proba: ArrayView2<f64>,
        labels: &[String],
        snr_db: &[f64],
        rpm: &[f64],
    ) -> Metrics {
        let pred: Vec<usize> = proba
            .rows()
            .into_iter()
            .map(|r| super::models::argmax(r.iter()))
            .collect();
        let conf: Vec<f64> = proba
            .rows()
            .into_iter()
            .map(|r| r.iter().copied().fold(0.0, f64::max))
            .collect();
        let (accuracy, balanced_accuracy, macro_f1, per_class, confusion) =
            core(truth, &pred, labels);

        // Calibration.
        let n = truth.len();
        let mut reliability: Vec<ReliabilityBin> = (0..ECE_BINS)
            .map(|b| ReliabilityBin {
                lo: b as f64 / ECE_BINS as f64,
                hi: (b + 1) as f64 / ECE_BINS as f64,
                count: 0,
                accuracy: 0.0,
                confidence: 0.0,
            })
            .collect();
        for i in 0..n {
            // Bin b holds conf in (b/10, (b+1)/10]; conf = 0 goes to bin 0.
            let b = ((conf[i] * ECE_BINS as f64).ceil() as usize)
                .saturating_sub(1)
                .min(ECE_BINS - 1);
            let r = &mut reliability[b];
            r.count += 1;
            r.accuracy += f64::from(u8::from(pred[i] == truth[i]));
            r.confidence += conf[i];
        }
        let mut ece = 0.0;
        for r in &mut reliability {
            if r.count > 0 {
                r.accuracy /= r.count as f64;
                r.confidence /= r.count as f64;
                ece += r.count as f64 / n as f64 * (r.accuracy - r.confidence).abs();
            }
        }

        // By SNR.
        let mut by_snr = Vec::new();
        let snr_name = |b: usize| -> String {
            match b {
                0 => format!("< {} dB", SNR_EDGES[0]),
                b if b == SNR_EDGES.len() => format!(">= {} dB", SNR_EDGES[b - 1]),
                b if b > SNR_EDGES.len() => "clean".into(),
                b => format!("{}-{} dB", SNR_EDGES[b - 1], SNR_EDGES[b]),
            }
        };
        let mut snr_idx: Vec<Vec<usize>> = vec![Vec::new(); SNR_EDGES.len() + 3];
        for (i, &s) in snr_db.iter().enumerate().take(n) {
            let b = if s.is_nan() {
                SNR_EDGES.len() + 2
            } else if s.is_infinite() && s > 0.0 {
                SNR_EDGES.len() + 1
            } else {
                SNR_EDGES.iter().take_while(|&&e| s >= e).count()
            };
            snr_idx[b].push(i);
        }
        for (b, idx) in snr_idx.iter().enumerate() {
            if !idx.is_empty() {
                let name = if b == SNR_EDGES.len() + 2 {
                    "unknown".to_string()
                } else {
                    snr_name(b)
                };
                by_snr.push(bin_accuracy(name, idx, truth, &pred, labels));
            }
        }

        // By speed: equal-width bins over the finite range.
        let mut by_rpm = Vec::new();
        let finite: Vec<f64> = rpm.iter().copied().filter(|v| v.is_finite()).collect();
        if !finite.is_empty() {
            let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let nb = if hi > lo { RPM_BINS } else { 1 };
            let w = if hi > lo { (hi - lo) / nb as f64 } else { 1.0 };
            let mut idx: Vec<Vec<usize>> = vec![Vec::new(); nb];
            for (i, &r) in rpm.iter().enumerate().take(n) {
                if r.is_finite() {
                    let b = (((r - lo) / w).floor() as usize).min(nb - 1);
                    idx[b].push(i);
                }
            }
            for (b, ix) in idx.iter().enumerate() {
                if !ix.is_empty() {
                    let a = lo + b as f64 * w;
                    let name = if nb == 1 {
                        format!("{lo:.0} rpm")
                    } else {
                        format!("{:.0}-{:.0} rpm", a, a + w)
                    };
                    by_rpm.push(bin_accuracy(name, ix, truth, &pred, labels));
                }
            }
        }
        let unknown: Vec<usize> = (0..n.min(rpm.len()))
            .filter(|&i| !rpm[i].is_finite())
            .collect();
        if !unknown.is_empty() {
            by_rpm.push(bin_accuracy(
                "unknown".into(),
                &unknown,
                truth,
                &pred,
                labels,
            ));
        }

        Metrics {
            n: n as u64,
            accuracy,
            balanced_accuracy,
            macro_f1,
            per_class,
            confusion,
            ece,
            reliability,
            by_snr,
            by_rpm,
        }
    }

    /// Human-readable report (summary, per-class table, confusion, bins).
    pub fn to_text(&self) -> String {
        let mut s = format!(
            "signals {}  accuracy {:.4}  balanced accuracy {:.4}  macro-F1 {:.4}  ECE {:.4}\n\n",
            self.n, self.accuracy, self.balanced_accuracy, self.macro_f1, self.ece
        );
        s.push_str("class        support  precision  recall     F1\n");
        for c in &self.per_class {
            s.push_str(&format!(
                "{:<12} {:>7}  {:>9.4}  {:>6.4}  {:>6.4}\n",
                c.label, c.support, c.precision, c.recall, c.f1
            ));
        }
        s.push_str("\nconfusion matrix (rows = true, columns = predicted)\n");
        s.push_str(&self.confusion.to_text());
        for (title, bins) in [("SNR", &self.by_snr), ("speed", &self.by_rpm)] {
            s.push_str(&format!("\naccuracy by {title}\n"));
            for b in bins {
                s.push_str(&format!(
                    "  {:<16} n={:<6} accuracy {:.4}  balanced {:.4}\n",
                    b.label, b.count, b.accuracy, b.balanced_accuracy
                ));
            }
        }
        s
    }
}
