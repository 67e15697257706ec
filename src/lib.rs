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
//! ModelArtifact + FeatureVector ─diagnose→ DiagnosisReport (text | JSON | plots)
//! ```
//!
//! Units are SI inside (m, s, N, rad/s); the CLI speaks rev/min and µm.

pub mod classify;
pub mod dynamics;
pub mod fe;
pub mod io;
pub mod linalg;
pub mod modal;
pub mod model;
pub mod plot;
pub mod report;
