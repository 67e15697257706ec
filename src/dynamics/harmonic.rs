//! Frequency-domain unbalance response of the linear (tight) system:
//!
//! ```text
//! (K − Ω²M + iΩ(C + ΩG)) X = F,   F_y = m r Ω² e^{iφ},  F_z = −i m r Ω² e^{iφ}
//! q(t) = Re(X e^{iΩt})   (so f_y = m r Ω² cos(Ωt+φ), f_z = m r Ω² sin(Ωt+φ))
//! ```
//! The peak-to-peak amplitude of a DOF is 2|X_j|.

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

/// Steady-state complex amplitudes X of every DOF at speed Ω (rad/s).
pub fn harmonic_response(sys: &System, omega: f64) -> Result<DVector<Complex64>, DynamicsError> {
    let n = sys.len();
    let i = Complex64::new(0.0, 1.0);
    let d = &sys.c + &sys.g * omega;
    let a = DMatrix::from_fn(n, n, |r, c| {
        Complex64::new(sys.k[(r, c)] - omega * omega * sys.m[(r, c)], 0.0) + i * omega * d[(r, c)]
    });
    a.lu()
        .solve(&unbalance_phasor(sys, omega))
        .ok_or_else(|| DynamicsError::Singular(format!("dynamic stiffness at Ω = {omega} rad/s")))
}

/// Real state `(q, q̇)` of the harmonic steady state at time t.
pub fn harmonic_state(
    sys: &System,
    omega: f64,
    t: f64,
) -> Result<(DVector<f64>, DVector<f64>), DynamicsError> {
    let x = harmonic_response(sys, omega)?;
    let e = Complex64::from_polar(1.0, omega * t);
    let q = x.map(|z| (z * e).re);
    let v = x.map(|z| (z * e * Complex64::new(0.0, omega)).re);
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
