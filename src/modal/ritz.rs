//! Reduced modal models: undamped modes, Ritz bases (modes below a cut-off plus correction
//! vectors) and the damped modes of the projected system.

use super::{refine_mode, state_matrix, whirl_of, ModalError, Mode, CRITICAL_DAMPING_CUTOFF};
use crate::fe::System;
use crate::linalg::{eig, LinalgError};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// Undamped natural frequencies (Hz) at rest, ascending (see [`natural_frequencies`]).
pub fn undamped_natural_frequencies(sys: &System) -> Result<Vec<f64>, ModalError> {
    natural_frequencies(&sys.m, &sys.k)
}

/// Natural frequencies (Hz) of `K φ = ω² M φ`, ascending, using the symmetric part of K:
/// the symmetric eigenproblem of `L⁻¹ K L⁻ᵀ` with `M = L Lᵀ` (Cholesky). Negative round-off
/// eigenvalues of rigid-body modes are clamped to 0.
pub fn natural_frequencies(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Result<Vec<f64>, ModalError> {
    let chol = m
        .clone()
        .cholesky()
        .ok_or(ModalError::Linalg(LinalgError::Singular("mass matrix")))?;
    let l = chol.l();
    let ks = (k + k.transpose()) * 0.5;
    let linv = l
        .try_inverse()
        .ok_or(ModalError::Linalg(LinalgError::Singular(
            "Cholesky factor of M",
        )))?;
    let a = &linv * ks * linv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let se = nalgebra::SymmetricEigen::new(a);
    let mut f: Vec<f64> = se
        .eigenvalues
        .iter()
        .map(|&w2| w2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    f.sort_by(f64::total_cmp);
    Ok(f)
}

/// Undamped modes of `K φ = ω² M φ` (symmetric part of K), ascending: the natural
/// frequencies ω_k (rad/s, round-off negatives clamped to 0) and the mass-normalised shapes
/// Φ (columns, `Φᵀ M Φ = I`), from the symmetric eigenproblem of `L⁻¹ K L⁻ᵀ`, `M = L Lᵀ`,
/// `φ = L⁻ᵀ u`.
pub fn undamped_modes(
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Result<(Vec<f64>, DMatrix<f64>), ModalError> {
    let chol = m
        .clone()
        .cholesky()
        .ok_or(ModalError::Linalg(LinalgError::Singular("mass matrix")))?;
    let l = chol.l();
    let linv = l
        .clone()
        .try_inverse()
        .ok_or(ModalError::Linalg(LinalgError::Singular(
            "Cholesky factor of M",
        )))?;
    let ks = (k + k.transpose()) * 0.5;
    let a = &linv * ks * linv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let se = nalgebra::SymmetricEigen::new(a);
    let mut order: Vec<usize> = (0..se.eigenvalues.len()).collect();
    order.sort_by(|&i, &j| se.eigenvalues[i].total_cmp(&se.eigenvalues[j]));
    let w: Vec<f64> = order
        .iter()
        .map(|&i| se.eigenvalues[i].max(0.0).sqrt())
        .collect();
    let u = DMatrix::from_fn(m.nrows(), order.len(), |r, c| {
        se.eigenvectors[(r, order[c])]
    });
    let phi = linv.transpose() * u;
    Ok((w, phi))
}

/// A Ritz basis of a system: the undamped modes below a cut-off plus correction vectors,
/// mass-orthonormal (`Tᵀ M T = I`). The Galerkin projection `Tᵀ(·)T` of M, C + ΩG and K
/// depends only on the span of T; a correction vector ψ in the span makes the projected
/// response to its load exact (e.g. ψ = K⁻¹e: the static, residual-flexibility response of
/// the discarded modes to a force at DOF e).
#[derive(Debug, Clone)]
pub struct RitzBasis {
    /// The basis vectors as columns (n × m): modes first (ascending), then corrections.
    pub t: DMatrix<f64>,
    /// Natural frequencies (rad/s) of the kept modes.
    pub omega: Vec<f64>,
    /// Number of correction vectors kept (those not already in the span, to 1e-10 relative).
    pub n_corrections: usize,
    /// The cut-off (rad/s).
    pub cutoff_rad_s: f64,
}

impl RitzBasis {
    /// Modes of `(M, K)` with ω < `cutoff_rad_s` (at least one), then each correction vector
    /// mass-orthogonalised against the basis (Gram–Schmidt, twice) and normalised; a vector
    /// whose remainder is below 1e-10 of its M-norm is already in the span and is skipped.
    pub fn new(
        m: &DMatrix<f64>,
        k: &DMatrix<f64>,
        cutoff_rad_s: f64,
        corrections: &[DVector<f64>],
    ) -> Result<Self, ModalError> {
        if cutoff_rad_s.is_nan() || cutoff_rad_s <= 0.0 {
            return Err(ModalError::Invalid(format!(
                "reduction cut-off must be > 0 rad/s, got {cutoff_rad_s}"
            )));
        }
        let (w, phi) = undamped_modes(m, k)?;
        let n_keep = w.iter().filter(|&&x| x < cutoff_rad_s).count().max(1);
        let mut cols: Vec<DVector<f64>> = (0..n_keep).map(|j| phi.column(j).into_owned()).collect();
        let mut n_corr = 0;
        for v in corrections {
            let mnorm = |x: &DVector<f64>| x.dot(&(m * x)).max(0.0).sqrt();
            let n0 = mnorm(v);
            if !(n0 > 0.0 && n0.is_finite()) {
                continue;
            }
            let mut x = v.clone();
            for _ in 0..2 {
                let mx = m * &x;
                for c in &cols {
                    let p = c.dot(&mx);
                    x.axpy(-p, c, 1.0);
                }
            }
            let n1 = mnorm(&x);
            if n1 > 1e-10 * n0 {
                cols.push(x / n1);
                n_corr += 1;
            }
        }
        Ok(Self {
            t: DMatrix::from_columns(&cols),
            omega: w[..n_keep].to_vec(),
            n_corrections: n_corr,
            cutoff_rad_s,
        })
    }

    /// Number of basis vectors m.
    pub fn len(&self) -> usize {
        self.t.ncols()
    }

    /// True for an empty basis (never: at least one mode is kept).
    pub fn is_empty(&self) -> bool {
        self.t.ncols() == 0
    }

    /// `Tᵀ A T`.
    pub fn project(&self, a: &DMatrix<f64>) -> DMatrix<f64> {
        self.t.transpose() * a * &self.t
    }

    /// The projected system: M, C, G, K replaced by `Tᵀ(·)T`; no loads, no loose link, no
    /// shaft nodes (the caller keeps the physical DOFs through T).
    pub fn project_system(&self, sys: &System) -> System {
        let r = self.len();
        System {
            m: self.project(&sys.m),
            c: self.project(&sys.c),
            g: self.project(&sys.g),
            k: self.project(&sys.k),
            f_static: DVector::zeros(r),
            loose: None,
            unbalances: Vec::new(),
            harmonic_loads: Vec::new(),
            half_bandwidth: r,
            shaft_yz: Vec::new(),
        }
    }
}

/// A basis for the modes below `f_max_hz` ([`modes_reduced`]): the undamped modes below
/// `factor · f_max` and the static responses `K⁻¹ c_j` to every non-zero column j of the
/// damping matrix C (the bearings' and links' forces on the discarded modes, quasi-statically
/// exact).
pub fn modal_basis(sys: &System, f_max_hz: f64, factor: f64) -> Result<RitzBasis, ModalError> {
    if !(f_max_hz > 0.0 && f_max_hz.is_finite() && factor >= 1.0 && factor.is_finite()) {
        return Err(ModalError::Invalid(format!(
            "modal basis needs f_max > 0 and factor ≥ 1, got {f_max_hz} Hz and {factor}"
        )));
    }
    let lu = sys.k.clone().lu();
    let mut corr = Vec::new();
    for j in 0..sys.len() {
        let c = sys.c.column(j);
        if c.iter().any(|v| *v != 0.0) {
            let psi =
                lu.solve(&c.into_owned())
                    .ok_or(ModalError::Linalg(LinalgError::Singular(
                        "stiffness matrix",
                    )))?;
            corr.push(psi);
        }
    }
    RitzBasis::new(
        &sys.m,
        &sys.k,
        factor * 2.0 * std::f64::consts::PI * f_max_hz,
        &corr,
    )
}

/// A system's reduced modal model: a [`modal_basis`] for the modes below `f_max_hz` and the
/// projected system `Tᵀ(·)T`, built once for every speed.
#[derive(Debug, Clone)]
pub struct ReducedModal {
    /// The basis.
    pub basis: RitzBasis,
    /// The projected system.
    pub projected: System,
    /// Highest frequency reported (Hz).
    pub f_max_hz: f64,
}

impl ReducedModal {
    /// Build the basis ([`modal_basis`], cut-off `factor · f_max_hz`) and the projection.
    pub fn new(sys: &System, f_max_hz: f64, factor: f64) -> Result<Self, ModalError> {
        let basis = modal_basis(sys, f_max_hz, factor)?;
        let projected = basis.project_system(sys);
        Ok(Self {
            basis,
            projected,
            f_max_hz,
        })
    }

    /// The modes with 0 < ω_d ≤ 2π·f_max at speed Ω, ascending; `refine` polishes each with
    /// [`refine_mode`] on the full system `sys` (the one the basis was built from).
    pub fn modes(&self, sys: &System, omega: f64, refine: bool) -> Result<Vec<Mode>, ModalError> {
        let m = self.projected.len();
        let e = eig(&state_matrix(&self.projected, omega)?)?;
        let w_max = 2.0 * std::f64::consts::PI * self.f_max_hz;
        let tc = self.basis.t.map(|v| Complex64::new(v, 0.0));
        let mut out = Vec::new();
        for (k, lambda) in e.values.iter().enumerate() {
            // A margin so that a mode the refinement moves across w_max is still seen.
            if lambda.im <= 1e-9 * lambda.norm().max(1.0) || lambda.im > w_max * 1.001 {
                continue;
            }
            let mut x = &tc * e.vectors.column(k).rows(0, m);
            let mut lam = *lambda;
            if refine {
                (lam, x) = refine_mode(sys, omega, lam, &x);
            }
            if !(lam.im > 0.0 && lam.im <= w_max) {
                continue;
            }
            let (whirl, ff) = whirl_of(sys, |i| x[i]);
            out.push(Mode {
                omega_d: lam.im,
                damping_ratio: -lam.re / lam.norm(),
                whirl,
                forward_fraction: ff,
            });
        }
        out.sort_by(|a, b| a.omega_d.total_cmp(&b.omega_d));
        Ok(out)
    }

    /// Damped frequencies ω_d (rad/s) of the modes with ζ < [`CRITICAL_DAMPING_CUTOFF`] and
    /// ω_d ≤ 2π·f_max, ascending (eigenvalues only).
    pub fn light_freqs(&self, omega: f64) -> Result<Vec<f64>, ModalError> {
        let w_max = 2.0 * std::f64::consts::PI * self.f_max_hz;
        let mut f: Vec<f64> = state_matrix(&self.projected, omega)?
            .complex_eigenvalues()
            .iter()
            .filter(|l| {
                l.im > 1e-9 * l.norm().max(1.0)
                    && l.im <= w_max
                    && -l.re / l.norm() < CRITICAL_DAMPING_CUTOFF
            })
            .map(|l| l.im)
            .collect();
        f.sort_by(f64::total_cmp);
        Ok(f)
    }
}
