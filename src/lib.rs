//! # rotordx — pedestal-looseness diagnosis for rotating machinery
//!
//! A finite-element rotor–bearing–pedestal–foundation simulator with a piecewise-linear
//! loose pedestal, and the signal analysis, features, classifiers and diagnosis built on it.
//!
//! ```text
//! models/rotors/*.toml ─load→ RotorSpec ─validate→ Model ─assemble→ System{M,C,G,K,DofMap}
//! System + Forces{Unbalance, LoosePedestal} ─Newmark→ Response (probe channels only)
//! Response | signal.csv ─→ Signal ─extract→ FeatureVector (named, ordered, versioned)
//! [FeatureVector + Labels]* ─→ Dataset ─train→ ModelArtifact (models/classifiers/)
//! ModelArtifact + FeatureVector (+ baseline FeatureVector ─monitor→ BaselineComparison)
//!   ─diagnose→ DiagnosisReport (text | JSON | plots)
//! ```
//!
//! Units are SI inside (m, s, N, rad/s); the CLI speaks rev/min and µm.

// No unsafe code but the one audited exception (the SSE2 resampling kernel's call,
// `signal::order`), which allows it locally.
#![deny(unsafe_code)]

pub use error::Error;

// Stages in pipeline order (model → assembly → integration → signal → features →
// dataset → classifier → diagnosis); blank-line groups keep rustfmt from sorting them.

/// Rotor specification, validation, presets, DOFs.
pub mod model;

/// Finite-element assembly.
pub mod fe;

/// Eigen-analysis, Campbell diagram, critical speeds.
pub mod modal;

/// Time integration with the loose pedestal.
pub mod dynamics;

/// Signals, spectra, Poincaré sections, motion form.
pub mod signal;

/// The feature vector.
pub mod features;

/// Labelled dataset generation.
pub mod dataset;

/// Severity classifiers (linfa, smartcore), evaluation, model artifacts.
pub mod classify;

/// Condition monitoring: what changed since a baseline record of the same machine.
pub mod monitor;

/// Diagnosis of a measured signal.
pub mod diagnose;

/// Windowed diagnosis of long records, streamed in bounded memory.
pub mod trend;

/// Inverse identification of the looseness parameters.
pub mod identify;

/// Reproduction of Ma et al. (2011).
pub mod reproduce;

/// Machine twins: a severity model trained for one rotor file (`rotordx twin`).
pub mod twin;

// Support.
pub mod error;
pub mod io;
pub mod linalg;
pub mod optimize;
pub mod plot;
pub mod report;
pub mod rng;
mod spelling;
