//! Condition monitoring against a baseline: what changed since a record of the same
//! machine, at the same speed, when it was tight.
//!
//! One record cannot tell a pedestal floating in its clearance (a linear machine on a
//! softer support) from a healthy machine that happens to be softer. A baseline can: the
//! 1X response of an unchanged machine at the same speed and unbalance is unchanged, while
//! losing the vertical support stiffness moves it. The comparison uses only quantities of
//! the same probes on the same machine:
//! ```text
//! r_y   = A_y(1) / A_y,base(1)                 1X amplitude ratio, vertical
//! r_yz  = (A_y/A_z)(1) / (A_y/A_z)base(1)      change of the 1X y/z amplitude ratio
//! Δθ    = |θ − θ_base| (mod 180°)               1X orbit inclination change (origin-free)
//! Δε    = |ε − ε_base|                          1X orbit ellipticity change
//! new   = robust line evidence now, none in the baseline
//! changed = |ln r_y| > ln 1.3  ∨  |ln r_yz| > ln 1.3  ∨  Δθ > 15°  ∨  Δε > 0.15  ∨  new
//! ```
//! The comparison replaces the record-only evidence gate
//! ([`crate::classify::baseline_gate`]): a changed machine multiplies the looseness odds
//! by 1/λ = 9, an unchanged one by λ = 1/9. The thresholds
//! assume the same speed (within [`SPEED_TOLERANCE`]) and the same unbalance: a balancing
//! job or a process change between the records also moves the 1X vector.

use crate::classify::{
    baseline_gate, gate_probabilities, ClassifyError, Dataset, DetectionScore, ModelArtifact,
    RobustEvidence,
};
use crate::features::Feature;
use serde::Serialize;

/// 1X amplitude ratio (either way) above which the response counts as changed.
pub const AMPLITUDE_CHANGE: f64 = 1.3;
/// 1X orbit inclination change (degrees) above which the response counts as changed.
pub const INCLINATION_CHANGE_DEG: f64 = 15.0;
/// 1X orbit ellipticity change above which the response counts as changed.
pub const ELLIPTICITY_CHANGE: f64 = 0.15;
/// Largest relative speed difference between the records for a valid comparison.
pub const SPEED_TOLERANCE: f64 = 0.02;

/// What changed between a baseline record and the current one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaselineComparison {
    /// Speed of the baseline record (rev/min), when known.
    pub baseline_rpm: Option<f64>,
    /// Whether the speeds agree within [`SPEED_TOLERANCE`] (else the 1X comparison is
    /// not made and only new lines count).
    pub comparable: bool,
    /// r_y: current over baseline 1X amplitude of y.
    pub amp_1x_ratio: Option<f64>,
    /// r_yz: current over baseline 1X y/z amplitude ratio.
    pub yz_ratio_change: Option<f64>,
    /// Δθ: 1X orbit inclination change (degrees, 0–90).
    pub inclination_change_deg: Option<f64>,
    /// Δε: 1X orbit ellipticity change.
    pub ellipticity_change: Option<f64>,
    /// Robust line evidence now, none in the baseline.
    pub new_lines: bool,
    /// Whether anything above changed beyond its threshold.
    pub changed: bool,
    /// What changed, in words.
    pub findings: Vec<String>,
}

/// Compare the current record's features with the baseline's, both looked up by feature
/// (`rpm` is the speed of each record in rev/min, when known).
pub fn compare(
    current: impl Fn(Feature) -> Option<f64>,
    baseline: impl Fn(Feature) -> Option<f64>,
    rpm: (Option<f64>, Option<f64>),
) -> BaselineComparison {
    let finite = |v: Option<f64>| v.filter(|x| x.is_finite());
    let comparable = match rpm {
        (Some(a), Some(b)) => (a - b).abs() <= SPEED_TOLERANCE * b.abs().max(1e-9),
        _ => true,
    };
    let ratio = |f: Feature| match (finite(current(f)), finite(baseline(f))) {
        (Some(a), Some(b)) if a > 0.0 && b > 0.0 && comparable => Some(a / b),
        _ => None,
    };
    let amp_1x_ratio = ratio(Feature::Amp1x);
    let yz_ratio_change = ratio(Feature::YzOneXRatio);
    let inclination_change_deg = match (
        finite(current(Feature::OrbitInclination)),
        finite(baseline(Feature::OrbitInclination)),
    ) {
        (Some(a), Some(b)) if comparable => {
            let d = (a - b).rem_euclid(std::f64::consts::PI).to_degrees();
            Some(d.min(180.0 - d))
        }
        _ => None,
    };
    let ellipticity_change = match (
        finite(current(Feature::OrbitEllipticity)),
        finite(baseline(Feature::OrbitEllipticity)),
    ) {
        (Some(a), Some(b)) if comparable => Some((a - b).abs()),
        _ => None,
    };
    let new_lines = RobustEvidence::from_features(&current).present
        && !RobustEvidence::from_features(&baseline).present;
    let mut findings = Vec::new();
    let big = |r: f64| r.ln().abs() > AMPLITUDE_CHANGE.ln();
    if let Some(r) = amp_1x_ratio.filter(|r| big(*r)) {
        findings.push(format!(
            "1X amplitude of y changed × {r:.2} since the baseline"
        ));
    }
    if let Some(r) = yz_ratio_change.filter(|r| big(*r)) {
        findings.push(format!("1X y/z amplitude ratio changed × {r:.2}"));
    }
    if let Some(d) = inclination_change_deg.filter(|d| *d > INCLINATION_CHANGE_DEG) {
        findings.push(format!("1X orbit turned by {d:.0}°"));
    }
    if let Some(d) = ellipticity_change.filter(|d| *d > ELLIPTICITY_CHANGE) {
        findings.push(format!("1X orbit ellipticity changed by {d:.2}"));
    }
    if new_lines {
        findings.push("fractional or 3X–6X lines that the baseline did not have".into());
    }
    BaselineComparison {
        baseline_rpm: rpm.1,
        comparable,
        amp_1x_ratio,
        yz_ratio_change,
        inclination_change_deg,
        ellipticity_change,
        new_lines,
        changed: !findings.is_empty(),
        findings,
    }
}

/// The lift a baseline gives, measured on a dataset generated with
/// `variation.baseline_pairs` (the first row of each group is the machine's healthy
/// baseline; the others differ only in k_b1 and noise). Scores the other rows with the
/// model alone, behind the evidence gate, behind the gate with the baseline comparison
/// as evidence, and the baseline comparison alone.
pub fn pair_study(
    artifact: &ModelArtifact,
    data: &Dataset,
) -> Result<Vec<DetectionScore>, ClassifyError> {
    let proba = artifact.predict_dataset(data)?;
    let tight = artifact.tight_index();
    let value = |i: usize, f: Feature| data.feature_column(f).map(|j| data.features[[i, j]]);
    let mut first_of_group = std::collections::BTreeMap::new();
    for (i, g) in data.groups.iter().enumerate() {
        first_of_group.entry(*g).or_insert(i);
    }
    let loose = |row: &[f64]| crate::classify::argmax(row.iter()) != tight;
    let (mut alone, mut gated, mut with_base, mut base_only) = (vec![], vec![], vec![], vec![]);
    let (mut kb1, mut conf) = (vec![], vec![]);
    for i in 0..data.len() {
        let b = first_of_group[&data.groups[i]];
        if b == i {
            continue;
        }
        let rpm = |r: usize| Some(data.rpm[r]).filter(|v| v.is_finite());
        let cmp = compare(|n| value(i, n), |n| value(b, n), (rpm(i), rpm(b)));
        let ev = RobustEvidence::from_features(|f| value(i, f));
        let row = proba.row(i).to_vec();
        alone.push(loose(&row));
        let mut g = row.clone();
        gate_probabilities(&mut g, tight, &ev);
        gated.push(loose(&g));
        let mut wb = row;
        baseline_gate(&mut wb, tight, cmp.changed);
        with_base.push(loose(&wb));
        base_only.push(cmp.changed);
        kb1.push(data.kb1_ratio[i]);
        conf.push(data.confounded[i]);
    }
    Ok(vec![
        DetectionScore::compute("model alone", &alone, &kb1, &conf),
        DetectionScore::compute("model + evidence gate", &gated, &kb1, &conf),
        DetectionScore::compute("model + gate + baseline", &with_base, &kb1, &conf),
        DetectionScore::compute("baseline change alone", &base_only, &kb1, &conf),
    ])
}

/// The change features of the baseline model: what moved between a machine's baseline
/// record and the current one, each as a difference or a log ratio of the two records'
/// features (NaN when either record lacks the feature, e.g. a y-only record's orbit):
///
/// ```text
/// chg_amp_1x_y_log    ln(A_y / A_y,b)                     1X amplitude, vertical
/// chg_amp_1x_z_log    ln(A_z / A_z,b),  A_z = A_y / (A_y/A_z)   1X amplitude, horizontal
/// chg_yz_1x_log       ln(r_yz / r_yz,b)                   1X y/z amplitude ratio
/// chg_inclination_rad θ − θ_b wrapped into [−π/2, π/2)     1X orbit inclination
/// chg_ellipticity     ε − ε_b;   chg_precession  p − p_b  1X orbit shape and whirl sense
/// chg_pp_log          ln(pp / pp_b)                       peak-to-peak of y
/// chg_mean_offset     (ȳ − ȳ_b) / pp_b                    mean position (pedestal lift)
/// chg_<r>_log         ln((r + 10⁻³)/(r_b + 10⁻³))        r ∈ {ratio_2x, nl_ratio, harmonic_ratio,
///                                                          fractional_ratio, nl_ratio_z}
/// chg_<s>             s − s_b                             s ∈ {nl_score, nl_frac_score, nl_upper_score,
///                                                          truncation_index, clean_kurtosis,
///                                                          yz_distortion_db, spectral_entropy}
/// base_<s>            s_b                                 the baseline's own line scores and 2X
/// chg_rpm_rel         n / n_b − 1                          speed change
/// ```
/// The model reads them beside the current record's shape features
/// ([`crate::features::Feature::model_inputs`]): [`pair_feature_names`].
pub const CHANGE_FEATURES: [&str; 26] = [
    "chg_amp_1x_y_log",
    "chg_amp_1x_z_log",
    "chg_yz_1x_log",
    "chg_inclination_rad",
    "chg_ellipticity",
    "chg_precession",
    "chg_pp_log",
    "chg_mean_offset",
    "chg_ratio_2x_log",
    "chg_nl_ratio_log",
    "chg_harmonic_ratio_log",
    "chg_fractional_ratio_log",
    "chg_nl_ratio_z_log",
    "chg_nl_score",
    "chg_nl_frac_score",
    "chg_nl_upper_score",
    "chg_truncation_index",
    "chg_clean_kurtosis",
    "chg_yz_distortion_db",
    "chg_spectral_entropy",
    "base_nl_score",
    "base_nl_frac_score",
    "base_nl_upper_score",
    "base_ratio_2x",
    "base_orbit_ellipticity",
    "chg_rpm_rel",
];

/// The inputs of the baseline model, in order: the current record's shape features, then
/// [`CHANGE_FEATURES`].
pub fn pair_feature_names() -> Vec<String> {
    crate::features::Feature::model_inputs()
        .into_iter()
        .chain(CHANGE_FEATURES.iter().map(|s| s.to_string()))
        .collect()
}

/// [`CHANGE_FEATURES`] of a current record against its baseline (features looked up by
/// feature; `rpm` the two speeds in rev/min).
pub fn change_features(
    current: impl Fn(Feature) -> Option<f64>,
    baseline: impl Fn(Feature) -> Option<f64>,
    rpm: (f64, f64),
) -> [f64; 26] {
    type Lookup<'a> = &'a dyn Fn(Feature) -> Option<f64>;
    let get = |f: Lookup, n: Feature| f(n).filter(|v| v.is_finite());
    let (c, b): (Lookup, Lookup) = (&current, &baseline);
    let nan = f64::NAN;
    let log_ratio = |n: Feature| match (get(c, n), get(b, n)) {
        (Some(x), Some(y)) if x > 0.0 && y > 0.0 => (x / y).ln(),
        _ => nan,
    };
    let soft_log_ratio = |n: Feature| match (get(c, n), get(b, n)) {
        (Some(x), Some(y)) => ((x.max(0.0) + 1e-3) / (y.max(0.0) + 1e-3)).ln(),
        _ => nan,
    };
    let diff = |n: Feature| match (get(c, n), get(b, n)) {
        (Some(x), Some(y)) => x - y,
        _ => nan,
    };
    let amp_z = |f: Lookup| match (get(f, Feature::Amp1x), get(f, Feature::YzOneXRatio)) {
        (Some(a), Some(r)) if r > 0.0 => Some(a / r),
        _ => None,
    };
    let chg_amp_z = match (amp_z(c), amp_z(b)) {
        (Some(x), Some(y)) if x > 0.0 && y > 0.0 => (x / y).ln(),
        _ => nan,
    };
    let half_pi = std::f64::consts::FRAC_PI_2;
    let inclination = match diff(Feature::OrbitInclination) {
        d if d.is_finite() => (d + half_pi).rem_euclid(std::f64::consts::PI) - half_pi,
        d => d,
    };
    let mean_offset = match (
        get(c, Feature::MeanOffset),
        get(c, Feature::PeakToPeak),
        get(b, Feature::MeanOffset),
        get(b, Feature::PeakToPeak),
    ) {
        (Some(mc), Some(pc), Some(mb), Some(pb)) if pb > 0.0 => (mc * pc - mb * pb) / pb,
        _ => nan,
    };
    let base = |n: Feature| get(b, n).unwrap_or(nan);
    let rpm_rel = if rpm.1 > 0.0 && rpm.0.is_finite() {
        rpm.0 / rpm.1 - 1.0
    } else {
        nan
    };
    [
        log_ratio(Feature::Amp1x),
        chg_amp_z,
        log_ratio(Feature::YzOneXRatio),
        inclination,
        diff(Feature::OrbitEllipticity),
        diff(Feature::OrbitPrecession),
        log_ratio(Feature::PeakToPeak),
        mean_offset,
        soft_log_ratio(Feature::Ratio2x),
        soft_log_ratio(Feature::NlRatio),
        soft_log_ratio(Feature::HarmonicRatio),
        soft_log_ratio(Feature::FractionalRatio),
        soft_log_ratio(Feature::NlRatioZ),
        diff(Feature::NlScore),
        diff(Feature::NlFracScore),
        diff(Feature::NlUpperScore),
        diff(Feature::TruncationIndex),
        diff(Feature::CleanKurtosis),
        diff(Feature::YzDistortionDb),
        diff(Feature::SpectralEntropy),
        base(Feature::NlScore),
        base(Feature::NlFracScore),
        base(Feature::NlUpperScore),
        base(Feature::Ratio2x),
        base(Feature::OrbitEllipticity),
        rpm_rel,
    ]
}

/// The value of feature `feature` in the mirror image of a record (z negated: the other spin
/// sense, or a horizontal probe counted the other way). Negating z conjugates the orbit:
/// the whirl sense and the signed area change sign, the 1X major axis θ becomes π − θ
/// (mod π); the magnitudes, y-only quantities, loop counts and the '8' shape are unchanged.
/// One feature is not derivable from the table: `truncation_index_z` reads z's troughs,
/// which the mirror image turns into its crests; it is returned as recorded
/// ([`MIRROR_APPROXIMATED`]; the real mirrored held-out records read 0.791 against 0.800,
/// `reports/baseline/`).
pub fn mirrored_value(feature: Feature, v: f64) -> f64 {
    // MIRROR_APPROXIMATED falls through to `v`.
    match feature {
        Feature::OrbitPrecession | Feature::OrbitArea => -v,
        Feature::OrbitInclination if v.is_finite() => {
            let m = (std::f64::consts::PI - v).rem_euclid(std::f64::consts::PI);
            // π − 0 is π, outside [0, π): it is the same axis as 0.
            if m >= std::f64::consts::PI {
                0.0
            } else {
                m
            }
        }
        _ => v,
    }
}

/// The features [`mirrored_value`] returns as recorded although the mirror image changes
/// them (not derivable from the feature table).
pub const MIRROR_APPROXIMATED: [Feature; 1] = [Feature::TruncationIndexZ];

/// The baseline model's training table from a dataset of baseline pairs
/// (`variation.baseline_pairs`): one row per later run of a machine, its
/// [`pair_feature_names`] against the machine's first (baseline) run, labelled as the later
/// run. A share `mirror_fraction` of the machines (seeded, per machine) is taken mirrored
/// ([`mirrored_value`], both records alike: a machine of the other spin sense), so the model
/// learns that a backward whirl that did not change is no looseness cue. Groups, families,
/// SNR, speed and k_b1/k_b follow the later run.
pub fn pair_dataset(
    data: &Dataset,
    mirror_fraction: f64,
    seed: u64,
) -> Result<Dataset, ClassifyError> {
    let col: std::collections::BTreeMap<&str, usize> = data
        .feature_names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let mut first_of_group = std::collections::BTreeMap::new();
    for (i, g) in data.groups.iter().enumerate() {
        first_of_group.entry(*g).or_insert(i);
    }
    let names = pair_feature_names();
    let inputs = Feature::model_input_features();
    let mut rows: Vec<f64> = Vec::new();
    let mut keep = Vec::new();
    for i in 0..data.len() {
        let b = first_of_group[&data.groups[i]];
        if b == i {
            continue;
        }
        let mirrored = crate::rng::Rng::new(seed, data.groups[i], 31).uniform() < mirror_fraction;
        let value = |r: usize, f: Feature| {
            col.get(f.name()).map(|&j| {
                let v = data.features[[r, j]];
                if mirrored {
                    mirrored_value(f, v)
                } else {
                    v
                }
            })
        };
        for f in &inputs {
            rows.push(value(i, *f).unwrap_or(f64::NAN));
        }
        let chg = change_features(|n| value(i, n), |n| value(b, n), (data.rpm[i], data.rpm[b]));
        rows.extend(
            chg.iter()
                .map(|v| if v.is_finite() { *v } else { f64::NAN }),
        );
        keep.push(i);
    }
    let features =
        ndarray::Array2::from_shape_vec((keep.len(), names.len()), rows).map_err(|e| {
            ClassifyError::Dataset {
                path: "<pairs>".into(),
                message: "pair table".into(),
                cause: Some(Box::new(e)),
            }
        })?;
    let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let mut out = Dataset::new(
        features,
        names,
        keep.iter().map(|&i| data.labels[i]).collect(),
        keep.iter().map(|&i| data.groups[i]).collect(),
    )?
    .with_families(keep.iter().map(|&i| data.families[i].clone()).collect())?
    .with_snr_db(pick(&data.snr_db))?
    .with_rpm(pick(&data.rpm))?
    .with_ids(keep.iter().map(|&i| data.ids[i].clone()).collect())?
    .with_provenance(
        data.feature_set_version,
        format!("pairs:{}", data.manifest_checksum),
    );
    out.kb1_ratio = pick(&data.kb1_ratio);
    out.stiffness_loss = pick(&data.stiffness_loss);
    out.confounded = keep.iter().map(|&i| data.confounded[i]).collect();
    Ok(out)
}

/// Score a baseline model ([`pair_feature_names`]) on a dataset of baseline pairs: every
/// later run against its machine's first run ([`pair_dataset`], a share `mirror_fraction`
/// of the machines mirrored). Returns the class metrics (balanced accuracy, ECE, confusion)
/// and the detection score of its arg-max (loose = not tight).
pub fn evaluate_pairs(
    artifact: &ModelArtifact,
    data: &Dataset,
    mirror_fraction: f64,
    seed: u64,
) -> Result<(crate::classify::Metrics, DetectionScore), ClassifyError> {
    let pairs = pair_dataset(data, mirror_fraction, seed)?;
    let metrics = crate::classify::evaluate(artifact, &pairs)?;
    let proba = artifact.predict_dataset(&pairs)?;
    let tight = artifact.tight_index();
    let called: Vec<bool> = proba
        .rows()
        .into_iter()
        .map(|r| crate::classify::argmax(r.iter()) != tight)
        .collect();
    let score = DetectionScore::compute(
        "baseline model",
        &called,
        &pairs.kb1_ratio,
        &pairs.confounded,
    );
    Ok((metrics, score))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn look(v: &'static [(Feature, f64)]) -> impl Fn(Feature) -> Option<f64> {
        move |n| v.iter().find(|(k, _)| *k == n).map(|(_, x)| *x)
    }

    #[test]
    fn an_unchanged_record_is_unchanged_and_a_moved_orbit_is_not() {
        let base = &[
            (Feature::Amp1x, 10e-6),
            (Feature::YzOneXRatio, 1.0),
            (Feature::OrbitInclination, 3.1),
            (Feature::OrbitEllipticity, 0.5),
        ];
        let same = compare(look(base), look(base), (Some(3000.0), Some(3000.0)));
        assert!(!same.changed && same.findings.is_empty());
        // Inclination wraps at π: 3.1 rad and 0.05 rad are 10° apart, not 170°.
        let wrapped = &[
            (Feature::Amp1x, 10e-6),
            (Feature::YzOneXRatio, 1.0),
            (Feature::OrbitInclination, 0.05),
            (Feature::OrbitEllipticity, 0.5),
        ];
        let w = compare(look(wrapped), look(base), (Some(3000.0), Some(3000.0)));
        let d = w.inclination_change_deg.unwrap();
        assert!(
            (d - (std::f64::consts::PI - 3.05).to_degrees()).abs() < 1e-9,
            "{d}"
        );
        assert!(!w.changed);
        let moved = &[
            (Feature::Amp1x, 16e-6),
            (Feature::YzOneXRatio, 1.0),
            (Feature::OrbitInclination, 3.1),
            (Feature::OrbitEllipticity, 0.5),
        ];
        let m = compare(look(moved), look(base), (Some(3000.0), Some(3000.0)));
        assert!(m.changed && m.findings.len() == 1, "{:?}", m.findings);
        // Another speed: the 1X comparison is not made.
        let other = compare(look(moved), look(base), (Some(3300.0), Some(3000.0)));
        assert!(!other.comparable && !other.changed);
    }
}
