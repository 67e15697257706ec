//! Modal analysis of the gyroscopic system: damped modes at a speed, whirl direction,
//! Campbell diagram, 1X critical speeds and calibration to a measured critical speed.
//!
//! The state-space form of `M q̈ + (C + ΩG) q̇ + K q = 0` is
//!
//! ```text
//! ẋ = A x,   A = [ 0        I            ]     x = [q; q̇]
//!                [ −M⁻¹K   −M⁻¹(C + ΩG)  ]
//! ```
//! An eigenvalue λ = −ζω_n + iω_d gives the damped natural frequency ω_d and damping ratio
//! ζ = −Re λ / |λ|. The whirl direction comes from the shaft-node orbits of the mode shape:
//! with y = Re(Y e^{iω t}), z = Re(Z e^{iω t}), the forward and backward circular components
//! are r_f = |Y + iZ|/2 and r_b = |Y − iZ|/2; the mode whirls forward when Σ(r_f² − r_b²) > 0.
//! A 1X critical speed is a speed Ω at which some ω_d(Ω) = Ω.

mod analysis;
mod calibrate;
mod critical;
mod figure;
mod modes;
mod ritz;

pub use analysis::*;
pub use calibrate::*;
pub use critical::*;
pub use figure::{campbell_figure, CampbellFigure};
use modes::whirl_of;
pub use modes::{modes, refine_mode, state_matrix, Mode, Whirl};
pub use ritz::*;

use crate::linalg::LinalgError;
use crate::model::ModelError;

/// Convert rev/min to rad/s.
pub fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * std::f64::consts::PI / 30.0
}

/// Convert rad/s to rev/min.
pub fn rad_s_to_rpm(w: f64) -> f64 {
    w * 30.0 / std::f64::consts::PI
}

/// Errors of modal analysis.
#[derive(Debug, thiserror::Error)]
pub enum ModalError {
    /// A decomposition failed.
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// Bad analysis parameter.
    #[error("{0}")]
    Invalid(String),
    /// A parameter that breaks its constraint (a front end names it its own way).
    #[error("{0}")]
    Param(#[source] crate::error::ParamError),
    /// Model error during calibration.
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl ModalError {
    /// A bad analysis parameter or rotor model is input; a decomposition failure is not.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            ModalError::Invalid(_) | ModalError::Param(_) | ModalError::Model(_)
        )
    }
}
