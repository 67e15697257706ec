//! Rotor model: the hand-written specification ([`RotorSpec`]), its validation into a
//! checked [`Model`], presets, and the typed degrees of freedom ([`DofMap`]).
//!
//! Conventions (used everywhere downstream):
//! - x is the shaft axis, y is vertical (up), z horizontal; the shaft spins at Ω about +x,
//!   so forward whirl goes from +y towards +z.
//! - Each shaft node carries 4 DOF `[y, z, θy, θz]` where θy and θz are the cross-section
//!   rotations in the x–y and x–z planes (θy ≈ dy/dx, θz ≈ dz/dx for a slender shaft).
//! - Each pedestal carries 2 DOF `[y, z]`, numbered right after its journal node.
//! - Node numbers in files and messages are the user's 1-based numbers; inside they are 0-based.

mod dof;
pub mod presets;
mod spec;
mod validate;

pub use dof::{Dir, Dof, DofMap, Point};
pub use spec::*;
pub use validate::*;

use std::path::Path;

/// Errors of the model stage: reading, parsing and validating a rotor file.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("cannot read rotor file {path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// Underlying error.
        source: std::io::Error,
    },
    /// TOML syntax or unknown/missing key.
    #[error("{path}: {source}")]
    Parse {
        /// File path (or `<preset NAME>`).
        path: String,
        /// The parser's error (its message includes line, column and key; boxed, it is
        /// large).
        source: Box<toml::de::Error>,
    },
    /// A value violates a constraint; `key` is the path such as `pedestals[0].looseness.delta1_m`.
    #[error("{key} {constraint}")]
    Invalid {
        /// Key path.
        key: String,
        /// Constraint and actual value, e.g. `must be > 0 m, got -0.001`.
        constraint: String,
    },
    /// Unknown preset.
    #[error("unknown preset `{0}` (available: {presets})", presets = presets::NAMES.join(", "))]
    UnknownPreset(String),
}

impl ModelError {
    /// Every model error is caused by the rotor file, preset name or override given.
    pub fn is_input(&self) -> bool {
        true
    }
}

impl RotorSpec {
    /// Parse a rotor specification from TOML text; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ModelError> {
        toml::from_str(text).map_err(|source| ModelError::Parse {
            path: origin.to_string(),
            source: Box::new(source),
        })
    }

    /// Read and parse a rotor file.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
            path: path.display().to_string(),
            source: e,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }
}

/// Load and validate a rotor file in one call.
pub fn load(path: &Path) -> Result<Model, ModelError> {
    RotorSpec::load(path)?.validate()
}
