//! The looseness feature vector: named, ordered and versioned.
//!
//! ```text
//! Signal ─resolve y, z, speed→ AngleDomain (R whole revs × M samples/rev, after the transient cut)
//!        ─order spectra (y, z)→ amplitudes, ratios, entropy, centroid, 1X ellipse
//!        ─denoise (λ = 20 × median bin power)→ truncation, orbit shape, Poincaré section
//!        ─classify_motion→ motion form, 0–1 test K
//! ```
//!
//! # Definitions
//! `y` is the vertical channel (the one a loose pedestal truncates), `z` the horizontal one.
//! All waveform statistics are over the R analysed revolutions of the constant-angle
//! resampled `y` (uniform in time at constant speed). Orders are multiples of the rotor
//! speed X. `A(q)` is the single-sided amplitude of `y` at order q from the order
//! spectrum; `k·X/n` lines fall on bins when n divides R (R is a multiple of 60 whenever
//! ≥ 60 revolutions are available, see [`crate::signal::order`]).
//!
//! Each feature's formula is in [`FEATURES`] (also printed by `rotordx features --help`).
//!
//! **Truncation index.** No standard exists; rotordx defines
//! ```text
//! α  = (max + min − 2ȳ)/(max − min)                 midrange above the mean, per p-p
//! β  = fraction of samples with y ≤ min + ε·(max − min),  ε = 0.05
//! β₀ = arccos(1 − 2ε)/π = 0.143566                   β of a pure sine
//! β' = (β − β₀)/(1 − β₀)
//! TI = (α + β')/2
//! ```
//! on the denoised y. A sine gives TI = 0; clipping the troughs raises α (the mean moves
//! up relative to the midrange) and β (the waveform dwells at its floor): a sine clipped
//! at −A/2 gives α = 1 − 2(½ + (√3 − π/3)/(2π))/1.5 = 0.18800, β = ½ − asin(0.425)/π =
//! 0.36027, TI = 0.22051; a sine clipped at 0 (the lower half removed) gives α = 1 − 2/π =
//! 0.36338, β = ½ + asin(0.05)/π = 0.51592, TI = 0.39908. Clipping the peaks instead gives
//! TI < 0.
//!
//! **Absent features.** Orbit features need z; for a y-only signal they are absent (NaN in
//! [`FeatureVector::values`], `false` in [`FeatureVector::present`], `null` in JSON).

mod extract;
mod lines;
mod orbit;
mod table;
mod vector;
mod vector_serde;
mod waveform;

pub use extract::{
    channel_indices, entropy_and_centroid, extract, Analysis, FeatureConfig, FeatureExtractor,
};
pub use table::{definitions, Feature, FeatureDef, FEATURES};
pub use vector::FeatureVector;

/// What a too-short record read at an estimated speed says the caller can do (a front end
/// names its own option for it).
pub const ESTIMATED_SPEED_HINT: &str = "give the speed if that is not it";

pub use lines::{line_stats, ln_gamma_q, LineStats};
pub use orbit::{ellipse, shape, Ellipse, Shape};
pub use waveform::{sine_trough_dwell, stats, truncation, Truncation, WaveformStats};

use crate::signal::SignalError;

/// Version of the feature set: bumped whenever a feature is added, removed, reordered or
/// redefined. Classifier artifacts record it and refuse a mismatch.
pub const FEATURE_SET_VERSION: u32 = 5;

/// Errors of the feature stage.
#[derive(Debug, thiserror::Error)]
pub enum FeatureError {
    /// A configuration value violates its constraint.
    #[error("features.{key} {constraint}")]
    InvalidConfig {
        /// Key, e.g. `transient_s`.
        key: &'static str,
        /// Constraint and value.
        constraint: String,
    },
    /// A named channel is not in the signal.
    #[error("no channel `{name}` in the signal (channels: {available})")]
    MissingChannel {
        /// Requested name.
        name: String,
        /// Comma-separated channel names.
        available: String,
    },
    /// The signal stage failed (resampling, speed estimation, section).
    #[error(transparent)]
    Signal(#[from] SignalError),
    /// A serialised feature vector does not match this feature set.
    #[error("feature vector mismatch: {0}")]
    Mismatch(String),
}

impl FeatureError {
    /// Every feature error is caused by the signal or configuration given.
    pub fn is_input(&self) -> bool {
        true
    }
}
