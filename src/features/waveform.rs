//! Waveform statistics and the truncation index.

use crate::signal::reduce;

/// Moments and shape factors of a waveform (module docs of [`super`] give the formulas).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaveformStats {
    /// max − min.
    pub pp: f64,
    /// Mean ȳ.
    pub mean: f64,
    /// σ = RMS of y − ȳ.
    pub rms: f64,
    /// E[(y−ȳ)³]/σ³.
    pub skewness: f64,
    /// E[(y−ȳ)⁴]/σ⁴ − 3.
    pub kurtosis_excess: f64,
    /// max|y−ȳ| / σ.
    pub crest: f64,
    /// σ / mean|y−ȳ|.
    pub shape: f64,
    /// max|y−ȳ| / mean|y−ȳ|.
    pub impulse: f64,
}

/// `a/b`, or 0 when `b` is not positive (a constant waveform has no shape).
pub(crate) fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 && a.is_finite() {
        a / b
    } else {
        0.0
    }
}

/// Statistics of `y` (empty input gives zeros).
///
/// The sums run in four interleaved lanes ([`crate::signal::reduce`]): a fixed order, the
/// same on every machine and thread count, and four independent chains instead of one. `max|y − ȳ| = max(max − ȳ, ȳ − min)` exactly,
/// since rounding is monotone.
pub fn stats(y: &[f64]) -> WaveformStats {
    stats_in(y, Extent::of(y))
}

/// The range and mean of a waveform, computed once for the statistics, the truncation
/// index and the orbit of the same channel.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Extent {
    pub lo: f64,
    pub hi: f64,
    pub mean: f64,
}

impl Extent {
    /// `min`, `max` ([`reduce::min_max`]) and the mean ([`reduce::sum`]/n) of `y`.
    pub fn of(y: &[f64]) -> Self {
        let (lo, hi) = min_max(y);
        Extent {
            lo,
            hi,
            mean: reduce::sum(y) / y.len().max(1) as f64,
        }
    }
}

/// [`stats`] with the extent of `y` given.
pub(crate) fn stats_in(y: &[f64], e: Extent) -> WaveformStats {
    let n = y.len().max(1) as f64;
    let Extent { lo, hi, mean } = e;
    let peak = if y.is_empty() {
        0.0
    } else {
        (hi - mean).max(mean - lo)
    };
    let mut acc = [[0.0f64; 4]; 4]; // [m2, m3, m4, mabs] × lane
    let moments = |acc: &mut [[f64; 4]; 4], lane: usize, v: f64| {
        let d = v - mean;
        let d2 = d * d;
        acc[0][lane] += d2;
        acc[1][lane] += d2 * d;
        acc[2][lane] += d2 * d2;
        acc[3][lane] += d.abs();
    };
    let chunks = y.chunks_exact(4);
    let tail = chunks.remainder();
    for c in chunks {
        for (lane, &v) in c.iter().enumerate() {
            moments(&mut acc, lane, v);
        }
    }
    for (lane, &v) in tail.iter().enumerate() {
        moments(&mut acc, lane, v);
    }
    let total = |l: [f64; 4]| reduce::combine(l) / n;
    let (m2, m3, m4, mabs) = (total(acc[0]), total(acc[1]), total(acc[2]), total(acc[3]));
    let rms = m2.sqrt();
    WaveformStats {
        pp: if y.is_empty() { 0.0 } else { hi - lo },
        mean,
        rms,
        skewness: ratio(m3, rms * rms * rms),
        kurtosis_excess: if m2 > 0.0 { m4 / (m2 * m2) - 3.0 } else { 0.0 },
        crest: ratio(peak, rms),
        shape: ratio(rms, mabs),
        impulse: ratio(peak, mabs),
    }
}

pub(crate) fn min_max(y: &[f64]) -> (f64, f64) {
    reduce::min_max(y)
}

/// The three parts of the truncation index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Truncation {
    /// α = (max + min − 2ȳ)/(max − min): midrange above the mean, per p-p.
    pub asymmetry: f64,
    /// β' = (β − β₀)/(1 − β₀), β the fraction of samples within ε·pp of the minimum,
    /// β₀ = arccos(1 − 2ε)/π its value for a sine.
    pub trough_dwell: f64,
    /// TI = (α + β')/2.
    pub index: f64,
}

/// β₀(ε) = arccos(1 − 2ε)/π: the fraction of a sine's period within ε·pp of its minimum.
pub fn sine_trough_dwell(eps: f64) -> f64 {
    (1.0 - 2.0 * eps).clamp(-1.0, 1.0).acos() / std::f64::consts::PI
}

/// Truncation index of `y` with trough band ε (see [`Truncation`]); zeros for a constant.
pub fn truncation(y: &[f64], eps: f64) -> Truncation {
    truncation_in(y, eps, Extent::of(y))
}

/// [`truncation`] with the extent of `y` given.
pub(crate) fn truncation_in(y: &[f64], eps: f64, e: Extent) -> Truncation {
    let Extent { lo, hi, mean } = e;
    let pp = hi - lo;
    if y.is_empty() || !(pp.is_finite() && pp > 0.0) {
        return Truncation {
            asymmetry: 0.0,
            trough_dwell: 0.0,
            index: 0.0,
        };
    }
    let asymmetry = (hi + lo - 2.0 * mean) / pp;
    let band = lo + eps * pp;
    let beta = y.iter().filter(|&&v| v <= band).count() as f64 / y.len() as f64;
    let b0 = sine_trough_dwell(eps);
    let trough_dwell = (beta - b0) / (1.0 - b0);
    Truncation {
        asymmetry,
        trough_dwell,
        index: 0.5 * (asymmetry + trough_dwell),
    }
}
