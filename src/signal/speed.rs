//! Rotor speed from a tacho pulse train or from the spectrum (harmonic-family search).
//!
//! # Family search ([`estimate_speed`])
//! 1. Hann spectrum of each channel (mean removed; transform in single precision,
//!    [`SpectrumPlanner::centred_power_spectrum_f32_into`]); power summed over channels.
//! 2. Lines: local maxima at bins ≥ 3 that are ≥ 20 dB above the median bin power and
//!    ≥ 1 % of the largest line's amplitude (at most 32, largest first); frequency refined
//!    by the Hann amplitude-ratio interpolation `δ = ±(2α − 1)/(α + 1)`, `α` the ratio of
//!    the larger neighbour to the peak bin (exact for an isolated tone).
//! 3. Every line frequency f in the search range is a candidate speed, scored by
//!    ```text
//!    E(f)   = Σ_{lines at k·f/n, n ≤ 6} A_i² / Σ_lines A_i²      (family-explained energy)
//!    a(f)   = (Π_c A_c(f)/A_c,max)^(1/C)                          (own strength, C channels)
//!    D(f)   = A(f) / max{A_i : f < f_i ≤ 2f}                      (octave dominance)
//!    q(f)   = 1            if a ≥ ρ  or  (a ≥ ρ_sub and D ≥ c)
//!           = a/ρ          otherwise                              ρ = 0.5, ρ_sub = 0.2, c = 4
//!    h(f)   = min over the channels c ≥ 2 of min(1, (A_c(f)/A_c,max)/ρ)   (1 on one channel)
//!    score  = E(f) · q(f) · h(f)
//!    ```
//!    For a candidate off mains, E(f) is taken over the lines off mains (within 0.05 Hz of
//!    50, 60 Hz and their 2nd and 3rd harmonics: pickup, no rotor line); a candidate at mains
//!    (a synchronous machine at exactly 3000/3600 rev/min) is scored over every line.
//!    A_c(f)/A_c,max is the line's amplitude in channel c over that channel's strongest line.
//!    The first channel is the vertical one (the loose direction); h(f) asks the others for
//!    a full-strength 1X, with no octave exception.
//!    The family k·f/n contains the subharmonic teeth, so a candidate at X explains strong
//!    X/2 … X/6 lines; a candidate at X/n explains everything too, which is why, among the
//!    candidates scoring within 5 % of the best, the **highest** frequency is chosen.
//! 4. The chosen speed is refined by weighted least squares over its explained lines,
//!    twice, the second time with a tight tolerance (½ bin + 0.05 %):
//!    `f = Σ w_i r_i f_i / Σ w_i r_i²`, `r_i = k_i/n_i`, `w_i = A_i²`.
//!
//! **Why these cues.** A spectrum of one channel cannot tell a P-2 response at speed X from
//! a P-1 response at X/2 whose 2X is strong: both are lines at j·X/2. Two physical cues
//! decide:
//! - *The 1X is in every direction.* The unbalance force rotates, so 1X appears in both the
//!   vertical and the horizontal channel, while the looseness subharmonics are confined to
//!   the loose (vertical) direction: in the `ma2011` simulations the horizontal channel
//!   carries its 1X 50–500× above any X/n line. The geometric mean over channels in `a(f)`
//!   uses this whenever two channels are given.
//! - *The 1X stands above the octave above it.* A subharmonic resonance puts a strong X/n
//!   line below 1X, but the fractional lines between X and 2X stay weak (≤ 0.25 of 1X in
//!   the simulations, while 1X may be as low as 0.33 of the X/2 line); `D ≥ c` with
//!   `a ≥ ρ_sub` accepts such a 1X on one channel.
//!
//! - *The horizontal 1X is full strength.* The octave exception is for the vertical
//!   channel, where a subharmonic resonance lives. Without h(f) a P-1 record whose 2X is
//!   0.3 of its 1X vertically and 0.15 horizontally was read at 2X (the 2X passes
//!   a ≥ ρ_sub, D ≥ c on the geometric mean); with it, the horizontal channel vetoes that
//!   reading. On the held-out datasets (`examples/speed_survey.rs`) the share of records
//!   read within 0.1 % rose from 90.5 to 93.2 % (`heldout`) and from 48.2 to 54.0 %
//!   (`heldout_confounders`, where 2X forcing and runout act in both directions).
//!
//! - *A lower line that beats it everywhere.* Among the near-best candidates the highest
//!   is chosen, unless a candidate at f/m (m = 2 … 6) is the stronger line in every
//!   channel (two or more channels): f is then read as that line's harmonic. Chosen on
//!   2,000 records of the training spec (`examples/diagnose_survey.rs`): speeds misread
//!   by more than 1 % fell from 159 to 137, false alarms from 2.4 to 2.0 %.
//!
//! **Alternative.** The best-scoring other candidate at an integer ratio m or 1/m
//! (m = 2 … 6) of the chosen speed is returned with its score ratio. `diagnose` reads a
//! record that looks loose at the chosen speed at the alternative too (see
//! `diagnose::second_reading`): a 2X that beats the 1X in every direction, which no rule
//! on the spectrum can tell from a P-2 response at twice the speed, then does not raise a
//! false alarm.
//!
//! **Limit.** On one channel, a P-1 record whose 2X exceeds ρ = ½ of its 1X, or exceeds
//! ρ_sub = 0.2 of it while standing c = 4× above every line between 2X and 4X, is read at
//! 2X. Give the speed (`--rpm`, a tacho column) or the second channel when this may happen;
//! the confidence tells how ambiguous the reading was.
//!
//! **Confidence** = `score · (1 − ½·min(1, s_alt/score))`, `s_alt` the best score of a
//! candidate not at the chosen frequency: 1 for a clean unambiguous family, ≈ 0.5 when an
//! X/2 reading was equally plausible (typical of one-channel records with subharmonics).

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
    /// ρ_sub: a weaker 1X (down to this fraction) scores fully if it dominates its octave.
    pub sub_line_ratio: f64,
    /// c: the octave dominance `D(f)` that lets a 1X between ρ_sub and ρ score fully.
    pub dominance: f64,
}

impl Default for SpeedSearch {
    fn default() -> Self {
        SpeedSearch {
            min_hz: 1.0,
            max_hz: 2000.0,
            min_line_ratio: 0.5,
            sub_line_ratio: 0.2,
            dominance: 4.0,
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
    /// E(f): fraction of line energy on the family k·f/n, n ≤ 6.
    pub explained_fraction: f64,
    /// Number of spectral lines found.
    pub lines: usize,
    /// The runner-up reading at an integer ratio m or 1/m (m = 2 … 6) of the chosen speed,
    /// as (speed in Hz, its score over the chosen one's); `None` when no such candidate
    /// scored. A ratio near 1 means the spectrum cannot tell the two speeds apart.
    pub alternative: Option<(f64, f64)>,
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

/// Mains frequencies (Hz): 50 and 60 Hz and their 2nd and 3rd harmonics. A line there is
/// taken for electrical pickup, not for a rotor line (here and in the line tests of
/// `features`).
pub const MAINS_HZ: [f64; 6] = [50.0, 60.0, 100.0, 120.0, 150.0, 180.0];
/// A spectral line this close to a mains frequency (Hz) is taken for pickup.
const MAINS_TOLERANCE_HZ: f64 = 0.05;

/// Whether `hi ≈ m·lo` for an integer m = 2 … [`MAX_DENOMINATOR`], within `tol_hi` (Hz).
fn integer_multiple(hi: f64, lo: f64, tol_hi: f64) -> bool {
    let m = (hi / lo).round();
    (2.0..=MAX_DENOMINATOR as f64).contains(&m) && (hi - m * lo).abs() <= tol_hi
}

/// Largest subharmonic denominator n of the family k·f/n.
const MAX_DENOMINATOR: usize = 6;

/// Estimate the rotor speed of displacement channels sampled at `fs_hz` by a
/// harmonic-family search (module docs).
pub fn estimate_speed(
    planner: &mut SpectrumPlanner,
    channels: &[&[f64]],
    fs_hz: f64,
    search: &SpeedSearch,
) -> Result<SpeedEstimate, SignalError> {
    estimate_speed_in(
        planner,
        &mut SpeedScratch::default(),
        channels,
        fs_hz,
        search,
    )
}

/// The spectra [`estimate_speed_in`] works in, kept between calls so that a warm estimator
/// allocates nothing of the record's size (a 2^16-sample record needs four 256 kB buffers).
#[derive(Clone, Debug, Default)]
pub struct SpeedScratch {
    per_channel: Vec<Vec<f64>>,
    power: Vec<f64>,
    sorted: Vec<f64>,
}

/// [`estimate_speed`] in the buffers of `scratch` (same result, bit for bit).
pub fn estimate_speed_in(
    planner: &mut SpectrumPlanner,
    scratch: &mut SpeedScratch,
    channels: &[&[f64]],
    fs_hz: f64,
    search: &SpeedSearch,
) -> Result<SpeedEstimate, SignalError> {
    if !(search.min_hz > 0.0
        && search.max_hz > search.min_hz
        && search.min_line_ratio > 0.0
        && search.sub_line_ratio > 0.0
        && search.dominance > 0.0)
    {
        return Err(SignalError::Invalid(format!(
            "speed search needs 0 < min_hz < max_hz and min_line_ratio, sub_line_ratio, dominance > 0, got {search:?}"
        )));
    }
    let SpeedScratch {
        per_channel,
        power,
        sorted,
    } = scratch;
    per_channel.resize_with(channels.len(), Vec::new);
    let mut df = 0.0;
    for (x, p) in channels.iter().zip(per_channel.iter_mut()) {
        // Single precision: the line frequencies need no deeper floor (see the method).
        df = planner.centred_power_spectrum_f32_into(x, fs_hz, Window::Hann, p)?;
    }
    let per_channel: &[Vec<f64>] = per_channel;
    power.clear();
    power.extend_from_slice(per_channel.first().map_or(&[], Vec::as_slice));
    for pc in per_channel.iter().skip(1) {
        for (p, q) in power.iter_mut().zip(pc) {
            *p += q;
        }
    }
    let power: &[f64] = power;
    if power.len() < 8 {
        return Err(SignalError::NoSpeed(
            "record too short for a spectrum".into(),
        ));
    }
    sorted.clear();
    sorted.extend_from_slice(&power[1..]);
    let mid = sorted.len() / 2;
    let floor = *sorted.select_nth_unstable_by(mid, f64::total_cmp).1;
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
    let max_hz = search
        .max_hz
        .min(fs_hz / super::order::MIN_SAMPLES_PER_REV as f64);
    let tol = |f: f64| 0.75 * df + 0.002 * f;

    // Power of channel c at a line: the peak of the three bins around it.
    let at = |pc: &[f64], f: f64| -> f64 {
        let k = (f / df).round() as usize;
        pc.get(k.saturating_sub(1)..(k + 2).min(pc.len()))
            .map_or(0.0, |w| w.iter().cloned().fold(0.0, f64::max))
    };
    let channel_max: Vec<f64> = per_channel
        .iter()
        .map(|pc| lines.iter().map(|l| at(pc, l.f)).fold(0.0, f64::max))
        .collect();
    // a(f): geometric mean over channels of the line's amplitude relative to the channel's
    // strongest line (module docs).
    let strength = |f: f64| -> f64 {
        let log_sum: f64 = per_channel
            .iter()
            .zip(&channel_max)
            .map(|(pc, &m)| {
                if m > 0.0 {
                    0.5 * (at(pc, f) / m).max(1e-300).ln()
                } else {
                    0.0
                }
            })
            .sum();
        (log_sum / per_channel.len().max(1) as f64).exp()
    };
    // h(f) = min(1, a_h(f)/ρ): the weakest relative strength over the channels after the
    // first (the directions the loose link does not act in), where the unbalance 1X is the
    // strongest line; no octave exception there (module docs). 1 on one channel.
    let cross = |f: f64| -> f64 {
        per_channel
            .iter()
            .zip(&channel_max)
            .skip(1)
            .map(|(pc, &m)| {
                if m > 0.0 {
                    ((at(pc, f) / m).sqrt() / search.min_line_ratio).min(1.0)
                } else {
                    1.0
                }
            })
            .fold(1.0, f64::min)
    };
    // D(f): the line over the strongest line in (f, 2f].
    let dominance = |l: &Line| -> f64 {
        let above = lines
            .iter()
            .filter(|o| o.f > l.f + tol(l.f) && o.f <= 2.0 * l.f + tol(2.0 * l.f))
            .map(|o| o.a2)
            .fold(0.0, f64::max);
        if above > 0.0 {
            (l.a2 / above).sqrt()
        } else {
            f64::INFINITY
        }
    };

    // (k, n) of line `l` on the family of candidate `fc`, if explained within `tl`.
    let comb = |fc: f64, l: &Line, tl: f64| -> Option<(usize, usize)> {
        let mut best: Option<(usize, usize, f64)> = None;
        for n in 1..=MAX_DENOMINATOR {
            if fc / (n as f64) < 3.0 * df {
                break;
            }
            let k = (l.f / fc * n as f64).round();
            if k < 1.0 {
                continue;
            }
            let err = (l.f - k * fc / n as f64).abs();
            if err <= tl && best.is_none_or(|b| err < b.2 - 1e-12 * fc) {
                best = Some((k as usize, n, err));
            }
        }
        best.map(|b| (b.0, b.1))
    };
    // E(f) of a candidate off mains is taken over the lines off mains (pickup is no rotor
    // line); a candidate at mains is scored over every line.
    let at_mains = |f: f64| MAINS_HZ.iter().any(|m| (f - m).abs() <= MAINS_TOLERANCE_HZ);
    let total_off_mains: f64 = lines.iter().filter(|o| !at_mains(o.f)).map(|o| o.a2).sum();
    let score = |l: &Line| -> (f64, f64) {
        let off = !at_mains(l.f) && total_off_mains > 0.0;
        let explained: f64 = lines
            .iter()
            .filter(|o| !(off && at_mains(o.f)) && comb(l.f, o, tol(o.f)).is_some())
            .map(|o| o.a2)
            .sum();
        let e = explained / if off { total_off_mains } else { total };
        let a = strength(l.f);
        let q = if a >= search.min_line_ratio
            || (a >= search.sub_line_ratio && dominance(l) >= search.dominance)
        {
            1.0
        } else {
            (a / search.min_line_ratio).min(1.0)
        };
        (e * q * cross(l.f), e)
    };
    let mut cands: Vec<(f64, f64, f64)> = lines
        .iter()
        .filter(|l| l.f >= search.min_hz && l.f <= max_hz)
        .map(|l| {
            let (s, e) = score(l);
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
    // Among the near-best candidates the highest wins, unless a lower one at f/m
    // (m = 2 … 6) is the stronger line in every channel (two or more channels): then f is
    // taken for that line's harmonic (2X forcing, runout), not for the speed.
    let ties: Vec<(f64, f64, f64)> = cands
        .iter()
        .copied()
        .filter(|c| c.1 >= 0.95 * best)
        .collect();
    let under = |g: f64, f: f64| -> bool {
        integer_multiple(f, g, tol(f)) && per_channel.iter().all(|pc| at(pc, g) > at(pc, f))
    };
    let Some(&(f0, s0, e0)) = ties
        .iter()
        .rev()
        .find(|c| per_channel.len() < 2 || !ties.iter().any(|g| g.0 < c.0 && under(g.0, c.0)))
    else {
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

    // Weighted least-squares refinement over the explained lines: once with the search
    // tolerance, then with a tight one so that near-coincident lines of another family
    // (quasi-periodic records) do not pull the estimate.
    let refine = |f: f64, tl: &dyn Fn(f64) -> f64| -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for l in &lines {
            if let Some((k, n)) = comb(f, l, tl(l.f)) {
                let r = k as f64 / n as f64;
                num += l.a2 * r * l.f;
                den += l.a2 * r * r;
            }
        }
        let g = if den > 0.0 { num / den } else { f };
        if (g - f).abs() <= tol(f) {
            g
        } else {
            f
        }
    };
    let f1 = refine(f0, &tol);
    let speed_hz = refine(f1, &|f: f64| 0.5 * df + 5e-4 * f);
    let related = |g: f64| -> bool {
        let (hi, lo) = if g > f0 { (g, f0) } else { (f0, g) };
        integer_multiple(hi, lo, tol(hi))
    };
    let alternative = cands
        .iter()
        .filter(|c| c.1 > 0.0 && related(c.0))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|c| (refine(c.0, &tol), if s0 > 0.0 { c.1 / s0 } else { 0.0 }));
    Ok(SpeedEstimate {
        alternative,
        speed_hz,
        confidence: confidence.clamp(0.0, 1.0),
        explained_fraction: e0,
        lines: lines.len(),
    })
}
