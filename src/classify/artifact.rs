//! The model artifact: one versioned, checksummed JSON file that loads anywhere.
//!
//! ## Checksum
//! ```text
//! canonical = serde_json compact bytes of the artifact as a JSON value without the
//!             "checksum" key (object keys sorted, as serde_json's default map is a
//!             BTreeMap; floats printed shortest-round-trip and parsed exactly with the
//!             `float_roundtrip` feature)
//! checksum  = "sha256:" + hex(SHA-256(canonical))
//! file      = compact JSON of the same value with "checksum" added, plus "\n"
//! ```
//! Loading re-derives `canonical` from the parsed file, so any edit of any value (or an
//! added/removed key) fails the check. The same data and seed give identical bytes: no
//! timing, host or path is stored, and every container is ordered.
//!
//! ## Compression
//! A path ending in `.gz` is written gzip-compressed (level 9, no file name, mtime 0, so
//! still byte-reproducible); `from_bytes` recognises the gzip magic `1f 8b` and inflates
//! first (at most [`MAX_ARTIFACT_BYTES`]). The checksum is over the uncompressed JSON.
//!
//! ## Compact binary form (`.rdxm`)
//! ```text
//! file = "RDXMODL\x01" ‖ payload ‖ SHA-256(payload)      (32 raw bytes at the end)
//! payload = postcard encoding of the artifact, "checksum" (of the JSON form) included
//! ```
//! Loading checks the magic and the trailing digest, then decodes: no JSON, no
//! canonicalisation, so a 0.5 MB boosted model loads in about a millisecond. The JSON
//! form stays available for inspection (`rotordx train --out model.json`), and both
//! forms carry the same `checksum`.

// File and option data reach this module: no panicking shortcuts (RELIABILITY.md).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use super::{
    models::FittedModel, sha256_tagged, Algorithm, Classifier, ClassifyError, CvSummary, Scaler,
};
use ndarray::Array2;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Largest uncompressed artifact `from_bytes` accepts (256 MiB).
pub const MAX_ARTIFACT_BYTES: u64 = 256 << 20;

/// Current artifact format; `load` refuses any other.
pub const ARTIFACT_FORMAT_VERSION: u32 = 1;

/// Where a model came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// `CARGO_PKG_VERSION` of the rotordx that trained it.
    pub rotordx_version: String,
    /// `manifest_checksum` of the training dataset.
    pub dataset_manifest_checksum: String,
    /// RNG seed of the training run.
    pub seed: u64,
    /// Signals the final model was fitted on.
    pub n_train: u64,
    /// Distinct groups the final model was fitted on.
    pub n_groups: u64,
    /// Grouped cross-validation summary of this algorithm on the training dataset.
    pub cv: Option<CvSummary>,
}

/// A fitted model with everything needed to use it on a new signal.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelArtifact {
    /// [`ARTIFACT_FORMAT_VERSION`].
    pub format_version: u32,
    /// The algorithm.
    pub algorithm: Algorithm,
    /// Feature-set version of the extractor the model expects.
    pub feature_set_version: u32,
    /// The ordered feature names the model expects.
    pub feature_names: Vec<String>,
    /// Class names, probability column order.
    pub label_names: Vec<String>,
    /// Standardisation fitted on the training data.
    pub scaler: Scaler,
    /// The fitted model.
    pub model: FittedModel,
    /// Provenance.
    pub provenance: Provenance,
    /// `sha256:<hex>` over the canonical JSON of everything else (module docs).
    #[serde(default)]
    pub checksum: String,
}

/// The prediction for one signal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    /// The most probable class.
    pub class: String,
    /// `(class, probability)` for every class, label order.
    pub probabilities: Vec<(String, f64)>,
}

/// How a feature list differs from the one a model expects.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", self.describe())]
pub struct FeatureMismatch {
    /// Expected by the model but not given.
    pub missing: Vec<String>,
    /// Given but not expected.
    pub extra: Vec<String>,
    /// Present on both sides at different positions: `(name, expected, given)`, 0-based.
    pub reordered: Vec<(String, usize, usize)>,
}

impl FeatureMismatch {
    fn describe(&self) -> String {
        let mut parts = Vec::new();
        if !self.missing.is_empty() {
            parts.push(format!("missing: {}", self.missing.join(", ")));
        }
        if !self.extra.is_empty() {
            parts.push(format!("extra: {}", self.extra.join(", ")));
        }
        if !self.reordered.is_empty() {
            let r: Vec<String> = self
                .reordered
                .iter()
                .map(|(n, e, g)| format!("{n} (expected at {e}, given at {g})"))
                .collect();
            parts.push(format!("reordered: {}", r.join(", ")));
        }
        format!(
            "feature names differ from the model's: {}",
            parts.join("; ")
        )
    }
}

fn art_err(origin: &str, message: impl Into<String>) -> ClassifyError {
    ClassifyError::Artifact {
        origin: origin.to_string(),
        message: message.into(),
        cause: None,
    }
}

/// [`art_err`] keeping the underlying error as the source.
fn art_cause(origin: &str, message: &str, cause: impl Into<crate::error::Cause>) -> ClassifyError {
    ClassifyError::Artifact {
        origin: origin.to_string(),
        message: message.to_string(),
        cause: Some(cause.into()),
    }
}

fn canonical(value: &serde_json::Value, origin: &str) -> Result<Vec<u8>, ClassifyError> {
    serde_json::to_vec(value).map_err(|e| art_cause(origin, "cannot serialise", e))
}

/// Magic bytes of the binary form.
const BINARY_MAGIC: &[u8; 8] = b"RDXMODL\x01";

/// Gunzip `bytes` if they are gzip (bounded by [`MAX_ARTIFACT_BYTES`]); `None` for plain JSON.
fn inflate(bytes: &[u8], origin: &str) -> Result<Option<Vec<u8>>, ClassifyError> {
    if !bytes.starts_with(&[0x1f, 0x8b]) {
        return Ok(None);
    }
    use std::io::Read;
    let mut out = Vec::new();
    flate2::read::GzDecoder::new(bytes)
        .take(MAX_ARTIFACT_BYTES + 1)
        .read_to_end(&mut out)
        .map_err(|e| art_cause(origin, "bad gzip data", e))?;
    if out.len() as u64 > MAX_ARTIFACT_BYTES {
        return Err(art_err(
            origin,
            format!("inflates to more than {MAX_ARTIFACT_BYTES} bytes"),
        ));
    }
    Ok(Some(out))
}

impl ModelArtifact {
    /// Assemble an artifact and compute its checksum.
    pub fn new(
        feature_set_version: u32,
        feature_names: Vec<String>,
        label_names: Vec<String>,
        scaler: Scaler,
        model: FittedModel,
        provenance: Provenance,
    ) -> Result<Self, ClassifyError> {
        let mut a = ModelArtifact {
            format_version: ARTIFACT_FORMAT_VERSION,
            algorithm: model.algorithm(),
            feature_set_version,
            feature_names,
            label_names,
            scaler,
            model,
            provenance,
            checksum: String::new(),
        };
        a.checksum = sha256_tagged(&canonical(&a.value_without_checksum()?, "<memory>")?);
        Ok(a)
    }

    fn value_without_checksum(&self) -> Result<serde_json::Value, ClassifyError> {
        let mut v =
            serde_json::to_value(self).map_err(|e| art_cause("<memory>", "cannot serialise", e))?;
        if let Some(m) = v.as_object_mut() {
            m.remove("checksum");
        }
        Ok(v)
    }

    /// The file bytes (compact JSON, sorted keys, trailing newline).
    pub fn to_bytes(&self) -> Result<Vec<u8>, ClassifyError> {
        let mut v = self.value_without_checksum()?;
        let sum = sha256_tagged(&canonical(&v, "<memory>")?);
        if let Some(m) = v.as_object_mut() {
            m.insert("checksum".into(), serde_json::Value::String(sum));
        }
        let mut bytes = canonical(&v, "<memory>")?;
        bytes.push(b'\n');
        Ok(bytes)
    }

    /// The compact binary form (module docs).
    pub fn to_binary(&self) -> Result<Vec<u8>, ClassifyError> {
        use sha2::{Digest, Sha256};
        let payload =
            postcard::to_stdvec(self).map_err(|e| art_cause("<memory>", "cannot encode", e))?;
        let mut out = Vec::with_capacity(BINARY_MAGIC.len() + payload.len() + 32);
        out.extend_from_slice(BINARY_MAGIC);
        out.extend_from_slice(&payload);
        out.extend_from_slice(&Sha256::digest(&payload));
        Ok(out)
    }

    /// Decode and verify the binary form (magic, digest, format version, shapes, smoke
    /// prediction).
    pub fn from_binary(bytes: &[u8], origin: &str) -> Result<Self, ClassifyError> {
        use sha2::{Digest, Sha256};
        let body = bytes
            .strip_prefix(BINARY_MAGIC.as_slice())
            .ok_or_else(|| art_err(origin, "not a rotordx binary model"))?;
        if body.len() < 32 {
            return Err(art_err(origin, "truncated binary model"));
        }
        let (payload, digest) = body.split_at(body.len() - 32);
        if Sha256::digest(payload).as_slice() != digest {
            return Err(art_err(
                origin,
                "digest mismatch: the file was modified or damaged",
            ));
        }
        let a: ModelArtifact = postcard::from_bytes(payload)
            .map_err(|e| art_cause(origin, "unexpected content", e))?;
        a.validate(origin)?;
        Ok(a)
    }

    /// Write the artifact atomically: binary if `path` ends in `.rdxm`, gzip-compressed
    /// JSON if it ends in `.gz`, JSON otherwise.
    pub fn save(&self, path: &Path) -> Result<(), ClassifyError> {
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("rdxm"))
        {
            return Ok(crate::io::write_atomic(path, &self.to_binary()?)?);
        }
        let bytes = self.to_bytes()?;
        let gz = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("gz"));
        if gz {
            use std::io::Write;
            let mut enc = flate2::GzBuilder::new()
                .mtime(0)
                .write(Vec::new(), flate2::Compression::best());
            let packed = enc
                .write_all(&bytes)
                .and_then(|_| enc.finish())
                .map_err(|source| crate::io::WriteError {
                    path: path.display().to_string(),
                    source,
                })?;
            Ok(crate::io::write_atomic(path, &packed)?)
        } else {
            Ok(crate::io::write_atomic(path, &bytes)?)
        }
    }

    /// Read and verify an artifact file.
    pub fn load(path: &Path) -> Result<Self, ClassifyError> {
        let bytes = std::fs::read(path).map_err(|source| ClassifyError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }

    /// Parse and verify artifact bytes: JSON, format version, checksum, shapes, and one
    /// smoke prediction (so a model that would fail at `predict` fails here instead).
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Self, ClassifyError> {
        if bytes.starts_with(BINARY_MAGIC) {
            return Self::from_binary(bytes, origin);
        }
        let inflated = inflate(bytes, origin)?;
        let bytes = inflated.as_deref().unwrap_or(bytes);
        let mut v: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| {
            let at = format!("not valid JSON at line {}, column {}", e.line(), e.column());
            art_cause(origin, &at, e)
        })?;
        let Some(obj) = v.as_object_mut() else {
            return Err(art_err(origin, "not a JSON object"));
        };
        match obj.get("format_version").and_then(|f| f.as_u64()) {
            Some(f) if f == u64::from(ARTIFACT_FORMAT_VERSION) => {}
            Some(f) => {
                return Err(art_err(
                    origin,
                    format!(
                        "format_version {f} is not supported (this rotordx reads {ARTIFACT_FORMAT_VERSION})"
                    ),
                ))
            }
            None => return Err(art_err(origin, "missing format_version")),
        }
        let stated = match obj.remove("checksum") {
            Some(serde_json::Value::String(s)) => s,
            _ => return Err(art_err(origin, "missing checksum")),
        };
        let actual = sha256_tagged(&canonical(&v, origin)?);
        if actual != stated {
            return Err(art_err(
                origin,
                format!("checksum mismatch: file says {stated}, content hashes to {actual} (the file was modified or damaged)"),
            ));
        }
        let mut a: ModelArtifact =
            serde_json::from_value(v).map_err(|e| art_cause(origin, "unexpected content", e))?;
        a.checksum = stated;
        a.validate(origin)?;
        Ok(a)
    }

    /// Parse artifact bytes whose checksum was verified when they were built in (the
    /// embedded default model; `tests/diagnose.rs` checks it with [`Self::from_bytes`]).
    /// Skips the canonical re-serialisation of the checksum (≈4× the parse time) but still
    /// checks the format version, the shapes and a smoke prediction.
    pub fn from_trusted_bytes(bytes: &[u8], origin: &str) -> Result<Self, ClassifyError> {
        if bytes.starts_with(BINARY_MAGIC) {
            return Self::from_binary(bytes, origin);
        }
        let inflated = inflate(bytes, origin)?;
        let bytes = inflated.as_deref().unwrap_or(bytes);
        let a: ModelArtifact = serde_json::from_slice(bytes)
            .map_err(|e| art_cause(origin, "unexpected content", e))?;
        a.validate(origin)?;
        Ok(a)
    }

    /// The same artifact with its model replaced by `f(model)`, checksum recomputed.
    pub fn map_model(
        self,
        f: impl FnOnce(FittedModel) -> FittedModel,
    ) -> Result<Self, ClassifyError> {
        ModelArtifact::new(
            self.feature_set_version,
            self.feature_names,
            self.label_names,
            self.scaler,
            f(self.model),
            self.provenance,
        )
    }

    fn validate(&self, origin: &str) -> Result<(), ClassifyError> {
        if self.format_version != ARTIFACT_FORMAT_VERSION {
            return Err(art_err(
                origin,
                format!("format_version {} is not supported", self.format_version),
            ));
        }
        let m = self.feature_names.len();
        if self.scaler.len() != m || self.scaler.std.len() != m {
            return Err(art_err(
                origin,
                format!("scaler has {} features, the model {m}", self.scaler.len()),
            ));
        }
        if self.model.n_classes() != self.label_names.len() || self.label_names.is_empty() {
            return Err(art_err(
                origin,
                format!(
                    "model has {} classes, the label list {}",
                    self.model.n_classes(),
                    self.label_names.len()
                ),
            ));
        }
        if self.model.algorithm() != self.algorithm {
            return Err(art_err(
                origin,
                format!(
                    "algorithm `{}` but the model is `{}`",
                    self.algorithm,
                    self.model.algorithm()
                ),
            ));
        }
        if let FittedModel::Gbt { model } = &self.model {
            model
                .check(m)
                .map_err(|e| art_cause(origin, "boosted trees", e))?;
        }
        let zero = Array2::<f64>::zeros((1, m));
        let smoke = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            self.model.predict_proba(zero.view())
        }));
        match smoke {
            Ok(Ok(p)) if p.dim() == (1, self.label_names.len()) => Ok(()),
            Ok(Ok(p)) => Err(art_err(
                origin,
                format!("model returns {} probabilities", p.ncols()),
            )),
            Ok(Err(e)) => Err(art_cause(origin, "model cannot predict", e)),
            Err(_) => Err(art_err(
                origin,
                "model panics on prediction (damaged content)",
            )),
        }
    }

    /// Check that `names` (the running feature extractor's) equal the model's, in order.
    pub fn check_features(&self, names: &[&str]) -> Result<(), FeatureMismatch> {
        let expected: Vec<&str> = self.feature_names.iter().map(|s| s.as_str()).collect();
        if expected == names {
            return Ok(());
        }
        let pos = |list: &[&str], n: &str| list.iter().position(|x| *x == n);
        let missing = expected
            .iter()
            .filter(|n| pos(names, n).is_none())
            .map(|s| s.to_string())
            .collect();
        let extra = names
            .iter()
            .filter(|n| pos(&expected, n).is_none())
            .map(|s| s.to_string())
            .collect();
        let reordered = expected
            .iter()
            .enumerate()
            .filter_map(|(i, n)| match pos(names, n) {
                Some(j) if j != i => Some((n.to_string(), i, j)),
                _ => None,
            })
            .collect();
        Err(FeatureMismatch {
            missing,
            extra,
            reordered,
        })
    }

    /// Class probabilities of every row of `data`, reading the model's own feature
    /// columns by name (a dataset may hold more features than the model uses).
    pub fn predict_dataset(&self, data: &super::Dataset) -> Result<Array2<f64>, ClassifyError> {
        self.predict_proba(data.select_features(&self.feature_names)?.features.view())
    }

    /// Index of the `tight` class among the labels (0 when absent).
    pub fn tight_index(&self) -> usize {
        self.label_names
            .iter()
            .position(|l| l == "tight")
            .unwrap_or(0)
    }

    /// Probabilities for a table of raw (unscaled) features in the model's column order.
    pub fn predict_proba(
        &self,
        features: ndarray::ArrayView2<f64>,
    ) -> Result<Array2<f64>, ClassifyError> {
        if features.ncols() != self.feature_names.len() {
            return Err(ClassifyError::Params(format!(
                "{} feature columns given, the model expects {}",
                features.ncols(),
                self.feature_names.len()
            )));
        }
        let z = self.scaler.transform(features);
        self.model.predict_proba(z.view())
    }

    /// Classify one signal from its raw feature vector (model order, NaN = absent).
    pub fn predict(&self, features: &[f64]) -> Result<Prediction, ClassifyError> {
        if features.len() != self.feature_names.len() {
            return Err(ClassifyError::Params(format!(
                "{} features given, the model expects {} ({})",
                features.len(),
                self.feature_names.len(),
                self.feature_names.join(", ")
            )));
        }
        let z = Array2::from_shape_vec((1, features.len()), self.scaler.transform_row(features))
            .map_err(|e| ClassifyError::Params(e.to_string()))?;
        let p = self.model.predict_proba(z.view())?;
        let row = p.row(0);
        let best = super::models::argmax(row.iter());
        Ok(Prediction {
            class: self.label_names.get(best).cloned().unwrap_or_default(),
            probabilities: self
                .label_names
                .iter()
                .cloned()
                .zip(row.iter().copied())
                .collect(),
        })
    }
}
