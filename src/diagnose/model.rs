//! What a diagnosis reads a record with: the [`SeverityModel`] a classifier is seen
//! through, the training data's [`ReferenceRanges`] the evidence is judged against, and the
//! bundled default model and ranges with the check that a model fits this feature set.

use super::*;

/// A severity model: the diagnose stage needs only names and probabilities.
pub trait SeverityModel {
    /// Ordered feature names the model expects.
    fn feature_names(&self) -> Vec<String>;
    /// Class probabilities `(label, p)` for one feature vector in that order (NaN = absent).
    fn probabilities(
        &self,
        features: &[f64],
    ) -> Result<Vec<(String, f64)>, crate::classify::ClassifyError>;
    /// Short description (algorithm, provenance) for reports.
    fn describe(&self) -> String;
}

/// Per-feature reference statistics of the training data.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ReferenceRanges {
    /// Feature-set version they were computed for.
    pub feature_set_version: u32,
    /// Speed range of the training data (rev/min).
    pub rpm: (f64, f64),
    /// Per feature: healthy (tight) 5th, 50th, 95th percentiles and the overall min, max.
    pub features: BTreeMap<String, FeatureRange>,
}

/// Reference statistics of one feature.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FeatureRange {
    /// Tight-class 5th percentile.
    pub healthy_p5: f64,
    /// Tight-class median.
    pub healthy_p50: f64,
    /// Tight-class 95th percentile.
    pub healthy_p95: f64,
    /// Smallest value in the training data.
    pub min: f64,
    /// Largest value in the training data.
    pub max: f64,
}

/// Linear-interpolated quantile of sorted values (NaN when empty).
pub(super) fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let i = pos.floor() as usize;
    let f = pos - pos.floor();
    let a = sorted.get(i).copied().unwrap_or(f64::NAN);
    let b = sorted.get(i + 1).copied().unwrap_or(a);
    a * (1.0 - f) + b * f
}

impl ReferenceRanges {
    /// From a dataset directory (`features.csv`, `labels.csv`, `manifest.json`), read by
    /// [`crate::classify::Dataset::load`]: rows are joined by `id` (any order), and a
    /// missing or duplicate id is an error naming the file and line. Non-finite feature
    /// values and unknown speeds are left out of the statistics.
    pub fn from_dataset(dir: &std::path::Path) -> Result<Self, DiagnoseError> {
        let data = crate::classify::Dataset::load(dir).map_err(DiagnoseError::Dataset)?;
        Ok(Self::from_data(&data))
    }

    /// From an in-memory dataset: healthy = tight-class 5th/50th/95th percentiles, overall
    /// min/max per feature, the speed range; non-finite values and unknown speeds are
    /// left out.
    pub fn from_data(data: &crate::classify::Dataset) -> Self {
        let mut rpm = (f64::INFINITY, f64::NEG_INFINITY);
        for r in data.rpm.iter().filter(|r| r.is_finite()) {
            rpm = (rpm.0.min(*r), rpm.1.max(*r));
        }
        let mut features = BTreeMap::new();
        for (k, name) in data.feature_names.iter().enumerate() {
            let col = data.features.column(k);
            let mut all: Vec<f64> = col.iter().copied().filter(|v| v.is_finite()).collect();
            let mut healthy: Vec<f64> = col
                .iter()
                .zip(&data.labels)
                .filter(|(v, l)| v.is_finite() && **l == Severity::Tight)
                .map(|(v, _)| *v)
                .collect();
            all.sort_by(f64::total_cmp);
            healthy.sort_by(f64::total_cmp);
            features.insert(
                name.clone(),
                FeatureRange {
                    healthy_p5: quantile(&healthy, 0.05),
                    healthy_p50: quantile(&healthy, 0.5),
                    healthy_p95: quantile(&healthy, 0.95),
                    min: all.first().copied().unwrap_or(f64::NAN),
                    max: all.last().copied().unwrap_or(f64::NAN),
                },
            );
        }
        Self {
            feature_set_version: data.feature_set_version,
            rpm,
            features,
        }
    }
}

impl SeverityModel for crate::classify::ModelArtifact {
    fn feature_names(&self) -> Vec<String> {
        self.feature_names.clone()
    }

    fn probabilities(
        &self,
        features: &[f64],
    ) -> Result<Vec<(String, f64)>, crate::classify::ClassifyError> {
        self.predict(features).map(|p| p.probabilities)
    }

    fn describe(&self) -> String {
        format!(
            "{:?} trained on {} signals from {} machines (rotordx {}, feature set {})",
            self.algorithm,
            self.provenance.n_train,
            self.provenance.n_groups,
            self.provenance.rotordx_version,
            self.feature_set_version
        )
    }
}

/// The bytes of the shipped default model, embedded in the binary.
pub const DEFAULT_MODEL_BYTES: &[u8] = include_bytes!("../../models/classifiers/default.rdxm");

/// The shipped default model (`models/classifiers/default.rdxm`, the compact binary form),
/// embedded in the binary.
pub fn default_model() -> Result<crate::classify::ModelArtifact, DiagnoseError> {
    let m = crate::classify::ModelArtifact::from_trusted_bytes(
        DEFAULT_MODEL_BYTES,
        "embedded default model",
    )
    .map_err(DiagnoseError::Classifier)?;
    check_model(&m)?;
    Ok(m)
}

/// The training data's reference ranges for the default model.
pub fn default_ranges() -> Result<ReferenceRanges, DiagnoseError> {
    const TEXT: &str = include_str!("../../models/classifiers/default.ranges.json");
    serde_json::from_str(TEXT).map_err(DiagnoseError::EmbeddedRanges)
}

/// A model must expect exactly the running extractor's features (names, order, version).
pub fn check_model(m: &crate::classify::ModelArtifact) -> Result<(), DiagnoseError> {
    let names: Vec<&str> = crate::features::definitions()
        .iter()
        .map(|d| d.name)
        .collect();
    if m.feature_set_version != crate::features::FEATURE_SET_VERSION {
        return Err(DiagnoseError::Model(format!(
            "model was trained on feature set {}, this rotordx extracts feature set {}",
            m.feature_set_version,
            crate::features::FEATURE_SET_VERSION
        )));
    }
    // A model may use a subset of the features (the shape features), in any order; every
    // one it names must be one this extractor computes.
    if let Some(missing) = m
        .feature_names
        .iter()
        .find(|n| !names.contains(&n.as_str()))
    {
        return Err(DiagnoseError::Model(format!(
            "model expects feature `{missing}`, which feature set {} does not have",
            crate::features::FEATURE_SET_VERSION
        )));
    }
    Ok(())
}
