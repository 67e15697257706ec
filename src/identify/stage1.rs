//! Stage 1: one gradient-boosted median regressor per target on the feature vector, with
//! split-conformal 90 % intervals (see the module docs of [`crate::identify`]); its training,
//! validation on another dataset and the shipped model.

use super::IdentifyError;
use crate::classify::{grouped_holdout, Dataset, GbtParams, Scaler, TreeEnsemble};
use crate::features::FeatureVector;
use serde::{Deserialize, Serialize};

/// The boosting settings of stage 1: 300 rounds of depth-6 trees with ≥ 30 rows per leaf
/// and η = 0.08, chosen on the grouped hold-out of the training spec (median error of
/// log10 k_b1/k_b 0.360, against 0.373 for 200 × depth 5 and 0.366 for 400 × depth 5); the
/// three models of the 20,000-signal training set take 0.77 MB.
pub const STAGE1_PARAMS: GbtParams = GbtParams {
    iterations: 300,
    learning_rate: 0.08,
    max_depth: 6,
    l2: 1.0,
    min_leaf_weight: 30.0,
    nbins: 128,
};

/// The regression targets, as stored in `labels.csv` (regressed in log10).
pub const TARGETS: [&str; 3] = ["kb1_ratio", "delta1_m", "cbl_ns_m"];

/// One target's regressor and its conformal half-width.
#[derive(Debug, Serialize, Deserialize)]
pub struct TargetModel {
    /// Target name.
    pub name: String,
    /// The median regressor (on standardised features, target in log10).
    pub booster: TreeEnsemble,
    /// 90 % conformal half-width (log10 units).
    pub q90: f64,
}

/// Stage-1 model (serialised next to the default classifier).
#[derive(Debug, Serialize, Deserialize)]
pub struct IdentifyModel {
    /// Ordered feature names.
    pub feature_names: Vec<String>,
    /// Feature-set version.
    pub feature_set_version: u32,
    /// Scaler fitted on the training split.
    pub scaler: Scaler,
    /// One model per target.
    pub targets: Vec<TargetModel>,
}

/// Held-out validation of stage 1.
#[derive(Debug, Clone, Serialize)]
pub struct IdentifyValidation {
    /// Test signals (machines never used for fitting or calibration).
    pub n_test: usize,
    /// Per target: (name, median |error| in log10, coverage of the 90 % interval).
    pub targets: Vec<(String, f64, f64)>,
}

/// Predictions of `model` for every row of `x`.
fn predict_rows(model: &TreeEnsemble, x: &ndarray::Array2<f64>) -> Vec<f64> {
    x.rows()
        .into_iter()
        .map(|r| model.score(r.as_slice().unwrap_or(&r.to_vec())))
        .collect()
}

/// The log10 targets of every signal of `ids`, in that order, from the dataset's
/// `labels.csv` (the shared reader, joined by id). A missing row or a target that is not
/// a positive number is an error naming the file and line.
pub(super) fn read_targets(
    dir: &std::path::Path,
    ids: &[String],
) -> Result<Vec<[f64; 3]>, IdentifyError> {
    let table = crate::dataset::LabelsTable::read(&dir.join("labels.csv"))?;
    ids.iter()
        .map(|id| {
            let row = table.get(id)?;
            let mut out = [0.0; 3];
            let values = [row.kb1_ratio, row.delta1_m, row.cbl_ns_m];
            for ((o, v), name) in out.iter_mut().zip(values).zip(TARGETS) {
                if !(v.is_finite() && v > 0.0) {
                    let col = crate::dataset::REQUIRED_LABEL_COLUMNS
                        .iter()
                        .position(|c| *c == name)
                        .map_or(0, |j| j + 1);
                    return Err(IdentifyError::Input(format!(
                        "{}:{}:{col}: {name} = {v} of signal `{id}`: expected a positive number",
                        table.path, row.line
                    )));
                }
                *o = v.log10();
            }
            Ok(out)
        })
        .collect()
}

fn conformal_q(mut residuals: Vec<f64>, level: f64) -> f64 {
    residuals.sort_by(f64::total_cmp);
    let n = residuals.len();
    if n == 0 {
        return f64::INFINITY;
    }
    let k = ((level * (n + 1) as f64).ceil() as usize).clamp(1, n);
    residuals[k - 1]
}

/// Train stage 1 on a generated dataset: 60 % of machines fit, 20 % calibrate the
/// intervals, 20 % test. Returns the model and its held-out validation.
pub fn train(
    dir: &std::path::Path,
    seed: u64,
) -> Result<(IdentifyModel, IdentifyValidation), IdentifyError> {
    let ds = Dataset::load(dir)?;
    let y = read_targets(dir, &ds.ids)?;
    train_on(&ds, &y, seed)
}

/// [`train`] on a feature table in memory (a twin's records): `y` holds the log10 targets
/// ([`TARGETS`]) of each row of `ds`, in its order.
pub fn train_on(
    ds: &Dataset,
    y: &[[f64; 3]],
    seed: u64,
) -> Result<(IdentifyModel, IdentifyValidation), IdentifyError> {
    if y.len() != ds.ids.len() {
        return Err(IdentifyError::Input(format!(
            "{} target rows for {} signals",
            y.len(),
            ds.ids.len()
        )));
    }
    let outer = grouped_holdout(&ds.label_indices(), &ds.groups, ds.n_classes(), 0.2, seed)?;
    let rest = ds.subset(&outer.train);
    let inner = grouped_holdout(
        &rest.label_indices(),
        &rest.groups,
        rest.n_classes(),
        0.25,
        seed + 1,
    )?;
    let fit_idx: Vec<usize> = inner.train.iter().map(|&i| outer.train[i]).collect();
    let cal_idx: Vec<usize> = inner.test.iter().map(|&i| outer.train[i]).collect();
    let test_idx = outer.test.clone();
    let x_fit = ds.subset(&fit_idx).features;
    let scaler = Scaler::fit(x_fit.view());
    let xs = |idx: &[usize]| scaler.transform(ds.subset(idx).features.view());
    let (xf, xc, xt) = (xs(&fit_idx), xs(&cal_idx), xs(&test_idx));
    // The three targets are independent: fitted in parallel, each with its own seed, so the
    // result does not depend on the thread count.
    use rayon::prelude::*;
    let fitted: Vec<(TargetModel, (String, f64, f64))> = TARGETS
        .par_iter()
        .enumerate()
        .map(|(t, name)| -> Result<_, IdentifyError> {
            let yt = |idx: &[usize]| idx.iter().map(|&i| y[i][t]).collect::<Vec<f64>>();
            let booster =
                TreeEnsemble::fit_lad(xf.view(), &yt(&fit_idx), &STAGE1_PARAMS, seed + t as u64)
                    .map_err(IdentifyError::Regressor)?;
            let pc = predict_rows(&booster, &xc);
            let q90 = conformal_q(
                pc.iter()
                    .zip(yt(&cal_idx))
                    .map(|(p, y)| (p - y).abs())
                    .collect(),
                0.9,
            );
            let pt = predict_rows(&booster, &xt);
            let errs: Vec<f64> = pt
                .iter()
                .zip(yt(&test_idx))
                .map(|(p, y)| (p - y).abs())
                .collect();
            let coverage =
                errs.iter().filter(|e| **e <= q90).count() as f64 / errs.len().max(1) as f64;
            let mut sorted = errs;
            sorted.sort_by(f64::total_cmp);
            let median = sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN);
            Ok((
                TargetModel {
                    name: name.to_string(),
                    booster,
                    q90,
                },
                (name.to_string(), median, coverage),
            ))
        })
        .collect::<Result<_, _>>()?;
    let (targets, val): (Vec<TargetModel>, Vec<(String, f64, f64)>) = fitted.into_iter().unzip();
    Ok((
        IdentifyModel {
            feature_names: ds.feature_names.clone(),
            feature_set_version: ds.feature_set_version,
            scaler,
            targets,
        },
        IdentifyValidation {
            n_test: test_idx.len(),
            targets: val,
        },
    ))
}

/// One estimated parameter.
#[derive(Debug, Clone, Serialize)]
pub struct Estimate {
    /// Name (`kb1_ratio`, `delta1_m`, `cbl_ns_m`).
    pub name: String,
    /// Point estimate (natural units).
    pub value: f64,
    /// 90 % interval (natural units).
    pub interval90: (f64, f64),
}

impl IdentifyModel {
    /// Stage-1 estimates for a feature vector.
    pub fn predict(&self, fv: &FeatureVector) -> Result<Vec<Estimate>, IdentifyError> {
        let x: Vec<f64> = self
            .feature_names
            .iter()
            .map(|n| fv.by_name(n).flatten().unwrap_or(f64::NAN))
            .collect();
        let z = self.scaler.transform_row(&x);
        self.targets
            .iter()
            .map(|t| {
                let v = t.booster.score(&z);
                // k_b1/k_b ≤ 1 by definition (a loosened bolt never stiffens the link).
                let cap = if t.name == TARGETS[0] {
                    1.0
                } else {
                    f64::INFINITY
                };
                Ok(Estimate {
                    name: t.name.clone(),
                    value: 10f64.powf(v).min(cap),
                    interval90: (
                        10f64.powf(v - t.q90).min(cap),
                        10f64.powf(v + t.q90).min(cap),
                    ),
                })
            })
            .collect()
    }

    /// Serialise (gzip when the path ends in `.gz`), atomically.
    pub fn save(&self, path: &std::path::Path) -> Result<(), IdentifyError> {
        let bytes = self.to_bytes(path.extension().is_some_and(|e| e == "gz"))?;
        Ok(crate::io::write_atomic(path, &bytes)?)
    }

    /// The JSON form, gzipped when `gzip` ([`IdentifyModel::from_bytes`] reads both).
    pub fn to_bytes(&self, gzip: bool) -> Result<Vec<u8>, IdentifyError> {
        let json = serde_json::to_vec(self).map_err(IdentifyError::Json)?;
        if !gzip {
            return Ok(json);
        }
        use std::io::Write;
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
        enc.write_all(&json).map_err(IdentifyError::Compress)?;
        enc.finish().map_err(IdentifyError::Compress)
    }

    /// Load from bytes (gzip or JSON).
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Self, IdentifyError> {
        let stored =
            |origin: &str, message: String, cause: crate::error::Cause| IdentifyError::Stored {
                origin: origin.to_string(),
                message,
                cause,
            };
        let mut out = Vec::new();
        let bytes = if bytes.starts_with(&[0x1f, 0x8b]) {
            use std::io::Read;
            flate2::read::GzDecoder::new(bytes)
                .take(512 << 20)
                .read_to_end(&mut out)
                .map_err(|e| stored(origin, "bad gzip data".into(), Box::new(e)))?;
            &out[..]
        } else {
            bytes
        };
        let m: Self = serde_json::from_slice(bytes)
            .map_err(|e| stored(origin, String::new(), Box::new(e)))?;
        let names: Vec<&str> = crate::features::definitions()
            .iter()
            .map(|d| d.name)
            .collect();
        if m.feature_names != names {
            return Err(IdentifyError::Input(format!(
                "{origin}: trained on other features than this rotordx extracts"
            )));
        }
        for t in &m.targets {
            t.booster
                .check(names.len())
                .map_err(|e| stored(origin, format!("target {}", t.name), Box::new(e)))?;
        }
        Ok(m)
    }
}

/// The bytes of the shipped stage-1 model (`models/classifiers/identify.json.gz`),
/// embedded in the binary.
pub const DEFAULT_MODEL_BYTES: &[u8] = include_bytes!("../../models/classifiers/identify.json.gz");

/// The shipped stage-1 model; one that does not load is an internal failure
/// ([`IdentifyError::Embedded`]).
pub fn default_model() -> Result<IdentifyModel, IdentifyError> {
    IdentifyModel::from_bytes(DEFAULT_MODEL_BYTES, "embedded identification model")
        .map_err(|e| IdentifyError::Embedded(Box::new(e)))
}

/// Stage-1 errors and interval coverage on another dataset (e.g. the paper's ranges).
pub fn validate(
    model: &IdentifyModel,
    dir: &std::path::Path,
) -> Result<IdentifyValidation, IdentifyError> {
    let ds = Dataset::load(dir)?;
    if ds.feature_names != model.feature_names {
        return Err(IdentifyError::Input(format!(
            "{}: other features than the model's",
            dir.display()
        )));
    }
    let y = read_targets(dir, &ds.ids)?;
    let x = model.scaler.transform(ds.features.view());
    let mut targets = Vec::new();
    for (t, tm) in model.targets.iter().enumerate() {
        let p = predict_rows(&tm.booster, &x);
        let mut errs: Vec<f64> = p.iter().zip(&y).map(|(p, y)| (p - y[t]).abs()).collect();
        let coverage =
            errs.iter().filter(|e| **e <= tm.q90).count() as f64 / errs.len().max(1) as f64;
        errs.sort_by(f64::total_cmp);
        targets.push((
            tm.name.clone(),
            errs.get(errs.len() / 2).copied().unwrap_or(f64::NAN),
            coverage,
        ));
    }
    Ok(IdentifyValidation {
        n_test: ds.len(),
        targets,
    })
}
