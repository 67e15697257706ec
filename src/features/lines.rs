//! Order lines against the order spectrum's own noise floor: the training-free
//! nonlinearity test and the scale-free line features.
//!
//! A linear rotor driven by unbalance answers at 1X only. Every other order line
//! `q = k/n` (n ≤ 6, 0 < q ≤ 6, q ≠ 1: the harmonics 2X…6X and the fractional lines of
//! period-n motion) is therefore either noise or a sign of a nonlinearity (or of another
//! forcing). The test compares their power with the noise floor measured in the bins
//! *between* the lines of the same spectrum, so it needs no training and no amplitude
//! scale:
//! ```text
//! P_j   = |c_j|²/2                      bin power (mean-square) of bin j = order j/R
//! P₀(q) = median{P_j : |j − bin(q)| ≤ 6, j not a line bin} / ln 2     the local floor
//! L     = {k/n : n ≤ 6, 0 < k/n ≤ 6, k/n ≠ 1}     (|L| = 65 when 60 | R)
//! T     = Σ_{q∈L} P(q) / P₀(q)           under H₀ (Gaussian noise, linear rotor): T ~ Gamma(|L|, 1)
//! p     = Q(|L|, T) = e^{−T} Σ_{i<|L|} Tⁱ/i!      (regularised upper incomplete gamma)
//! e(q)  = max(P(q) − P₀(q), 0)           noise-corrected line power
//! NL    = √(Σ_{q∈L} e(q)) / |c(1)|·√2  nonlinear content relative to 1X (an amplitude ratio)
//! ```
//! `NL` splits into the integer harmonics (2X…6X) and the fractional lines (the
//! sub-harmonic families); `−log₁₀ p` is the calibrated "is anything beyond 1X here" score
//! (false-alarm probability p on a linear machine with white measurement noise).
//!
//! The same test restricted to two subsets of L gives scores that the common confounders
//! of a tight machine cannot raise: the *fractional* lines (n ≥ 2 in lowest terms; no
//! synchronous source — unbalance, a 2X misalignment force, bow, probe runout — makes
//! them) and the *upper harmonics* 3X…6X (a linear rotor under a 1X and a 2X force, with
//! 1X/2X runout, has none). Each subset S gives `T_S ~ Gamma(|S|, 1)` under H₀ and its own
//! `−log₁₀ p_S`.
//!
//! Two non-mechanical sources are kept out of the confounder-proof subsets:
//! * **mains pickup**: a line within one bin of 50 or 60 Hz or their 2nd and 3rd
//!   harmonics is not tested (it would pass for a k/n line at speeds where they meet);
//! * **a probe glitch** (a scratch or an electrical-runout spot: a pulse once per
//!   revolution) has harmonics that stay flat far beyond 6X, whereas a support
//!   nonlinearity's fall off with order (the structure filters them). When the mean
//!   noise-corrected power per harmonic over 7X…12X is at least [`GLITCH_FLATNESS`] of that
//!   over 3X…6X, the upper-harmonic score is set to 0 (flatness reported as a feature).
//!
//! Harmonic phases are taken relative to 1X, `Δ_k = arg c(k) − k·arg c(1)`, which does not
//! depend on the angle origin (keyphasor or none): a trough-truncated waveform fixes Δ₂
//! and Δ₃, whereas a 2X force of independent origin (misalignment) does not.

use crate::signal::order::gcd;
use crate::signal::OrderSpectrum;

/// Largest denominator n of the lines k/n.
pub const MAX_DENOMINATOR: usize = 6;
/// Largest line order.
pub const MAX_ORDER: usize = 6;

/// Mains frequencies (Hz) whose lines are not tested (the speed estimator's list).
pub use crate::signal::MAINS_HZ;

/// Flatness (power per harmonic over 7X…12X relative to 3X…6X) from which the upper
/// harmonics are read as a once-per-revolution probe glitch, not as a nonlinearity.
pub const GLITCH_FLATNESS: f64 = 0.3;

/// The line statistics of one channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineStats {
    /// Median of the lines' local floors P₀(q) (mean-square per bin, m²).
    pub floor: f64,
    /// Number of tested lines |L|.
    pub lines: usize,
    /// T = Σ P(q)/P₀ over the tested lines.
    pub statistic: f64,
    /// −log₁₀ p of the test (capped at 300).
    pub neg_log10_p: f64,
    /// −log₁₀ p of the test over the fractional lines only (n ≥ 2 in lowest terms).
    pub fractional_neg_log10_p: f64,
    /// −log₁₀ p of the test over the upper harmonics 3X…6X only (0 when their comb is
    /// glitch-flat, see [`GLITCH_FLATNESS`]).
    pub upper_harmonic_neg_log10_p: f64,
    /// Mean noise-corrected power per harmonic over 7X…12X relative to 3X…6X, each
    /// harmonic summed over the bins within 1 % of its order (0 when 12X is beyond the
    /// spectrum or neither comb carries power above the floor; at most 1000).
    pub upper_flatness: f64,
    /// NL: all non-1X lines, relative to 1X.
    pub nonlinear_ratio: f64,
    /// Integer harmonics 2X…6X only, relative to 1X.
    pub harmonic_ratio: f64,
    /// Fractional lines (n ≥ 2 in lowest terms) only, relative to 1X.
    pub fractional_ratio: f64,
    /// Noise-corrected family ratio per n = 2..=6: √Σ e(k/n) over k/n in lowest terms, / A(1).
    pub family_ratio: [f64; 5],
    /// 10·log₁₀(max P(q)/P₀) over the tested lines (dB above the floor).
    pub peak_line_db: f64,
    /// 1X power over the floor (dB): the record's own signal-to-noise at 1X.
    pub one_x_db: f64,
    /// (cos Δ₂, sin Δ₂) of the 2X phase relative to 1X (0, 0 when 2X is below the floor).
    pub phase2: (f64, f64),
    /// (cos Δ₃, sin Δ₃).
    pub phase3: (f64, f64),
}

/// log of the regularised upper incomplete gamma Q(n, x) for integer n ≥ 1, x ≥ 0:
/// `Q(n, x) = e^{−x} Σ_{i<n} xⁱ/i!`, summed in log space so large x does not underflow.
pub fn ln_gamma_q(n: usize, x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return 0.0;
    }
    let lx = x.ln();
    let mut terms = Vec::with_capacity(n);
    let mut ln_fact = 0.0;
    for i in 0..n {
        if i > 0 {
            ln_fact += (i as f64).ln();
        }
        terms.push(i as f64 * lx - ln_fact);
    }
    let m = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let s: f64 = terms.iter().map(|t| (t - m).exp()).sum();
    (-x + m + s.ln()).min(0.0)
}

/// Bins of the line at order k/n: the bin itself when n divides R, else the two bins
/// around it (a line between bins spreads over both with a rectangular window).
fn line_bins(r: usize, k: usize, n: usize) -> (usize, usize) {
    if (k * r).is_multiple_of(n) {
        (k * r / n, 1)
    } else {
        (k * r / n, 2)
    }
}

/// Half-width (bins) of the neighbourhood that gives a line its local floor.
const FLOOR_HALF_WIDTH: usize = 6;

/// Line statistics of an order spectrum (see the module docs), at rotor speed `speed_hz`
/// (for the mains exclusion; `None` tests every line).
///
/// The floor P₀ is local: for a line at bin j, the median power of the non-line bins in
/// `[j − 6, j + 6]` (divided by ln 2, the median of a unit exponential), so a slow probe
/// drift leaking into the low orders or a coloured noise floor is not taken for a line.
pub fn line_stats(o: &OrderSpectrum, speed_hz: Option<f64>) -> LineStats {
    let r = o.revolutions.max(1);
    let len = o.phasors.len();
    let top = (MAX_ORDER * r + r / 2).min(len.saturating_sub(1));
    // Mark every line bin (and the 1X bin) so floors are taken between them.
    let mut is_line = vec![false; top + FLOOR_HALF_WIDTH + 2];
    let mut lines_at: Vec<(usize, usize, usize)> = Vec::new(); // (n, first bin, bins)
    for n in 1..=MAX_DENOMINATOR {
        for k in 1..=MAX_ORDER * n {
            if gcd(k, n) != 1 {
                continue;
            }
            let (j, nb) = line_bins(r, k, n);
            if j + nb >= len {
                continue;
            }
            for b in j..j + nb {
                if let Some(m) = is_line.get_mut(b) {
                    *m = true;
                }
            }
            if !(n == 1 && k == 1) {
                lines_at.push((n, j, nb));
            }
        }
    }
    let mut scratch: Vec<f64> = Vec::with_capacity(4 * FLOOR_HALF_WIDTH);
    let mut local_floor = |j: usize, nb: usize| -> f64 {
        for w in [FLOOR_HALF_WIDTH, 2 * FLOOR_HALF_WIDTH, 4 * FLOOR_HALF_WIDTH] {
            scratch.clear();
            let lo = j.saturating_sub(w).max(1);
            let hi = (j + nb - 1 + w).min(len.saturating_sub(1));
            for b in lo..=hi {
                if !is_line.get(b).copied().unwrap_or(false) {
                    scratch.push(o.power(b));
                }
            }
            if scratch.len() >= 4 {
                break;
            }
        }
        if scratch.is_empty() {
            return 0.0;
        }
        scratch.sort_by(f64::total_cmp);
        scratch[scratch.len() / 2] / std::f64::consts::LN_2
    };
    let c1 = o.phasor(1, 1);
    let p1 = 0.5 * c1.norm_sqr();
    let floor1 = if r < len { local_floor(r, 1) } else { 0.0 };
    let mut family = [0.0f64; 5];
    let (mut t, mut bins) = (0.0, 0usize);
    let (mut t_frac, mut bins_frac) = (0.0, 0usize);
    let (mut t_upper, mut bins_upper) = (0.0, 0usize);
    let (mut harm, mut frac, mut peak) = (0.0, 0.0, 0.0f64);
    // Bins (in 1/R orders) of the mains lines at this speed.
    let mains_bins: Vec<f64> = speed_hz
        .filter(|f| f.is_finite() && *f > 0.0)
        .map(|f| MAINS_HZ.iter().map(|m| m / f * r as f64).collect())
        .unwrap_or_default();
    let near_mains = |j: usize, nb: usize| {
        let centre = j as f64 + 0.5 * (nb as f64 - 1.0);
        mains_bins
            .iter()
            .any(|m| (centre - m).abs() <= 1.0 + 0.5 * nb as f64)
    };
    let mut floors = Vec::with_capacity(lines_at.len());
    let mut floor_at_2 = 0.0;
    let mut floor_at_3 = 0.0;
    for &(n, j, nb) in &lines_at {
        let p: f64 = (j..j + nb).map(|b| o.power(b)).sum();
        let f = local_floor(j, nb);
        floors.push(f);
        if n == 1 && j == 2 * r {
            floor_at_2 = f;
        }
        if n == 1 && j == 3 * r {
            floor_at_3 = f;
        }
        let excess = (p - nb as f64 * f).max(0.0);
        if f > 0.0 {
            t += p / f;
            bins += nb;
            peak = peak.max(p / (nb as f64 * f));
            if near_mains(j, nb) {
                // not a subset line: mains pickup would pass for it
            } else if n > 1 {
                t_frac += p / f;
                bins_frac += nb;
            } else if j >= 3 * r {
                t_upper += p / f;
                bins_upper += nb;
            }
        }
        if n == 1 {
            harm += excess;
        } else {
            frac += excess;
            family[n - 2] += excess;
        }
    }
    floors.sort_by(f64::total_cmp);
    let floor = floors.get(floors.len() / 2).copied().unwrap_or(0.0);
    let rel = |e: f64| if p1 > 0.0 { (e / p1).sqrt() } else { 0.0 };
    let score = |bins: usize, t: f64| {
        if bins > 0 {
            (-ln_gamma_q(bins, t) / std::f64::consts::LN_10).min(300.0)
        } else {
            0.0
        }
    };
    let neg_log10_p = score(bins, t);
    // The 7X…12X comb against 3X…6X, noise-corrected, for the glitch test. Each harmonic
    // k takes the bins within 1 % of its order (at least ±2) so that a speed wander,
    // which smears a line in proportion to its order, does not make a flat comb look
    // falling.
    let mut comb = |k: usize| {
        let w = ((0.01 * (k * r) as f64).ceil() as usize).max(2);
        let (lo, hi) = (k * r - w.min(k * r), k * r + w);
        let p: f64 = (lo..=hi).map(|b| o.power(b)).sum();
        (p - (hi - lo + 1) as f64 * local_floor(k * r, 1)).max(0.0)
    };
    let top_bin = 12 * r + ((0.12 * r as f64).ceil() as usize).max(2) + FLOOR_HALF_WIDTH;
    let upper_flatness = if top_bin < len {
        let high: f64 = (7..=12).map(&mut comb).sum::<f64>() / 6.0;
        let low: f64 = (3..=6).map(&mut comb).sum::<f64>() / 4.0;
        if low > 0.0 {
            (high / low).min(1e3)
        } else if high > 0.0 {
            1e3
        } else {
            0.0
        }
    } else {
        0.0
    };
    let glitch_flat = upper_flatness >= GLITCH_FLATNESS;
    let db = |x: f64| {
        if x > 0.0 && x.is_finite() {
            (10.0 * x.log10()).clamp(-50.0, 200.0)
        } else {
            0.0
        }
    };
    let rel_phase = |k: usize, f: f64| {
        let ck = o.phasor(k, 1);
        let significant = 0.5 * ck.norm_sqr() > 4.0 * f && c1.norm() > 0.0;
        if significant {
            let d = ck.arg() - k as f64 * c1.arg();
            (d.cos(), d.sin())
        } else {
            (0.0, 0.0)
        }
    };
    LineStats {
        floor,
        lines: lines_at.len(),
        statistic: t,
        neg_log10_p,
        fractional_neg_log10_p: score(bins_frac, t_frac),
        upper_harmonic_neg_log10_p: if glitch_flat {
            0.0
        } else {
            score(bins_upper, t_upper)
        },
        upper_flatness,
        nonlinear_ratio: rel(harm + frac),
        harmonic_ratio: rel(harm),
        fractional_ratio: rel(frac),
        family_ratio: family.map(rel),
        peak_line_db: db(peak),
        one_x_db: if floor1 > 0.0 { db(p1 / floor1) } else { 200.0 },
        phase2: rel_phase(2, floor_at_2),
        phase3: rel_phase(3, floor_at_3),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_q_matches_closed_forms() {
        // Q(1, x) = e^{−x}; Q(2, x) = e^{−x}(1 + x).
        for x in [0.1, 1.0, 7.5, 40.0] {
            assert!((ln_gamma_q(1, x) + x).abs() < 1e-12);
            assert!((ln_gamma_q(2, x) - (-x + (1.0 + x).ln())).abs() < 1e-12);
        }
        // Large x does not underflow: ln Q(65, 2000) ≈ −2000 + 64 ln 2000 − ln 64!.
        let l = ln_gamma_q(65, 2000.0);
        assert!(l.is_finite() && l < -1000.0);
    }
}
