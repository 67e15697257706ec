//! `manifest.json`: the one manifest type, written last by `rotordx generate` and read by
//! every stage that opens a dataset directory (`dataset verify/info/refeature/merge`,
//! [`crate::classify::Dataset::load`]).

use super::{DatasetError, GenerationSpec, SignalFormat};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The manifest (`manifest.json`). A dataset written by `rotordx generate` has every
/// field; a hand-made feature table needs only `feature_set_version` and
/// `feature_names` (the generation fields then read empty or `None`, and unknown keys are
/// ignored).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Dataset name.
    #[serde(default)]
    pub name: String,
    /// The spec (`None` for a manifest not written by `rotordx generate`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spec: Option<GenerationSpec>,
    /// Master seed.
    #[serde(default)]
    pub seed: u64,
    /// rotordx version.
    #[serde(default)]
    pub rotordx_version: String,
    /// Feature-set version.
    pub feature_set_version: u32,
    /// Feature names in column order.
    pub feature_names: Vec<String>,
    /// Signal storage (`None` for a manifest not written by `rotordx generate`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub signals_format: Option<SignalFormat>,
    /// Signals per severity.
    #[serde(default)]
    pub counts: BTreeMap<String, usize>,
    /// SHA-256 of every file (relative path → hex; `sha256:<hex>` is also read).
    #[serde(default)]
    pub checksums: BTreeMap<String, String>,
}

impl Manifest {
    /// Parse `manifest.json` bytes; `path` names the file in the error.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Manifest, DatasetError> {
        serde_json::from_slice(bytes).map_err(|source| DatasetError::Json {
            path: path.display().to_string(),
            source,
        })
    }

    /// The spec and the signal storage of a generated dataset; an error naming `dir` when
    /// the manifest was not written by `rotordx generate`.
    pub fn generation(&self, dir: &Path) -> Result<(&GenerationSpec, SignalFormat), DatasetError> {
        match (&self.spec, self.signals_format) {
            (Some(spec), Some(format)) => Ok((spec, format)),
            _ => Err(DatasetError::Corrupt(format!(
                "{}: manifest.json has no spec or signals_format (not written by rotordx generate)",
                dir.join("manifest.json").display()
            ))),
        }
    }
}

/// Read a dataset's manifest.
pub fn read_manifest(dir: &Path) -> Result<Manifest, DatasetError> {
    let p = dir.join("manifest.json");
    let bytes = std::fs::read(&p).map_err(|source| DatasetError::Io {
        path: p.display().to_string(),
        source,
    })?;
    Manifest::parse(&bytes, &p)
}
