//! Frequency-domain unbalance response of the linear (tight) system:
//!
//! ```text
//! (K − Ω²M + iΩ(C + ΩG)) X = F,   F_y = m r Ω² e^{iφ},  F_z = −i m r Ω² e^{iφ}
//! q(t) = Re(X e^{iΩt})   (so f_y = m r Ω² cos(Ωt+φ), f_z = m r Ω² sin(Ωt+φ))
//! ```
//! The peak-to-peak amplitude of a DOF is 2|X_j|.
//!
//! Synchronous fault forces ([`crate::fe::HarmonicLoad`]) of order h are solved at their own
//! frequency hΩ, the gyroscopic matrix keeping the spin speed Ω:
//!
//! ```text
//! (K − (hΩ)²M + ihΩ(C + ΩG)) X_h = F_h,   q(t) = Σ_h Re(X_h e^{ihΩt})
//! ```

use super::DynamicsError;
use crate::fe::{assemble, LinkStiffness, System};
use crate::modal::rpm_to_rad_s;
use crate::model::Model;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

/// Complex unbalance force amplitude vector F at speed Ω.
pub fn unbalance_phasor(sys: &System, omega: f64) -> DVector<Complex64> {
    let mut f = DVector::from_element(sys.len(), Complex64::new(0.0, 0.0));
    for u in &sys.unbalances {
        let a = Complex64::from_polar(u.mr * omega * omega, u.phase);
        f[u.y] += a;
        f[u.z] += a * Complex64::new(0.0, -1.0);
    }
    f
}

/// Complex amplitude vector F_h of the order-h forcing: the unbalance (order 1 only) plus the
/// synchronous fault forces of that order, `F_y = A e^{iφ}`, `F_z = −i A e^{iφ}`.
pub fn order_phasor(sys: &System, omega: f64, order: u32) -> DVector<Complex64> {
    let mut f = if order == 1 {
        unbalance_phasor(sys, omega)
    } else {
        DVector::from_element(sys.len(), Complex64::new(0.0, 0.0))
    };
    for h in sys.harmonic_loads.iter().filter(|h| h.order == order) {
        let a = Complex64::from_polar(h.amplitude, h.phase);
        f[h.y] += a;
        f[h.z] += a * Complex64::new(0.0, -1.0);
    }
    f
}

/// The orders present in the forcing: 1 (always, the unbalance) and those of the fault forces,
/// ascending.
pub fn forcing_orders(sys: &System) -> Vec<u32> {
    let mut o: Vec<u32> = std::iter::once(1)
        .chain(sys.harmonic_loads.iter().map(|h| h.order))
        .collect();
    o.sort_unstable();
    o.dedup();
    o
}

/// Steady-state complex amplitudes X of every DOF at speed Ω (rad/s): the 1X response.
pub fn harmonic_response(sys: &System, omega: f64) -> Result<DVector<Complex64>, DynamicsError> {
    harmonic_response_order(sys, omega, 1)
}

/// Steady-state complex amplitudes X_h of the order-h forcing at spin speed Ω (rad/s):
/// `(K − (hΩ)²M + ihΩ(C + ΩG)) X_h = F_h`. Order 0 gives the static response to the order-0
/// forces, `K X_0 = F_0`.
pub fn harmonic_response_order(
    sys: &System,
    omega: f64,
    order: u32,
) -> Result<DVector<Complex64>, DynamicsError> {
    let n = sys.len();
    let i = Complex64::new(0.0, 1.0);
    let w = order as f64 * omega;
    let d = &sys.c + &sys.g * omega;
    let a = DMatrix::from_fn(n, n, |r, c| {
        Complex64::new(sys.k[(r, c)] - w * w * sys.m[(r, c)], 0.0) + i * w * d[(r, c)]
    });
    a.lu()
        .solve(&order_phasor(sys, omega, order))
        .ok_or_else(|| {
            DynamicsError::Singular(format!("dynamic stiffness at {order}X, Ω = {omega} rad/s"))
        })
}

/// Real state `(q, q̇)` of the harmonic steady state at time t (every forcing order).
pub fn harmonic_state(
    sys: &System,
    omega: f64,
    t: f64,
) -> Result<(DVector<f64>, DVector<f64>), DynamicsError> {
    let part = |h: u32| -> Result<(DVector<f64>, DVector<f64>), DynamicsError> {
        let w = h as f64 * omega;
        let x = harmonic_response_order(sys, omega, h)?;
        let e = Complex64::from_polar(1.0, w * t);
        let q = x.map(|z| (z * e).re);
        let v = x.map(|z| (z * e * Complex64::new(0.0, w)).re);
        Ok((q, v))
    };
    // The unbalance part first and alone when there are no fault forces (unchanged bytes).
    let (mut q, mut v) = part(1)?;
    for h in forcing_orders(sys).into_iter().filter(|&h| h != 1) {
        let (qh, vh) = part(h)?;
        q += qh;
        v += vh;
    }
    Ok((q, v))
}

/// One probe's unbalance response over speed.
#[derive(Debug, Clone, Serialize)]
pub struct ProbeCurve {
    /// Probe name.
    pub name: String,
    /// Peak-to-peak amplitude (m) at each speed.
    pub pp_m: Vec<f64>,
    /// Phase (deg) of q = Re(X e^{iΩt}) relative to the unbalance reference, at each speed.
    pub phase_deg: Vec<f64>,
}

/// Unbalance response (Bode data) of the tight linear model.
#[derive(Debug, Clone, Serialize)]
pub struct UnbalanceResponse {
    /// Speeds (rev/min).
    pub rpm: Vec<f64>,
    /// Per-probe curves.
    pub probes: Vec<ProbeCurve>,
}

/// Compute the unbalance response of a model at the given speeds (rev/min), in parallel.
pub fn unbalance_response(model: &Model, rpm: &[f64]) -> Result<UnbalanceResponse, DynamicsError> {
    use rayon::prelude::*;
    let sys = assemble(model, LinkStiffness::Tight);
    let dofs: Vec<(String, usize)> = model
        .probes
        .iter()
        .map(|p| (p.name.clone(), model.probe_dof(p)))
        .collect();
    let sols: Result<Vec<DVector<Complex64>>, _> = rpm
        .par_iter()
        .map(|&r| harmonic_response(&sys, rpm_to_rad_s(r)))
        .collect();
    let sols = sols?;
    Ok(UnbalanceResponse {
        rpm: rpm.to_vec(),
        probes: dofs
            .into_iter()
            .map(|(name, dof)| ProbeCurve {
                name,
                pp_m: sols.iter().map(|x| 2.0 * x[dof].norm()).collect(),
                phase_deg: sols.iter().map(|x| x[dof].arg().to_degrees()).collect(),
            })
            .collect(),
    })
}
