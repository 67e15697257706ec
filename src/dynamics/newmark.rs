//! The reference integrator: Newmark-β in displacement form with the loose link implicit.
//!
//! ```text
//! S_r q_{n+1} = f_{n+1} − f0_r e + M(a₀q_n + a₂v_n + a₃a_n) + D(a₁q_n + a₄v_n + a₅a_n)
//! S_r = a₀M + a₁D + K + (k_r − k_ref) e eᵀ,   D = C + ΩG
//! a_{n+1} = a₀(q_{n+1} − q_n) − a₂v_n − a₃a_n,   v_{n+1} = v_n + dt((1−γ)a_n + γa_{n+1})
//! a₀ = 1/(βdt²), a₁ = γ/(βdt), a₂ = 1/(βdt), a₃ = 1/(2β) − 1, a₄ = γ/β − 1, a₅ = dt(γ/β − 2)/2
//! ```
//! The regime r of the step is iterated until the solved y is in r (the factorisation of each
//! S_r is cached); a cycle means the solution sits on a regime boundary (the secant law's
//! force jump), where y is held at the boundary with a Sherman–Morrison-style correction
//! `q += μ S_r⁻¹ e`.
//!
//! # References
//! Newmark (1959), J. Eng. Mech. Div. ASCE 85; Bathe, *Finite Element Procedures* §9.2.4.

use super::link_stats::LinkAccumulator;
use super::{
    invalid, DynamicsError, InitialState, LoosePedestal, Recorder, Regime, Response, SimParams,
    Solver, SpeedProfile, Stats,
};
use crate::dynamics::harmonic::harmonic_state;
use crate::fe::System;
use nalgebra::{DMatrix, DVector, LU};
use serde::Serialize;

/// Newmark-β parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NewmarkParams {
    /// β.
    pub beta: f64,
    /// γ.
    pub gamma: f64,
}

impl NewmarkParams {
    /// Average acceleration (trapezoidal): β = 1/4, γ = 1/2; unconditionally stable,
    /// second order, no numerical damping.
    pub const AVERAGE_ACCELERATION: Self = Self {
        beta: 0.25,
        gamma: 0.5,
    };

    /// Unconditional stability needs γ ≥ 1/2 and β ≥ (γ + 1/2)²/4.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let (b, g) = (self.beta, self.gamma);
        if !(g.is_finite() && (0.5..=1.0).contains(&g)) {
            return Err(invalid(
                "gamma",
                format!("must be in [0.5, 1] (γ < 1/2 is unstable), got {g}"),
            ));
        }
        let bmin = (g + 0.5) * (g + 0.5) / 4.0;
        if !(b.is_finite() && b >= bmin - 1e-12 && b <= 1.0) {
            return Err(invalid(
                "beta",
                format!(
                    "must be in [(γ+1/2)²/4, 1] = [{bmin}, 1] for unconditional stability, got {b}"
                ),
            ));
        }
        Ok(())
    }
}

/// Newmark integration constants.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Coef {
    pub dt: f64,
    pub gamma: f64,
    pub a: [f64; 6],
}

impl Coef {
    pub fn new(p: NewmarkParams, dt: f64) -> Self {
        let (b, g) = (p.beta, p.gamma);
        Self {
            dt,
            gamma: g,
            a: [
                1.0 / (b * dt * dt),
                g / (b * dt),
                1.0 / (b * dt),
                1.0 / (2.0 * b) - 1.0,
                g / b - 1.0,
                dt * (g / b - 2.0) / 2.0,
            ],
        }
    }
}

/// Loose-link data the integrators need.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinkInfo {
    pub dof: usize,
    pub law: LoosePedestal,
    pub k_ref: f64,
}

pub(crate) fn link_info(sys: &System) -> Option<LinkInfo> {
    sys.loose.map(|l| LinkInfo {
        dof: l.dof,
        law: LoosePedestal {
            kb: l.kb,
            kb1: l.kb1,
            delta1: l.delta1,
            law: l.law,
        },
        k_ref: l.k_in_matrix,
    })
}

/// Static deflection under the constant load, `K q_s = f_s` (zero without gravity).
pub(crate) fn static_state(sys: &System) -> Result<DVector<f64>, DynamicsError> {
    if sys.f_static.iter().all(|v| *v == 0.0) {
        return Ok(DVector::zeros(sys.len()));
    }
    sys.k
        .clone()
        .lu()
        .solve(&sys.f_static)
        .ok_or_else(|| DynamicsError::Singular("stiffness matrix (static deflection)".into()))
}

/// Initial `(q, v)` for a run: rest, or the linear (tight) steady state plus static deflection.
pub(crate) fn initial_state(
    sys: &System,
    params: &SimParams,
) -> Result<(DVector<f64>, DVector<f64>), DynamicsError> {
    let n = sys.len();
    match &params.initial {
        InitialState::Rest => Ok((DVector::zeros(n), DVector::zeros(n))),
        InitialState::Given { q, v } => {
            if q.len() != n || v.len() != n {
                return Err(invalid(
                    "initial",
                    format!(
                        "needs {n} displacements and {n} velocities, got {} and {}",
                        q.len(),
                        v.len()
                    ),
                ));
            }
            Ok((DVector::from_column_slice(q), DVector::from_column_slice(v)))
        }
        InitialState::LinearSteadyState => {
            let (omega, _, _) = params.kinematics(0.0);
            let (q, v) = harmonic_state(sys, omega, 0.0)?;
            Ok((q + static_state(sys)?, v))
        }
    }
}

fn effective(
    sys: &System,
    d: &DMatrix<f64>,
    c: &Coef,
    link: Option<(&LinkInfo, Regime)>,
) -> DMatrix<f64> {
    let mut s = &sys.m * c.a[0] + d * c.a[1] + &sys.k;
    if let Some((l, r)) = link {
        let (k, _) = l.law.branch(r);
        s[(l.dof, l.dof)] += k - l.k_ref;
    }
    s
}

pub(crate) fn check_finite(
    step: usize,
    time: f64,
    y: f64,
    q: &DVector<f64>,
) -> Result<(), DynamicsError> {
    const LIMIT: f64 = 10.0; // metres: no rotor moves this far
    if !y.is_finite() || y.abs() > LIMIT || q.iter().any(|v| !v.is_finite() || v.abs() > LIMIT) {
        return Err(DynamicsError::Diverged {
            step,
            time,
            what: "state is non-finite or beyond 10 m".into(),
        });
    }
    Ok(())
}

/// A cached factorisation of S_r and S_r⁻¹e.
type Factor = (LU<f64, nalgebra::Dyn, nalgebra::Dyn>, DVector<f64>);

/// Run the reference integrator.
pub fn run_reference(
    sys: &System,
    probes: &[(String, usize)],
    params: &SimParams,
) -> Result<Response, DynamicsError> {
    let n = sys.len();
    let dt = params.dt();
    let c = Coef::new(params.newmark, dt);
    let link = link_info(sys);
    let ramp = matches!(params.speed, SpeedProfile::Ramp { .. });
    let f_s = sys.f_static.clone();

    let (mut q, mut v) = initial_state(sys, params)?;
    let (omega0, theta0, alpha0) = params.kinematics(0.0);
    let mut d = &sys.c + &sys.g * omega0;
    let mut f = DVector::zeros(n);
    sys.unbalance_force(theta0, omega0, alpha0, &mut f);
    sys.add_harmonic_force(theta0, &mut f);
    f += &f_s;
    let mut regime = link
        .map(|l| l.law.regime(q[l.dof]))
        .unwrap_or(Regime::Below);
    if let Some(l) = &link {
        let (k, f0) = l.law.branch(regime);
        f[l.dof] -= (k - l.k_ref) * q[l.dof] + f0;
    }
    // a_0 from the equation of motion.
    let mchol = sys
        .m
        .clone()
        .cholesky()
        .ok_or_else(|| DynamicsError::Singular("mass matrix".into()))?;
    let mut a = {
        let mut r = f.clone();
        r.gemv(-1.0, &d, &v, 1.0);
        r.gemv(-1.0, &sys.k, &q, 1.0);
        mchol.solve(&r)
    };

    let n_out = (params.duration_s * params.fs_hz).round().max(1.0) as usize;
    let mut rec = Recorder::new(probes.len(), dt, params.settle_s, params.fs_hz, n_out);
    let n_steps = rec.steps_needed();
    let mut stats = Stats::default();
    let mut cache: [Option<Factor>; 3] = [None, None, None];
    let mut rhs = DVector::zeros(n);
    let mut rhs_r = DVector::zeros(n);
    let mut tmp = DVector::zeros(n);
    let mut q_new = DVector::zeros(n);
    let mut vals = vec![0.0; probes.len()];
    let mut max_y = f64::NEG_INFINITY;
    let mut acc = LinkAccumulator::new(
        dt,
        params.settle_s,
        (n_out.saturating_sub(1)) as f64 / params.fs_hz,
        params.steps_per_rev,
    );
    if rec.wants(0) {
        for (k, (_, dof)) in probes.iter().enumerate() {
            vals[k] = q[*dof];
        }
        rec.push(0, &vals);
    }

    for step in 0..n_steps {
        let t1 = (step + 1) as f64 * dt;
        let (omega, theta, alpha) = params.kinematics(t1);
        if ramp {
            d = &sys.c + &sys.g * omega;
            cache = [None, None, None];
        }
        sys.unbalance_force(theta, omega, alpha, &mut f);
        sys.add_harmonic_force(theta, &mut f);
        f += &f_s;
        // rhs = f + M(a0 q + a2 v + a3 a) + D(a1 q + a4 v + a5 a)
        rhs.copy_from(&f);
        tmp.copy_from(&q);
        tmp *= c.a[0];
        tmp.axpy(c.a[2], &v, 1.0);
        tmp.axpy(c.a[3], &a, 1.0);
        rhs.gemv(1.0, &sys.m, &tmp, 1.0);
        tmp.copy_from(&q);
        tmp *= c.a[1];
        tmp.axpy(c.a[4], &v, 1.0);
        tmp.axpy(c.a[5], &a, 1.0);
        rhs.gemv(1.0, &d, &tmp, 1.0);

        let mut r = regime;
        let mut visited = [false; 3];
        let mut iters = 0;
        let mut mu_step = 0.0;
        loop {
            iters += 1;
            visited[r as usize] = true;
            let slot = r as usize;
            if cache[slot].is_none() {
                let s = effective(sys, &d, &c, link.as_ref().map(|l| (l, r)));
                let lu = s.lu();
                let mut z = DVector::zeros(n);
                if let Some(l) = &link {
                    z[l.dof] = 1.0;
                    if !lu.solve_mut(&mut z) {
                        return Err(DynamicsError::Singular(format!(
                            "regime {r:?} at step {step}"
                        )));
                    }
                }
                stats.factorizations += 1;
                cache[slot] = Some((lu, z));
            }
            let Some((lu, z)) = &cache[slot] else {
                unreachable!()
            };
            rhs_r.copy_from(&rhs);
            if let Some(l) = &link {
                rhs_r[l.dof] -= l.law.branch(r).1;
            }
            if !lu.solve_mut(&mut rhs_r) {
                return Err(DynamicsError::Singular(format!(
                    "regime {r:?} at step {step}"
                )));
            }
            q_new.copy_from(&rhs_r);
            let Some(l) = &link else { break };
            let y = q_new[l.dof];
            let r_new = l.law.regime(y);
            if r_new == r {
                break;
            }
            if visited[r_new as usize] || iters >= 4 {
                if let Some(yb) = l.law.boundary(r, r_new) {
                    let mu = (yb - y) / z[l.dof];
                    q_new.axpy(mu, z, 1.0);
                    q_new[l.dof] = yb;
                    mu_step = mu;
                    stats.boundary_steps += 1;
                }
                break;
            }
            r = r_new;
        }
        stats.iterations += iters;
        if r != regime {
            stats.regime_switches += 1;
        }
        regime = r;
        // a_{n+1}, v_{n+1}
        tmp.copy_from(&q_new);
        tmp -= &q;
        tmp *= c.a[0];
        tmp.axpy(-c.a[2], &v, 1.0);
        tmp.axpy(-c.a[3], &a, 1.0);
        v.axpy(c.dt * (1.0 - c.gamma), &a, 1.0);
        v.axpy(c.dt * c.gamma, &tmp, 1.0);
        a.copy_from(&tmp);
        q.copy_from(&q_new);
        let y = link.map(|l| q[l.dof]).unwrap_or(0.0);
        check_finite(step + 1, t1, y, &q)?;
        stats.steps += 1;
        if let Some(l) = &link {
            if acc.wants(step + 1) {
                // The force the step used: regime branch minus the boundary load μ.
                let (k, f0) = l.law.branch(r);
                acc.push(&l.law, y, k * y + f0 - mu_step);
            }
        }
        if rec.wants(step + 1) {
            for (k, (_, dof)) in probes.iter().enumerate() {
                vals[k] = q[*dof];
            }
            rec.push(step + 1, &vals);
            if t1 >= params.settle_s {
                max_y = max_y.max(y);
            }
        }
        if rec.done() {
            break;
        }
    }
    let (rpm0, _) = match params.speed {
        SpeedProfile::Constant(r) => (r, r),
        SpeedProfile::Ramp { from, to } => (from, to),
    };
    Ok(Response {
        t0: params.settle_s,
        fs_hz: params.fs_hz,
        names: probes.iter().map(|(n, _)| n.clone()).collect(),
        channels: rec.finish(),
        rpm: rpm0,
        max_loose_y: link.map(|_| max_y),
        contact: link.map(|l| max_y > l.law.delta1),
        link_stats: link.and_then(|_| acc.finish()),
        stats,
        solver: Solver::Reference,
        timing: super::SimTiming::default(),
    })
}
