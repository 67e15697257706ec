//! Damped modes of the full state-space system at a speed, their whirl direction, and the
//! refinement of an eigenpair of the quadratic eigenproblem (see the module docs of
//! [`crate::modal`] for the state-space form and the whirl rule).

use super::ModalError;
use crate::fe::System;
use crate::linalg::{eig, LinalgError};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

/// Whirl direction of a mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Whirl {
    /// Same direction as the spin.
    Forward,
    /// Opposite to the spin.
    Backward,
}

/// One damped mode at a given speed.
#[derive(Debug, Clone, Serialize)]
pub struct Mode {
    /// Damped natural frequency ω_d (rad/s).
    pub omega_d: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
    /// Whirl direction.
    pub whirl: Whirl,
    /// Forward fraction Σr_f² / Σ(r_f² + r_b²) ∈ [0, 1].
    pub forward_fraction: f64,
}

impl Mode {
    /// Damped natural frequency (Hz).
    pub fn freq_hz(&self) -> f64 {
        self.omega_d / (2.0 * std::f64::consts::PI)
    }
}

/// Modes with ω_d > 0 (one of each conjugate pair), ascending in frequency.
/// Over-damped (real) eigenvalues are left out.
pub fn modes(sys: &System, omega: f64) -> Result<Vec<Mode>, ModalError> {
    let a = state_matrix(sys, omega)?;
    let e = eig(&a)?;
    let mut out = Vec::new();
    for (k, lambda) in e.values.iter().enumerate() {
        if lambda.im <= 1e-9 * lambda.norm().max(1.0) {
            continue;
        }
        let v = e.vectors.column(k);
        let (mut sf, mut sb) = (0.0, 0.0);
        for &(y, z) in &sys.shaft_yz {
            let (yy, zz) = (v[y], v[z]);
            let i = Complex64::new(0.0, 1.0);
            sf += (yy + i * zz).norm_sqr();
            sb += (yy - i * zz).norm_sqr();
        }
        let ff = sf / (sf + sb).max(f64::MIN_POSITIVE);
        out.push(Mode {
            omega_d: lambda.im,
            damping_ratio: -lambda.re / lambda.norm(),
            whirl: if sf >= sb {
                Whirl::Forward
            } else {
                Whirl::Backward
            },
            forward_fraction: ff,
        });
    }
    out.sort_by(|a, b| a.omega_d.total_cmp(&b.omega_d));
    Ok(out)
}

/// The state matrix A at spin speed Ω (rad/s).
pub fn state_matrix(sys: &System, omega: f64) -> Result<DMatrix<f64>, ModalError> {
    let n = sys.len();
    let chol = sys
        .m
        .clone()
        .cholesky()
        .ok_or(ModalError::Linalg(LinalgError::Singular("mass matrix")))?;
    let minv_k = chol.solve(&sys.k);
    let d = &sys.c + &sys.g * omega;
    let minv_d = chol.solve(&d);
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = -minv_k[(i, j)];
            a[(n + i, n + j)] = -minv_d[(i, j)];
        }
    }
    Ok(a)
}

/// Refine an eigenpair `(λ, x)` of `(λ²M + λD + K) x = 0`, D = C + ΩG, by nonlinear inverse
/// iteration (quadratic convergence from a close guess):
/// ```text
/// y = Q(λ)⁻¹ Q′(λ) x,   λ ← λ − (xᴴx)/(xᴴy),   x ← y/‖y‖,
/// Q(λ) = λ²M + λD + K,  Q′(λ) = 2λM + D
/// ```
/// until |Δλ| ≤ 1e-14|λ| (at most 6 steps). Returns the refined pair.
pub fn refine_mode(
    sys: &System,
    omega: f64,
    lambda: Complex64,
    x: &DVector<Complex64>,
) -> (Complex64, DVector<Complex64>) {
    let n = sys.len();
    let d = &sys.c + &sys.g * omega;
    let (mut l, mut x) = (lambda, x.clone());
    for _ in 0..6 {
        let q = DMatrix::from_fn(n, n, |i, j| {
            l * l * sys.m[(i, j)] + l * d[(i, j)] + Complex64::new(sys.k[(i, j)], 0.0)
        });
        let dq = DMatrix::from_fn(n, n, |i, j| l * 2.0 * sys.m[(i, j)] + d[(i, j)]);
        let Some(y) = q.lu().solve(&(dq * &x)) else {
            break; // λ is an eigenvalue to working precision
        };
        let den = x.dotc(&y);
        if den.norm() == 0.0 || !den.is_finite() {
            break;
        }
        let step = x.dotc(&x) / den;
        l -= step;
        let ny = y.norm();
        if ny > 0.0 && ny.is_finite() {
            x = y / Complex64::new(ny, 0.0);
        }
        if step.norm() <= 1e-14 * l.norm() {
            break;
        }
    }
    (l, x)
}

/// Whirl of a physical mode shape (module doc).
pub(super) fn whirl_of(sys: &System, v: impl Fn(usize) -> Complex64) -> (Whirl, f64) {
    let (mut sf, mut sb) = (0.0, 0.0);
    for &(y, z) in &sys.shaft_yz {
        let (yy, zz) = (v(y), v(z));
        let i = Complex64::new(0.0, 1.0);
        sf += (yy + i * zz).norm_sqr();
        sb += (yy - i * zz).norm_sqr();
    }
    let ff = sf / (sf + sb).max(f64::MIN_POSITIVE);
    (
        if sf >= sb {
            Whirl::Forward
        } else {
            Whirl::Backward
        },
        ff,
    )
}
