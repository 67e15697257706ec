//! The baseline reading: a record against one or more records of the same machine when it
//! was tight, scored by the learned baseline model.
//!
//! ```text
//! record   ─prepare→ features f ──┐
//! baseline ─prepare→ features f_b ┴→ [shape(f), change(f, f_b)] ─baseline model→ P_b(class)
//! P(class) = mean over the baselines b of P_b(class)
//! ```
//! The change features ([`crate::monitor::change_features`]) and the record's own shape
//! features, line scores included, are the model's inputs: what the one-record path does with
//! a fixed evidence gate and a spin-sense re-reading, the baseline model learned from pairs
//! with service drift between the records (`datasets/specs/pairs_train.toml`), both spin
//! senses included. Each baseline is prepared like the record (probe frame, spin sense,
//! `last_revs`), at its own speed.

use super::{
    extractor, prepared_features, report, DiagnoseError, DiagnosisReport, ReferenceRanges,
    SeverityModel, ValidDiagnoseParams,
};
use crate::dataset::Severity;
use crate::features::{Feature, FeatureVector};
use crate::signal::Signal;
use serde::Serialize;

/// Largest relative speed difference between a record and its baseline: the baseline
/// model was trained on pairs within ±0.5 % (service drift), and the 1X response of a
/// machine near a critical speed moves with the speed; beyond 2 % the comparison is refused.
pub const PAIR_SPEED_TOLERANCE: f64 = 0.02;

/// τ of the baseline reading: loose when P(loose) = 1 − P(tight) ≥ τ, the class then the most
/// probable loose one ([`crate::classify::decide_at`]). Chosen on the training families only,
/// leave one family out (`examples/pair_threshold_study.rs` on `pairs_train.toml`): the lowest
/// τ at which no clean healthy machine was called loose. Arg-max / 0.4 / 0.3 / 0.2 gave
/// balanced 0.972 / 0.978 / 0.981 / 0.985 at false alarms (clean; confounded)
/// 0 / 0 / 0 / 0.1 % and 0 / 0 / 0.1 / 0.1 %.
pub const PAIR_LOOSE_THRESHOLD: f64 = 0.3;

/// −log₁₀ p of the fractional lines (X/2, X/3, … families) above which a baseline that reads
/// loose on its own is refused: no linear machine with a synchronous confounder makes them
/// (3X–6X lines alone are not enough: a healthy machine with a misalignment or a glitch
/// can show them, and is warned about instead).
pub const LOOSE_BASELINE_FRACTIONAL_SCORE: f64 = 10.0;

/// A baseline record of the machine when it was tight, with its own speed when known.
#[derive(Debug, Clone)]
pub struct Baseline {
    /// The record (same channels as the diagnosed one).
    pub signal: Signal,
    /// Its speed (rev/min); `None`: its tacho column, else estimated within
    /// [`PAIR_SPEED_TOLERANCE`] of the diagnosed record's speed.
    pub rpm: Option<f64>,
}

/// The baseline model's reading, in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaselineSummary {
    /// Number of baseline records.
    pub baselines: usize,
    /// Each baseline's speed (rev/min), in the order given.
    pub baseline_rpm: Vec<f64>,
    /// P(loose) against each baseline, in the order given.
    pub loose_probability_each: Vec<f64>,
    /// With two or more baselines: the largest |ln| of the 1X amplitude ratio (y) between any
    /// two of them, the scale of an unchanged machine's drift; the record's own ratio to the
    /// nearest baseline is set against it in the findings.
    pub history_amp_1x_log_spread: Option<f64>,
    /// The baseline model (description).
    pub model: String,
    /// `Some(what)`: the baseline is the machine's tight record stored in its model (a
    /// calibrated twin, `rotordx twin --baseline`), not one given with the record.
    pub stored: Option<String>,
    /// Whether the class probabilities are the baseline model's pooled with the one-record
    /// model's ([`pool_probabilities`], a twin's), the class their arg-max; else the baseline
    /// model's alone, loose at P(loose) ≥ [`PAIR_LOOSE_THRESHOLD`].
    pub pooled_with_model: bool,
}

/// What the baseline path hands to the report.
#[derive(Debug, Clone)]
pub(crate) struct BaselineReading {
    pub(crate) probabilities: Vec<(String, f64)>,
    /// Pool with the one-record model ([`pool_probabilities`]) and decide by the arg-max.
    pub(crate) pooled: bool,
    pub(crate) comparison: crate::monitor::BaselineComparison,
    pub(crate) summary: BaselineSummary,
    pub(crate) warnings: Vec<String>,
}

/// Diagnose `signal` against `baselines` (at least one) with the one-record `model` (for the
/// evidence list and the model-alone P(loose)) and the baseline model `pairs`.
///
/// Refused with an input error: a baseline whose channels differ from the record's, one at
/// a speed more than [`PAIR_SPEED_TOLERANCE`] from the record's, and one that itself reads
/// loose with fractional lines ([`LOOSE_BASELINE_FRACTIONAL_SCORE`]: it is not a tight
/// machine). The class is loose at P(loose) ≥ [`PAIR_LOOSE_THRESHOLD`].
pub fn diagnose_against(
    signal: &Signal,
    baselines: &[Baseline],
    model: &dyn SeverityModel,
    ranges: &ReferenceRanges,
    pairs: &dyn SeverityModel,
    params: &ValidDiagnoseParams,
) -> Result<DiagnosisReport, DiagnoseError> {
    let readers = Readers {
        model,
        ranges,
        pairs,
        pooled: false,
    };
    against(signal, baselines, &readers, params)
}

/// The models of a baseline reading. With `pooled` the class probabilities are the baseline
/// model's pooled with the one-record model's ([`pool_probabilities`]), the class their
/// arg-max (a machine's own model, a twin, beside the baseline model).
pub(crate) struct Readers<'a> {
    pub(crate) model: &'a dyn SeverityModel,
    pub(crate) ranges: &'a ReferenceRanges,
    pub(crate) pairs: &'a dyn SeverityModel,
    pub(crate) pooled: bool,
}

/// [`diagnose_against`] with the readers `r`.
pub(crate) fn against(
    signal: &Signal,
    baselines: &[Baseline],
    r: &Readers<'_>,
    params: &ValidDiagnoseParams,
) -> Result<DiagnosisReport, DiagnoseError> {
    let mut ex = extractor(params)?;
    let (signal, fv) = prepared_features(&mut ex, signal, params)?;
    against_prepared(&signal, &fv, baselines, r, params)
}

/// [`against`] on the record already prepared (`signal`) with its features `fv`.
fn against_prepared(
    signal: &Signal,
    fv: &FeatureVector,
    baselines: &[Baseline],
    r: &Readers<'_>,
    params: &ValidDiagnoseParams,
) -> Result<DiagnosisReport, DiagnoseError> {
    let Readers {
        model,
        ranges,
        pairs,
        pooled,
    } = *r;
    if baselines.is_empty() {
        return Err(DiagnoseError::Input(
            "a baseline reading needs at least one baseline record".into(),
        ));
    }
    let rpm = fv.speed.rpm();
    let mut each = Vec::with_capacity(baselines.len());
    let mut warnings = Vec::new();
    for (k, b) in baselines.iter().enumerate() {
        let fb = baseline_features(fv, b, params, rpm)
            .map_err(|e| DiagnoseError::Baseline(Box::new(e)))?;
        let b_rpm = fb.speed.rpm();
        if (rpm / b_rpm - 1.0).abs() > PAIR_SPEED_TOLERANCE {
            return Err(DiagnoseError::Input(format!(
                "baseline {}: recorded at {b_rpm:.0} rev/min, this record at {rpm:.0} rev/min ({:+.1} %): the baseline model compares records within ±{:.0} % of one speed (is it another machine, or another operating point? give the baseline's own speed if it is known)",
                k + 1,
                (rpm / b_rpm - 1.0) * 100.0,
                PAIR_SPEED_TOLERANCE * 100.0
            )));
        }
        let alone = report(&b.signal, &fb, model, ranges, None)?;
        let robust = &alone.nonlinearity.robust;
        if alone.severity != Severity::Tight
            && robust.fractional_score >= LOOSE_BASELINE_FRACTIONAL_SCORE
        {
            return Err(DiagnoseError::Input(format!(
                "baseline {}: it reads {} on its own, with fractional (sub-harmonic) lines, −log10 p {:.0}: a baseline must be a record of the machine when it was tight",
                k + 1,
                alone.severity,
                robust.fractional_score
            )));
        }
        if alone.severity != Severity::Tight && robust.present {
            warnings.push(format!(
                "baseline {}: it reads {} on its own (3X–6X lines, −log10 p {:.0}); if the machine was not tight then, a looseness already present is not seen as a change",
                k + 1,
                alone.severity,
                robust.upper_harmonic_score
            ));
        }
        let p = pair_probabilities(pairs, fv, &fb)?;
        each.push((fb, p));
    }
    let classes: Vec<String> = each[0].1.iter().map(|(c, _)| c.clone()).collect();
    let n = each.len() as f64;
    let probabilities: Vec<(String, f64)> = classes
        .iter()
        .enumerate()
        .map(|(j, c)| (c.clone(), each.iter().map(|(_, p)| p[j].1).sum::<f64>() / n))
        .collect();
    let loose_of = |p: &[(String, f64)]| {
        1.0 - p
            .iter()
            .find(|(c, _)| c == Severity::Tight.name())
            .map_or(0.0, |(_, q)| *q)
    };
    // The findings in words against the baseline nearest in speed.
    let nearest = each
        .iter()
        .min_by(|a, b| {
            (a.0.speed.rpm() - rpm)
                .abs()
                .total_cmp(&(b.0.speed.rpm() - rpm).abs())
        })
        .map(|(fb, _)| fb)
        .unwrap_or(&each[0].0);
    let comparison = crate::monitor::compare(
        |x| fv.get(x),
        |x| nearest.get(x),
        (Some(rpm), Some(nearest.speed.rpm())),
    );
    let amp = |f: &FeatureVector| f.get(Feature::Amp1x).filter(|a| *a > 0.0);
    let history_amp_1x_log_spread = (each.len() >= 2).then(|| {
        let a: Vec<f64> = each.iter().filter_map(|(f, _)| amp(f)).collect();
        let (lo, hi) = a
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        (hi / lo).ln()
    });
    if let (Some(spread), Some(r)) = (history_amp_1x_log_spread, comparison.amp_1x_ratio) {
        if r.ln().abs() > spread.max(0.0) {
            warnings.push(format!(
                "1X amplitude of y × {r:.2} against the nearest baseline, beyond the baselines' own spread (× {:.2})",
                spread.exp()
            ));
        }
    }
    let summary = BaselineSummary {
        baselines: each.len(),
        baseline_rpm: each.iter().map(|(f, _)| f.speed.rpm()).collect(),
        loose_probability_each: each.iter().map(|(_, p)| loose_of(p)).collect(),
        history_amp_1x_log_spread,
        model: pairs.describe(),
        stored: None,
        pooled_with_model: pooled,
    };
    let reading = BaselineReading {
        probabilities,
        pooled,
        comparison,
        summary,
        warnings,
    };
    report(signal, fv, model, ranges, Some(reading))
}

/// Diagnose `signal` against the machine's own tight record `stored` (kept in its model; `what`
/// names it): as [`diagnose_against`] when the record can be compared with it, else as one
/// record ([`super::diagnose`]) with a warning saying why not — the speed more than
/// [`PAIR_SPEED_TOLERANCE`] from the stored record's, or a horizontal channel the stored
/// record lacks. The user did not give this baseline, so neither is an input error. The
/// stored channels are taken by role (vertical first), renamed as the record's.
/// The record is prepared and its features extracted once, for the check and the reading.
pub(crate) fn diagnose_against_stored(
    signal: &Signal,
    (stored, what): (&Baseline, &str),
    r: &Readers<'_>,
    params: &ValidDiagnoseParams,
) -> Result<DiagnosisReport, DiagnoseError> {
    let mut ex = extractor(params)?;
    let (prepared, fv) = prepared_features(&mut ex, signal, params)?;
    let rpm = fv.speed.rpm();
    // The stored channels by role (vertical, horizontal), named as the record's.
    let roles: Vec<&str> = std::iter::once(fv.y_channel.as_str())
        .chain(fv.z_channel.as_deref())
        .collect();
    let stored_channels = stored.signal.channels();
    let stored_rpm = stored.rpm.unwrap_or(rpm);
    let why_not = if stored_channels.len() < roles.len() {
        Some(format!(
            "it has only a vertical channel, this record is read on {}",
            roles.join(" and ")
        ))
    } else if (rpm / stored_rpm - 1.0).abs() > PAIR_SPEED_TOLERANCE {
        Some(format!(
            "it was recorded at {stored_rpm:.0} rev/min, this record runs at {rpm:.0} rev/min ({:+.1} %; the baseline model compares records within ±{:.0} %)",
            (rpm / stored_rpm - 1.0) * 100.0,
            PAIR_SPEED_TOLERANCE * 100.0
        ))
    } else {
        None
    };
    let renamed = || -> Result<Baseline, DiagnoseError> {
        let channels = roles
            .iter()
            .zip(stored_channels)
            .map(|(name, c)| {
                crate::signal::Channel::from_metres(*name, c.unit, c.samples_m.clone())
            })
            .collect();
        let s = Signal::new(stored.signal.fs_hz(), stored.signal.t0_s(), channels)
            .map_err(|e| DiagnoseError::Model(format!("{what}: {e}")))?;
        Ok(Baseline {
            signal: s,
            rpm: stored.rpm,
        })
    };
    match why_not {
        Some(why) => {
            // The one-record path, with its re-readings (mirror, runner-up speed, frame).
            let mut rep = super::diagnose(signal, r.model, r.ranges, params)?;
            rep.warnings
                .push(format!("read as one record, not against {what}: {why}"));
            Ok(rep)
        }
        None => {
            let mut rep = against_prepared(&prepared, &fv, &[renamed()?], r, params)?;
            if let Some(m) = rep.baseline_model.as_mut() {
                m.stored = Some(what.to_string());
            }
            Ok(rep)
        }
    }
}

/// Log-linear pooling of two readings of one record, each weighted ½:
/// `P(c) = √(P_a(c)·P_b(c)) / Σ_k √(P_a(k)·P_b(k))`. The two models read overlapping
/// features of the record (both see its shape), so their odds are not multiplied as if
/// independent; the geometric mean keeps a class that either model rules out unlikely.
/// Classes are matched by name; a class one model lacks gets 0.
pub fn pool_probabilities(a: &[(String, f64)], b: &[(String, f64)]) -> Vec<(String, f64)> {
    let mut out: Vec<(String, f64)> = a
        .iter()
        .map(|(c, pa)| {
            let pb = b.iter().find(|(k, _)| k == c).map_or(0.0, |(_, p)| *p);
            (c.clone(), (pa.max(0.0) * pb.max(0.0)).sqrt())
        })
        .collect();
    let total: f64 = out.iter().map(|(_, p)| p).sum();
    if total > 0.0 {
        for (_, p) in &mut out {
            *p /= total;
        }
    } else {
        // The models rule out each other's classes entirely: fall back to their mean.
        out = a
            .iter()
            .map(|(c, pa)| {
                let pb = b.iter().find(|(k, _)| k == c).map_or(0.0, |(_, p)| *p);
                (c.clone(), 0.5 * (pa + pb))
            })
            .collect();
    }
    out
}

/// The baseline's features: prepared like the record (frame, spin sense, `last_revs`), on the
/// record's channels, at the baseline's own speed (given, its tacho, or estimated within
/// [`PAIR_SPEED_TOLERANCE`] of `rpm`).
fn baseline_features(
    current: &FeatureVector,
    b: &Baseline,
    params: &ValidDiagnoseParams,
    rpm: f64,
) -> Result<FeatureVector, DiagnoseError> {
    let names: Vec<&str> = b
        .signal
        .channels()
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    for ch in std::iter::once(&current.y_channel).chain(current.z_channel.as_ref()) {
        if !names.contains(&ch.as_str()) {
            return Err(DiagnoseError::Input(format!(
                "no channel `{ch}` (the record is analysed on {}; the baseline has {}): a baseline must come from the same probes",
                std::iter::once(current.y_channel.as_str())
                    .chain(current.z_channel.as_deref())
                    .collect::<Vec<_>>()
                    .join(", "),
                names.join(", ")
            )));
        }
    }
    let p = super::DiagnoseParams {
        y: Some(current.y_channel.clone()),
        z: current.z_channel.clone(),
        rpm: b.rpm,
        ..params.params().clone()
    }
    .validate()?;
    let mut ex = extractor(&p)?;
    if b.rpm.is_none() && b.signal.speed().is_none() {
        // Estimated near the record's speed: two records of one machine at one operating
        // point differ by a fraction of a percent, not by a harmonic.
        let hz = rpm / 60.0;
        let mut cfg = ex.config().clone();
        cfg.speed_search.min_hz = hz * (1.0 - 1.5 * PAIR_SPEED_TOLERANCE);
        cfg.speed_search.max_hz = hz * (1.0 + 1.5 * PAIR_SPEED_TOLERANCE);
        ex = crate::features::FeatureExtractor::new(cfg)?;
    }
    if current.z_channel.is_none() {
        let mut cfg = ex.config().clone();
        cfg.use_z = false;
        ex = crate::features::FeatureExtractor::new(cfg)?;
    }
    let (_, fb) = prepared_features(&mut ex, &b.signal, &p)?;
    Ok(fb)
}

/// The baseline model's class probabilities for the record `f` against the baseline `fb`.
fn pair_probabilities(
    pairs: &dyn SeverityModel,
    f: &FeatureVector,
    fb: &FeatureVector,
) -> Result<Vec<(String, f64)>, DiagnoseError> {
    let get = |v: &FeatureVector, n: &str| v.by_name(n).flatten();
    let chg = crate::monitor::change_features(
        |x| f.get(x),
        |x| fb.get(x),
        (f.speed.rpm(), fb.speed.rpm()),
    );
    let row: Vec<f64> = pairs
        .feature_names()
        .iter()
        .map(
            |n| match crate::monitor::CHANGE_FEATURES.iter().position(|c| c == n) {
                Some(j) => chg[j],
                None => get(f, n).unwrap_or(f64::NAN),
            },
        )
        .map(|v| if v.is_finite() { v } else { f64::NAN })
        .collect();
    pairs.probabilities(&row).map_err(DiagnoseError::Classifier)
}

#[cfg(test)]
mod tests {
    use super::pool_probabilities;

    fn p(v: &[(&str, f64)]) -> Vec<(String, f64)> {
        v.iter().map(|(c, q)| (c.to_string(), *q)).collect()
    }

    /// √(0.5·0.8) : √(0.5·0.2) = 2 : 1; a class one model lacks gets 0; classes are matched
    /// by name, not position; two models that exclude each other fall back to the mean.
    #[test]
    fn pooling_is_the_normalised_geometric_mean() {
        let got = pool_probabilities(
            &p(&[("tight", 0.5), ("severe", 0.5)]),
            &p(&[("severe", 0.2), ("tight", 0.8)]),
        );
        assert_eq!(got[0].0, "tight");
        assert!((got[0].1 - 2.0 / 3.0).abs() < 1e-12 && (got[1].1 - 1.0 / 3.0).abs() < 1e-12);
        let got = pool_probabilities(
            &p(&[("tight", 0.4), ("slight", 0.6)]),
            &p(&[("tight", 1.0)]),
        );
        assert_eq!((got[0].1, got[1].1), (1.0, 0.0));
        let got = pool_probabilities(
            &p(&[("tight", 1.0), ("slight", 0.0)]),
            &p(&[("tight", 0.0), ("slight", 1.0)]),
        );
        assert_eq!((got[0].1, got[1].1), (0.5, 0.5));
    }
}
