//! Evaluation of a trained artifact on a dataset: the metrics, the detection study of the
//! physics evidence gate on datasets with detection labels, and [`evaluate_dir`].

use super::*;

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
/// evidence gate ([`gate_probabilities`](crate::classify::gate_probabilities)), and the line tests
/// alone, scored on healthy (k_b1 = k_b) and loose (k_b1/k_b < 0.5) machines. `None` when
/// the dataset lacks the evidence features or the k_b1/k_b labels.
pub fn evaluate_detection(
    artifact: &ModelArtifact,
    data: &Dataset,
) -> Result<Option<(Metrics, Vec<crate::classify::DetectionScore>)>, ClassifyError> {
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
/// [`NO_EVIDENCE_ODDS`](crate::classify::NO_EVIDENCE_ODDS) = 1/9).
pub(super) const GATE_STUDY: [(f64, &str); 4] = [
    (1.0 / 4.0, "1/4"),
    (1.0 / 9.0, "1/9"),
    (1.0 / 19.0, "1/19"),
    (1.0 / 49.0, "1/49"),
];

pub(super) fn has_detection_labels(data: &Dataset) -> bool {
    data.feature_names
        .iter()
        .any(|f| f == crate::classify::EVIDENCE_FEATURES[0].name())
        && data.kb1_ratio.iter().any(|v| v.is_finite())
}

/// Gate model probabilities row by row and score every detector (see
/// [`evaluate_detection`]); returns the metrics of the shipped gate and the table.
pub(super) fn detection_from_proba(
    mut proba: ndarray::Array2<f64>,
    tight: usize,
    data: &Dataset,
) -> (Metrics, Vec<crate::classify::DetectionScore>) {
    use crate::classify::{
        gate_probabilities_with, DetectionScore, RobustEvidence, NO_EVIDENCE_ODDS,
    };
    use crate::features::Feature;
    let col = |f: Feature| data.feature_column(f);
    let loose_call = |row: &[f64]| crate::classify::argmax(row.iter()) != tight;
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
            .map(|i| crate::classify::decide_at(&proba.row(i).to_vec(), Some(tight), tau) != tight)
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
            .map(|row| crate::classify::decide_at(row, Some(tight), tau) != tight)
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

pub(super) fn write_detection(
    f: &mut std::fmt::Formatter<'_>,
    what: &str,
    gated: &Metrics,
    scores: &[crate::classify::DetectionScore],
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
    writeln!(f, "{}", crate::classify::DetectionScore::header())?;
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
    pub detection: Option<(Metrics, Vec<crate::classify::DetectionScore>)>,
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
