//! Order analysis: resampling to constant shaft angle and the order spectrum.
//!
//! ```text
//! θ_m = 2π m / M,   t_m = t_start + m / (M·speed_hz),   m = 0 .. R·M − 1
//! c_j = 2 X_j / (R·M)  (c_0 = X_0/(R·M)),   order(j) = j / R
//! x(θ) ≈ Σ_j |c_j| cos(j θ / R + arg c_j)
//! ```
//! `t_start` is a strobe time (θ ≡ 0 mod 2π relative to the angle origin), so phases are
//! phases relative to the keyphasor (a given speed: to `t = 0 s`; an estimated speed, which
//! has no angle reference: to the record's start). Over an integer number of
//! revolutions R, a line at order k/n falls exactly on bin `k·R/n` when n divides R.
//!
//! **Choice of R.** From the revolutions available after the transient cut, R is the largest
//! multiple of 60 (= lcm(1..6), so every k/n line with n ≤ 6 is on a bin); with fewer than
//! 60 revolutions the largest multiple of 12, then of 6, 2, 1. The *last* R revolutions of
//! the record are used (the most settled part).
//!
//! **Choice of M** (samples per revolution): the largest `2^a·3^b` with a ≥ 3 that is
//! ≤ min(fs/speed_hz, 128) (never upsampling, so no spurious content is invented; at most
//! a 1.5× decimation without an anti-alias filter, which aliases content above order M/2
//! only). At least 24 samples per revolution are required (Nyquist order 12 > 10).
//! Interpolation is 4-point cubic (Catmull–Rom); its amplitude error at order q is
//! O((2πq/spr)⁴). When fs/speed is an integer multiple of M and the window starts on a
//! sample (e.g. a simulation written at 128 or 256 samples per revolution), the samples
//! are picked directly: exact and cheap.

use super::{RotorSpeed, Signal, SignalError, SpectrumPlanner};
use num_complex::Complex64;

/// Smallest accepted samples per revolution.
pub const MIN_SAMPLES_PER_REV: usize = 24;
/// Largest samples per revolution used after resampling.
pub const MAX_SAMPLES_PER_REV: usize = 128;

/// Channels resampled to constant shaft angle over an integer number of revolutions.
#[derive(Clone, Debug, PartialEq)]
pub struct AngleDomain {
    /// Speed used (Hz).
    pub speed_hz: f64,
    /// M, samples per revolution.
    pub samples_per_rev: usize,
    /// R, whole revolutions.
    pub revolutions: usize,
    /// Time of the first resampled point (a strobe time), s.
    pub start_s: f64,
    /// Resampled channels, each of length R·M, in metres.
    pub channels: Vec<Vec<f64>>,
}

/// R for `available` whole revolutions (see the module docs).
pub fn choose_revolutions(available: usize) -> usize {
    for base in [60, 12, 6, 2, 1] {
        if available >= base {
            return available / base * base;
        }
    }
    0
}

/// Name an order as a fraction, e.g. 0.3333 → `1X/3`, 1.5 → `3X/2`, 2 → `2X`: the first
/// denominator up to 12 whose numerator is within 0.02/den of an integer ≥ 1, else the
/// order to three decimals (`0.437X`).
pub fn order_name(order: f64) -> String {
    for den in 1..=12u32 {
        let num = (order * den as f64).round();
        if num >= 1.0 && (order * den as f64 - num).abs() < 0.02 {
            let num = num as u32;
            return if den == 1 {
                format!("{num}X")
            } else {
                format!("{num}X/{den}")
            };
        }
    }
    format!("{order:.3}X")
}

/// M for `samples_per_rev` = fs/speed (see the module docs); `None` if below the minimum.
pub fn choose_samples_per_rev(samples_per_rev: f64) -> Option<usize> {
    let cap = samples_per_rev.min(MAX_SAMPLES_PER_REV as f64);
    if !(cap.is_finite() && cap >= MIN_SAMPLES_PER_REV as f64) {
        return None;
    }
    let mut best = MIN_SAMPLES_PER_REV;
    let mut p2 = 8usize;
    while p2 <= MAX_SAMPLES_PER_REV {
        let mut m = p2;
        while m as f64 <= cap {
            best = best.max(m);
            m *= 3;
        }
        p2 *= 2;
    }
    Some(best)
}

/// 4-point cubic (Catmull–Rom) interpolation of a uniformly sampled `x` at fractional
/// index `u` (clamped to the record). In the first and the last sample interval the
/// stencil's missing neighbour is the quadratic extrapolation of the three end samples,
/// `x₋₁ = 3x₀ − 3x₁ + x₂` (and its mirror at the end), so the edge error stays O(h³)
/// instead of the O(h) of a repeated end sample.
pub(crate) fn cubic_at(x: &[f64], u: f64) -> f64 {
    let n = x.len();
    if n == 0 {
        return 0.0;
    }
    let last = (n - 1) as f64;
    let u = if u.is_finite() {
        u.clamp(0.0, last)
    } else {
        0.0
    };
    let i = (u.floor() as usize).min(n - 1);
    let f = u - i as f64;
    let (before, after) = if n >= 3 {
        (
            3.0 * x[0] - 3.0 * x[1] + x[2],
            3.0 * x[n - 1] - 3.0 * x[n - 2] + x[n - 3],
        )
    } else {
        (x[0], x[n - 1])
    };
    let at = |k: isize| match i as isize + k {
        j if j < 0 => before,
        j if j >= n as isize => after,
        j => x[j as usize],
    };
    let (xm, x0, x1, x2) = (at(-1), at(0), at(1), at(2));
    x0 + 0.5 * f * (x1 - xm)
        + f * f * (xm - 2.5 * x0 + 2.0 * x1 - 0.5 * x2)
        + f * f * f * (1.5 * (x0 - x1) + 0.5 * (x2 - xm))
}

/// Each of `xs` at fractional indices `u0 + m·step`, m = 0..len, into `out` (Catmull–Rom,
/// see [`cubic_at`]); the weights are computed once per point for all channels and the
/// output buffers are reused.
///
/// The crate's one `unsafe`: the two calls of the SSE2 kernel. Rust (1.95) still requires
/// an `unsafe` block to call a `#[target_feature]` function from a function without that
/// attribute, even where the feature is in the target's baseline (SSE2 on x86-64); a
/// kernel in plain two-lane Rust measured slower (see benches/README.md).
#[allow(unsafe_code)]
fn resample_channels(xs: &[&[f64]], u0: f64, step: f64, len: usize, out: &mut Vec<Vec<f64>>) {
    let n = xs.first().map_or(0, |x| x.len());
    out.resize_with(xs.len(), Vec::new);
    // Every one of the `len` points is written below: zero-fill only on a length change.
    for o in out.iter_mut() {
        if o.len() != len {
            o.clear();
            o.resize(len, 0.0);
        }
    }
    // Integer step from a grid point (e.g. 256 samples/rev → M = 128): pick samples, exact.
    // Positions within 1e-6 sample of a grid point are taken as that sample.
    let (s_int, u_int) = (step.round(), u0.round());
    if (step - s_int).abs() * len as f64 <= 1e-6 && (u0 - u_int).abs() <= 1e-6 && u_int >= 0.0 {
        let (s, u) = (s_int as usize, u_int as usize);
        if s >= 1 && len > 0 && u + (len - 1) * s < n {
            for (x, o) in xs.iter().zip(out.iter_mut()) {
                for (m, v) in o.iter_mut().enumerate() {
                    *v = x[u + m * s];
                }
            }
            return;
        }
    }
    // Interior points (1 ≤ u < n − 2) need no clamping; the few edge points do.
    let fast = |u: f64| u >= 1.0 && u < n as f64 - 2.0;
    let lo = (0..len)
        .find(|&m| fast(u0 + m as f64 * step))
        .unwrap_or(len);
    let hi = (lo..len)
        .rev()
        .find(|&m| fast(u0 + m as f64 * step))
        .map_or(lo, |m| m + 1);
    // Sample index and Catmull–Rom weights of grid point m (interior: no clamping needed).
    // Conversions go through i64 (one instruction each way on x86-64, where u64 ↔ f64
    // takes a branchy sequence); exact, since every index is far below 2^53.
    let last = n.saturating_sub(3).max(1) as i64;
    let at = |m: usize| {
        let u = u0 + (m as i64) as f64 * step;
        let i = (u as i64).clamp(1, last);
        let f = u - i as f64;
        let i = i as usize;
        let (f2, f3) = (f * f, f * f * f);
        let w = [
            -0.5 * f3 + f2 - 0.5 * f,
            1.5 * f3 - 2.5 * f2 + 1.0,
            -1.5 * f3 + 2.0 * f2 + 0.5 * f,
            0.5 * f3 - 0.5 * f2,
        ];
        (i - 1, w)
    };
    let dot = |x: &[f64], w: &[f64; 4]| x[0] * w[0] + x[1] * w[1] + x[2] * w[2] + x[3] * w[3];
    if let ([x, z], [ox, oz]) = (xs, out.as_mut_slice()) {
        // The y/z pair (every feature extraction): one weight computation, two outputs.
        // Plain slices, so that the stores cannot be taken to move the buffers.
        let (x, z): (&[f64], &[f64]) = (x, z);
        let (ox, oz) = (&mut ox[lo..hi], &mut oz[lo..hi]);
        #[cfg(target_arch = "x86_64")]
        let done = if n <= i32::MAX as usize {
            // SAFETY: SSE2 is part of the x86-64 baseline, so every x86-64 CPU has it.
            unsafe { pairs_sse2::resample([x, z], [&mut *ox, &mut *oz], lo, u0, step) }
        } else {
            0
        };
        #[cfg(not(target_arch = "x86_64"))]
        let done = 0;
        // In blocks of four points so that their (long, independent) dependency chains
        // interleave; the arithmetic per point is the same as below.
        const B: usize = 4;
        let (ox, oz) = (&mut ox[done..], &mut oz[done..]);
        let mut bx = ox.chunks_exact_mut(B);
        let mut bz = oz.chunks_exact_mut(B);
        let mut m0 = lo + done;
        for (cx, cz) in (&mut bx).zip(&mut bz) {
            let pts: [(usize, [f64; 4]); B] = std::array::from_fn(|j| at(m0 + j));
            for ((a, b), (i, w)) in cx.iter_mut().zip(cz.iter_mut()).zip(&pts) {
                *a = dot(&x[*i..*i + 4], w);
                *b = dot(&z[*i..*i + 4], w);
            }
            m0 += B;
        }
        let tail = bx.into_remainder().iter_mut().zip(bz.into_remainder());
        for (m, (a, b)) in (m0..).zip(tail) {
            let (i, w) = at(m);
            *a = dot(&x[i..i + 4], &w);
            *b = dot(&z[i..i + 4], &w);
        }
    } else {
        // One channel (a single probe) in SSE2 as well; three or more in the scalar loop.
        #[cfg(target_arch = "x86_64")]
        let done = match (xs, out.as_mut_slice()) {
            ([x], [o]) if n <= i32::MAX as usize => {
                // SAFETY: SSE2 is part of the x86-64 baseline, so every x86-64 CPU has it.
                unsafe { pairs_sse2::resample([x], [&mut o[lo..hi]], lo, u0, step) }
            }
            _ => 0,
        };
        #[cfg(not(target_arch = "x86_64"))]
        let done = 0;
        for m in lo + done..hi {
            let (i, w) = at(m);
            for (x, o) in xs.iter().zip(out.iter_mut()) {
                o[m] = dot(&x[i..i + 4], &w);
            }
        }
    }
    for m in (0..lo).chain(hi..len) {
        for (x, o) in xs.iter().zip(out.iter_mut()) {
            o[m] = cubic_at(x, u0 + m as f64 * step);
        }
    }
}

/// The interior of [`resample_channels`] for one or two channels, two points per step in
/// SSE2 registers (part of every x86-64 CPU).
///
/// Every operation is the scalar path's, in the same order and rounding (a product, then
/// a sum; no fused multiply-add), so the output is bit-for-bit that of the scalar loop:
/// the two lanes are two grid points, and the four stencil samples of a point are
/// transposed into four registers so that the dot product keeps its left-to-right order.
#[cfg(target_arch = "x86_64")]
mod pairs_sse2 {
    use std::arch::x86_64::{
        __m128d, _mm_add_pd, _mm_cvtepi32_pd, _mm_cvtsd_f64, _mm_cvtsi128_si32, _mm_cvttpd_epi32,
        _mm_mul_pd, _mm_set1_pd, _mm_set_pd, _mm_shuffle_epi32, _mm_sub_pd, _mm_unpackhi_pd,
        _mm_unpacklo_pd,
    };

    /// Fills `os[k][j]` with the Catmull–Rom value of channel `xs[k]` at `u0 + (lo + j)·step`
    /// for the even-length prefix of the shortest output; returns how many points it wrote.
    /// The caller guarantees that every point is an interior one (1 ≤ u < n − 2) and that
    /// the sample count fits an i32.
    #[target_feature(enable = "sse2")]
    pub(super) fn resample<const K: usize>(
        xs: [&[f64]; K],
        mut os: [&mut [f64]; K],
        lo: usize,
        u0: f64,
        step: f64,
    ) -> usize {
        let n = xs.iter().map(|x| x.len()).min().unwrap_or(0);
        let xs = xs.map(|x| &x[..n]);
        let len = os.iter().map(|o| o.len()).min().unwrap_or(0) & !1;
        let c = |v: f64| _mm_set1_pd(v);
        let (u0v, stepv) = (c(u0), c(step));
        // Stencil columns of the two points a, b: (x[ia + t], x[ib + t]), t = 0..4.
        let columns = |s: &[f64], ia: usize, ib: usize| -> [__m128d; 4] {
            let (a, b) = (&s[ia..ia + 4], &s[ib..ib + 4]);
            let (a0, a1) = (_mm_set_pd(a[1], a[0]), _mm_set_pd(a[3], a[2]));
            let (b0, b1) = (_mm_set_pd(b[1], b[0]), _mm_set_pd(b[3], b[2]));
            [
                _mm_unpacklo_pd(a0, b0),
                _mm_unpackhi_pd(a0, b0),
                _mm_unpacklo_pd(a1, b1),
                _mm_unpackhi_pd(a1, b1),
            ]
        };
        let dot = |k: [__m128d; 4], w: &[__m128d; 4]| {
            let s = _mm_add_pd(_mm_mul_pd(k[0], w[0]), _mm_mul_pd(k[1], w[1]));
            let s = _mm_add_pd(s, _mm_mul_pd(k[2], w[2]));
            _mm_add_pd(s, _mm_mul_pd(k[3], w[3]))
        };
        let split = |v: __m128d| (_mm_cvtsd_f64(v), _mm_cvtsd_f64(_mm_unpackhi_pd(v, v)));
        for j in (0..len).step_by(2) {
            let m = (lo + j) as i64;
            // u = u0 + m·step for the two points, as the scalar path computes it.
            let mv = _mm_set_pd((m + 1) as f64, m as f64);
            let u = _mm_add_pd(u0v, _mm_mul_pd(mv, stepv));
            // Interior points have u ≥ 1, where truncation is the floor.
            let iv = _mm_cvttpd_epi32(u);
            let f = _mm_sub_pd(u, _mm_cvtepi32_pd(iv));
            let ia = _mm_cvtsi128_si32(iv) as usize - 1;
            let ib = _mm_cvtsi128_si32(_mm_shuffle_epi32::<1>(iv)) as usize - 1;
            let f2 = _mm_mul_pd(f, f);
            let f3 = _mm_mul_pd(f2, f);
            let w = [
                _mm_sub_pd(
                    _mm_add_pd(_mm_mul_pd(c(-0.5), f3), f2),
                    _mm_mul_pd(c(0.5), f),
                ),
                _mm_add_pd(
                    _mm_sub_pd(_mm_mul_pd(c(1.5), f3), _mm_mul_pd(c(2.5), f2)),
                    c(1.0),
                ),
                _mm_add_pd(
                    _mm_add_pd(_mm_mul_pd(c(-1.5), f3), _mm_mul_pd(c(2.0), f2)),
                    _mm_mul_pd(c(0.5), f),
                ),
                _mm_sub_pd(_mm_mul_pd(c(0.5), f3), _mm_mul_pd(c(0.5), f2)),
            ];
            for (x, o) in xs.iter().zip(os.iter_mut()) {
                let (a, b) = split(dot(columns(x, ia, ib), &w));
                o[j] = a;
                o[j + 1] = b;
            }
        }
        len
    }
}

impl AngleDomain {
    /// Resample the channels with indices `channels` of `signal` to constant angle, at
    /// constant `speed`, skipping `transient_s` seconds at the start.
    pub fn resample(
        signal: &Signal,
        channels: &[usize],
        speed: &RotorSpeed,
        transient_s: f64,
    ) -> Result<Self, SignalError> {
        let mut out = AngleDomain {
            speed_hz: speed.speed_hz,
            samples_per_rev: 0,
            revolutions: 0,
            start_s: 0.0,
            channels: Vec::new(),
        };
        out.resample_from(signal, channels, speed, transient_s)?;
        Ok(out)
    }

    /// [`AngleDomain::resample`] into `self`, reusing its buffers (no allocation once warm).
    pub fn resample_from(
        &mut self,
        signal: &Signal,
        channels: &[usize],
        speed: &RotorSpeed,
        transient_s: f64,
    ) -> Result<(), SignalError> {
        let f = speed.speed_hz;
        if !(f.is_finite() && f > 0.0) {
            return Err(SignalError::Invalid(format!(
                "rotor speed must be > 0 Hz, got {f}"
            )));
        }
        if !(transient_s.is_finite() && transient_s >= 0.0) {
            return Err(SignalError::Invalid(format!(
                "transient cut must be ≥ 0 s, got {transient_s}"
            )));
        }
        if channels.is_empty() {
            return Err(SignalError::Invalid("no channel to resample".into()));
        }
        if let Some(&bad) = channels.iter().find(|&&c| c >= signal.channels().len()) {
            return Err(SignalError::Invalid(format!(
                "channel index {bad} out of range"
            )));
        }
        let spr = signal.fs_hz() / f;
        let m = choose_samples_per_rev(spr).ok_or(SignalError::Undersampled {
            samples_per_rev: spr,
            needed: MIN_SAMPLES_PER_REV,
        })?;
        let period = 1.0 / f;
        // Times relative to the record's start, so that an absolute clock (an epoch time of
        // 1.7e9 s) costs no precision in the count: `skip` is the time from the end of the
        // transient cut to the first strobe (θ ≡ 0 relative to the angle origin).
        let lead = ((signal.t0_s() - speed.angle_origin_s) + transient_s) / period;
        let skip = ((lead - 1e-9).ceil() - lead).max(0.0) * period;
        // R revolutions of M points end one resampling step before revolution R closes:
        // the last point, (R − 1/M)·period after the first strobe, must lie within the
        // record. (Counting whole periods of record instead lost a revolution whenever the
        // samples span exactly R revolutions, as N = R·fs/f samples do: 60 → 59 → R = 48.)
        let span = signal.duration_s() - transient_s - skip;
        let avail = (span / period + 1.0 / m as f64 + 1e-9).floor();
        if !(avail.is_finite() && avail >= 1.0) {
            return Err(SignalError::TooShort(format!(
                "no whole revolution after a {transient_s} s transient cut ({:.3} s of record, {:.3} s per revolution)",
                signal.duration_s(),
                period
            )));
        }
        let avail = avail.min(1e9) as usize;
        let r = choose_revolutions(avail);
        let start_rel = transient_s + skip + (avail - r) as f64 * period;
        let start = signal.t0_s() + start_rel;
        let u0 = start_rel * signal.fs_hz();
        let step = spr / m as f64;
        let len = r * m;
        let xs: Vec<&[f64]> = channels
            .iter()
            .map(|&c| signal.channels()[c].samples_m.as_slice())
            .collect();
        resample_channels(&xs, u0, step, len, &mut self.channels);
        self.speed_hz = f;
        self.samples_per_rev = m;
        self.revolutions = r;
        self.start_s = start;
        Ok(())
    }

    /// Number of resampled points R·M.
    pub fn len(&self) -> usize {
        self.samples_per_rev * self.revolutions
    }

    /// True when there are no points (never, for a value built by [`AngleDomain::resample`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Order spectrum of channel `i` (`None` if out of range).
    pub fn order_spectrum(&self, planner: &mut SpectrumPlanner, i: usize) -> Option<OrderSpectrum> {
        let x = self.channels.get(i)?;
        Some(OrderSpectrum::compute(
            planner,
            x,
            self.revolutions,
            self.samples_per_rev,
        ))
    }
}

/// Single-sided order spectrum over R revolutions (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct OrderSpectrum {
    /// R: revolutions analysed (bin spacing 1/R orders).
    pub revolutions: usize,
    /// M: samples per revolution (Nyquist order M/2).
    pub samples_per_rev: usize,
    /// Phasors `c_j`, j = 0..=R·M/2: `x ≈ Σ |c_j| cos(2π j m/(R·M) + arg c_j)`.
    pub phasors: Vec<Complex64>,
}

impl OrderSpectrum {
    /// Order spectrum of one angle-domain channel `x` of length `revolutions·samples_per_rev`.
    pub fn compute(
        planner: &mut SpectrumPlanner,
        x: &[f64],
        revolutions: usize,
        samples_per_rev: usize,
    ) -> Self {
        let mut o = OrderSpectrum {
            revolutions,
            samples_per_rev,
            phasors: Vec::new(),
        };
        o.compute_from(planner, x, revolutions, samples_per_rev);
        o
    }

    /// [`OrderSpectrum::compute`] into `self`, reusing the phasor buffer.
    pub fn compute_from(
        &mut self,
        planner: &mut SpectrumPlanner,
        x: &[f64],
        revolutions: usize,
        samples_per_rev: usize,
    ) {
        planner.forward_into(x, &mut self.phasors);
        self.revolutions = revolutions;
        self.samples_per_rev = samples_per_rev;
        normalise(&mut self.phasors, x.len());
    }

    /// Order of bin j: `j / R`.
    pub fn order(&self, j: usize) -> f64 {
        j as f64 / self.revolutions.max(1) as f64
    }

    /// Whether every line k/n falls exactly on a bin (n divides R).
    pub fn is_exact(&self, n: usize) -> bool {
        n > 0 && self.revolutions.is_multiple_of(n)
    }

    /// Bin nearest to order k/n (`None` for n = 0 or above the Nyquist order).
    pub fn bin(&self, k: usize, n: usize) -> Option<usize> {
        if n == 0 {
            return None;
        }
        let j = (k.saturating_mul(self.revolutions) as f64 / n as f64).round() as usize;
        (j < self.phasors.len()).then_some(j)
    }

    /// Phasor at order k/n (zero if out of range).
    pub fn phasor(&self, k: usize, n: usize) -> Complex64 {
        self.bin(k, n).map(|j| self.phasors[j]).unwrap_or_default()
    }

    /// Amplitude |c| at order k/n (zero if out of range).
    pub fn amplitude(&self, k: usize, n: usize) -> f64 {
        self.phasor(k, n).norm()
    }

    /// Mean-square power of bin j: `|c_j|²/2` (`|c_0|²` for DC), so Σ power = mean(x²).
    pub fn power(&self, j: usize) -> f64 {
        let Some(c) = self.phasors.get(j) else {
            return 0.0;
        };
        let edge = j == 0
            || (j + 1 == self.phasors.len()
                && (self.revolutions * self.samples_per_rev).is_multiple_of(2));
        if edge {
            c.norm_sqr()
        } else {
            0.5 * c.norm_sqr()
        }
    }
}

/// Dynamic-range floor of the denoiser, as a power ratio to the strongest bin: 1e−14
/// (−140 dB; a line below 1e−7 of the strongest amplitude is dropped).
///
/// No measuring chain resolves lines that far down (a 24-bit digitiser's range is about
/// 140 dB, a vibration chain's 100–120 dB), so a noisy record never reaches it (a 40 dB
/// record's noise bins sit about 90 dB below its 1X bin). A noise-free record (a
/// simulation) would otherwise keep thousands of round-off and resampling-error bins at
/// −160 to −300 dB: nothing a feature can see, and they break the one-period inverse.
pub const DENOISE_FLOOR: f64 = 1e-14;

/// `X_k → c_k`: ×2/n inside, ×1/n at DC and (even n) Nyquist.
fn normalise(dft: &mut [Complex64], n: usize) {
    let scale = 1.0 / n.max(1) as f64;
    let last = dft.len().saturating_sub(1);
    for (j, c) in dft.iter_mut().enumerate() {
        let edge = j == 0 || (n.is_multiple_of(2) && j == last);
        *c *= if edge { scale } else { 2.0 * scale };
    }
}

/// A channel reconstructed from its significant order lines, with the estimated noise
/// left in it.
#[derive(Clone, Debug, PartialEq)]
pub struct Denoised {
    /// Reconstructed angle-domain samples (m).
    pub samples: Vec<f64>,
    /// Estimated RMS noise left in `samples` (m).
    pub noise_rms: f64,
    /// Bins kept (excluding DC).
    pub kept: usize,
}

impl OrderSpectrum {
    /// Keep the bins whose power exceeds `threshold` × the median bin power, and the
    /// dynamic-range floor [`DENOISE_FLOOR`] × the strongest bin, and invert.
    ///
    /// ```text
    /// keep j ⇔ |c_j|² > max(λ·median_j |c_j|², ρ·max_j |c_j|²)
    ///                           (DC always kept; λ = threshold, e.g. 20; ρ = 1e−14, −140 dB)
    /// P̄ = median/ln 2          (mean of an exponential noise-bin power)
    /// σ_left² = kept · P̄ / 2   (the noise riding on the kept bins)
    /// ```
    /// For white noise only a fraction `2^{−λ}` of the noise bins survives (≈ 1e−6 at λ = 20),
    /// while spectral lines, which stand far above the median for any record longer than a
    /// few revolutions, are kept intact. With no noise (median ≈ round-off) the floor
    /// decides instead: the lines are kept and the reconstruction equals the input to
    /// 1e−7 of its strongest line, without the round-off and resampling-error bins.
    pub fn denoised(&self, planner: &mut SpectrumPlanner, threshold: f64) -> Denoised {
        let mut samples = Vec::new();
        let (noise_rms, kept) = self.denoise_into(
            planner,
            threshold,
            &mut samples,
            &mut Vec::new(),
            &mut Vec::new(),
        );
        Denoised {
            samples,
            noise_rms,
            kept,
        }
    }

    /// [`OrderSpectrum::denoised`] into `out` with caller-held scratch buffers; returns
    /// `(noise_rms, kept)`.
    pub fn denoise_into(
        &self,
        planner: &mut SpectrumPlanner,
        threshold: f64,
        out: &mut Vec<f64>,
        power: &mut Vec<f64>,
        spec: &mut Vec<Complex64>,
    ) -> (f64, usize) {
        let n = self.revolutions * self.samples_per_rev;
        let len = self.phasors.len();
        out.clear();
        if len < 3 || n == 0 {
            out.resize(n, self.phasors.first().map_or(0.0, |c| c.re));
            return (0.0, 0);
        }
        power.clear();
        power.extend(self.phasors[1..].iter().map(|c| c.norm_sqr()));
        let strongest = crate::signal::reduce::min_max(power).1;
        let mid = power.len() / 2;
        let median = *power.select_nth_unstable_by(mid, f64::total_cmp).1;
        let thr = (threshold * median).max(DENOISE_FLOOR * strongest);
        let mut kept = 0usize;
        // g: the gcd of the kept bins (0 while none is kept).
        let mut g = 0usize;
        for (j, c) in self.phasors.iter().enumerate().skip(1) {
            if c.norm_sqr() > thr {
                kept += 1;
                if g != 1 {
                    g = gcd(g, j);
                }
            }
        }
        // Bin j of the half spectrum to invert: the kept phasor (halved off the edges) or 0.
        let bin = |j: usize| -> Complex64 {
            let c = self.phasors[j];
            if j == 0 {
                c
            } else if c.norm_sqr() > thr {
                if n.is_multiple_of(2) && j + 1 == len {
                    c
                } else {
                    0.5 * c
                }
            } else {
                Complex64::new(0.0, 0.0)
            }
        };
        // When every kept bin is a multiple of d (a periodic record: lines at k/n orders
        // only), the reconstruction repeats every p = N/d samples and equals the inverse
        // transform of length p of bins 0, d, 2d, … (same sum, term by term): transform one
        // period and repeat it, instead of the full length.
        let d = gcd(g, n);
        let p = if d > 1 { n / d } else { n };
        spec.clear();
        if p < n && p >= 8 {
            spec.extend((0..=p / 2).map(|k| bin(k * d)));
            planner.inverse_into(spec, p, out);
            out.reserve(n - p);
            for _ in 1..d {
                out.extend_from_within(..p);
            }
        } else {
            spec.extend((0..len).map(bin));
            planner.inverse_into(spec, n, out);
        }
        let pbar = median / std::f64::consts::LN_2;
        ((kept as f64 * pbar / 2.0).sqrt(), kept)
    }
}

/// Greatest common divisor (`gcd(0, b) = b`).
pub(crate) fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}
