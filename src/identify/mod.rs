//! Inverse identification: estimate the looseness parameters from a measured signal.
//!
//! Stage 1 (fast): one gradient-boosted **median** regressor per target on the feature
//! vector — log10(k_b1/k_b), log10(δ1), log10(c_bl) — trained with the absolute-error loss
//! ([`TreeEnsemble::fit_lad`]: the k_b1/k_b target is bimodal, healthy at 0 and floating
//! pedestals at −2…−4 looking alike, and a squared loss answers between the modes), with
//! split-conformal 90 % intervals:
//! `ŷ ± q`, q the ⌈0.9(n+1)⌉-th smallest |y − ŷ| on a calibration split of machines
//! never used for fitting (Vovk et al. 2005; Lei et al. 2018, JASA 113).
//!
//! Stage 2 (physical): starting from stage 1, Nelder–Mead over (log10 k_b1/k_b, log10 δ1)
//! on the rotor model, minimising the distance between the measured and simulated
//! looseness features (noise-corrected fractional-family and harmonic ratios, truncation
//! index, log p-p, or with a tight record of the machine the change of p-p and 1X from it),
//! each evaluation a short simulation at the measured speed.

mod figure;
mod refine;
mod stage1;

pub use figure::*;
pub use refine::*;
pub use stage1::*;

use crate::classify::ClassifyError;
use crate::diagnose::SpinSense;
use crate::features::{FeatureConfig, FeatureVector};
use crate::signal::{ProbeFrame, Signal};
use serde::Serialize;

/// Stage 1 on one record, the one path of `rotordx identify` and the Python `identify`:
/// the record rotated into vertical/horizontal (`frame`, as `diagnose` does), put into the
/// training machines' spin sense (`spin`: `z-to-y` negates z), its features with `cfg`, and
/// `model`'s estimates. Returns the prepared record (a stage-2 figure draws it), its
/// features (stage 2 fits them) and the estimates.
pub fn identify_record(
    model: &IdentifyModel,
    signal: Signal,
    cfg: &FeatureConfig,
    frame: Option<ProbeFrame>,
    spin: SpinSense,
) -> Result<(Signal, FeatureVector, Vec<Estimate>), crate::Error> {
    let (signal, fv) = prepared_features(signal, cfg, frame, spin)?;
    let est = model.predict(&fv)?;
    Ok((signal, fv, est))
}

/// A record rotated into vertical/horizontal (`frame`), put into the training machines'
/// spin sense (`spin`) and its features with `cfg`: the steps of [`identify_record`] before
/// the estimates, which a tight record of stage 2 takes too.
fn prepared_features(
    signal: Signal,
    cfg: &FeatureConfig,
    frame: Option<ProbeFrame>,
    spin: SpinSense,
) -> Result<(Signal, FeatureVector), crate::Error> {
    let signal = crate::diagnose::with_frame(signal, cfg, frame)?;
    let signal = crate::diagnose::with_spin(signal, cfg, spin)?;
    let fv = crate::features::extract(&signal, cfg)?;
    Ok((signal, fv))
}

/// Stage 2 on a record [`identify_record`] read (its features `fv` and stage-1 estimates
/// `est`): [`refine_against`] on `rotor` with `budget_s`, against the machine's tight
/// record `tight` when given, prepared by the same steps (`cfg`, `frame`, `spin`; no
/// estimates of its own). The one
/// path of `identify --refine [--baseline]` and the Python `identify(refine=True)`.
#[allow(clippy::too_many_arguments)]
pub fn refine_record(
    rotor: &crate::model::RotorSpec,
    fv: &FeatureVector,
    est: &[Estimate],
    tight: Option<Signal>,
    cfg: &FeatureConfig,
    frame: Option<ProbeFrame>,
    spin: SpinSense,
    budget_s: f64,
    progress: &dyn Fn(usize, f64),
) -> Result<Refinement, crate::Error> {
    check_budget(budget_s)?;
    let tight = match tight {
        Some(t) => Some(TightReference {
            measured: prepared_features(t, cfg, frame, spin)?.1,
        }),
        None => None,
    };
    let params = RefineParams::from_estimates(est, budget_s);
    Ok(refine_against(
        rotor,
        fv,
        tight.as_ref(),
        &params,
        progress,
    )?)
}

/// What `identify --json` prints: the speed the record was read at (rev/min), the stage-1
/// estimates, and the stage-2 refinement when it ran.
#[derive(Debug, Clone, Serialize)]
pub struct IdentifyReport {
    /// Speed of the record (rev/min).
    pub rpm: f64,
    /// Stage-1 estimates with their 90 % intervals.
    pub stage1: Vec<Estimate>,
    /// Stage 2 (`None` unless refined by simulation).
    pub stage2: Option<Refinement>,
}

/// Errors of identification.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// Dataset or input problem.
    #[error("{0}")]
    Input(String),
    /// Backend failure.
    #[error("identification model: {0}")]
    Model(String),
    /// The dataset could not be read.
    #[error(transparent)]
    Dataset(#[from] ClassifyError),
    /// The labels table could not be read or has no row for a signal.
    #[error(transparent)]
    Labels(#[from] crate::dataset::LabelsError),
    /// The rotor model with the trial parameters is invalid.
    #[error(transparent)]
    Rotor(#[from] crate::model::ModelError),
    /// The trial parameters cannot be applied to the rotor.
    #[error(transparent)]
    Overrides(crate::dynamics::DynamicsError),
    /// A trial simulation failed.
    #[error("identification model: {0}")]
    Simulation(#[source] crate::dynamics::DynamicsError),
    /// A regressor failed to fit, or a stored one is malformed.
    #[error("identification model: {0}")]
    Regressor(#[source] crate::classify::BoostError),
    /// A stored model that does not load (`origin`: file or `<embedded>`).
    #[error("{origin}: {}", crate::error::with_cause(.message, Some(.cause)))]
    Stored {
        /// Where the model came from.
        origin: String,
        /// What is wrong (may be empty when the cause says it).
        message: String,
        /// The underlying error.
        #[source]
        cause: crate::error::Cause,
    },
    /// The model could not be (de)serialised.
    #[error("identification model: {0}")]
    Json(#[source] serde_json::Error),
    /// Compressing the model failed.
    #[error("identification model: {0}")]
    Compress(#[source] std::io::Error),
    /// The model file could not be written.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
    /// The model embedded in the binary does not load.
    #[error("{0}")]
    Embedded(#[source] Box<IdentifyError>),
}

impl IdentifyError {
    /// Whether a dataset, file, rotor or parameter given is at fault (else the
    /// regression backend or a simulation failed).
    pub fn is_input(&self) -> bool {
        match self {
            IdentifyError::Input(_)
            | IdentifyError::Stored { .. }
            | IdentifyError::Dataset(_)
            | IdentifyError::Labels(_)
            | IdentifyError::Rotor(_)
            | IdentifyError::Overrides(_)
            | IdentifyError::Write(_) => true,
            IdentifyError::Model(_)
            | IdentifyError::Simulation(_)
            | IdentifyError::Regressor(_)
            | IdentifyError::Json(_)
            | IdentifyError::Compress(_)
            | IdentifyError::Embedded(_) => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::stage1::read_targets;
    use super::*;

    /// The shipped model loads; the same model with one tree child pointing outside its
    /// table is refused with the target named, not walked.
    #[test]
    fn a_damaged_booster_is_refused_on_load() {
        let m = IdentifyModel::from_bytes(DEFAULT_MODEL_BYTES, "embedded").unwrap();
        let mut v = serde_json::to_value(&m).unwrap();
        let left = &mut v["targets"][0]["booster"]["left"];
        let n = left.as_array().unwrap().len();
        let inner = v["targets"][0]["booster"]["feature"]
            .as_array()
            .unwrap()
            .iter()
            .position(|f| f.as_u64() != Some(u64::from(u16::MAX)))
            .unwrap();
        v["targets"][0]["booster"]["left"][inner] = serde_json::json!(n + 5);
        let e = IdentifyModel::from_bytes(v.to_string().as_bytes(), "damaged.json")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("damaged.json") && e.contains("target kb1_ratio"),
            "{e}"
        );
    }

    const HEADER: &str =
        "id,group,severity,contact,motion_form,kb1_ratio,kb_n_m,delta1_m,cbl_ns_m,rpm,snr_db,y_only,family";

    /// A temporary dataset directory holding only `labels.csv` (removed when dropped).
    fn dir_with_labels(rows: &[&str]) -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        let text = format!("{HEADER}\n{}\n", rows.join("\n"));
        std::fs::write(dir.path().join("labels.csv"), text).unwrap();
        dir
    }

    const ROWS: [&str; 3] = [
        "a,0,tight,false,P-1,1,2e7,1e-5,100,1500,inf,false,jeffcott",
        "b,1,severe,true,P-1,0.001,2e7,1e-4,1000,1500,30,false,jeffcott",
        "c,2,slight,true,P-1,0.1,2e7,1e-6,10,1500,30,false,jeffcott",
    ];

    /// The budget limit: (0, 3600] s, refused with the key and the value.
    #[test]
    fn budget_must_be_positive_and_at_most_an_hour() {
        for ok in [1e-3, 30.0, MAX_BUDGET_S] {
            assert!(check_budget(ok).is_ok(), "{ok}");
        }
        for bad in [-1.0, 0.0, f64::NAN, f64::INFINITY, 3600.5] {
            let e = check_budget(bad).unwrap_err().to_string();
            assert!(e.starts_with("budget must be in (0, 3600] s, got "), "{e}");
        }
    }

    /// Targets follow the ids, not the row order: log10 of (kb1_ratio, δ1, c_bl).
    #[test]
    fn targets_are_joined_by_id() {
        let ids: Vec<String> = ["b", "c", "a"].iter().map(|s| s.to_string()).collect();
        let want = vec![[-3.0, -4.0, 3.0], [-1.0, -6.0, 1.0], [0.0, -5.0, 2.0]];
        let ordered = read_targets(dir_with_labels(&ROWS).path(), &ids).unwrap();
        let shuffled =
            read_targets(dir_with_labels(&[ROWS[2], ROWS[0], ROWS[1]]).path(), &ids).unwrap();
        for got in [&ordered, &shuffled] {
            assert_eq!(got.len(), 3);
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    g.iter().zip(w).all(|(g, w)| (g - w).abs() < 1e-12),
                    "{got:?}"
                );
            }
        }
    }

    /// A signal without a row, or with a target that is not positive, is an error naming
    /// the file (and the line of the offending row).
    #[test]
    fn a_missing_id_or_a_bad_target_is_an_error() {
        let dir = dir_with_labels(&ROWS[..2]);
        let ids: Vec<String> = ["a", "c"].iter().map(|s| s.to_string()).collect();
        let e = read_targets(dir.path(), &ids).unwrap_err().to_string();
        assert!(e.contains("labels.csv") && e.contains("`c`"), "{e}");

        let bad = "c,2,slight,true,P-1,0.1,2e7,0,10,1500,30,false,jeffcott";
        let dir = dir_with_labels(&[ROWS[0], bad]);
        let e = read_targets(dir.path(), &ids).unwrap_err().to_string();
        assert!(
            e.contains("labels.csv:3:8:") && e.contains("delta1_m"),
            "{e}"
        );
    }
}
