//! Rotor speed from a tacho pulse train or from the spectrum (harmonic-comb search).
//!
//! # Comb search ([`estimate_speed`])
//! 1. Hann spectrum of each channel (mean removed); power summed over channels.
//! 2. Lines: local maxima at bins ≥ 3 that are ≥ 20 dB above the median bin power and
//!    ≥ 1 % of the largest line's amplitude (at most 32, largest first); frequency refined
//!    by the Hann amplitude-ratio interpolation `δ = ±(2α − 1)/(α + 1)`, `α` the ratio of
//!    the larger neighbour to the peak bin (exact for an isolated tone).
//! 3. Every line frequency f in the search range is a candidate speed. Its score is
//!    ```text
//!    E(f)     = Σ_{lines at k·f/n, n ≤ 6} A_i² / Σ_lines A_i²     (comb-explained energy)
//!    a(f)     = A(f) / A_max                                      (its own 1X line)
//!    score(f) = E(f) · min(1, a(f)/ρ)                              ρ = min_line_ratio = 0.5
//!    ```
//!    The comb includes the subharmonic teeth k·f/n, so a candidate at X explains a strong
//!    X/2 or X/3 line; a candidate at X/2 explains everything too, which is why, among the
//!    candidates scoring within 5 % of the best, the **highest** frequency is chosen.
//! 4. The chosen speed is refined by weighted least squares over its explained lines:
//!    `f = Σ w_i r_i f_i / Σ w_i r_i²`, `r_i = k_i/n_i`, `w_i = A_i²`.
//!
//! **Prior and its limit.** A spectrum alone cannot tell a P-2 response at speed X from a
//! P-1 response at X/2 whose 2X is strong. The estimator assumes the true 1X line is at
//! least ρ = 0.5 of the largest line; a subharmonic up to 2× the 1X line is therefore
//! recognised as a subharmonic, while a P-1 signal whose 2X exceeds half its 1X would be
//! read at 2X. Give the speed (`--rpm`, a tacho column) when this may fail; the
//! confidence tells how ambiguous the reading was.
//!
//! **Confidence** = `score · (1 − ½·min(1, s_alt/score))`, `s_alt` the best score of a
//! candidate not at the chosen frequency: 1 for a clean unambiguous comb, ≈ 0.5 when an
//! X/2 reading was equally plausible.

use super::{SignalError, SpectrumPlanner, Window};
use serde::{Deserialize, Serialize};

/// Search range and prior of [`estimate_speed`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SpeedSearch {
    /// Lowest candidate speed (Hz).
    pub min_hz: f64,
    /// Highest candidate speed (Hz); also capped at fs/24.
    pub max_hz: f64,
    /// ρ: the 1X line must be at least this fraction of the largest line to score fully.
    pub min_line_ratio: f64,
}

impl Default for SpeedSearch {
    fn default() -> Self {
        SpeedSearch {
            min_hz: 1.0,
            max_hz: 2000.0,
            min_line_ratio: 0.5,
        }
    }
}

/// Result of [`estimate_speed`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeedEstimate {
    /// Estimated speed (Hz).
    pub speed_hz: f64,
    /// Confidence ∈ [0, 1] (module docs).
    pub confidence: f64,
    /// E(f): fraction of line energy on the comb k·f/n, n ≤ 6.
    pub explained_fraction: f64,
    /// Number of spectral lines found.
    pub lines: usize,
}

/// Speed (Hz) and angle origin (s) from once-per-revolution pulse times (least-squares
/// fit `t_i = t_origin + i/speed`); `None` for fewer than 2 pulses or a degenerate fit.
pub fn speed_from_pulses(pulses: &[f64]) -> Option<(f64, f64)> {
    let n = pulses.len();
    if n < 2 || pulses.iter().any(|t| !t.is_finite()) {
        return None;
    }
    let ibar = (n - 1) as f64 / 2.0;
    let tbar = pulses.iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, t) in pulses.iter().enumerate() {
        let di = i as f64 - ibar;
        sxy += di * (t - tbar);
        sxx += di * di;
    }
    let period = sxy / sxx;
    if !(period.is_finite() && period > 0.0) {
        return None;
    }
    Some((1.0 / period, tbar - ibar * period))
}

#[derive(Clone, Copy, Debug)]
struct Line {
    f: f64,
    a2: f64,
}

/// Estimate the rotor speed of displacement channels sampled at `fs_hz` by a harmonic-comb
/// search (module docs).
pub fn estimate_speed(
    planner: &mut SpectrumPlanner,
    channels: &[&[f64]],
    fs_hz: f64,
    search: &SpeedSearch,
) -> Result<SpeedEstimate, SignalError> {
    if !(search.min_hz > 0.0 && search.max_hz > search.min_hz && search.min_line_ratio > 0.0) {
        return Err(SignalError::Invalid(format!(
            "speed search needs 0 < min_hz < max_hz and min_line_ratio > 0, got {search:?}"
        )));
    }
    let mut power: Vec<f64> = Vec::new();
    let mut df = 0.0;
    for x in channels {
        let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
        let centred: Vec<f64> = x.iter().map(|v| v - mean).collect();
        let s = planner.amplitude_spectrum(&centred, fs_hz, Window::Hann)?;
        df = s.df_hz;
        if power.is_empty() {
            power = vec![0.0; s.amplitudes.len()];
        }
        for (p, a) in power.iter_mut().zip(&s.amplitudes) {
            *p += a * a;
        }
    }
    if power.len() < 8 {
        return Err(SignalError::NoSpeed(
            "record too short for a spectrum".into(),
        ));
    }
    let mut scratch: Vec<f64> = power[1..].to_vec();
    let mid = scratch.len() / 2;
    let floor = *scratch.select_nth_unstable_by(mid, f64::total_cmp).1;
    let pmax = power[3..power.len() - 1]
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    if !(pmax.is_finite() && pmax > 0.0) {
        return Err(SignalError::NoSpeed(
            "the signal has no spectral lines".into(),
        ));
    }
    let mut lines: Vec<Line> = Vec::new();
    for k in 3..power.len() - 1 {
        let (pm, p0, pp) = (power[k - 1], power[k], power[k + 1]);
        if p0 > pm && p0 >= pp && p0 > 100.0 * floor && p0 >= 1e-4 * pmax {
            // Hann amplitude-ratio interpolation (exact for an isolated tone):
            // α = |X_{k±1}|/|X_k| on the larger side, δ = ±(2α − 1)/(α + 1).
            let (am, a0, ap) = (pm.sqrt(), p0.sqrt(), pp.sqrt());
            let delta = if ap >= am {
                let al = ap / a0;
                (2.0 * al - 1.0) / (al + 1.0)
            } else {
                let al = am / a0;
                -(2.0 * al - 1.0) / (al + 1.0)
            }
            .clamp(-0.5, 0.5);
            lines.push(Line {
                f: (k as f64 + delta) * df,
                a2: p0,
            });
        }
    }
    lines.sort_by(|a, b| b.a2.total_cmp(&a.a2));
    lines.truncate(32);
    let total: f64 = lines.iter().map(|l| l.a2).sum();
    let amax = lines.first().map(|l| l.a2.sqrt()).unwrap_or(0.0);
    let max_hz = search
        .max_hz
        .min(fs_hz / super::order::MIN_SAMPLES_PER_REV as f64);
    let tol = |f: f64| 0.75 * df + 0.002 * f;

    // (k, n) of line `l` on the comb of candidate `fc`, if explained.
    let comb = |fc: f64, l: &Line| -> Option<(usize, usize)> {
        let mut best: Option<(usize, usize, f64)> = None;
        for n in 1..=6usize {
            if fc / (n as f64) < 3.0 * df {
                break;
            }
            let k = (l.f / fc * n as f64).round();
            if k < 1.0 {
                continue;
            }
            let err = (l.f - k * fc / n as f64).abs();
            if err <= tol(l.f) && best.is_none_or(|b| err < b.2 - 1e-12 * fc) {
                best = Some((k as usize, n, err));
            }
        }
        best.map(|b| (b.0, b.1))
    };
    let score = |fc: f64, own: f64| -> (f64, f64) {
        let explained: f64 = lines
            .iter()
            .filter(|l| comb(fc, l).is_some())
            .map(|l| l.a2)
            .sum();
        let e = explained / total;
        (e * (own.sqrt() / amax / search.min_line_ratio).min(1.0), e)
    };
    let mut cands: Vec<(f64, f64, f64)> = lines
        .iter()
        .filter(|l| l.f >= search.min_hz && l.f <= max_hz)
        .map(|l| {
            let (s, e) = score(l.f, l.a2);
            (l.f, s, e)
        })
        .collect();
    if cands.is_empty() {
        return Err(SignalError::NoSpeed(format!(
            "no spectral line between {} Hz and {max_hz:.3} Hz",
            search.min_hz
        )));
    }
    cands.sort_by(|a, b| a.0.total_cmp(&b.0));
    let best = cands.iter().map(|c| c.1).fold(0.0, f64::max);
    let Some(&(f0, s0, e0)) = cands.iter().rev().find(|c| c.1 >= 0.95 * best) else {
        return Err(SignalError::NoSpeed("no candidate scored".into()));
    };
    let alt = cands
        .iter()
        .filter(|c| (c.0 - f0).abs() > 2.0 * tol(f0))
        .map(|c| c.1)
        .fold(0.0, f64::max);
    let confidence = if s0 > 0.0 {
        s0 * (1.0 - 0.5 * (alt / s0).min(1.0))
    } else {
        0.0
    };

    // Weighted least-squares refinement over the explained lines.
    let (mut num, mut den) = (0.0, 0.0);
    for l in &lines {
        if let Some((k, n)) = comb(f0, l) {
            let r = k as f64 / n as f64;
            num += l.a2 * r * l.f;
            den += l.a2 * r * r;
        }
    }
    let refined = if den > 0.0 { num / den } else { f0 };
    let speed_hz = if (refined - f0).abs() <= tol(f0) {
        refined
    } else {
        f0
    };
    Ok(SpeedEstimate {
        speed_hz,
        confidence: confidence.clamp(0.0, 1.0),
        explained_fraction: e0,
        lines: lines.len(),
    })
}
