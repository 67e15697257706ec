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
//! looseness features (subharmonic and harmonic ratios, truncation index, log p-p), each
//! evaluation a short simulation at the measured speed.

use crate::classify::{grouped_holdout, ClassifyError, Dataset, Scaler};
use crate::classify::{GbtParams, TreeEnsemble};
use crate::features::{FeatureConfig, FeatureExtractor, FeatureVector};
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
    Regressor(String),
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
fn read_targets(dir: &std::path::Path, ids: &[String]) -> Result<Vec<[f64; 3]>, IdentifyError> {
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

/// The longest stage-2 time budget [`refine`] accepts (s).
pub const MAX_BUDGET_S: f64 = 3600.0;

/// Check a stage-2 time budget: in (0, [`MAX_BUDGET_S`]] s. [`refine`] calls it; a caller
/// may call it first to refuse a bad budget before stage 1.
pub fn check_budget(budget_s: f64) -> Result<(), IdentifyError> {
    if budget_s.is_finite() && budget_s > 0.0 && budget_s <= MAX_BUDGET_S {
        Ok(())
    } else {
        Err(IdentifyError::Input(format!(
            "budget must be in (0, {MAX_BUDGET_S}] s, got {budget_s}"
        )))
    }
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
    let outer = grouped_holdout(&ds.labels, &ds.groups, ds.n_classes(), 0.2, seed)?;
    let rest = ds.subset(&outer.train);
    let inner = grouped_holdout(&rest.labels, &rest.groups, rest.n_classes(), 0.25, seed + 1)?;
    let fit_idx: Vec<usize> = inner.train.iter().map(|&i| outer.train[i]).collect();
    let cal_idx: Vec<usize> = inner.test.iter().map(|&i| outer.train[i]).collect();
    let test_idx = outer.test.clone();
    let x_fit = ds.subset(&fit_idx).features;
    let scaler = Scaler::fit(x_fit.view());
    let xs = |idx: &[usize]| scaler.transform(ds.subset(idx).features.view());
    let (xf, xc, xt) = (xs(&fit_idx), xs(&cal_idx), xs(&test_idx));
    let mut targets = Vec::new();
    let mut val = Vec::new();
    for (t, name) in TARGETS.iter().enumerate() {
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
        let coverage = errs.iter().filter(|e| **e <= q90).count() as f64 / errs.len().max(1) as f64;
        let mut sorted = errs.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN);
        val.push((name.to_string(), median, coverage));
        targets.push(TargetModel {
            name: name.to_string(),
            booster,
            q90,
        });
    }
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
        let json = serde_json::to_vec(self).map_err(IdentifyError::Json)?;
        let bytes = if path.extension().is_some_and(|e| e == "gz") {
            use std::io::Write;
            let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
            enc.write_all(&json).map_err(IdentifyError::Compress)?;
            enc.finish().map_err(IdentifyError::Compress)?
        } else {
            json
        };
        Ok(crate::io::write_atomic(path, &bytes)?)
    }

    /// Load from bytes (gzip or JSON).
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Self, IdentifyError> {
        let mut out = Vec::new();
        let bytes = if bytes.starts_with(&[0x1f, 0x8b]) {
            use std::io::Read;
            flate2::read::GzDecoder::new(bytes)
                .take(512 << 20)
                .read_to_end(&mut out)
                .map_err(|e| IdentifyError::Input(format!("{origin}: bad gzip data: {e}")))?;
            &out[..]
        } else {
            bytes
        };
        let m: Self = serde_json::from_slice(bytes)
            .map_err(|e| IdentifyError::Input(format!("{origin}: {e}")))?;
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
                .map_err(|e| IdentifyError::Input(format!("{origin}: target {}: {e}", t.name)))?;
        }
        Ok(m)
    }
}

/// Stage-2 result.
#[derive(Debug, Clone, Serialize)]
pub struct Refinement {
    /// Fitted k_b1/k_b.
    pub kb1_ratio: f64,
    /// Fitted δ1 (m).
    pub delta1_m: f64,
    /// Feature distance at the start and at the optimum.
    pub residual_start: f64,
    /// Residual at the optimum.
    pub residual: f64,
    /// Simulations run.
    pub evaluations: usize,
    /// Wall time (s).
    pub wall_s: f64,
}

const FIT_FEATURES: [&str; 10] = [
    "sub_ratio_2",
    "sub_ratio_3",
    "sub_ratio_4",
    "sub_ratio_5",
    "sub_ratio_6",
    "ratio_2x",
    "ratio_3x",
    "ratio_4x",
    "truncation_index",
    "pp_m",
];

fn fit_vector(fv: &FeatureVector) -> Vec<f64> {
    FIT_FEATURES
        .iter()
        .map(|n| {
            let v = fv.by_name(n).flatten().unwrap_or(0.0);
            if *n == "pp_m" {
                (v.max(1e-9) * 1e6).ln()
            } else {
                v
            }
        })
        .collect()
}

/// The looseness of one stage-2 forward simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitParams {
    /// Speed (rev/min).
    pub rpm: f64,
    /// k_b1/k_b.
    pub kb1_ratio: f64,
    /// Clearance δ1 (m).
    pub delta1_m: f64,
    /// Damping of the loose link c_bl (N·s/m).
    pub cbl_ns_m: f64,
}

/// Simulate `base` with the looseness of `fit` (300 settling and 60 recorded revolutions
/// at 64 samples per revolution): the stage-2 forward model.
pub fn simulate_fit(
    base: &crate::model::RotorSpec,
    fit: &FitParams,
) -> Result<crate::dynamics::Response, IdentifyError> {
    let FitParams {
        rpm,
        kb1_ratio: ratio,
        delta1_m: delta1,
        cbl_ns_m: cbl,
    } = *fit;
    let mut spec = base.clone();
    crate::dynamics::LooseOverrides {
        kb1_ratio: Some(ratio),
        delta1: Some(delta1),
        cbl: Some(cbl),
        ..Default::default()
    }
    .apply(&mut spec)
    .map_err(IdentifyError::Overrides)?;
    let model = spec.validate()?;
    let p = crate::reproduce::case_sim_params(
        rpm,
        &crate::reproduce::ReproduceParams {
            settle_revs: 300,
            record_revs: 60,
            steps_per_rev: 256,
            ..Default::default()
        },
    );
    let p = p.validate().map_err(IdentifyError::Simulation)?;
    crate::dynamics::simulate(&model, &p).map_err(IdentifyError::Simulation)
}

/// Where stage 2 starts and how long it may search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineParams {
    /// Start k_b1/k_b (stage 1's estimate).
    pub kb1_ratio: f64,
    /// Start δ1 (m).
    pub delta1_m: f64,
    /// c_bl of every simulation (N·s/m; stage 1's estimate).
    pub cbl_ns_m: f64,
    /// Time budget (s), checked by [`check_budget`].
    pub budget_s: f64,
}

impl RefineParams {
    /// Stage 2 from the stage-1 estimates (`kb1_ratio`, `delta1_m`, `cbl_ns_m`; NaN for
    /// one that is missing) with a time budget.
    pub fn from_estimates(estimates: &[Estimate], budget_s: f64) -> Self {
        let get = |n: &str| {
            estimates
                .iter()
                .find(|e| e.name == n)
                .map_or(f64::NAN, |e| e.value)
        };
        Self {
            kb1_ratio: get("kb1_ratio"),
            delta1_m: get("delta1_m"),
            cbl_ns_m: get("cbl_ns_m"),
            budget_s,
        }
    }
}

/// Stage 2: refine (k_b1/k_b, δ1) by Nelder–Mead on simulations of `base` at the measured
/// speed; `progress(evaluations, elapsed_s)` after each simulation.
pub fn refine(
    base: &crate::model::RotorSpec,
    measured: &FeatureVector,
    params: &RefineParams,
    progress: &dyn Fn(usize, f64),
) -> Result<Refinement, IdentifyError> {
    let RefineParams {
        kb1_ratio: start_ratio,
        delta1_m: start_delta1,
        cbl_ns_m: cbl,
        budget_s,
    } = *params;
    let start = (start_ratio, start_delta1);
    check_budget(budget_s)?;
    let t0 = std::time::Instant::now();
    let rpm = measured.speed.speed_hz * 60.0;
    let target = fit_vector(measured);
    let evaluations = std::cell::Cell::new(0usize);
    let eval = |x: [f64; 2]| -> f64 {
        evaluations.set(evaluations.get() + 1);
        progress(evaluations.get(), t0.elapsed().as_secs_f64());
        let ratio = 10f64.powf(x[0].clamp(-4.0, 0.0));
        let delta1 = 10f64.powf(x[1].clamp(-6.0, -2.0));
        let fit = FitParams {
            rpm,
            kb1_ratio: ratio,
            delta1_m: delta1,
            cbl_ns_m: cbl,
        };
        let Ok(r) = simulate_fit(base, &fit) else {
            return f64::INFINITY;
        };
        let Ok(sig) = r.to_signal() else {
            return f64::INFINITY;
        };
        let Ok(mut ex) = FeatureExtractor::new(FeatureConfig::default()) else {
            return f64::INFINITY;
        };
        let Ok(fv) = ex.extract(&sig) else {
            return f64::INFINITY;
        };
        fit_vector(&fv)
            .iter()
            .zip(&target)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    // A coarse grid (k_b1/k_b 1e-4…1 in half decades × δ1 5 µm…1 mm) against local minima,
    // then Nelder–Mead (coefficients 1, 2, 0.5, 0.5) in log10 space from the best of the grid
    // and the stage-1 start.
    let mut x0 = [start.0.max(1e-4).log10(), start.1.max(1e-6).log10()];
    let mut f0 = eval(x0);
    // The start's residual, simulated once (the grid may replace x0 and f0 below).
    let residual_start = f0;
    'grid: for i in 0..9 {
        for j in 0..5 {
            if t0.elapsed().as_secs_f64() > 0.5 * budget_s {
                break 'grid;
            }
            let x = [-4.0 + 0.5 * i as f64, -5.3 + 0.575 * j as f64];
            let fx = eval(x);
            if fx < f0 {
                x0 = x;
                f0 = fx;
            }
        }
    }
    let mut objective = |x: [f64; 2]| eval(x);
    let keep_going = || t0.elapsed().as_secs_f64() < budget_s && evaluations.get() < 400;
    let best = crate::optimize::nelder_mead_2d(
        &mut objective,
        x0,
        Some(f0),
        &crate::optimize::NelderMeadOptions::default(),
        &keep_going,
    );
    Ok(Refinement {
        kb1_ratio: 10f64.powf(best.x[0].clamp(-4.0, 0.0)),
        delta1_m: 10f64.powf(best.x[1].clamp(-6.0, -2.0)),
        residual_start,
        residual: best.f,
        evaluations: evaluations.get(),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The bytes of the shipped stage-1 model (`models/classifiers/identify.json.gz`),
/// embedded in the binary.
pub const DEFAULT_MODEL_BYTES: &[u8] = include_bytes!("../models/classifiers/identify.json.gz");

/// The shipped stage-1 model; one that does not load is an internal failure
/// ([`IdentifyError::Embedded`]).
pub fn default_model() -> Result<IdentifyModel, IdentifyError> {
    IdentifyModel::from_bytes(DEFAULT_MODEL_BYTES, "embedded identification model")
        .map_err(|e| IdentifyError::Embedded(Box::new(e)))
}

/// Spectral lines `(order, amplitude µm)`.
pub type LineList = Vec<(f64, f64)>;

/// A waveform of the comparison figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Waveform {
    /// Times (s).
    pub t_s: Vec<f64>,
    /// Vertical displacement (µm).
    pub y_um: Vec<f64>,
    /// Horizontal displacement (µm), when there is a second channel.
    pub z_um: Option<Vec<f64>>,
}

/// Measured against fitted: waveform, spectrum (orders), orbit.
pub struct ComparisonFigure {
    /// Title.
    pub title: String,
    /// Measured.
    pub measured: Waveform,
    /// Fitted simulation.
    pub fitted: Waveform,
    /// Line spectrum (order, amplitude µm) of the measured y.
    pub measured_lines: LineList,
    /// Line spectrum of the fitted y.
    pub fitted_lines: LineList,
}

impl ComparisonFigure {
    /// The measured record against the fitted simulation: the last 10 revolutions of the
    /// measured y (and z) and of the fit's first (and second) probe, and the line spectra
    /// of both y in orders of the measured speed.
    pub fn new(
        signal: &crate::signal::Signal,
        fv: &FeatureVector,
        fit: &crate::dynamics::Response,
    ) -> Result<Self, IdentifyError> {
        let f_rot = fv.speed.rpm() / 60.0;
        let find = |n: &str| signal.channels().iter().find(|c| c.name == n);
        let y = find(&fv.y_channel)
            .ok_or_else(|| IdentifyError::Input("vertical channel missing".into()))?;
        let z = fv.z_channel.as_deref().and_then(find);
        let fs = signal.fs_hz();
        let keep = |n: usize, fs: f64| n.saturating_sub(((10.0 / f_rot) * fs) as usize);
        let sm = keep(y.samples_m.len(), fs);
        let um = |v: &[f64]| v.iter().map(|x| x * 1e6).collect::<Vec<f64>>();
        let mut planner = crate::signal::SpectrumPlanner::new();
        let mut spec = |x: &[f64], fs: f64| {
            planner
                .line_spectrum(x, fs, f_rot)
                .into_iter()
                .map(|(f, a)| (f / f_rot, a * 1e6))
                .collect::<Vec<_>>()
        };
        let sf = keep(fit.len(), fit.fs_hz);
        Ok(ComparisonFigure {
            title: "measured (blue) against the fitted simulation (red)".into(),
            measured: Waveform {
                t_s: (sm..y.samples_m.len()).map(|j| j as f64 / fs).collect(),
                y_um: um(y.samples_m.get(sm..).unwrap_or(&[])),
                z_um: z.map(|z| um(z.samples_m.get(sm..).unwrap_or(&[]))),
            },
            fitted: Waveform {
                t_s: (sf..fit.len()).map(|j| fit.time(j)).collect(),
                y_um: um(fit
                    .channels
                    .first()
                    .and_then(|c| c.get(sf..))
                    .unwrap_or(&[])),
                z_um: fit.channels.get(1).map(|c| um(c.get(sf..).unwrap_or(&[]))),
            },
            measured_lines: spec(&y.samples_m, fs),
            fitted_lines: spec(
                fit.channels.first().map(|c| &c[..]).unwrap_or(&[]),
                fit.fs_hz,
            ),
        })
    }
}

impl crate::plot::Figure for ComparisonFigure {
    fn draw<DB: plotters::prelude::DrawingBackend>(
        &self,
        root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        use crate::plot::msg;
        use plotters::prelude::*;
        root.fill(&WHITE).map_err(msg)?;
        let root = root.titled(&self.title, ("sans-serif", 18)).map_err(msg)?;
        let panels = root.split_evenly((3, 1));
        // Waveforms on a common time axis starting at 0.
        let shift = |t: &[f64]| {
            t.iter()
                .map(|x| x - t.first().copied().unwrap_or(0.0))
                .collect::<Vec<f64>>()
        };
        let (tm, tf) = (shift(&self.measured.t_s), shift(&self.fitted.t_s));
        let t_hi = tm
            .last()
            .copied()
            .unwrap_or(1.0)
            .min(tf.last().copied().unwrap_or(1.0))
            .max(1e-6);
        let all_y: Vec<f64> = self
            .measured
            .y_um
            .iter()
            .chain(&self.fitted.y_um)
            .copied()
            .collect();
        let (y0, y1) = crate::plot::bounds(&all_y);
        let mut ch = crate::plot::panel(&panels[0], 0.0..t_hi, y0..y1, "t (s)", "y (µm)")?;
        ch.draw_series(LineSeries::new(
            tm.iter()
                .copied()
                .zip(self.measured.y_um.iter().copied())
                .filter(|p| p.0 <= t_hi),
            BLUE,
        ))
        .map_err(msg)?
        .label("measured")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 14, y)], BLUE));
        ch.draw_series(LineSeries::new(
            tf.iter()
                .copied()
                .zip(self.fitted.y_um.iter().copied())
                .filter(|p| p.0 <= t_hi),
            RED,
        ))
        .map_err(msg)?
        .label("fitted simulation")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 14, y)], RED));
        ch.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(msg)?;
        let a_hi = self
            .measured_lines
            .iter()
            .chain(&self.fitted_lines)
            .filter(|p| p.0 <= 5.0)
            .map(|p| p.1)
            .fold(1e-9, f64::max)
            * 1.1;
        let mut ch =
            crate::plot::panel(&panels[1], 0.0..5.0, 0.0..a_hi, "order", "amplitude (µm)")?;
        for (spec, color, dx) in [
            (&self.measured_lines, BLUE, -0.01),
            (&self.fitted_lines, RED, 0.01),
        ] {
            ch.draw_series(
                spec.iter()
                    .filter(|p| p.0 <= 5.0)
                    .map(|&(o, a)| PathElement::new([(o + dx, 0.0), (o + dx, a)], color)),
            )
            .map_err(msg)?;
        }
        if let (Some(zm), Some(zf)) = (&self.measured.z_um, &self.fitted.z_um) {
            let all_z: Vec<f64> = zm.iter().chain(zf).copied().collect();
            let (z0, z1) = crate::plot::bounds(&all_z);
            let mut ch = crate::plot::panel(&panels[2], z0..z1, y0..y1, "z (µm)", "y (µm)")?;
            ch.draw_series(LineSeries::new(
                zm.iter().copied().zip(self.measured.y_um.iter().copied()),
                BLUE,
            ))
            .map_err(msg)?;
            ch.draw_series(LineSeries::new(
                zf.iter().copied().zip(self.fitted.y_um.iter().copied()),
                RED,
            ))
            .map_err(msg)?;
        }
        Ok(())
    }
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

#[cfg(test)]
mod tests {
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

    fn dir_with_labels(name: &str, rows: &[&str]) -> std::path::PathBuf {
        let dir =
            std::env::temp_dir().join(format!("rotordx-identify-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let text = format!("{HEADER}\n{}\n", rows.join("\n"));
        std::fs::write(dir.join("labels.csv"), text).unwrap();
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
        let ordered = read_targets(&dir_with_labels("ordered", &ROWS), &ids).unwrap();
        let shuffled = read_targets(
            &dir_with_labels("shuffled", &[ROWS[2], ROWS[0], ROWS[1]]),
            &ids,
        )
        .unwrap();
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
        let dir = dir_with_labels("missing", &ROWS[..2]);
        let ids: Vec<String> = ["a", "c"].iter().map(|s| s.to_string()).collect();
        let e = read_targets(&dir, &ids).unwrap_err().to_string();
        assert!(e.contains("labels.csv") && e.contains("`c`"), "{e}");

        let bad = "c,2,slight,true,P-1,0.1,2e7,0,10,1500,30,false,jeffcott";
        let dir = dir_with_labels("zero", &[ROWS[0], bad]);
        let e = read_targets(&dir, &ids).unwrap_err().to_string();
        assert!(
            e.contains("labels.csv:3:8:") && e.contains("delta1_m"),
            "{e}"
        );
    }
}
