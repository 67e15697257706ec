//! One small trait over every backend, and the serialisable fitted model.
//!
//! Every backend receives standardised features (see [`super::Scaler`]) and labels as
//! indices `0..n_classes`; every backend returns probabilities with one column per class
//! in label order, so a class absent from a training fold simply gets probability 0.
//!
//! | algorithm    | backend | probabilities |
//! | ---          | ---     | --- |
//! | `rf`         | smartcore: a bag of one-tree `RandomForestClassifier`s (bootstrap + √d features per tree, seed `seed + i`; unused node statistics zeroed) | vote fraction over the trees |
//! | `knn`        | smartcore `KNNClassifier`, k = 5, Euclidean, linear search | neighbour vote fraction |
//! | `tree`       | smartcore `DecisionTreeClassifier` (Gini), unused node statistics zeroed | one-hot (pure leaves) |
//! | `nb`         | smartcore `GaussianNB` (μ, σ², priors) | posterior, σ² + 10⁻⁹·max σ² (scikit-learn's smoothing) |
//! | `logistic`   | linfa-logistic `MultiLogisticRegression`, L2 α = 10⁻³ | softmax |
//! | `svm`        | linfa-svm, one-vs-all RBF `Svm<f64, Pr>`, ε = n_features, C = 1 | Platt outputs, normalised to sum 1 |
//! | `linfa-tree` | linfa-trees `DecisionTree` (Gini), HashMap-dependent fields reset | one-hot |
//! | `baseline`   | [`BaselineRule`] | one-hot |
//!
//! The random forest is a bag of one-tree forests rather than one smartcore forest because
//! smartcore 0.7 exposes neither the votes nor `predict_proba` for its forest. Ties in any
//! arg-max go to the lowest label index.

use super::{BaselineParams, BaselineRule, ClassifyError, Scaler};
use linfa::prelude::*;
use ndarray::{Array1, Array2, ArrayView2};
use serde::{Deserialize, Serialize};
use smartcore::algorithm::neighbour::KNNAlgorithmName;
use smartcore::ensemble::random_forest_classifier::{
    RandomForestClassifier, RandomForestClassifierParameters,
};
use smartcore::linalg::basic::matrix::DenseMatrix;
use smartcore::metrics::distance::euclidian::Euclidian;
use smartcore::naive_bayes::gaussian::{GaussianNB, GaussianNBParameters};
use smartcore::neighbors::knn_classifier::{KNNClassifier, KNNClassifierParameters};
use smartcore::tree::decision_tree_classifier::{
    DecisionTreeClassifier, DecisionTreeClassifierParameters,
};

type Mx = DenseMatrix<f64>;
type Lab = Vec<u32>;
type SmartForest = RandomForestClassifier<f64, u32, Mx, Lab>;
type SmartKnn = KNNClassifier<f64, u32, Mx, Lab, Euclidian<f64>>;
type SmartTree = DecisionTreeClassifier<f64, u32, Mx, Lab>;
type SmartNb = GaussianNB<f64, u32, Mx, Lab>;

/// Number of trees in the random forest.
pub const RF_TREES: u16 = 100;
/// Neighbours in k-NN.
pub const KNN_K: usize = 5;

/// The learning algorithms (CLI names in `Display`/`FromStr`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// smartcore random forest.
    Rf,
    /// smartcore k-nearest neighbours.
    Knn,
    /// smartcore decision tree.
    Tree,
    /// smartcore Gaussian naive Bayes.
    Nb,
    /// linfa multinomial logistic regression.
    Logistic,
    /// linfa one-vs-all RBF SVM.
    Svm,
    /// linfa decision tree.
    LinfaTree,
    /// The public looseness rule.
    Baseline,
    /// forust-ml gradient-boosted trees, ordinal (cumulative) severity.
    Gbt,
    /// forust-ml gradient-boosted trees, one booster per class.
    GbtOvr,
}

impl Algorithm {
    /// Every algorithm, in comparison-table order.
    pub const ALL: [Algorithm; 10] = [
        Algorithm::Rf,
        Algorithm::Knn,
        Algorithm::Tree,
        Algorithm::Nb,
        Algorithm::Logistic,
        Algorithm::Svm,
        Algorithm::LinfaTree,
        Algorithm::Baseline,
        Algorithm::Gbt,
        Algorithm::GbtOvr,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Rf => "rf",
            Algorithm::Knn => "knn",
            Algorithm::Tree => "tree",
            Algorithm::Nb => "nb",
            Algorithm::Logistic => "logistic",
            Algorithm::Svm => "svm",
            Algorithm::LinfaTree => "linfa-tree",
            Algorithm::Baseline => "baseline",
            Algorithm::Gbt => "gbt",
            Algorithm::GbtOvr => "gbt-ovr",
        }
    }
}

impl std::fmt::Display for Algorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Algorithm {
    type Err = ClassifyError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Algorithm::ALL
            .iter()
            .copied()
            .find(|a| a.name() == s)
            .ok_or_else(|| {
                ClassifyError::Params(format!(
                    "unknown algorithm `{s}` (expected one of {})",
                    Algorithm::ALL.map(|a| a.name()).join(", ")
                ))
            })
    }
}

/// What a fit may need besides the standardised table: names (for the baseline), the
/// scaler (to carry the baseline threshold into standardised units) and the seed.
#[derive(Debug, Clone, Copy)]
pub struct FitContext<'a> {
    /// Ordered feature names.
    pub feature_names: &'a [String],
    /// Class names (`n_classes = label_names.len()`).
    pub label_names: &'a [String],
    /// The training scaler.
    pub scaler: &'a Scaler,
    /// RNG seed.
    pub seed: u64,
    /// The baseline rule's parameters.
    pub baseline: &'a BaselineParams,
}

/// Our one small trait: fit on standardised features, predict probabilities and classes.
pub trait Classifier: Sized {
    /// Fit on a standardised table `x` with labels `y` (indices into `ctx.label_names`).
    fn fit(
        algorithm: Algorithm,
        x: ArrayView2<f64>,
        y: &[usize],
        ctx: &FitContext<'_>,
    ) -> Result<Self, ClassifyError>;

    /// Class probabilities, `n_rows × n_classes`, rows summing to 1.
    fn predict_proba(&self, x: ArrayView2<f64>) -> Result<Array2<f64>, ClassifyError>;

    /// Most probable class per row (ties to the lowest index).
    fn predict(&self, x: ArrayView2<f64>) -> Result<Vec<usize>, ClassifyError> {
        let p = self.predict_proba(x)?;
        Ok(p.rows().into_iter().map(|r| argmax(r.iter())).collect())
    }
}

/// A two-stage class decision on a P(loose) threshold τ, the alternative to the arg-max
/// that the detection study compares (`rotordx train` / `evaluate` tables):
/// ```text
/// P(loose) = 1 − P(tight);  class = tight                       if P(loose) < τ
///                                   argmax_{c ≠ tight} P(c)      otherwise
/// ```
/// Without a tight class (`tight = None`) it is the plain arg-max. The product keeps the
/// arg-max: on the pooled leave-one-family-out predictions it detects better than any τ
/// (balanced 0.832 vs 0.827 at τ = 0.6 and 0.826 at τ = 0.7, reports/detection), because a
/// loose share spread over three severities is itself a sign of doubt.
pub fn decide_at(p: &[f64], tight: Option<usize>, tau: f64) -> usize {
    let Some(t) = tight.filter(|&t| t < p.len()) else {
        return argmax(p.iter());
    };
    let loose: f64 = p
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != t)
        .map(|(_, v)| v)
        .sum();
    if loose.is_nan() || loose < tau {
        return t;
    }
    let mut best = if t == 0 { 1 } else { 0 };
    for (i, &v) in p.iter().enumerate() {
        if i != t && v > p[best] {
            best = i;
        }
    }
    best
}

/// Index of the largest value; ties go to the lowest index, NaN never wins.
pub fn argmax<'a>(v: impl Iterator<Item = &'a f64>) -> usize {
    let mut best = 0;
    let mut best_v = f64::NEG_INFINITY;
    for (i, &x) in v.enumerate() {
        if x > best_v {
            best_v = x;
            best = i;
        }
    }
    best
}

/// A linfa SVM per class (one-vs-all); `None` for a class absent from training.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct OneVsAllSvm {
    /// Per-class binary models, in label order.
    pub models: Vec<Option<linfa_svm::Svm<f64, Pr>>>,
}

/// Gaussian naive Bayes: smartcore's fitted model and the posterior computed from its
/// μ, σ² and priors.
#[derive(Debug, Serialize, Deserialize)]
pub struct NaiveBayes {
    /// smartcore's fit.
    pub model: SmartNb,
    /// Variance floor added to every σ² (10⁻⁹ · max σ²).
    pub var_smoothing: f64,
}

/// A fitted model of any backend (serialised in the artifact, tagged by algorithm).
#[derive(Debug, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FittedModel {
    /// Bag of one-tree smartcore forests.
    Rf {
        /// The trees.
        trees: Vec<SmartForest>,
        /// Number of classes.
        n_classes: usize,
    },
    /// smartcore k-NN.
    Knn {
        /// The model.
        model: SmartKnn,
        /// The sorted distinct training labels: smartcore's probability columns.
        classes: Vec<usize>,
        /// Number of classes.
        n_classes: usize,
    },
    /// smartcore decision tree.
    Tree {
        /// The model.
        model: SmartTree,
        /// Number of classes.
        n_classes: usize,
    },
    /// smartcore Gaussian naive Bayes.
    Nb {
        /// The model.
        model: NaiveBayes,
        /// Number of classes.
        n_classes: usize,
    },
    /// linfa multinomial logistic regression.
    Logistic {
        /// The model.
        model: linfa_logistic::MultiFittedLogisticRegression<f64, usize>,
        /// Number of classes.
        n_classes: usize,
    },
    /// linfa one-vs-all SVM.
    Svm {
        /// The per-class models.
        model: OneVsAllSvm,
        /// Number of classes.
        n_classes: usize,
    },
    /// linfa decision tree.
    LinfaTree {
        /// The model.
        model: linfa_trees::DecisionTree<f64, usize>,
        /// Number of classes.
        n_classes: usize,
    },
    /// The looseness rule.
    Baseline {
        /// The resolved rule.
        rule: BaselineRule,
    },
    /// Gradient-boosted trees (ordinal or one-vs-rest).
    Gbt {
        /// The compact ensemble.
        model: super::boost::GbtModel,
    },
}

fn backend(algorithm: Algorithm) -> impl Fn(String) -> ClassifyError {
    move |message| ClassifyError::Backend {
        algorithm: algorithm.name(),
        message,
        cause: None,
    }
}

/// The backend's own error as the cause (`context` says what failed, may be empty).
fn backend_cause(algorithm: Algorithm) -> impl Fn(&str, crate::error::Cause) -> ClassifyError {
    move |context, cause| ClassifyError::Backend {
        algorithm: algorithm.name(),
        message: context.to_string(),
        cause: Some(cause),
    }
}

fn to_dense(x: ArrayView2<f64>) -> Result<Mx, ClassifyError> {
    let (n, m) = x.dim();
    // Row-major copy; `DenseMatrix::new(.., column_major = false)` takes it as is.
    let values: Vec<f64> = x.iter().copied().collect();
    DenseMatrix::new(n, m, values, false).map_err(|e| ClassifyError::Backend {
        algorithm: "smartcore",
        message: String::new(),
        cause: Some(Box::new(e)),
    })
}

fn one_hot(classes: &[usize], n_classes: usize) -> Array2<f64> {
    let mut p = Array2::zeros((classes.len(), n_classes));
    for (i, &c) in classes.iter().enumerate() {
        if c < n_classes {
            p[(i, c)] = 1.0;
        }
    }
    p
}

impl FittedModel {
    /// The algorithm of this model.
    pub fn algorithm(&self) -> Algorithm {
        match self {
            FittedModel::Rf { .. } => Algorithm::Rf,
            FittedModel::Knn { .. } => Algorithm::Knn,
            FittedModel::Tree { .. } => Algorithm::Tree,
            FittedModel::Nb { .. } => Algorithm::Nb,
            FittedModel::Logistic { .. } => Algorithm::Logistic,
            FittedModel::Svm { .. } => Algorithm::Svm,
            FittedModel::LinfaTree { .. } => Algorithm::LinfaTree,
            FittedModel::Baseline { .. } => Algorithm::Baseline,
            FittedModel::Gbt { model } => match model.kind {
                super::boost::GbtKind::Ordinal => Algorithm::Gbt,
                super::boost::GbtKind::OneVsRest => Algorithm::GbtOvr,
            },
        }
    }

    /// Number of classes the probabilities have.
    pub fn n_classes(&self) -> usize {
        match self {
            FittedModel::Rf { n_classes, .. }
            | FittedModel::Knn { n_classes, .. }
            | FittedModel::Tree { n_classes, .. }
            | FittedModel::Nb { n_classes, .. }
            | FittedModel::Logistic { n_classes, .. }
            | FittedModel::Svm { n_classes, .. }
            | FittedModel::LinfaTree { n_classes, .. } => *n_classes,
            FittedModel::Baseline { rule } => rule.n_classes,
            FittedModel::Gbt { model } => model.n_classes,
        }
    }
}

impl Classifier for FittedModel {
    fn fit(
        algorithm: Algorithm,
        x: ArrayView2<f64>,
        y: &[usize],
        ctx: &FitContext<'_>,
    ) -> Result<Self, ClassifyError> {
        let n_classes = ctx.label_names.len();
        let err = backend(algorithm);
        if x.nrows() == 0 || x.nrows() != y.len() {
            return Err(err(format!(
                "cannot fit on {} rows with {} labels",
                x.nrows(),
                y.len()
            )));
        }
        let y32: Lab = y.iter().map(|&l| l as u32).collect();
        let cause = backend_cause(algorithm);
        let fe = |e: smartcore::error::Failed| cause("", Box::new(e));
        Ok(match algorithm {
            Algorithm::Rf => {
                let xd = to_dense(x)?;
                let mut trees = Vec::with_capacity(RF_TREES as usize);
                for i in 0..RF_TREES {
                    let params = RandomForestClassifierParameters::default()
                        .with_n_trees(1)
                        .with_seed(ctx.seed.wrapping_add(u64::from(i)));
                    let t = SmartForest::fit(&xd, &y32, params).map_err(fe)?;
                    trees.push(strip_tree_stats(&t).map_err(|e| cause("", Box::new(e)))?);
                }
                FittedModel::Rf { trees, n_classes }
            }
            Algorithm::Knn => {
                let xd = to_dense(x)?;
                let params = KNNClassifierParameters::default()
                    .with_k(KNN_K.min(x.nrows()))
                    .with_algorithm(KNNAlgorithmName::LinearSearch);
                let classes: Vec<usize> = y
                    .iter()
                    .copied()
                    .collect::<std::collections::BTreeSet<usize>>()
                    .into_iter()
                    .collect();
                FittedModel::Knn {
                    model: SmartKnn::fit(&xd, &y32, params).map_err(fe)?,
                    classes,
                    n_classes,
                }
            }
            Algorithm::Tree => {
                let xd = to_dense(x)?;
                let params = DecisionTreeClassifierParameters {
                    seed: Some(ctx.seed),
                    ..Default::default()
                };
                let t = SmartTree::fit(&xd, &y32, params).map_err(fe)?;
                FittedModel::Tree {
                    model: strip_tree_stats(&t).map_err(|e| cause("", Box::new(e)))?,
                    n_classes,
                }
            }
            Algorithm::Nb => {
                let xd = to_dense(x)?;
                let model = SmartNb::fit(&xd, &y32, GaussianNBParameters::default()).map_err(fe)?;
                let max_var = model
                    .var()
                    .iter()
                    .flatten()
                    .copied()
                    .filter(|v| v.is_finite())
                    .fold(0.0, f64::max);
                let var_smoothing = if max_var > 0.0 { 1e-9 * max_var } else { 1e-9 };
                FittedModel::Nb {
                    model: NaiveBayes {
                        model,
                        var_smoothing,
                    },
                    n_classes,
                }
            }
            Algorithm::Logistic => {
                let ds = linfa::Dataset::new(x.to_owned(), Array1::from(y.to_vec()));
                let model = linfa_logistic::MultiLogisticRegression::default()
                    .alpha(1e-3)
                    .max_iterations(200)
                    .fit(&ds)
                    .map_err(|e| cause("", Box::new(e)))?;
                FittedModel::Logistic { model, n_classes }
            }
            Algorithm::Svm => {
                let eps = x.ncols().max(1) as f64;
                let mut models = Vec::with_capacity(n_classes);
                for c in 0..n_classes {
                    let pos = y.iter().filter(|&&l| l == c).count();
                    if pos == 0 || pos == y.len() {
                        models.push(None);
                        continue;
                    }
                    let targets = Array1::from_iter(y.iter().map(|&l| l == c));
                    let ds = linfa::Dataset::new(x.to_owned(), targets);
                    let m = linfa_svm::Svm::<f64, Pr>::params()
                        .gaussian_kernel(eps)
                        .fit(&ds)
                        .map_err(|e| cause(&format!("class {c}"), Box::new(e)))?;
                    models.push(Some(m));
                }
                FittedModel::Svm {
                    model: OneVsAllSvm { models },
                    n_classes,
                }
            }
            Algorithm::LinfaTree => {
                let ds = linfa::Dataset::new(x.to_owned(), Array1::from(y.to_vec()));
                let model = linfa_trees::DecisionTree::params()
                    .fit(&ds)
                    .map_err(|e| cause("", Box::new(e)))?;
                FittedModel::LinfaTree {
                    model: canonical_linfa_tree(&model).map_err(|e| cause("", Box::new(e)))?,
                    n_classes,
                }
            }
            Algorithm::Baseline => FittedModel::Baseline {
                rule: BaselineRule::new(
                    ctx.baseline,
                    ctx.feature_names,
                    ctx.label_names,
                    ctx.scaler,
                )?,
            },
            Algorithm::Gbt | Algorithm::GbtOvr => {
                let kind = if algorithm == Algorithm::Gbt {
                    super::boost::GbtKind::Ordinal
                } else {
                    super::boost::GbtKind::OneVsRest
                };
                FittedModel::Gbt {
                    model: super::boost::GbtModel::fit(
                        kind,
                        x,
                        y,
                        n_classes,
                        &super::boost::GbtParams::default(),
                        ctx.seed,
                    )
                    .map_err(|e| cause("", Box::new(e)))?,
                }
            }
        })
    }

    fn predict_proba(&self, x: ArrayView2<f64>) -> Result<Array2<f64>, ClassifyError> {
        let algorithm = self.algorithm();
        let err = backend(algorithm);
        let cause = backend_cause(algorithm);
        let fe = |e: smartcore::error::Failed| cause("", Box::new(e));
        let n = x.nrows();
        let k = self.n_classes();
        if n == 0 {
            return Ok(Array2::zeros((0, k)));
        }
        let to_idx = |v: Lab| v.into_iter().map(|c| c as usize).collect::<Vec<usize>>();
        Ok(match self {
            FittedModel::Rf { trees, n_classes } => {
                let xd = to_dense(x)?;
                let mut p = Array2::zeros((n, *n_classes));
                for t in trees {
                    for (i, c) in t.predict(&xd).map_err(fe)?.into_iter().enumerate() {
                        if (c as usize) < *n_classes {
                            p[(i, c as usize)] += 1.0;
                        }
                    }
                }
                p /= trees.len().max(1) as f64;
                p
            }
            FittedModel::Knn {
                model,
                classes,
                n_classes,
            } => {
                // smartcore's columns are its sorted training classes; map them back.
                let xd = to_dense(x)?;
                let raw = model.predict_proba(&xd).map_err(fe)?;
                let mut p = Array2::zeros((n, *n_classes));
                for (i, row) in raw.iter().enumerate() {
                    for (j, &v) in row.iter().enumerate() {
                        if let Some(&c) = classes.get(j) {
                            if c < *n_classes {
                                p[(i, c)] = v;
                            }
                        }
                    }
                }
                p
            }
            FittedModel::Tree { model, n_classes } => {
                let xd = to_dense(x)?;
                one_hot(&to_idx(model.predict(&xd).map_err(fe)?), *n_classes)
            }
            FittedModel::Nb { model, n_classes } => {
                nb_posterior(model, x, *n_classes).map_err(&err)?
            }
            FittedModel::Logistic { model, n_classes } => {
                let raw = model.predict_probabilities(&x);
                let mut p = Array2::zeros((n, *n_classes));
                for (j, &c) in model.classes().iter().enumerate() {
                    if c < *n_classes {
                        p.column_mut(c).assign(&raw.column(j));
                    }
                }
                p
            }
            FittedModel::Svm { model, n_classes } => {
                let mut p = Array2::zeros((n, *n_classes));
                for (c, m) in model.models.iter().enumerate().take(*n_classes) {
                    if let Some(m) = m {
                        for (i, row) in x.rows().into_iter().enumerate() {
                            let pr: Pr = m.predict(row);
                            p[(i, c)] = f64::from(*pr);
                        }
                    }
                }
                normalise_rows(&mut p);
                p
            }
            FittedModel::LinfaTree { model, n_classes } => {
                let pred: Array1<usize> = model.predict(&x);
                one_hot(&pred.to_vec(), *n_classes)
            }
            FittedModel::Baseline { rule } => {
                let classes: Vec<usize> = x
                    .rows()
                    .into_iter()
                    .map(|r| rule.classify_row(&r.to_vec()))
                    .collect();
                one_hot(&classes, rule.n_classes)
            }
            FittedModel::Gbt { model } => {
                let mut p = Array2::zeros((n, k));
                let mut row = Vec::with_capacity(x.ncols());
                for (i, r) in x.rows().into_iter().enumerate() {
                    row.clear();
                    row.extend(r.iter().copied());
                    for (j, v) in model.probabilities(&row).into_iter().enumerate() {
                        p[(i, j)] = v;
                    }
                }
                p
            }
        })
    }
}

/// smartcore tree nodes carry training statistics (`impurity`, `split_score`,
/// `n_node_samples`) that prediction never reads; zeroing them shrinks a forest's JSON by
/// about a third and its gzip by more. Works on any serialisable value holding `nodes`.
fn strip_tree_stats<T: Serialize + serde::de::DeserializeOwned>(
    model: &T,
) -> Result<T, serde_json::Error> {
    fn walk(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                if let Some(serde_json::Value::Array(nodes)) = m.get_mut("nodes") {
                    for n in nodes.iter_mut().filter_map(|n| n.as_object_mut()) {
                        for key in ["impurity", "split_score"] {
                            if n.contains_key(key) {
                                n.insert(key.into(), serde_json::json!(0.0));
                            }
                        }
                        if n.contains_key("n_node_samples") {
                            n.insert("n_node_samples".into(), serde_json::json!(0));
                        }
                    }
                }
                m.values_mut().for_each(walk);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(walk),
            _ => {}
        }
    }
    let mut v = serde_json::to_value(model)?;
    walk(&mut v);
    serde_json::from_value(v)
}

/// linfa-trees keeps class frequencies in a `HashMap`: the modal class of an internal
/// node with tied counts, and the float sums behind `impurity_decrease`, vary from run to
/// run. Neither affects a prediction (only leaves predict), so both are reset (internal
/// prediction 0, impurity decrease 0) to make the artifact bytes reproducible. What stays
/// possible: a split chosen differently when two candidate scores tie to the last bit.
fn canonical_linfa_tree(
    model: &linfa_trees::DecisionTree<f64, usize>,
) -> Result<linfa_trees::DecisionTree<f64, usize>, serde_json::Error> {
    fn walk(node: &mut serde_json::Value) {
        let Some(obj) = node.as_object_mut() else {
            return;
        };
        obj.insert("impurity_decrease".into(), serde_json::json!(0.0));
        if obj.get("leaf_node") == Some(&serde_json::Value::Bool(false)) {
            obj.insert("prediction".into(), serde_json::json!(0));
        }
        for child in ["left_child", "right_child"] {
            if let Some(c) = obj.get_mut(child) {
                walk(c);
            }
        }
    }
    let mut v = serde_json::to_value(model)?;
    if let Some(root) = v.get_mut("root_node") {
        walk(root);
    }
    serde_json::from_value(v)
}

fn normalise_rows(p: &mut Array2<f64>) {
    let k = p.ncols();
    for mut row in p.rows_mut() {
        let s: f64 = row.sum();
        if s > 0.0 && s.is_finite() {
            row /= s;
        } else if k > 0 {
            row.fill(1.0 / k as f64);
        }
    }
}

/// `log P(c|x) ∝ log π_c − ½ Σ_j [ln(2π σ²_cj) + (x_j − μ_cj)²/σ²_cj]`, normalised by
/// log-sum-exp. A model whose priors, means or variances do not cover every class and
/// feature (a damaged artifact) is an error, not a panic.
fn nb_posterior(
    nb: &NaiveBayes,
    x: ArrayView2<f64>,
    n_classes: usize,
) -> Result<Array2<f64>, String> {
    let m = &nb.model;
    // smartcore's accessors unwrap its private `Option` of fitted state, which a damaged
    // file (a misspelt or missing key) leaves `None`; its serialised form shows which.
    let fitted = serde_json::to_value(m)
        .ok()
        .and_then(|v| v.get("inner").map(|i| !i.is_null()))
        .unwrap_or(false);
    if !fitted {
        return Err("naive Bayes model has no fitted state".into());
    }
    let classes = m.classes();
    let k = classes.len();
    let d = x.ncols();
    if m.class_priors().len() != k
        || m.var().len() != k
        || m.theta().len() != k
        || m.var().iter().chain(m.theta()).any(|v| v.len() != d)
    {
        return Err(format!(
            "naive Bayes tables do not match {k} classes × {d} features"
        ));
    }
    let mut p = Array2::zeros((x.nrows(), n_classes));
    let mut logp = vec![0.0; classes.len()];
    for (i, row) in x.rows().into_iter().enumerate() {
        for (ci, lp) in logp.iter_mut().enumerate() {
            let mut s = m.class_priors()[ci].max(f64::MIN_POSITIVE).ln();
            for (j, &v) in row.iter().enumerate() {
                let var = m.var()[ci][j] + nb.var_smoothing;
                let d = v - m.theta()[ci][j];
                s -= 0.5 * ((2.0 * std::f64::consts::PI * var).ln() + d * d / var);
            }
            *lp = s;
        }
        let mx = logp.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let z: f64 = logp.iter().map(|l| (l - mx).exp()).sum();
        for (&c, &l) in classes.iter().zip(&logp) {
            if let Some(slot) = p.get_mut((i, c as usize)) {
                *slot = (l - mx).exp() / z;
            }
        }
    }
    Ok(p)
}
