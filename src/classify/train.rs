//! Training with grouped cross-validation, model selection, and evaluation.

use super::{
    grouped_holdout, grouped_stratified_kfold, Algorithm, BaselineParams, Classifier,
    ClassifyError, ConfusionFigure, Dataset, FitContext, FittedModel, Metrics, ModelArtifact,
    Provenance, ReliabilityFigure, Scaler,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which algorithms `train` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlgoChoice {
    /// One algorithm.
    One(Algorithm),
    /// Every algorithm (baseline included when its features exist); the best by mean
    /// grouped-CV balanced accuracy is kept (ties to the earlier one in [`Algorithm::ALL`]).
    All,
}

/// Every choice, in help order: each algorithm of [`Algorithm::ALL`], then `all`.
const ALGO_CHOICES: [AlgoChoice; Algorithm::ALL.len() + 1] = {
    let mut out = [AlgoChoice::All; Algorithm::ALL.len() + 1];
    let mut i = 0;
    while i < Algorithm::ALL.len() {
        out[i] = AlgoChoice::One(Algorithm::ALL[i]);
        i += 1;
    }
    out
};

/// The CLI names: an algorithm's [`Algorithm::name`], or `all`.
impl clap::ValueEnum for AlgoChoice {
    fn value_variants<'a>() -> &'a [Self] {
        &ALGO_CHOICES
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(match self {
            AlgoChoice::One(a) => a.name(),
            AlgoChoice::All => "all",
        }))
    }
}

impl std::str::FromStr for AlgoChoice {
    type Err = ClassifyError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "all" {
            Ok(AlgoChoice::All)
        } else {
            s.parse().map(AlgoChoice::One).map_err(|_| {
                ClassifyError::Params(format!(
                    "unknown algorithm `{s}` (expected all, {})",
                    Algorithm::ALL.map(|a| a.name()).join(", ")
                ))
            })
        }
    }
}

/// Training parameters (unchecked); [`TrainParams::validate`] is the way to use them.
#[derive(Debug, Clone)]
pub struct TrainParams {
    /// Algorithm(s).
    pub algo: AlgoChoice,
    /// Grouped CV folds (≥ 2).
    pub folds: usize,
    /// Seed for splits and backends.
    pub seed: u64,
    /// Test fraction of the grouped hold-out (0, 0.5].
    pub holdout_fraction: f64,
    /// Feature names and classes of the baseline rule.
    pub baseline: BaselineParams,
    /// Model inputs: `None` = every feature of the dataset; listed names the dataset lacks
    /// are skipped (none present: every feature).
    pub features: Option<Vec<String>>,
}

impl Default for TrainParams {
    fn default() -> Self {
        TrainParams {
            algo: AlgoChoice::One(Algorithm::Rf),
            folds: 5,
            seed: 42,
            holdout_fraction: 0.2,
            baseline: BaselineParams::default(),
            features: None,
        }
    }
}

/// Checked [`TrainParams`].
#[derive(Debug, Clone)]
pub struct ValidTrainParams(TrainParams);

impl TrainParams {
    /// Check the constraints: `folds ≥ 2`, `0 < holdout_fraction ≤ 0.5`.
    pub fn validate(self) -> Result<ValidTrainParams, ClassifyError> {
        if self.folds < 2 {
            return Err(ClassifyError::Params(format!(
                "folds must be >= 2, got {}",
                self.folds
            )));
        }
        if !(self.holdout_fraction > 0.0 && self.holdout_fraction <= 0.5) {
            return Err(ClassifyError::Params(format!(
                "holdout_fraction must be in (0, 0.5], got {}",
                self.holdout_fraction
            )));
        }
        Ok(ValidTrainParams(self))
    }
}

impl ValidTrainParams {
    /// The checked parameters.
    pub fn get(&self) -> &TrainParams {
        &self.0
    }
}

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
    pub lofo_detection: Option<(Metrics, Vec<super::DetectionScore>)>,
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

fn human_bytes(b: usize) -> String {
    if b >= 1 << 20 {
        format!("{:.1} MiB", b as f64 / (1 << 20) as f64)
    } else if b >= 1 << 10 {
        format!("{:.1} KiB", b as f64 / 1024.0)
    } else {
        format!("{b} B")
    }
}

fn mean_std(v: &[f64]) -> (f64, f64) {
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
type Calibration = (f64, f64, f64);

/// Out-of-fold raw booster scores and labels (rows of held-out machines).
type OofScores = (Vec<Vec<f64>>, Vec<usize>);

/// [`cross_validate`], also returning the out-of-fold raw scores of a boosted model (for
/// its temperature calibration on machines it did not see).
fn cross_validate_oof(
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

fn predict_latency_us(art: &ModelArtifact, data: &Dataset) -> Result<f64, ClassifyError> {
    let n = data.len().min(200);
    let rows: Vec<Vec<f64>> = (0..n).map(|i| data.features.row(i).to_vec()).collect();
    let t0 = Instant::now();
    for r in &rows {
        std::hint::black_box(art.predict(r)?);
    }
    Ok(t0.elapsed().as_secs_f64() * 1e6 / n.max(1) as f64)
}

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

/// Calibrate a boosted artifact's temperature on out-of-fold scores (other algorithms
/// pass through). Returns the artifact and (T, NLL before, NLL after).
fn calibrated(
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
fn with_temperature(art: ModelArtifact, t: f64) -> Result<ModelArtifact, ClassifyError> {
    art.map_model(|model| match model {
        FittedModel::Gbt { mut model } => {
            model.temperature = t;
            FittedModel::Gbt { model }
        }
        m => m,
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

/// Evaluate an artifact on a dataset (its training set, a held-out set, or a shifted
/// domain): the feature names must match in order and the feature-set versions agree.
pub fn evaluate(artifact: &ModelArtifact, data: &Dataset) -> Result<Metrics, ClassifyError> {
    // A model trained on a subset of the features reads its own columns by name.
    let selected;
    let data = if artifact.feature_names != data.feature_names {
        match data.select_features(&artifact.feature_names) {
            Ok(d) => {
                selected = d;
                &selected
            }
            // Name both lists: the mismatch error says what differs.
            Err(_) => {
                let names: Vec<&str> = data.feature_names.iter().map(|s| s.as_str()).collect();
                artifact.check_features(&names)?;
                data
            }
        }
    } else {
        data
    };
    let names: Vec<&str> = data.feature_names.iter().map(|s| s.as_str()).collect();
    artifact.check_features(&names)?;
    if artifact.feature_set_version != data.feature_set_version {
        return Err(ClassifyError::Params(format!(
            "the model expects feature-set version {}, the dataset has {}",
            artifact.feature_set_version, data.feature_set_version
        )));
    }
    if artifact.label_names != data.label_names() {
        return Err(ClassifyError::Params(format!(
            "the model's classes [{}] differ from the dataset's [{}]",
            artifact.label_names.join(", "),
            data.label_names().join(", ")
        )));
    }
    let proba = artifact.predict_proba(data.features.view())?;
    Ok(Metrics::compute(
        &data.label_indices(),
        proba.view(),
        &data.label_names(),
        &data.snr_db,
        &data.rpm,
    ))
}

/// The detection view of [`evaluate`]: the model alone, the model behind the physics
/// evidence gate ([`gate_probabilities`](super::gate_probabilities)), and the line tests
/// alone, scored on healthy (k_b1 = k_b) and loose (k_b1/k_b < 0.5) machines. `None` when
/// the dataset lacks the evidence features or the k_b1/k_b labels.
pub fn evaluate_detection(
    artifact: &ModelArtifact,
    data: &Dataset,
) -> Result<Option<(Metrics, Vec<super::DetectionScore>)>, ClassifyError> {
    if !has_detection_labels(data) {
        return Ok(None);
    }
    let proba = artifact.predict_dataset(data)?;
    Ok(Some(detection_from_proba(
        proba,
        artifact.tight_index(),
        data,
    )))
}

/// The odds factors λ of the detection table (the shipped one is
/// [`NO_EVIDENCE_ODDS`](super::NO_EVIDENCE_ODDS) = 1/9).
const GATE_STUDY: [(f64, &str); 4] = [
    (1.0 / 4.0, "1/4"),
    (1.0 / 9.0, "1/9"),
    (1.0 / 19.0, "1/19"),
    (1.0 / 49.0, "1/49"),
];

fn has_detection_labels(data: &Dataset) -> bool {
    data.feature_names
        .iter()
        .any(|f| f == super::EVIDENCE_FEATURES[0].name())
        && data.kb1_ratio.iter().any(|v| v.is_finite())
}

/// Gate model probabilities row by row and score every detector (see
/// [`evaluate_detection`]); returns the metrics of the shipped gate and the table.
fn detection_from_proba(
    mut proba: ndarray::Array2<f64>,
    tight: usize,
    data: &Dataset,
) -> (Metrics, Vec<super::DetectionScore>) {
    use super::{gate_probabilities_with, DetectionScore, RobustEvidence, NO_EVIDENCE_ODDS};
    use crate::features::Feature;
    let col = |f: Feature| data.feature_column(f);
    let loose_call = |row: &[f64]| super::argmax(row.iter()) != tight;
    let n = data.labels.len();
    let (k, c) = (&data.kb1_ratio, &data.confounded);
    let evidence: Vec<RobustEvidence> = (0..n)
        .map(|i| RobustEvidence::from_features(|f| col(f).map(|j| data.features[[i, j]])))
        .collect();
    let model_alone: Vec<bool> = (0..n).map(|i| loose_call(&proba.row(i).to_vec())).collect();
    // The shipped gate, applied once: the τ study and the gated metrics read it.
    let gated: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut row = proba.row(i).to_vec();
            gate_probabilities_with(&mut row, tight, &evidence[i], NO_EVIDENCE_ODDS);
            row
        })
        .collect();
    let mut scores = vec![DetectionScore::compute("model alone", &model_alone, k, c)];
    for (lambda, name) in GATE_STUDY {
        let called: Vec<bool> = (0..n)
            .map(|i| {
                let mut row = proba.row(i).to_vec();
                gate_probabilities_with(&mut row, tight, &evidence[i], lambda);
                loose_call(&row)
            })
            .collect();
        let shipped = if lambda == NO_EVIDENCE_ODDS {
            " (shipped)"
        } else {
            ""
        };
        scores.push(DetectionScore::compute(
            &format!("model + gate λ = {name}{shipped}"),
            &called,
            k,
            c,
        ));
    }
    for tau in [0.4, 0.3, 0.2] {
        let called: Vec<bool> = (0..n)
            .map(|i| super::decide_at(&proba.row(i).to_vec(), Some(tight), tau) != tight)
            .collect();
        scores.push(DetectionScore::compute(
            &format!("model alone, P(loose) ≥ {tau}"),
            &called,
            k,
            c,
        ));
    }
    for tau in [0.6, 0.7, 0.8] {
        let called: Vec<bool> = gated
            .iter()
            .map(|row| super::decide_at(row, Some(tight), tau) != tight)
            .collect();
        scores.push(DetectionScore::compute(
            &format!("gate 1/9, P(loose) ≥ {tau}"),
            &called,
            k,
            c,
        ));
    }
    let robust: Vec<bool> = evidence.iter().map(|e| e.present).collect();
    scores.push(DetectionScore::compute(
        "robust line tests alone",
        &robust,
        k,
        c,
    ));
    let full_test = |f: Feature| col(f).map(|j| data.features.column(j).to_owned());
    if let Some(y) = full_test(Feature::NlScore) {
        let z = full_test(Feature::NlScoreZ);
        let called: Vec<bool> = (0..n)
            .map(|i| {
                let zi = z.as_ref().map_or(f64::NAN, |z| z[i]);
                y[i].max(if zi.is_nan() { 0.0 } else { zi }) >= 3.0
            })
            .collect();
        scores.push(DetectionScore::compute(
            "full line test alone",
            &called,
            k,
            c,
        ));
    }
    for (i, row) in gated.into_iter().enumerate() {
        for (j, p) in row.into_iter().enumerate() {
            proba[[i, j]] = p;
        }
    }
    let metrics = Metrics::compute(
        &data.label_indices(),
        proba.view(),
        &data.label_names(),
        &data.snr_db,
        &data.rpm,
    );
    (metrics, scores)
}

fn write_detection(
    f: &mut std::fmt::Formatter<'_>,
    what: &str,
    gated: &Metrics,
    scores: &[super::DetectionScore],
) -> std::fmt::Result {
    let (lt, fa) = loose_vs_tight(gated);
    writeln!(
        f,
        "\nbehind the evidence gate ({what}): balanced accuracy {:.4}, loose vs tight {lt:.4}, false alarms {:.1} %, ECE {:.4}",
        gated.balanced_accuracy,
        fa * 100.0,
        gated.ece
    )?;
    writeln!(
        f,
        "detection ({what}; healthy = k_b1/k_b = 1, loose = k_b1/k_b < 0.5, severe < 0.01):"
    )?;
    writeln!(f, "{}", super::DetectionScore::header())?;
    for sc in scores {
        writeln!(f, "{}", sc.row())?;
    }
    Ok(())
}

/// What `rotordx evaluate` needs.
#[derive(Debug, Clone)]
pub struct EvaluateParams {
    /// Model artifact file.
    pub model: PathBuf,
    /// Dataset directory.
    pub dataset: PathBuf,
    /// Directory for `confusion.svg`, `reliability.svg`, `metrics.json`, `metrics.txt`.
    pub report: Option<PathBuf>,
    /// Score only the records whose signal-to-noise ratio is at least this (dB); the
    /// detection targets are stated at SNR ≥ 20 dB.
    pub min_snr_db: Option<f64>,
}

/// The result of [`evaluate_dir`].
#[derive(Debug)]
pub struct EvaluationReport {
    /// Algorithm of the model.
    pub algorithm: Algorithm,
    /// The metrics.
    pub metrics: Metrics,
    /// The metrics behind the evidence gate and the detection table, when the dataset
    /// has the evidence features and k_b1/k_b labels ([`evaluate_detection`]).
    pub detection: Option<(Metrics, Vec<super::DetectionScore>)>,
    /// Files written.
    pub written: Vec<PathBuf>,
}

impl std::fmt::Display for EvaluationReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "model: {}", self.algorithm)?;
        write!(f, "{}", self.metrics.to_text())?;
        if let Some((gated, scores)) = &self.detection {
            write_detection(f, "this dataset", gated, scores)?;
        }
        for p in &self.written {
            writeln!(f, "wrote {}", p.display())?;
        }
        Ok(())
    }
}

/// Load a model and a dataset, [`evaluate`], and write the report files if asked.
pub fn evaluate_dir(params: &EvaluateParams) -> Result<EvaluationReport, ClassifyError> {
    let artifact = ModelArtifact::load(&params.model)?;
    let data = Dataset::load(&params.dataset)?;
    let data = match params.min_snr_db {
        Some(min) => data.with_min_snr_db(min)?,
        None => data,
    };
    let metrics = evaluate(&artifact, &data)?;
    let detection = evaluate_detection(&artifact, &data)?;
    let mut written = Vec::new();
    if let Some(dir) = &params.report {
        std::fs::create_dir_all(dir).map_err(|source| {
            ClassifyError::Write(crate::io::WriteError {
                path: dir.display().to_string(),
                source,
            })
        })?;
        let title = format!("{} on {}", artifact.algorithm, params.dataset.display());
        let conf = crate::plot::to_svg_string(
            &ConfusionFigure {
                matrix: &metrics.confusion,
                title: format!("Confusion — {title}"),
            },
            (720, 620),
        )?;
        let rel = crate::plot::to_svg_string(
            &ReliabilityFigure {
                bins: &metrics.reliability,
                ece: metrics.ece,
                title: "Reliability".into(),
            },
            (720, 560),
        )?;
        let json = serde_json::to_vec_pretty(&metrics).map_err(|e| ClassifyError::Backend {
            algorithm: "report",
            message: String::new(),
            cause: Some(Box::new(e)),
        })?;
        for (name, bytes) in [
            ("confusion.svg", conf.into_bytes()),
            ("reliability.svg", rel.into_bytes()),
            ("metrics.json", json),
            ("metrics.txt", metrics.to_text().into_bytes()),
        ] {
            let p = dir.join(name);
            crate::io::write_atomic(&p, &bytes)?;
            written.push(p);
        }
    }
    Ok(EvaluationReport {
        algorithm: artifact.algorithm,
        metrics,
        detection,
        written,
    })
}
