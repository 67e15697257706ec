//! The Campbell diagram and the 1X critical speeds: speeds Ω at which a lightly damped
//! mode's ω_d(Ω) = Ω.

use super::{modes, rpm_to_rad_s, state_matrix, ModalError, Mode, ReducedModal, Whirl};
use crate::fe::System;
use serde::Serialize;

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
