//! Reproduction of Ma, Zhao, Teng & Wen (2011): the 14 cases of Tables 2–4, 6 and 7, the
//! damping study that settles c_bl, Fig. 4, and bifurcation diagrams beyond the paper.
//!
//! Every case is simulated on the `ma2011` preset at constant speed from rest, classified on
//! a record taken after `settle_revs` revolutions (≈1000: with a lightly damped loose link
//! the transients last hundreds of revolutions), with the Poincaré section at exact strobe
//! times (the record is sampled at `samples_per_rev` points per revolution, starting on a
//! strobe) and [`classify_motion`](crate::signal::motion::classify_motion).
//!
//! # References
//! Ma H. et al., Shock and Vibration 18 (2011) 13–27: §3 (Tables 1–4, Figs 4–8), §4 (Tables
//! 5–7, Figs 9–10).
//!
//! # Layout
//! `cases` (the paper's cases and readings), `runner` (one case: rotor, simulation, motion
//! form), `study` (the damping study, Fig. 4), `report` (the files `rotordx reproduce`
//! writes), `bifurcation` (sweeps beyond the paper). Everything public is re-exported here.

use crate::dynamics::DynamicsError;
use crate::model::ModelError;

mod bifurcation;
mod cases;
mod report;
mod runner;
mod study;

pub use bifurcation::*;
pub use cases::*;
pub use report::*;
pub use runner::*;
pub use study::*;

/// Errors of the reproduction.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// Model error.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Simulation error.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// Classification error.
    #[error("motion classification failed: {0}")]
    Motion(#[source] crate::signal::SignalError),
    /// Output error.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
    /// Plot error.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// Invalid parameters (the key, the constraint and the value).
    #[error("{0}")]
    Invalid(String),
    /// A parameter that breaks its constraint (a front end names it its own way).
    #[error("{0}")]
    Param(#[source] crate::error::ParamError),
}

impl ReproduceError {
    /// A bad rotor model or parameter is input; everything else is an internal failure.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            ReproduceError::Model(_) | ReproduceError::Invalid(_) | ReproduceError::Param(_)
        )
    }
}
