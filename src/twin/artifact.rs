//! The twin artifact: a severity model with its reference ranges and what it was fitted on.
//!
//! ```text
//! file    = "RDXTWIN\x01" ‖ payload ‖ SHA-256(payload)        (32 raw bytes at the end)
//! payload = postcard(TwinFile { format_version, fitted_on, holdout, ranges, model })
//! model   = the severity model's own binary form (`ModelArtifact::to_binary`, "RDXMODL\x01"
//!           ‖ postcard ‖ SHA-256), verified again by `ModelArtifact::from_binary` on load
//! ```
//! [`load_model`] reads a twin or any plain model artifact (`.rdxm`, `.json`, `.json.gz`),
//! so `diagnose --model` and `evaluate --model` take either.

#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use super::TwinError;
use crate::classify::ModelArtifact;
use crate::diagnose::ReferenceRanges;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Magic bytes of a twin artifact.
pub const TWIN_MAGIC: &[u8; 8] = b"RDXTWIN\x01";

/// Current twin format; `load` refuses any other.
pub const TWIN_FORMAT_VERSION: u32 = 1;

/// What a twin was fitted on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedOn {
    /// Rotor file name (no directory).
    pub rotor_file: String,
    /// `sha256:<hex>` of the rotor file's bytes.
    pub rotor_sha256: String,
    /// The rotor's `name`.
    pub rotor_name: String,
    /// Speeds generated (rev/min).
    pub rpm_range: (f64, f64),
    /// k_b of the loose pedestal generated (N/m).
    pub kb_range_n_m: (f64, f64),
    /// Signals generated.
    pub signals: u64,
    /// Master seed.
    pub seed: u64,
    /// `sha256:<hex>` of the effective generation spec (TOML).
    pub spec_sha256: String,
    /// The calibration, for a twin calibrated on a tight record (one line per value).
    pub calibrated: Option<Vec<String>>,
    /// rotordx version that built it.
    pub rotordx_version: String,
}

/// The grouped hold-out of the twin's own machines (20 % of the simulated machines).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HoldoutSummary {
    /// Signals held out.
    pub signals: u64,
    /// 4-class balanced accuracy.
    pub balanced_accuracy: f64,
    /// Loose-vs-tight balanced accuracy (model alone).
    pub loose_balanced_accuracy: f64,
    /// Tight signals called loose (model alone).
    pub false_alarm_rate: f64,
    /// Expected calibration error.
    pub ece: f64,
}

/// The on-disk payload.
#[derive(Serialize, Deserialize)]
struct TwinFile {
    format_version: u32,
    fitted_on: FittedOn,
    holdout: HoldoutSummary,
    ranges: ReferenceRanges,
    model: Vec<u8>,
}

/// A twin: the severity model and what it carries ([`TwinInfo`]).
#[derive(Debug)]
pub struct TwinArtifact {
    /// The severity model.
    pub model: ModelArtifact,
    /// Ranges, provenance, hold-out.
    pub info: TwinInfo,
}

/// What a twin carries beside its model.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinInfo {
    /// Reference ranges of the twin's generated signals (what `diagnose` checks against).
    pub ranges: ReferenceRanges,
    /// What it was fitted on.
    pub fitted_on: FittedOn,
    /// Its grouped hold-out.
    pub holdout: HoldoutSummary,
}

fn art_err(path: &str, message: impl Into<String>) -> TwinError {
    TwinError::Artifact {
        path: path.to_string(),
        message: message.into(),
        cause: None,
    }
}

/// [`art_err`] keeping the decoder's error as the source.
fn art_cause(path: &str, message: &str, cause: postcard::Error) -> TwinError {
    TwinError::Artifact {
        path: path.to_string(),
        message: message.to_string(),
        cause: Some(Box::new(cause)),
    }
}

impl TwinArtifact {
    /// Assemble a twin artifact.
    pub fn new(
        model: ModelArtifact,
        ranges: ReferenceRanges,
        fitted_on: FittedOn,
        holdout: HoldoutSummary,
    ) -> Result<Self, TwinError> {
        Ok(Self {
            model,
            info: TwinInfo {
                ranges,
                fitted_on,
                holdout,
            },
        })
    }

    /// The file bytes (module docs).
    pub fn to_bytes(&self) -> Result<Vec<u8>, TwinError> {
        use sha2::{Digest, Sha256};
        let file = TwinFile {
            format_version: TWIN_FORMAT_VERSION,
            fitted_on: self.info.fitted_on.clone(),
            holdout: self.info.holdout,
            ranges: self.info.ranges.clone(),
            model: self.model.to_binary()?,
        };
        let payload =
            postcard::to_stdvec(&file).map_err(|e| art_cause("<memory>", "cannot encode", e))?;
        let mut out = Vec::with_capacity(TWIN_MAGIC.len() + payload.len() + 32);
        out.extend_from_slice(TWIN_MAGIC);
        out.extend_from_slice(&payload);
        out.extend_from_slice(&Sha256::digest(&payload));
        Ok(out)
    }

    /// Decode and verify (magic, digest, format version, the embedded model's own checks).
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Self, TwinError> {
        use sha2::{Digest, Sha256};
        let body = bytes
            .strip_prefix(TWIN_MAGIC.as_slice())
            .ok_or_else(|| art_err(origin, "not a rotordx twin"))?;
        if body.len() < 32 {
            return Err(art_err(origin, "truncated twin"));
        }
        let (payload, digest) = body.split_at(body.len() - 32);
        if Sha256::digest(payload).as_slice() != digest {
            return Err(art_err(
                origin,
                "digest mismatch: the file was modified or damaged",
            ));
        }
        let f: TwinFile = postcard::from_bytes(payload)
            .map_err(|e| art_cause(origin, "unexpected content", e))?;
        if f.format_version != TWIN_FORMAT_VERSION {
            return Err(art_err(
                origin,
                format!(
                    "format_version {} is not supported (this rotordx reads {TWIN_FORMAT_VERSION})",
                    f.format_version
                ),
            ));
        }
        let model = ModelArtifact::from_binary(&f.model, origin)?;
        if f.ranges.feature_set_version != model.feature_set_version {
            return Err(art_err(
                origin,
                format!(
                    "ranges of feature set {} beside a model of feature set {}",
                    f.ranges.feature_set_version, model.feature_set_version
                ),
            ));
        }
        Ok(Self {
            model,
            info: TwinInfo {
                ranges: f.ranges,
                fitted_on: f.fitted_on,
                holdout: f.holdout,
            },
        })
    }

    /// Write atomically ([`crate::io::write_atomic`]): a reader sees the old file or the
    /// whole new one.
    pub fn save(&self, path: &Path) -> Result<(), TwinError> {
        Ok(crate::io::write_atomic(path, &self.to_bytes()?)?)
    }

    /// Read and verify a twin file.
    pub fn load(path: &Path) -> Result<Self, TwinError> {
        let bytes = std::fs::read(path).map_err(|source| TwinError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }

    /// One line: what the twin was fitted on ([`TwinInfo::describe`]).
    pub fn describe(&self) -> String {
        self.info.describe()
    }
}

impl TwinInfo {
    /// One line: what the twin was fitted on.
    pub fn describe(&self) -> String {
        let f = &self.fitted_on;
        format!(
            "twin of {} ({}, {}), {:.0}–{:.0} rev/min, k_b {:.3e}–{:.3e} N/m, {} signals, seed {}{}",
            f.rotor_file,
            f.rotor_name,
            f.rotor_sha256.get(..19).unwrap_or(&f.rotor_sha256),
            f.rpm_range.0,
            f.rpm_range.1,
            f.kb_range_n_m.0,
            f.kb_range_n_m.1,
            f.signals,
            f.seed,
            if f.calibrated.is_some() {
                ", calibrated on a tight record"
            } else {
                ", design-only"
            }
        )
    }
}

/// Read a model for `diagnose`/`evaluate`: a twin's model and the twin's reference ranges
/// and provenance, or a plain model artifact (`None` beside it).
pub fn load_model(path: &Path) -> Result<(ModelArtifact, Option<TwinInfo>), TwinError> {
    let bytes = std::fs::read(path).map_err(|source| TwinError::Read {
        path: path.display().to_string(),
        source,
    })?;
    let origin = path.display().to_string();
    if bytes.starts_with(TWIN_MAGIC) {
        let twin = TwinArtifact::from_bytes(&bytes, &origin)?;
        return Ok((twin.model, Some(twin.info)));
    }
    Ok((ModelArtifact::from_bytes(&bytes, &origin)?, None))
}
