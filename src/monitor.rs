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

/// Compare the current record's features with the baseline's, both looked up by name
/// (`rpm` is the speed of each record in rev/min, when known).
pub fn compare(
    current: impl Fn(&str) -> Option<f64>,
    baseline: impl Fn(&str) -> Option<f64>,
    rpm: (Option<f64>, Option<f64>),
) -> BaselineComparison {
    let finite = |v: Option<f64>| v.filter(|x| x.is_finite());
    let comparable = match rpm {
        (Some(a), Some(b)) => (a - b).abs() <= SPEED_TOLERANCE * b.abs().max(1e-9),
        _ => true,
    };
    let ratio = |n: &str| match (finite(current(n)), finite(baseline(n))) {
        (Some(a), Some(b)) if a > 0.0 && b > 0.0 && comparable => Some(a / b),
        _ => None,
    };
    let amp_1x_ratio = ratio("amp_1x_m");
    let yz_ratio_change = ratio("yz_1x_ratio");
    let inclination_change_deg = match (
        finite(current("orbit_inclination_rad")),
        finite(baseline("orbit_inclination_rad")),
    ) {
        (Some(a), Some(b)) if comparable => {
            let d = (a - b).rem_euclid(std::f64::consts::PI).to_degrees();
            Some(d.min(180.0 - d))
        }
        _ => None,
    };
    let ellipticity_change = match (
        finite(current("orbit_ellipticity")),
        finite(baseline("orbit_ellipticity")),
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
    let col = |n: &str| data.feature_names.iter().position(|f| f == n);
    let value = |i: usize, n: &str| col(n).map(|j| data.features[[i, j]]);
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
        let ev = RobustEvidence::from_features(|n| value(i, n));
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

#[cfg(test)]
mod tests {
    use super::*;

    fn look(v: &'static [(&'static str, f64)]) -> impl Fn(&str) -> Option<f64> {
        move |n| v.iter().find(|(k, _)| *k == n).map(|(_, x)| *x)
    }

    #[test]
    fn an_unchanged_record_is_unchanged_and_a_moved_orbit_is_not() {
        let base = &[
            ("amp_1x_m", 10e-6),
            ("yz_1x_ratio", 1.0),
            ("orbit_inclination_rad", 3.1),
            ("orbit_ellipticity", 0.5),
        ];
        let same = compare(look(base), look(base), (Some(3000.0), Some(3000.0)));
        assert!(!same.changed && same.findings.is_empty());
        // Inclination wraps at π: 3.1 rad and 0.05 rad are 10° apart, not 170°.
        let wrapped = &[
            ("amp_1x_m", 10e-6),
            ("yz_1x_ratio", 1.0),
            ("orbit_inclination_rad", 0.05),
            ("orbit_ellipticity", 0.5),
        ];
        let w = compare(look(wrapped), look(base), (Some(3000.0), Some(3000.0)));
        let d = w.inclination_change_deg.unwrap();
        assert!(
            (d - (std::f64::consts::PI - 3.05).to_degrees()).abs() < 1e-9,
            "{d}"
        );
        assert!(!w.changed);
        let moved = &[
            ("amp_1x_m", 16e-6),
            ("yz_1x_ratio", 1.0),
            ("orbit_inclination_rad", 3.1),
            ("orbit_ellipticity", 0.5),
        ];
        let m = compare(look(moved), look(base), (Some(3000.0), Some(3000.0)));
        assert!(m.changed && m.findings.len() == 1, "{:?}", m.findings);
        // Another speed: the 1X comparison is not made.
        let other = compare(look(moved), look(base), (Some(3300.0), Some(3000.0)));
        assert!(!other.comparable && !other.changed);
    }
}
