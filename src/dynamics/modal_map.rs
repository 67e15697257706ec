//! The fast path: the constant-speed Newmark map diagonalised once.
//!
//! With x = [q; q̇] the Newmark step is linear in (x_n, f_n, f_{n+1}):
//!
//! ```text
//! x_{n+1} = A x_n + B₀ f_n + B₁ f_{n+1},     A = V Λ V⁻¹
//! x_n = Re(X̂ e^{iΩt_n}) + x_s + x̃_n          (unbalance and static parts: exact discrete
//!                                              steady states of the map)
//! X̂ = (e^{iΩdt} I − A)⁻¹ (B₀ + e^{iΩdt} B₁) F̂,   x_s = (I − A)⁻¹ (B₀ + B₁) f_s
//! z = V⁻¹ x̃:   z_{n+1} = Λ z_n + β₀ g_n + β₁ g_{n+1},   β = V⁻¹ B e,   g = −r(y)
//! ```
//! A synchronous fault force of order h ≠ 1 adds its own steady state X̂_h (the same formula
//! with e^{ihΩdt}); order-1 fault forces join the unbalance phasor F̂.
//! The loose DOF is y_{n+1} = a + b·g_{n+1} with a known before g_{n+1} and b = Re(cᵀβ₁), so
//! the regime solve is a scalar one ([`solve_scalar`]). Conjugate pairs are folded (one mode
//! of each pair with weight 2), and the recurrence is carried on w_n = Λ z_n + β₀ g_n, so one
//! pass over the modes per step updates the state and forms every needed dot product:
//! `w_{n+1} = Λ w_n + (Λβ₁ + β₀) g_{n+1}`.
//!
//! A is built column by column from the same Newmark step as the reference integrator, so
//! both paths integrate the same discrete system and agree to round-off.

use super::link_stats::LinkAccumulator;
use super::newmark::{check_finite, initial_state, link_info, Coef, LinkInfo};
use super::{
    solve_scalar, DynamicsError, Recorder, Regime, Response, SimParams, Solver, SpeedProfile, Stats,
};
use crate::dynamics::harmonic::{forcing_orders, order_phasor};
use crate::fe::System;
use crate::linalg::eig;
use crate::modal::RitzBasis;
use nalgebra::{Cholesky, DMatrix, DVector, Dyn, LU};
use num_complex::Complex64;
use serde::Serialize;

/// Independent accumulators per dot product: lets the compiler vectorise the reductions
/// (a single accumulator forces strict left-to-right order); padded modes are zero.
const LANES: usize = 4;

/// The truncation of [`Solver::Reduced`]: keep the undamped modes below
/// `ω_c = factor · max(harmonics · Ω, ω_p)`, where Ω is the spin speed and
/// `ω_p = √(K_dd / M_dd)` the loose pedestal's blocked frequency (its DOF d alone on the
/// stiff, k_b, regime: above the stiff-regime pedestal mode it excites). The default keeps
/// every mode below 8× the 10X line and 8× ω_p: κ = 4 leaves 0.63 % p-p error on a stiff
/// pedestal (k_b = 2.1e8 N/m, 2788 rev/min, P-1), whose stiffness switching rings modes above
/// the cut-off (the error halves per doubling of κ; benches/README.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Reduction {
    /// Highest excitation order H kept (the loose link's harmonics of the shaft speed).
    pub harmonics: f64,
    /// Safety factor κ ≥ 1 on the highest kept frequency.
    pub factor: f64,
    /// Static correction vectors at the loose DOF, `(K⁻¹M)^{j−1} K⁻¹ e` for j = 1…order
    /// (1 = the residual flexibility; each further one removes the next term of the
    /// discarded modes' error `Σ φφᵀ (ω²/ω_k²)^j / ω_k²`). At least 1.
    pub static_order: usize,
}

impl Default for Reduction {
    fn default() -> Self {
        Self {
            harmonics: 10.0,
            factor: 8.0,
            static_order: 2,
        }
    }
}

impl Reduction {
    /// Check the parameters: H ≥ 1 and κ ≥ 1, finite.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        if !(self.harmonics.is_finite() && self.harmonics >= 1.0) {
            return Err(super::invalid(
                "reduction harmonics",
                format!("must be ≥ 1, got {}", self.harmonics),
            ));
        }
        if !(1..=8).contains(&self.static_order) {
            return Err(super::invalid(
                "reduction static_order",
                format!("must be in 1..=8, got {}", self.static_order),
            ));
        }
        if !(self.factor.is_finite() && self.factor >= 1.0) {
            return Err(super::invalid(
                "reduction factor",
                format!("must be ≥ 1, got {}", self.factor),
            ));
        }
        Ok(())
    }

    /// The cut-off ω_c (rad/s) at spin speed Ω and pedestal frequency ω_p (rad/s).
    pub fn cutoff(&self, omega: f64, omega_p: f64) -> f64 {
        self.factor * (self.harmonics * omega).max(omega_p)
    }
}

/// Magnitude below which a modal coordinate is set to zero (see [`ModalMap::run`]).
const FLUSH_TO_ZERO: f64 = 1e-200;
/// Steps between the flushes: a mode would need |λ| < 10^(−108/16) ≈ 2·10⁻⁷ per step to
/// fall from 1e-200 below the normal range (2.2e-308) in between.
const FLUSH_EVERY: usize = 16;

/// Steps between exact re-anchorings of the reduced path's rotating forcing phasor.
const ROTATION_ANCHOR: usize = 256;

/// Σ Re(a_k w_k) over padded SoA arrays, with LANES partial sums (deterministic order).
#[inline]
fn re_dot(ar: &[f64], ai: &[f64], wr: &[f64], wi: &[f64]) -> f64 {
    let mut acc = [0.0; LANES];
    for (((ar, ai), wr), wi) in ar
        .chunks_exact(LANES)
        .zip(ai.chunks_exact(LANES))
        .zip(wr.chunks_exact(LANES))
        .zip(wi.chunks_exact(LANES))
    {
        for l in 0..LANES {
            acc[l] += ar[l] * wr[l] - ai[l] * wi[l];
        }
    }
    acc.iter().sum()
}

/// The diagonalised constant-speed Newmark map of a system.
#[derive(Debug, Clone)]
pub struct ModalMap {
    omega: f64,
    dt: f64,
    /// Eigenvalues λ_k of the kept modes (split re/im for vectorisation).
    lr: Vec<f64>,
    li: Vec<f64>,
    /// γ_k = λ_k β₁_k + β₀_k.
    gr: Vec<f64>,
    gi: Vec<f64>,
    /// Weighted loose-DOF row of V.
    cr: Vec<f64>,
    ci: Vec<f64>,
    /// Initial w_0 (before g_0 is added) = Λ z_0.
    z0r: Vec<f64>,
    z0i: Vec<f64>,
    /// β₀, β₁ of kept modes.
    b0r: Vec<f64>,
    b0i: Vec<f64>,
    b1_loose: f64,
    /// Forcing steady state at the loose DOF and the initial state.
    ub_loose: Complex64,
    static_loose: f64,
    y0: f64,
    link: Option<LinkInfo>,
    /// Full V rows for arbitrary output DOFs (weighted, kept modes), computed on demand.
    v_rows: DMatrix<Complex64>,
    kept: Vec<usize>,
    ub_full: DVector<Complex64>,
    /// Steady states of the fault forces of order h ≠ 1: (h, full x̂_h, loose entry).
    extra: Vec<(u32, DVector<Complex64>, Complex64)>,
    static_full: DVector<f64>,
    beta1_full: Vec<Complex64>,
    x0: DVector<f64>,
    /// Which construction built the map (reported in the response).
    solver: Solver,
}

/// Inputs of [`ModalMap::from_parts`].
struct Parts<'a> {
    omega: f64,
    dt: f64,
    values: &'a [Complex64],
    kept: Vec<usize>,
    b0: &'a DVector<Complex64>,
    b1: &'a DVector<Complex64>,
    z0: &'a DVector<Complex64>,
    v_rows: DMatrix<Complex64>,
    loose_dof: Option<usize>,
    link: Option<LinkInfo>,
    y0: f64,
    ub_full: DVector<Complex64>,
    extra: Vec<(u32, DVector<Complex64>, Complex64)>,
    static_full: DVector<f64>,
    x0: DVector<f64>,
    solver: Solver,
}

/// The linear Newmark step of a system at a fixed speed (the loose link at k_ref, no regime
/// terms): the building block of the modal map, public for verification.
pub struct LinearNewmark<'a> {
    sys: &'a System,
    d: DMatrix<f64>,
    c: Coef,
    lu: LU<f64, Dyn, Dyn>,
    mchol: Cholesky<f64, Dyn>,
}

impl<'a> LinearNewmark<'a> {
    /// Factorise the effective matrix for speed Ω (rad/s) and step dt.
    pub fn new(
        sys: &'a System,
        omega: f64,
        params: super::NewmarkParams,
        dt: f64,
    ) -> Result<Self, DynamicsError> {
        let c = Coef::new(params, dt);
        let d = &sys.c + &sys.g * omega;
        let s = &sys.m * c.a[0] + &d * c.a[1] + &sys.k;
        let lu = s.lu();
        let mchol = sys
            .m
            .clone()
            .cholesky()
            .ok_or_else(|| DynamicsError::Singular("mass matrix".into()))?;
        Ok(Self {
            sys,
            d,
            c,
            lu,
            mchol,
        })
    }

    /// One step: `(q_{n+1}, q̇_{n+1})` from `(q_n, q̇_n)` and the loads f_n, f_{n+1}.
    pub fn step(
        &self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        f0: &DVector<f64>,
        f1: &DVector<f64>,
    ) -> (DVector<f64>, DVector<f64>) {
        let a = &self.c.a;
        let mut r = f0.clone();
        r.gemv(-1.0, &self.d, v, 1.0);
        r.gemv(-1.0, &self.sys.k, q, 1.0);
        let acc = self.mchol.solve(&r);
        let mut rhs = f1.clone();
        let t1 = q * a[0] + v * a[2] + &acc * a[3];
        rhs.gemv(1.0, &self.sys.m, &t1, 1.0);
        let t2 = q * a[1] + v * a[4] + &acc * a[5];
        rhs.gemv(1.0, &self.d, &t2, 1.0);
        let q1 = self.lu.solve(&rhs).unwrap_or(rhs);
        let acc1 = (&q1 - q) * a[0] - v * a[2] - &acc * a[3];
        let v1 = v + &acc * (self.c.dt * (1.0 - self.c.gamma)) + &acc1 * (self.c.dt * self.c.gamma);
        (q1, v1)
    }

    /// The step in balanced coordinates x = [q; dt·q̇] (entries of A are then O(1), which
    /// keeps the eigenvectors accurate; plain [q; q̇] mixes scales of 1/dt ≈ 10⁴–10⁵).
    fn step_state(&self, x: &DVector<f64>, f0: &DVector<f64>, f1: &DVector<f64>) -> DVector<f64> {
        let n = self.sys.len();
        let dt = self.c.dt;
        let q = x.rows(0, n).into_owned();
        let v = x.rows(n, n).into_owned() / dt;
        let (q1, v1) = self.step(&q, &v, f0, f1);
        stack(&q1, &v1, dt)
    }
}

/// Eigen-decomposition `A = V Λ V⁻¹` of a Newmark map with its conditioning guard (the
/// decomposition must reproduce A on two probe vectors to 1e-8 relative), and the modes kept
/// after folding conjugate pairs (one of each pair, weight 2; real modes weight 1).
#[allow(clippy::type_complexity)]
fn decompose(
    a: &DMatrix<f64>,
) -> Result<
    (
        crate::linalg::Eigen,
        DMatrix<Complex64>,
        Vec<usize>,
        Vec<f64>,
    ),
    DynamicsError,
> {
    let nn = a.nrows();
    let e = eig(a).map_err(DynamicsError::Eigen)?;
    let vinv = e.vectors.clone().try_inverse().ok_or_else(|| {
        DynamicsError::ModalMap("eigenvector matrix is singular (defective A)".into())
    })?;
    // Conditioning guard: the decomposition must reproduce A on probe vectors
    // (O(n²) per vector instead of an O(n³) reconstruction).
    let resid = {
        let mut worst: f64 = 0.0;
        for seed in 1..=2u64 {
            let x = DVector::from_fn(nn, |i, _| {
                (((i as u64 + 1) * seed * 2_654_435_761) % 1000) as f64 / 500.0 - 1.0
            });
            let ax = a * &x;
            let zx = &vinv * x.map(|v| Complex64::new(v, 0.0));
            let lz = DVector::from_fn(nn, |k, _| e.values[k] * zx[k]);
            let vx = &e.vectors * lz;
            let err = (0..nn).map(|i| (vx[i] - ax[i]).norm()).fold(0.0, f64::max);
            worst = worst.max(err / ax.amax().max(1e-300));
        }
        worst
    };
    if resid.is_nan() || resid > 1e-8 {
        return Err(DynamicsError::ModalMap(format!(
                "eigen-decomposition of the Newmark map is ill-conditioned (relative residual {resid:.1e})"
            )));
    }
    // Fold conjugate pairs.
    let scale = e
        .values
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
        .max(1e-300);
    let tol = 1e-9 * scale;
    let (mut kept, mut weights) = (Vec::new(), Vec::new());
    let (mut pos, mut neg) = (0, 0);
    for (k, l) in e.values.iter().enumerate() {
        if l.im > tol {
            kept.push(k);
            weights.push(2.0);
            pos += 1;
        } else if l.im < -tol {
            neg += 1;
        } else {
            kept.push(k);
            weights.push(1.0);
        }
    }
    if pos != neg {
        return Err(DynamicsError::ModalMap(
            "eigenvalues do not pair into conjugates".into(),
        ));
    }
    Ok((e, vinv, kept, weights))
}

fn stack(q: &DVector<f64>, v: &DVector<f64>, dt: f64) -> DVector<f64> {
    let n = q.len();
    let mut x = DVector::zeros(2 * n);
    x.rows_mut(0, n).copy_from(q);
    x.rows_mut(n, n).copy_from(&(v * dt));
    x
}

/// The one-step map A of a linear Newmark stepper on `dim` DOFs, built column by column:
/// A e_j = step(e_j, 0, 0).
fn step_matrix(st: &LinearNewmark, dim: usize) -> DMatrix<f64> {
    let zero = DVector::zeros(dim);
    let mut a = DMatrix::zeros(2 * dim, 2 * dim);
    for j in 0..2 * dim {
        let mut x = DVector::zeros(2 * dim);
        x[j] = 1.0;
        a.set_column(j, &st.step_state(&x, &zero, &zero));
    }
    a
}

/// A forcing order's steady state with its value at the loose DOF.
type OrderState = (u32, DVector<Complex64>, Complex64);

/// The steady states of the forcing orders other than 1X (`steady(h)` solves one).
fn other_orders(
    sys: &System,
    loose_dof: Option<usize>,
    mut steady: impl FnMut(u32) -> Result<DVector<Complex64>, DynamicsError>,
) -> Result<Vec<OrderState>, DynamicsError> {
    let mut extra = Vec::new();
    for order in forcing_orders(sys).into_iter().filter(|&h| h != 1) {
        let x = steady(order)?;
        let at_loose = loose_dof.map(|d| x[d]).unwrap_or_default();
        extra.push((order, x, at_loose));
    }
    Ok(extra)
}

/// The transient part of the initial state: x₀ minus every forced steady state.
fn transient_start(
    x0: &DVector<f64>,
    ub_full: &DVector<Complex64>,
    static_full: &DVector<f64>,
    extra: &[OrderState],
) -> DVector<f64> {
    let mut xt = x0 - ub_full.map(|z| z.re) - static_full;
    for (_, x, _) in extra {
        xt -= x.map(|z| z.re);
    }
    xt
}

impl ModalMap {
    /// Build the map for a constant-speed run (fails for a defective A, e.g. a free rotor).
    pub fn new(sys: &System, params: &SimParams) -> Result<Self, DynamicsError> {
        let SpeedProfile::Constant(_) = params.speed else {
            return Err(DynamicsError::ModalMap("needs a constant speed".into()));
        };
        let n = sys.len();
        let dt = params.dt();
        let (omega, _, _) = params.kinematics(0.0);
        let st = LinearNewmark::new(sys, omega, params.newmark, dt)?;
        let zero = DVector::zeros(n);
        let (e, vinv, kept, weights) = decompose(&step_matrix(&st, n))?;
        let link = link_info(sys);
        let loose_dof = link.map(|l| l.dof);
        let mut eload = DVector::zeros(n);
        if let Some(dof) = loose_dof {
            eload[dof] = 1.0;
        }
        let z2 = DVector::zeros(2 * n);
        let b0 = vinv.clone()
            * st.step_state(&z2, &eload, &zero)
                .map(|v| Complex64::new(v, 0.0));
        let b1 = vinv.clone()
            * st.step_state(&z2, &zero, &eload)
                .map(|v| Complex64::new(v, 0.0));
        // Unbalance (and order-h fault force) discrete steady states.
        let steady = |order: u32| -> Result<DVector<Complex64>, DynamicsError> {
            let fh = order_phasor(sys, omega, order);
            let (fr, fi) = (fh.map(|z| z.re), fh.map(|z| z.im));
            let cplx = |re: DVector<f64>, im: DVector<f64>| {
                DVector::from_fn(re.len(), |i, _| Complex64::new(re[i], im[i]))
            };
            let b0f = cplx(
                st.step_state(&z2, &fr, &zero),
                st.step_state(&z2, &fi, &zero),
            );
            let b1f = cplx(
                st.step_state(&z2, &zero, &fr),
                st.step_state(&z2, &zero, &fi),
            );
            let eith = Complex64::from_polar(1.0, order as f64 * omega * dt);
            let h = &vinv * (b0f + b1f * eith);
            let mut xm = DVector::from_element(2 * n, Complex64::new(0.0, 0.0));
            for k in 0..2 * n {
                let den = eith - e.values[k];
                if den.norm() < 1e-14 {
                    return Err(DynamicsError::ModalMap(format!(
                        "an undamped mode is exactly at {order}X resonance"
                    )));
                }
                xm[k] = h[k] / den;
            }
            Ok(&e.vectors * xm)
        };
        let ub_full = steady(1)?;
        let extra = other_orders(sys, loose_dof, steady)?;
        // Static part.
        let fs = sys.f_static.clone();
        let static_full = if fs.iter().any(|v| *v != 0.0) {
            let hs = &vinv
                * (st.step_state(&z2, &fs, &zero) + st.step_state(&z2, &zero, &fs))
                    .map(|v| Complex64::new(v, 0.0));
            let xs = DVector::from_fn(2 * n, |k, _| {
                hs[k] / (Complex64::new(1.0, 0.0) - e.values[k])
            });
            (&e.vectors * xs).map(|z| z.re)
        } else {
            DVector::zeros(2 * n)
        };
        // Initial modal state.
        let (q0, v0) = initial_state(sys, params)?;
        let x0 = stack(&q0, &v0, dt);
        let xt = transient_start(&x0, &ub_full, &static_full, &extra);
        let z0 = &vinv * xt.map(|v| Complex64::new(v, 0.0));
        let y0 = loose_dof.map(|d| x0[d]).unwrap_or(0.0);

        let v_rows = DMatrix::from_fn(n, kept.len(), |i, j| e.vectors[(i, kept[j])] * weights[j]);
        Ok(Self::from_parts(Parts {
            omega,
            dt,
            values: &e.values,
            kept,
            b0: &b0,
            b1: &b1,
            z0: &z0,
            v_rows,
            loose_dof,
            link,
            y0,
            ub_full,
            extra,
            static_full,
            x0,
            solver: Solver::Modal,
        }))
    }

    /// Build the map on a reduced (Ritz) basis: [`Solver::Reduced`].
    ///
    /// The basis T ([`RitzBasis`]) holds the undamped modes below the cut-off
    /// ω_c = κ·max(H·Ω, ω_p) ([`Reduction`]) and four correction vectors: the static
    /// residual flexibility K⁻¹e and the one-step Newmark flexibility S⁻¹e at the loose
    /// DOF e (S = a₀M + a₁(C + ΩG) + K: the regime solve's scalar b = eᵀS⁻¹e is then exact),
    /// and the initial transient's displacement and velocity. The Galerkin projection
    /// `M_r = TᵀMT`, `D_r = Tᵀ(C + ΩG)T`, `K_r = TᵀKT` carries the transient x̃ and the
    /// loose-link force; the forcing's steady states stay exact and full-size, solved directly
    /// for the discrete map at z = e^{ihΩdt}:
    /// ```text
    /// (s_a M + s_v D + K) Q = F,   V = s_v Q,
    /// s_a = (z−1)² / (dt² d),  s_v = p (z−1) / (dt d),
    /// p = (1−γ) + γz,  d = p + ((½−β) + βz)(z−1)
    /// ```
    /// (z = 1 gives the static deflection K Q = f_s; for β = ¼, γ = ½, s_v = (2/dt)(z−1)/(z+1)
    /// and s_a = s_v²). Probes read `T[dof, ·]` times the reduced state. Only the error of the
    /// discarded modes' *dynamics* remains; tests/reduced.rs bounds it against the full map.
    pub fn reduced(
        sys: &System,
        params: &SimParams,
        red: &Reduction,
    ) -> Result<Self, DynamicsError> {
        let SpeedProfile::Constant(_) = params.speed else {
            return Err(DynamicsError::ModalMap("needs a constant speed".into()));
        };
        red.validate()?;
        let n = sys.len();
        let dt = params.dt();
        let (omega, _, _) = params.kinematics(0.0);
        let link = link_info(sys);
        let loose_dof = link.map(|l| l.dof);
        let d = &sys.c + &sys.g * omega;
        let (beta, gamma) = (params.newmark.beta, params.newmark.gamma);
        let cplx = |x: &DVector<f64>| x.map(|v| Complex64::new(v, 0.0));
        // Exact discrete steady state of the full map under F e^{ihΩt_n}: [Q; dt·V].
        let steady =
            |order: u32, f: &DVector<Complex64>| -> Result<DVector<Complex64>, DynamicsError> {
                let one = Complex64::new(1.0, 0.0);
                let z = Complex64::from_polar(1.0, order as f64 * omega * dt);
                let p = (1.0 - gamma) + gamma * z;
                let den = p + ((0.5 - beta) + beta * z) * (z - one);
                let sa = (z - one) * (z - one) / (den * dt * dt);
                let sv = p * (z - one) / (den * dt);
                let s = DMatrix::from_fn(n, n, |i, j| {
                    sa * sys.m[(i, j)] + sv * d[(i, j)] + Complex64::new(sys.k[(i, j)], 0.0)
                });
                let q = s.lu().solve(f).ok_or_else(|| {
                    DynamicsError::ModalMap(format!(
                    "the discrete {order}X steady state is singular (an undamped mode at resonance)"
                ))
                })?;
                let mut x = DVector::from_element(2 * n, Complex64::new(0.0, 0.0));
                x.rows_mut(0, n).copy_from(&q);
                x.rows_mut(n, n).copy_from(&(&q * (sv * dt)));
                Ok(x)
            };
        let ub_full = steady(1, &order_phasor(sys, omega, 1))?;
        let extra = other_orders(sys, loose_dof, |h| steady(h, &order_phasor(sys, omega, h)))?;
        let fs = sys.f_static.clone();
        let static_full = if fs.iter().any(|v| *v != 0.0) {
            steady(0, &cplx(&fs))?.map(|z| z.re)
        } else {
            DVector::zeros(2 * n)
        };
        let (q0, v0) = initial_state(sys, params)?;
        let x0 = stack(&q0, &v0, dt);
        let xt = transient_start(&x0, &ub_full, &static_full, &extra);
        let y0 = loose_dof.map(|d| x0[d]).unwrap_or(0.0);
        // Correction vectors and the basis.
        let mut corrections = Vec::new();
        let mut eload = DVector::zeros(n);
        if let Some(dof) = loose_dof {
            eload[dof] = 1.0;
            let c = Coef::new(params.newmark, dt);
            let s_eff = &sys.m * c.a[0] + &d * c.a[1] + &sys.k;
            let k_lu = sys.k.clone().lu();
            let singular =
                |what: &str| DynamicsError::Singular(format!("{what} (residual flexibility)"));
            let mut psi = k_lu
                .solve(&eload)
                .ok_or_else(|| singular("stiffness matrix"))?;
            for _ in 1..red.static_order {
                let next = k_lu
                    .solve(&(&sys.m * &psi))
                    .ok_or_else(|| singular("stiffness matrix"))?;
                corrections.push(std::mem::replace(&mut psi, next));
            }
            corrections.push(psi);
            let s_psi = s_eff
                .lu()
                .solve(&eload)
                .ok_or_else(|| singular("effective Newmark matrix"))?;
            corrections.push(s_psi);
        }
        corrections.push(xt.rows(0, n).into_owned());
        corrections.push(xt.rows(n, n).into_owned());
        let wp = loose_dof
            .map(|dof| (sys.k[(dof, dof)] / sys.m[(dof, dof)]).max(0.0).sqrt())
            .unwrap_or(0.0);
        let cutoff = red.cutoff(omega, wp);
        let basis = RitzBasis::new(&sys.m, &sys.k, cutoff, &corrections)
            .map_err(|e| DynamicsError::Basis(Box::new(e)))?;
        let t = &basis.t;
        let m = basis.len();
        let sys_r = basis.project_system(sys);
        let st = LinearNewmark::new(&sys_r, omega, params.newmark, dt)?;
        let zero = DVector::zeros(m);
        let (e, vinv, kept, weights) = decompose(&step_matrix(&st, m))?;
        let er = t.transpose() * &eload;
        let z2 = DVector::zeros(2 * m);
        let b0 = &vinv * cplx(&st.step_state(&z2, &er, &zero));
        let b1 = &vinv * cplx(&st.step_state(&z2, &zero, &er));
        // Initial reduced state: the M-orthogonal projection (exact: x̃₀ is in the span).
        let mt = t.transpose() * &sys.m;
        let mut xr = DVector::zeros(2 * m);
        xr.rows_mut(0, m).copy_from(&(&mt * xt.rows(0, n)));
        xr.rows_mut(m, m).copy_from(&(&mt * xt.rows(n, n)));
        let z0 = &vinv * cplx(&xr);
        // Physical displacement rows of the kept modes: T · V_q.
        let vq = DMatrix::from_fn(m, kept.len(), |i, j| e.vectors[(i, kept[j])] * weights[j]);
        let v_rows = t.map(|v| Complex64::new(v, 0.0)) * vq;
        Ok(Self::from_parts(Parts {
            omega,
            dt,
            values: &e.values,
            kept,
            b0: &b0,
            b1: &b1,
            z0: &z0,
            v_rows,
            loose_dof,
            link,
            y0,
            ub_full,
            extra,
            static_full,
            x0,
            solver: Solver::Reduced,
        }))
    }

    /// Which construction built the map ([`Solver::Modal`] or [`Solver::Reduced`]).
    pub fn solver(&self) -> Solver {
        self.solver
    }

    /// The per-mode arrays of the map from a decomposition (shared by the full and the
    /// reduced construction; `v_rows` holds the weighted physical rows of the kept modes).
    fn from_parts(p: Parts<'_>) -> Self {
        let Parts {
            omega,
            dt,
            values,
            kept,
            b0,
            b1,
            z0,
            v_rows,
            loose_dof,
            link,
            y0,
            ub_full,
            extra,
            static_full,
            x0,
            solver,
        } = p;
        let nm = values.len();
        let pick = |v: &DVector<Complex64>| -> (Vec<f64>, Vec<f64>) {
            (
                kept.iter().map(|&k| v[k].re).collect(),
                kept.iter().map(|&k| v[k].im).collect(),
            )
        };
        let lam = DVector::from_vec(values.to_vec());
        let (lr, li) = pick(&lam);
        let gam = DVector::from_fn(nm, |k, _| lam[k] * b1[k] + b0[k]);
        let (gr, gi) = pick(&gam);
        let lz0 = DVector::from_fn(nm, |k, _| lam[k] * z0[k]);
        let (z0r, z0i) = pick(&lz0);
        let (b0r, b0i) = pick(b0);
        let crow = |dof: usize| -> (Vec<f64>, Vec<f64>) {
            (
                (0..kept.len()).map(|j| v_rows[(dof, j)].re).collect(),
                (0..kept.len()).map(|j| v_rows[(dof, j)].im).collect(),
            )
        };
        let (cr, ci) = loose_dof
            .map(crow)
            .unwrap_or((vec![0.0; kept.len()], vec![0.0; kept.len()]));
        let beta1_full: Vec<Complex64> = kept.iter().map(|&k| b1[k]).collect();
        let b1_loose = match loose_dof {
            Some(dof) => (0..kept.len())
                .map(|j| (v_rows[(dof, j)] * beta1_full[j]).re)
                .sum(),
            None => 0.0,
        };
        let pad = |mut v: Vec<f64>| {
            v.resize(kept.len().div_ceil(LANES) * LANES, 0.0);
            v
        };
        let (lr, li, gr, gi, cr, ci) = (pad(lr), pad(li), pad(gr), pad(gi), pad(cr), pad(ci));
        let (z0r, z0i, b0r, b0i) = (pad(z0r), pad(z0i), pad(b0r), pad(b0i));
        Self {
            omega,
            dt,
            lr,
            li,
            gr,
            gi,
            cr,
            ci,
            z0r,
            z0i,
            b0r,
            b0i,
            b1_loose,
            ub_loose: loose_dof.map(|d| ub_full[d]).unwrap_or_default(),
            static_loose: loose_dof.map(|d| static_full[d]).unwrap_or(0.0),
            y0,
            link,
            v_rows,
            kept,
            ub_full,
            extra,
            static_full,
            beta1_full,
            x0,
            solver,
        }
    }

    /// Initial displacement of a DOF (the state the run starts from).
    fn x0_probe(&self, dof: usize) -> f64 {
        self.x0[dof]
    }

    /// Replace the loose link's law (k_b, k_b1, δ1, force law) without rebuilding the map.
    ///
    /// The linear part holds k_ref (the k_b the map was built with) and the link enters only
    /// as the remainder g = −(F(y) − k_ref·y), so any law is exact with the same map: sweeps
    /// over k_b1, δ1 or even k_b reuse one eigen-decomposition. Fails without a loose link.
    pub fn set_law(&mut self, law: super::LoosePedestal) -> Result<(), DynamicsError> {
        match &mut self.link {
            Some(l) => {
                l.law = law;
                Ok(())
            }
            None => Err(DynamicsError::ModalMap(
                "the system has no loose link".into(),
            )),
        }
    }

    /// Run the map and record the probes.
    pub fn run(
        &self,
        probes: &[(String, usize)],
        params: &SimParams,
    ) -> Result<Response, DynamicsError> {
        let m = self.lr.len();
        let m_kept = self.kept.len();
        let np = probes.len();
        let dt = self.dt;
        let (or, oi): (Vec<Vec<f64>>, Vec<Vec<f64>>) = probes
            .iter()
            .map(|(_, dof)| {
                let mut r: Vec<f64> = (0..m_kept).map(|j| self.v_rows[(*dof, j)].re).collect();
                let mut i: Vec<f64> = (0..m_kept).map(|j| self.v_rows[(*dof, j)].im).collect();
                r.resize(m, 0.0);
                i.resize(m, 0.0);
                (r, i)
            })
            .unzip();
        let o_b1: Vec<f64> = probes
            .iter()
            .map(|(_, dof)| {
                (0..m_kept)
                    .map(|j| (self.v_rows[(*dof, j)] * self.beta1_full[j]).re)
                    .sum()
            })
            .collect();
        let o_ub: Vec<Complex64> = probes.iter().map(|(_, d)| self.ub_full[*d]).collect();
        let o_st: Vec<f64> = probes.iter().map(|(_, d)| self.static_full[*d]).collect();
        // Fault-force steady states at the probes: [order][probe].
        let o_ex: Vec<Vec<Complex64>> = self
            .extra
            .iter()
            .map(|(_, x, _)| probes.iter().map(|(_, d)| x[*d]).collect())
            .collect();
        let mut ex_rot = vec![Complex64::new(0.0, 0.0); self.extra.len()];

        let n_out = (params.duration_s * params.fs_hz).round().max(1.0) as usize;
        let mut rec = Recorder::new(np, dt, params.settle_s, params.fs_hz, n_out);
        let n_steps = rec.steps_needed();
        let mut stats = Stats {
            factorizations: 1,
            ..Stats::default()
        };
        // g_0 from the initial state.
        let mut regime = self
            .link
            .map(|l| l.law.regime(self.y0))
            .unwrap_or(Regime::Below);
        let mut g = match self.link {
            Some(l) => {
                let (k, f0) = l.law.branch(regime);
                -((k - l.k_ref) * self.y0 + f0)
            }
            None => 0.0,
        };
        // w_0 = Λ z_0 + β₀ g_0
        let mut wr: Vec<f64> = (0..m).map(|k| self.z0r[k] + self.b0r[k] * g).collect();
        let mut wi: Vec<f64> = (0..m).map(|k| self.z0i[k] + self.b0i[k] * g).collect();
        let mut dot_c = re_dot(&self.cr, &self.ci, &wr, &wi);
        let mut vals = vec![0.0; np];
        let mut max_y = f64::NEG_INFINITY;
        let mut link_acc = LinkAccumulator::new(
            dt,
            params.settle_s,
            (n_out.saturating_sub(1)) as f64 / params.fs_hz,
            params.steps_per_rev,
        );
        if rec.wants(0) {
            for p in 0..np {
                vals[p] = self.x0_probe(probes[p].1);
            }
            rec.push(0, &vals);
        }
        let w = self.omega;
        // The reduced path turns e^{iΩt} by e^{iΩdt} per step (one complex product instead of
        // a sin/cos), re-anchored on the exact value every ROTATION_ANCHOR steps (drift
        // ≤ ~1e-14); the full map keeps its exact sin/cos (its outputs are pinned).
        let rotate = self.solver == Solver::Reduced;
        let turn = Complex64::from_polar(1.0, w * dt);
        let mut rot = Complex64::new(1.0, 0.0);
        for step in 0..n_steps {
            let t1 = (step + 1) as f64 * dt;
            let (s1, c1) = if rotate && (step + 1) % ROTATION_ANCHOR != 0 {
                rot *= turn;
                (rot.im, rot.re)
            } else {
                let sc = (w * t1).sin_cos();
                rot = Complex64::new(sc.1, sc.0);
                sc
            };
            let forcing = |p: Complex64| p.re * c1 - p.im * s1;
            // e^{ihΩt} = (e^{iΩt})^h of each fault-force order: products, no extra sin/cos.
            for (k, (order, _, _)) in self.extra.iter().enumerate() {
                ex_rot[k] = Complex64::new(c1, s1).powu(*order);
            }
            // Predicted loose displacement without g_{n+1}, then the exact regime solve.
            let y = match self.link {
                Some(l) => {
                    let mut a = dot_c + forcing(self.ub_loose) + self.static_loose;
                    for (k, (_, _, xl)) in self.extra.iter().enumerate() {
                        a += (xl * ex_rot[k]).re;
                    }
                    let sol = solve_scalar(&l.law, l.k_ref, a, self.b1_loose, regime);
                    stats.iterations += sol.iterations as usize;
                    if sol.regime != regime {
                        stats.regime_switches += 1;
                    }
                    if sol.on_boundary {
                        stats.boundary_steps += 1;
                    }
                    regime = sol.regime;
                    g = sol.g;
                    sol.y
                }
                None => 0.0,
            };
            if !y.is_finite() || y.abs() > 10.0 {
                check_finite(step + 1, t1, y, &DVector::zeros(0))?;
            }
            stats.steps += 1;
            let record = rec.wants(step + 1);
            if record {
                // Outputs at n+1 from w_n: Re Σ o_k (w_k + β₁_k g).
                for p in 0..np {
                    let s = re_dot(&or[p], &oi[p], &wr, &wi);
                    vals[p] = s + o_b1[p] * g + forcing(o_ub[p]) + o_st[p];
                    for (k, ox) in o_ex.iter().enumerate() {
                        vals[p] += (ox[p] * ex_rot[k]).re;
                    }
                }
                if let Some(l) = &self.link {
                    if link_acc.wants(step + 1) {
                        // The force the step used: F = k_ref·y − g (g is the remainder).
                        link_acc.push(&l.law, y, l.k_ref * y - g);
                    }
                }
                rec.push(step + 1, &vals);
                if t1 >= params.settle_s {
                    max_y = max_y.max(y);
                }
                if rec.done() {
                    break;
                }
            }
            // w_{n+1} = Λ w_n + γ g_{n+1}, and the loose-row dot for the next step.
            let mut acc = [0.0; LANES];
            for (((((((wr, wi), lr), li), gr), gi), cr), ci) in wr
                .chunks_exact_mut(LANES)
                .zip(wi.chunks_exact_mut(LANES))
                .zip(self.lr.chunks_exact(LANES))
                .zip(self.li.chunks_exact(LANES))
                .zip(self.gr.chunks_exact(LANES))
                .zip(self.gi.chunks_exact(LANES))
                .zip(self.cr.chunks_exact(LANES))
                .zip(self.ci.chunks_exact(LANES))
            {
                for l in 0..LANES {
                    let nr = lr[l] * wr[l] - li[l] * wi[l] + gr[l] * g;
                    let ni = lr[l] * wi[l] + li[l] * wr[l] + gi[l] * g;
                    wr[l] = nr;
                    wi[l] = ni;
                    acc[l] += cr[l] * nr - ci[l] * ni;
                }
            }
            dot_c = acc.iter().sum();
            // Every FLUSH_EVERY steps a decayed mode is set to exact zero before it turns
            // subnormal: subnormal arithmetic made a tight record (g ≡ 0, every mode
            // decaying) 10× slower, and below 1e-200 a mode adds nothing that rounding
            // keeps in outputs of ≥ 1e-22 m (outputs are byte-identical).
            if step % FLUSH_EVERY == 0 {
                for (r, i) in wr.iter_mut().zip(wi.iter_mut()) {
                    if r.abs() < FLUSH_TO_ZERO && i.abs() < FLUSH_TO_ZERO {
                        (*r, *i) = (0.0, 0.0);
                    }
                }
            }
        }
        // The given value, not rad_s_to_rpm(Ω) (which reads 4000 back as 3999.9999999999995).
        let rpm = match params.speed {
            super::SpeedProfile::Constant(r) => r,
            super::SpeedProfile::Ramp { from, .. } => from,
        };
        Ok(Response {
            t0: params.settle_s,
            fs_hz: params.fs_hz,
            names: probes.iter().map(|(n, _)| n.clone()).collect(),
            channels: rec.finish(),
            rpm,
            max_loose_y: self.link.map(|_| max_y),
            contact: self.link.map(|l| max_y > l.law.delta1),
            link_stats: self.link.and_then(|_| link_acc.finish()),
            stats,
            solver: self.solver,
            timing: super::SimTiming::default(),
        })
    }
}
