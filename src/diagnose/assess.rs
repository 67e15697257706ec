//! One reading of a record turned into a report: the indicator messages, the physics
//! evidence gate on the class probabilities (or the baseline model's probabilities), the
//! range and clipping warnings, the zone and the limits.

use super::*;

/// Looseness indicators: (feature, message template with `{v}`), larger = looser.
pub(super) const INDICATORS: &[(Feature, &str)] = &[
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

/// Report one reading of a record. Its class probabilities come from one of two sources,
/// the only difference between the one-record and the baseline reading: without
/// `against`, the one-record model behind the physics evidence gate (no confounder-proof
/// nonlinearity → loose odds × λ); with it, the baseline model's probabilities, which
/// read the same evidence and the change against the baseline as inputs.
pub(super) fn report(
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
        Some(b) if b.pooled => probs = baseline::pool_probabilities(&probs, &b.probabilities),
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
        Some(b) if !b.pooled => crate::classify::decide_at(&p, tight, PAIR_LOOSE_THRESHOLD),
        _ => crate::classify::argmax(p.iter()),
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
