//! Training with grouped cross-validation, model selection, and evaluation.
//!
//! This file is the front page: [`train`] (cross-validate every algorithm asked for, pick
//! the best, calibrate, fit on all the data) and [`train_dir`]. The concepts live beside
//! it: `params` (what a run is asked for), `cv` (grouped cross-validation, calibration,
//! the fitted artifact), `report` (the training report and its text) and `evaluate`
//! (an artifact scored on a dataset, the gate's detection study).

use super::{
    grouped_holdout, grouped_stratified_kfold, Algorithm, BaselineParams, Classifier,
    ClassifyError, ConfusionFigure, Dataset, FitContext, FittedModel, Metrics, ModelArtifact,
    Provenance, ReliabilityFigure, Scaler,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

mod cv;
mod evaluate;
mod params;
mod report;

use cv::{calibrated, cross_validate_oof, predict_latency_us, with_temperature, Calibration};
pub use cv::{cross_validate, fit_artifact};
use evaluate::{detection_from_proba, has_detection_labels, write_detection};
pub use evaluate::{evaluate, evaluate_detection, evaluate_dir, EvaluateParams, EvaluationReport};
pub use params::{AlgoChoice, TrainParams, ValidTrainParams};
pub use report::{loose_vs_tight, AlgoScore, CvSummary, FamilyScore, TrainReport};

/// Train: grouped CV of the chosen algorithm(s), keep the best, fit it on the whole
/// dataset, and evaluate it on a grouped hold-out (fitted on the other groups).
pub fn train(data: &Dataset, params: &ValidTrainParams) -> Result<TrainReport, ClassifyError> {
    let p = params.get();
    // Listed features the dataset lacks are skipped; a dataset holding none of them (a
    // table of other features) is used whole.
    let selected;
    let data = match &p.features {
        Some(names) => {
            let present: Vec<String> = names
                .iter()
                .filter(|n| data.feature_names.contains(n))
                .cloned()
                .collect();
            if present.is_empty() {
                data
            } else {
                selected = data.select_features(&present)?;
                &selected
            }
        }
        None => data,
    };
    let algos: Vec<Algorithm> = match p.algo {
        AlgoChoice::One(a) => vec![a],
        AlgoChoice::All => Algorithm::ALL.to_vec(),
    };
    let mut scores = Vec::new();
    let mut skipped = Vec::new();
    let mut best: Option<(f64, ModelArtifact, Option<Calibration>)> = None;
    for &a in &algos {
        if a == Algorithm::Baseline && p.algo == AlgoChoice::All {
            let has = |n: &str| data.feature_names.iter().any(|f| f == n);
            if !has(&p.baseline.h2x_feature) || !has(&p.baseline.h3x_feature) {
                skipped.push((
                    a,
                    format!(
                        "needs features `{}` and `{}`",
                        p.baseline.h2x_feature, p.baseline.h3x_feature
                    ),
                ));
                continue;
            }
        }
        // With `all`, one backend failing (e.g. a fold without some class) skips that
        // algorithm instead of aborting the comparison; input errors still abort.
        let run = cross_validate_oof(a, data, params).and_then(|(cv, fit_s, oof)| {
            let art = fit_artifact(a, data, p.seed, &p.baseline, Some(cv.clone()))?;
            Ok((cv, fit_s, calibrated(art, &oof)?))
        });
        let (cv, fit_s, (art, cal)) = match run {
            Ok(r) => r,
            Err(e @ ClassifyError::Backend { .. }) if p.algo == AlgoChoice::All => {
                skipped.push((a, e.to_string()));
                continue;
            }
            Err(e) => return Err(e),
        };
        let score = cv.balanced_accuracy_mean;
        let model_bytes = art.to_bytes()?.len();
        let predict_us = predict_latency_us(&art, data)?;
        scores.push(AlgoScore {
            algorithm: a,
            cv,
            fit_s,
            predict_us,
            model_bytes,
        });
        if best.as_ref().is_none_or(|(s, _, _)| score > *s) {
            best = Some((score, art, cal));
        }
    }
    let Some((_, artifact, calibration)) = best else {
        return Err(ClassifyError::Params("no algorithm could run".into()));
    };
    let ho = grouped_holdout(
        &data.label_indices(),
        &data.groups,
        data.n_classes(),
        p.holdout_fraction,
        p.seed,
    )?;
    let ho_model = fit_artifact(
        artifact.algorithm,
        &data.subset(&ho.train),
        p.seed,
        &p.baseline,
        None,
    )?;
    let ho_model = match calibration {
        Some((t, _, _)) => with_temperature(ho_model, t)?,
        None => ho_model,
    };
    let holdout = evaluate(&ho_model, &data.subset(&ho.test))?;
    let mut lofo = Vec::new();
    let mut lofo_detection = None;
    let families = data.family_names();
    if families.len() >= 2 {
        let mut pooled = ndarray::Array2::<f64>::zeros((data.len(), data.n_classes()));
        for fam in &families {
            let (test, train): (Vec<usize>, Vec<usize>) =
                (0..data.len()).partition(|&i| data.families[i] == *fam);
            let m = fit_artifact(
                artifact.algorithm,
                &data.subset(&train),
                p.seed,
                &p.baseline,
                None,
            )?;
            let m = match calibration {
                Some((t, _, _)) => with_temperature(m, t)?,
                None => m,
            };
            let test_data = data.subset(&test);
            // One prediction serves the family's metrics and the pooled detection table.
            let proba = m.predict_dataset(&test_data)?;
            let metrics = Metrics::compute(
                &test_data.label_indices(),
                proba.view(),
                &test_data.label_names(),
                &test_data.snr_db,
                &test_data.rpm,
            );
            for (r, &i) in test.iter().enumerate() {
                pooled.row_mut(i).assign(&proba.row(r));
            }
            let (loose_balanced_accuracy, false_alarm_rate) = loose_vs_tight(&metrics);
            lofo.push(FamilyScore {
                family: fam.clone(),
                metrics,
                loose_balanced_accuracy,
                false_alarm_rate,
            });
        }
        if has_detection_labels(data) {
            lofo_detection = Some(detection_from_proba(pooled, artifact.tight_index(), data));
        }
    }
    Ok(TrainReport {
        scores,
        skipped,
        artifact,
        holdout,
        lofo,
        lofo_detection,
        calibration,
        out: None,
    })
}

/// Load a dataset directory, [`train`], and write the kept artifact to `out`.
pub fn train_dir(
    dataset: &Path,
    out: &Path,
    params: &ValidTrainParams,
) -> Result<TrainReport, ClassifyError> {
    let data = Dataset::load(dataset)?;
    let mut report = train(&data, params)?;
    report.artifact.save(out)?;
    report.out = Some(out.to_path_buf());
    Ok(report)
}
