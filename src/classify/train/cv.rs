//! Grouped cross-validation of one algorithm and what is fitted from it: the artifact of a
//! fit, the out-of-fold scores, the temperature calibration and the prediction latency.

use super::*;

pub(super) fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let m = v.iter().sum::<f64>() / n;
    let s = if v.len() > 1 {
        (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (m, s)
}

/// Fit one algorithm on the whole of `data` (scaler fitted on `data`) and wrap it in an
/// artifact with the given CV summary.
pub fn fit_artifact(
    algorithm: Algorithm,
    data: &Dataset,
    seed: u64,
    baseline: &BaselineParams,
    cv: Option<CvSummary>,
) -> Result<ModelArtifact, ClassifyError> {
    if data.is_empty() {
        return Err(ClassifyError::Dataset {
            path: "<memory>".into(),
            message: "no rows to train on".into(),
            cause: None,
        });
    }
    let scaler = Scaler::fit(data.features.view());
    let z = scaler.transform(data.features.view());
    let ctx = FitContext {
        feature_names: &data.feature_names,
        label_names: &data.label_names(),
        scaler: &scaler,
        seed,
        baseline,
    };
    let model = FittedModel::fit(algorithm, z.view(), &data.label_indices(), &ctx)?;
    let n_groups = data
        .groups
        .iter()
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    ModelArtifact::new(
        data.feature_set_version,
        data.feature_names.clone(),
        data.label_names().clone(),
        scaler,
        model,
        Provenance {
            rotordx_version: env!("CARGO_PKG_VERSION").to_string(),
            dataset_manifest_checksum: data.manifest_checksum.clone(),
            seed,
            n_train: data.len() as u64,
            n_groups: n_groups as u64,
            cv,
        },
    )
}

/// Grouped stratified k-fold CV of one algorithm: per fold the scaler and the model are
/// fitted on the training groups only. Returns the summary and the mean fit time (s).
pub fn cross_validate(
    algorithm: Algorithm,
    data: &Dataset,
    params: &ValidTrainParams,
) -> Result<(CvSummary, f64), ClassifyError> {
    cross_validate_oof(algorithm, data, params).map(|(cv, fit_s, _)| (cv, fit_s))
}

/// Temperature calibration result: (T, NLL before, NLL after).
pub(super) type Calibration = (f64, f64, f64);

/// Out-of-fold raw booster scores and labels (rows of held-out machines).
pub(super) type OofScores = (Vec<Vec<f64>>, Vec<usize>);

/// [`cross_validate`], also returning the out-of-fold raw scores of a boosted model (for
/// its temperature calibration on machines it did not see).
pub(super) fn cross_validate_oof(
    algorithm: Algorithm,
    data: &Dataset,
    params: &ValidTrainParams,
) -> Result<(CvSummary, f64, OofScores), ClassifyError> {
    let mut oof: OofScores = (Vec::new(), Vec::new());
    let p = params.get();
    let folds = grouped_stratified_kfold(
        &data.label_indices(),
        &data.groups,
        data.n_classes(),
        p.folds,
        p.seed,
    )?;
    let (mut bal, mut f1, mut acc, mut ece, mut fit_s) = (vec![], vec![], vec![], vec![], 0.0);
    for fold in &folds {
        let train = data.subset(&fold.train);
        let test = data.subset(&fold.test);
        let t0 = Instant::now();
        let art = fit_artifact(algorithm, &train, p.seed, &p.baseline, None)?;
        fit_s += t0.elapsed().as_secs_f64();
        if let FittedModel::Gbt { model } = &art.model {
            let z = art.scaler.transform(test.features.view());
            for (r, &l) in z.rows().into_iter().zip(&test.label_indices()) {
                oof.0.push(model.scores(&r.to_vec()));
                oof.1.push(l);
            }
        }
        let m = evaluate(&art, &test)?;
        bal.push(m.balanced_accuracy);
        f1.push(m.macro_f1);
        acc.push(m.accuracy);
        ece.push(m.ece);
    }
    let (bm, bs) = mean_std(&bal);
    Ok((
        CvSummary {
            folds: folds.len() as u64,
            balanced_accuracy_mean: bm,
            balanced_accuracy_std: bs,
            macro_f1_mean: mean_std(&f1).0,
            accuracy_mean: mean_std(&acc).0,
            ece_mean: mean_std(&ece).0,
        },
        fit_s / folds.len().max(1) as f64,
        oof,
    ))
}

pub(super) fn predict_latency_us(
    art: &ModelArtifact,
    data: &Dataset,
) -> Result<f64, ClassifyError> {
    let n = data.len().min(200);
    let rows: Vec<Vec<f64>> = (0..n).map(|i| data.features.row(i).to_vec()).collect();
    let t0 = Instant::now();
    for r in &rows {
        std::hint::black_box(art.predict(r)?);
    }
    Ok(t0.elapsed().as_secs_f64() * 1e6 / n.max(1) as f64)
}

/// Calibrate a boosted artifact's temperature on out-of-fold scores (other algorithms
/// pass through). Returns the artifact and (T, NLL before, NLL after).
pub(super) fn calibrated(
    art: ModelArtifact,
    oof: &OofScores,
) -> Result<(ModelArtifact, Option<Calibration>), ClassifyError> {
    let mut cal = None;
    let art = art.map_model(|model| match model {
        FittedModel::Gbt { mut model } if !oof.1.is_empty() => {
            let (before, after) = model.calibrate(&oof.0, &oof.1);
            cal = Some((model.temperature, before, after));
            FittedModel::Gbt { model }
        }
        m => m,
    })?;
    Ok((art, cal))
}

/// The artifact with a boosted model's temperature set to `t`.
pub(super) fn with_temperature(art: ModelArtifact, t: f64) -> Result<ModelArtifact, ClassifyError> {
    art.map_model(|model| match model {
        FittedModel::Gbt { mut model } => {
            model.temperature = t;
            FittedModel::Gbt { model }
        }
        m => m,
    })
}
