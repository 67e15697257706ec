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

mod figure;

pub use figure::{campbell_figure, CampbellFigure};

use crate::fe::{assemble, LinkStiffness, System};
use crate::linalg::{eig, LinalgError};
use crate::model::{Model, ModelError, RotorSpec};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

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
    /// Model error during calibration.
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl ModalError {
    /// A bad analysis parameter or rotor model is input; a decomposition failure is not.
    pub fn is_input(&self) -> bool {
        matches!(self, ModalError::Invalid(_) | ModalError::Model(_))
    }
}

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

/// A 1X critical speed.
#[derive(Debug, Clone, Serialize)]
pub struct CriticalSpeed {
    /// Speed (rev/min).
    pub rpm: f64,
    /// Whirl direction of the crossing mode.
    pub whirl: Whirl,
    /// Damping ratio of that mode at the crossing.
    pub damping_ratio: f64,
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
fn whirl_of(sys: &System, v: impl Fn(usize) -> Complex64) -> (Whirl, f64) {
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

/// A Campbell diagram: modes at each speed.
#[derive(Debug, Clone, Serialize)]
pub struct Campbell {
    /// Speeds (rev/min).
    pub rpm: Vec<f64>,
    /// Modes at each speed.
    pub modes: Vec<Vec<Mode>>,
}

/// Compute the Campbell diagram over `rpm` (in parallel over speeds).
pub fn campbell(sys: &System, rpm: &[f64]) -> Result<Campbell, ModalError> {
    use rayon::prelude::*;
    let modes: Result<Vec<_>, _> = rpm
        .par_iter()
        .map(|&r| modes(sys, rpm_to_rad_s(r)))
        .collect();
    Ok(Campbell {
        rpm: rpm.to_vec(),
        modes: modes?,
    })
}

/// Modes considered for critical speeds: damping ratio below this (a mode with ζ ≥ 0.5 has no
/// resonance peak to speak of).
pub const CRITICAL_DAMPING_CUTOFF: f64 = 0.5;

/// 1X critical speeds in `[rpm_lo, rpm_hi]`: sign changes of ω_k(Ω) − Ω of the k-th lightly
/// damped mode over a grid of `step` rev/min, refined by bisection to 1e-6 relative.
pub fn critical_speeds(
    sys: &System,
    rpm_lo: f64,
    rpm_hi: f64,
    step: f64,
) -> Result<Vec<CriticalSpeed>, ModalError> {
    critical_speeds_in(sys, None, rpm_lo, rpm_hi, step)
}

/// [`critical_speeds`] with the eigenvalues of a [`ReducedModal`] of `sys` (its modes below
/// f_max; f_max must exceed `rpm_hi`/60 Hz), or of the full state matrix for `None`.
pub fn critical_speeds_in(
    sys: &System,
    reduced: Option<&ReducedModal>,
    rpm_lo: f64,
    rpm_hi: f64,
    step: f64,
) -> Result<Vec<CriticalSpeed>, ModalError> {
    if !(rpm_lo >= 0.0 && rpm_hi > rpm_lo && step > 0.0) {
        return Err(ModalError::Invalid(format!(
            "speed range must satisfy 0 ≤ lo < hi and step > 0, got {rpm_lo}:{rpm_hi}:{step}"
        )));
    }
    if let Some(red) = reduced {
        if red.f_max_hz * 60.0 < rpm_hi {
            return Err(ModalError::Invalid(format!(
                "reduced modal basis valid to {:.0} Hz, below the speed range's {:.0} Hz",
                red.f_max_hz,
                rpm_hi / 60.0
            )));
        }
    }
    let all_modes = |w: f64| match reduced {
        Some(red) => red.modes(sys, w, false),
        None => modes(sys, w),
    };
    let light = |r: f64| -> Result<Vec<Mode>, ModalError> {
        Ok(all_modes(rpm_to_rad_s(r))?
            .into_iter()
            .filter(|m| m.damping_ratio < CRITICAL_DAMPING_CUTOFF)
            .collect())
    };
    // Bisection needs frequencies only: the real Schur form is ~10× cheaper than eigenvectors.
    let light_freqs = |r: f64| -> Result<Vec<f64>, ModalError> {
        if let Some(red) = reduced {
            return red.light_freqs(rpm_to_rad_s(r));
        }
        let a = state_matrix(sys, rpm_to_rad_s(r))?;
        let mut f: Vec<f64> = a
            .complex_eigenvalues()
            .iter()
            .filter(|l| {
                l.im > 1e-9 * l.norm().max(1.0) && -l.re / l.norm() < CRITICAL_DAMPING_CUTOFF
            })
            .map(|l| l.im)
            .collect();
        f.sort_by(f64::total_cmp);
        Ok(f)
    };
    let n_steps = ((rpm_hi - rpm_lo) / step).ceil() as usize;
    let grid: Vec<f64> = (0..=n_steps)
        .map(|i| (rpm_lo + i as f64 * step).min(rpm_hi))
        .collect();
    let cb = {
        use rayon::prelude::*;
        let r: Result<Vec<_>, _> = grid.par_iter().map(|&r| light_freqs(r)).collect();
        r?
    };
    let mut out = Vec::new();
    for w in 0..grid.len() - 1 {
        let (ra, rb) = (grid[w], grid[w + 1]);
        for (k, (&wa, &wb)) in cb[w].iter().zip(&cb[w + 1]).enumerate() {
            let fa = wa - rpm_to_rad_s(ra);
            let fb = wb - rpm_to_rad_s(rb);
            if fa > 0.0 && fb <= 0.0 {
                // Illinois-modified regula falsi on g(Ω) = ω_k(Ω) − Ω, bracketed.
                let (mut lo, mut hi, mut glo, mut ghi) = (ra, rb, fa, fb);
                let mut side = 0;
                let mut x = 0.5 * (lo + hi);
                for _ in 0..60 {
                    x = (lo * ghi - hi * glo) / (ghi - glo);
                    if !(x > lo && x < hi) {
                        x = 0.5 * (lo + hi);
                    }
                    let fs = light_freqs(x)?;
                    let Some(&wk) = fs.get(k) else { break };
                    let gx = wk - rpm_to_rad_s(x);
                    if gx > 0.0 {
                        lo = x;
                        glo = gx;
                        if side == -1 {
                            ghi *= 0.5;
                        }
                        side = -1;
                    } else {
                        hi = x;
                        ghi = gx;
                        if side == 1 {
                            glo *= 0.5;
                        }
                        side = 1;
                    }
                    if hi - lo < 1e-7 * hi.max(1.0) || gx.abs() < 1e-9 * wk {
                        break;
                    }
                }
                let ms = light(x)?;
                // Pick the mode whose frequency is nearest the crossing (robust to index shifts).
                let target = rpm_to_rad_s(x);
                let Some(mode) = ms
                    .iter()
                    .min_by(|a, b| {
                        (a.omega_d - target)
                            .abs()
                            .total_cmp(&(b.omega_d - target).abs())
                    })
                    .cloned()
                else {
                    continue;
                };
                out.push(CriticalSpeed {
                    rpm: x,
                    whirl: mode.whirl,
                    damping_ratio: mode.damping_ratio,
                });
            }
        }
    }
    out.sort_by(|a, b| a.rpm.total_cmp(&b.rpm));
    Ok(out)
}

/// What calibration adjusts.
#[derive(Debug, Clone, PartialEq)]
pub enum CalibrationTarget {
    /// The mass of disc `index` (0-based); inertias scale with it.
    DiscMass(usize),
    /// k_yy and k_zz of every bearing, scaled by a common factor.
    BearingStiffnessScale,
}

/// Result of a calibration: the adjusted value is an output, never written back to the file.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// Calibrated value (kg for a disc mass, −/factor for a stiffness scale).
    pub value: f64,
    /// First forward critical speed achieved (rev/min).
    pub achieved_rpm: f64,
    /// Bisection iterations.
    pub iterations: usize,
}

/// First forward undamped 1X critical speed of a model (tight loose-link), in `[lo, hi]` rev/min.
pub fn first_forward_critical(model: &Model, lo: f64, hi: f64) -> Result<Option<f64>, ModalError> {
    let sys = assemble(model, LinkStiffness::Tight).undamped();
    Ok(critical_speeds(&sys, lo, hi, (hi - lo) / 40.0)?
        .into_iter()
        .find(|c| c.whirl == Whirl::Forward)
        .map(|c| c.rpm))
}

/// Find the parameter value that puts the first forward critical speed at `target_rpm`
/// (bisection on a bracket of ×0.2…×5 of the current value; the critical speed decreases
/// monotonically with disc mass and increases with bearing stiffness).
pub fn calibrate(
    spec: &RotorSpec,
    target: &CalibrationTarget,
    target_rpm: f64,
) -> Result<Calibration, ModalError> {
    let apply = |v: f64| -> Result<Model, ModalError> {
        let mut s = spec.clone();
        match target {
            CalibrationTarget::DiscMass(i) => {
                let d = s.discs.get_mut(*i).ok_or_else(|| {
                    ModalError::Invalid(format!("calibration disc index {i} out of range"))
                })?;
                let f = v / d.mass_kg;
                d.mass_kg = v;
                d.polar_inertia_kg_m2 *= f;
                d.diametral_inertia_kg_m2 *= f;
            }
            CalibrationTarget::BearingStiffnessScale => {
                for b in &mut s.bearings {
                    b.kyy_n_m *= v;
                    b.kzz_n_m *= v;
                }
            }
        }
        Ok(s.validate()?)
    };
    let base = match target {
        CalibrationTarget::DiscMass(i) => {
            spec.discs.get(*i).map(|d| d.mass_kg).ok_or_else(|| {
                ModalError::Invalid(format!("calibration disc index {i} out of range"))
            })?
        }
        CalibrationTarget::BearingStiffnessScale => 1.0,
    };
    let (lo_rpm, hi_rpm) = (target_rpm * 0.2, target_rpm * 3.0);
    let crit = |v: f64| -> Result<f64, ModalError> {
        first_forward_critical(&apply(v)?, lo_rpm, hi_rpm)?.ok_or_else(|| {
            ModalError::Invalid(format!(
                "no forward critical speed in {lo_rpm:.0}–{hi_rpm:.0} rev/min"
            ))
        })
    };
    let increasing = matches!(target, CalibrationTarget::BearingStiffnessScale);
    let (mut a, mut b) = (base * 0.2, base * 5.0);
    let mut it = 0;
    let mut rpm = crit(base)?;
    let mut v = base;
    while (rpm - target_rpm).abs() > 1e-5 * target_rpm && it < 60 {
        v = 0.5 * (a + b);
        rpm = crit(v)?;
        if (rpm > target_rpm) ^ increasing {
            a = v;
        } else {
            b = v;
        }
        it += 1;
    }
    Ok(Calibration {
        value: v,
        achieved_rpm: rpm,
        iterations: it,
    })
}

/// Parameters of a modal analysis (validated by [`ModalParams::validate`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ModalParams {
    /// Campbell / critical-speed range start (rev/min).
    pub rpm_lo: f64,
    /// Range end (rev/min).
    pub rpm_hi: f64,
    /// Grid step (rev/min).
    pub rpm_step: f64,
    /// Which stiffness the loose link takes.
    pub link: LinkStiffness,
    /// Full state-space eigen-decompositions, or a reduced basis (the default).
    pub method: ModalMethod,
}

/// How [`analyse`] computes the modes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum ModalMethod {
    /// Every mode from the full 2n×2n state matrix at each speed (the reference).
    Full,
    /// A [`ReducedModal`] valid to `f_max = 4 · rpm_hi / 60` (the Campbell figure's range),
    /// cut-off `factor · f_max`: the Campbell diagram lists the modes below f_max only.
    Reduced {
        /// Cut-off over f_max (≥ 1).
        factor: f64,
    },
}

/// The reduced method's default cut-off factor (tests/modal_reduced.rs: frequencies within
/// 1e-4 of the full decomposition, critical speeds within 1e-5).
pub const REDUCED_MODAL_FACTOR: f64 = 4.0;

impl Default for ModalParams {
    fn default() -> Self {
        Self {
            rpm_lo: 0.0,
            rpm_hi: 8000.0,
            rpm_step: 100.0,
            link: LinkStiffness::Tight,
            method: ModalMethod::Reduced {
                factor: REDUCED_MODAL_FACTOR,
            },
        }
    }
}

/// Checked [`ModalParams`], the form [`analyse`] accepts: made by
/// [`ModalParams::validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidModalParams(ModalParams);

impl std::ops::Deref for ValidModalParams {
    type Target = ModalParams;
    fn deref(&self) -> &ModalParams {
        &self.0
    }
}

impl Default for ValidModalParams {
    /// The default speed range and method, valid by construction (tested).
    fn default() -> Self {
        ValidModalParams(ModalParams::default())
    }
}

impl ModalParams {
    /// Check the speed range.
    pub fn validate(self) -> Result<ValidModalParams, ModalError> {
        if !(self.rpm_lo.is_finite() && self.rpm_hi.is_finite() && self.rpm_step.is_finite()) {
            return Err(ModalError::Invalid("speed range must be finite".into()));
        }
        if self.rpm_lo < 0.0 || self.rpm_hi <= self.rpm_lo || self.rpm_step <= 0.0 {
            return Err(ModalError::Invalid(format!(
                "--speeds must be LO:HI:STEP with 0 ≤ LO < HI and STEP > 0, got {}:{}:{}",
                self.rpm_lo, self.rpm_hi, self.rpm_step
            )));
        }
        if (self.rpm_hi - self.rpm_lo) / self.rpm_step > 10_000.0 {
            return Err(ModalError::Invalid(format!(
                "--speeds gives more than 10000 speeds ({}:{}:{}); use a larger STEP",
                self.rpm_lo, self.rpm_hi, self.rpm_step
            )));
        }
        Ok(ValidModalParams(self))
    }

    /// The speed grid (rev/min).
    pub fn grid(&self) -> Vec<f64> {
        let n = ((self.rpm_hi - self.rpm_lo) / self.rpm_step).round() as usize;
        (0..=n)
            .map(|i| (self.rpm_lo + i as f64 * self.rpm_step).min(self.rpm_hi))
            .collect()
    }
}

/// Everything `rotordx modal` reports.
#[derive(Debug, Clone, Serialize)]
pub struct ModalReport {
    /// Model name.
    pub model: String,
    /// Undamped natural frequencies at 0 rev/min (Hz), ascending.
    pub natural_frequencies_hz: Vec<f64>,
    /// Undamped 1X critical speeds (C = 0, gyroscopics kept), ascending: the classical
    /// critical-speed map, and the definition behind the paper's 4135 rev/min.
    pub critical_speeds: Vec<CriticalSpeed>,
    /// Damped 1X critical speeds (ω_d(Ω) = Ω with the full C), ascending. The bearings'
    /// large damping (c·ω ≈ k) stiffens the supports, so these lie above the undamped ones.
    pub damped_critical_speeds: Vec<CriticalSpeed>,
    /// The Campbell diagram.
    pub campbell: Campbell,
    /// With the reduced method: the Campbell diagram lists only the modes below this
    /// frequency (Hz), where the basis is valid.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub campbell_f_max_hz: Option<f64>,
}

/// Run the modal analysis of a model.
pub fn analyse(model: &Model, params: &ValidModalParams) -> Result<ModalReport, ModalError> {
    let sys = assemble(model, params.link);
    let grid = params.grid();
    let (lo, hi, step) = (params.rpm_lo, params.rpm_hi, params.rpm_step);
    let ModalMethod::Reduced { factor } = params.method else {
        return Ok(ModalReport {
            model: model.name.clone(),
            natural_frequencies_hz: undamped_natural_frequencies(&sys)?,
            critical_speeds: critical_speeds(&sys.undamped(), lo, hi, step)?,
            damped_critical_speeds: critical_speeds(&sys, lo, hi, step)?,
            campbell: campbell(&sys, &grid)?,
            campbell_f_max_hz: None,
        });
    };
    let f_max = 4.0 * hi / 60.0;
    let undamped = sys.undamped();
    let (red_u, red) = (
        ReducedModal::new(&undamped, f_max, factor)?,
        ReducedModal::new(&sys, f_max, factor)?,
    );
    let campbell = {
        use rayon::prelude::*;
        let modes: Result<Vec<_>, _> = grid
            .par_iter()
            .map(|&r| red.modes(&sys, rpm_to_rad_s(r), false))
            .collect();
        Campbell {
            rpm: grid.clone(),
            modes: modes?,
        }
    };
    Ok(ModalReport {
        model: model.name.clone(),
        natural_frequencies_hz: undamped_natural_frequencies(&sys)?,
        critical_speeds: critical_speeds_in(&undamped, Some(&red_u), lo, hi, step)?,
        damped_critical_speeds: critical_speeds_in(&sys, Some(&red), lo, hi, step)?,
        campbell,
        campbell_f_max_hz: Some(f_max),
    })
}

impl ModalReport {
    /// Plain-text table (engineering units: Hz, rev/min).
    pub fn to_table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "rotor: {}", self.model);
        if let Some(f) = self.campbell_f_max_hz {
            let _ = writeln!(
                s,
                "(reduced modal basis: modes below {f:.0} Hz; `--full` for every mode)"
            );
        }
        let _ = writeln!(s, "\nundamped natural frequencies at 0 rev/min (Hz):");
        for (i, f) in self.natural_frequencies_hz.iter().take(10).enumerate() {
            let _ = writeln!(s, "  {:>2}  {:>10.2}", i + 1, f);
        }
        for (title, list) in [
            (
                "undamped 1X critical speeds (rev/min)",
                &self.critical_speeds,
            ),
            (
                "damped 1X critical speeds (rev/min)",
                &self.damped_critical_speeds,
            ),
        ] {
            let _ = writeln!(s, "\n{title}:");
            if list.is_empty() {
                let _ = writeln!(s, "  none in range");
            }
            for c in list {
                let w = match c.whirl {
                    Whirl::Forward => "forward",
                    Whirl::Backward => "backward",
                };
                let _ = writeln!(s, "  {:>10.1}  {:<8}  ζ = {:.4}", c.rpm, w, c.damping_ratio);
            }
        }
        s
    }
}
