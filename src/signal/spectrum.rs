//! Spectra with planned real FFTs (realfft / RustFFT): plan once, execute many.
//!
//! # Conventions
//! ```text
//! X_k = Σ_{n=0}^{N−1} w_n x_n e^{−j2πkn/N}        (unnormalised forward DFT, k = 0..N/2)
//! CG  = (1/N) Σ w_n                                 (coherent gain of the window)
//! A_k = 2|X_k| / (N·CG)     0 < k < N/2             (single-sided amplitude)
//! A_0 = |X_0| / (N·CG),  A_{N/2} = |X_{N/2}| / (N·CG)
//! f_k = k·fs/N
//! ```
//! so a tone `A cos(2π f_k t + φ)` reads `A` at bin k for every window (flat-top reads ≈A
//! between bins too). Windows are *periodic* (DFT-even): `w_n = w(n/N)`.
//!
//! Full spectrum of `y + j·z` (precession): with `Y_k`, `Z_k` the real DFTs,
//! ```text
//! W_{+k} = Y_k + j·Z_k,   W_{−k} = conj(Y_k) + j·conj(Z_k)
//! forward_k = |W_{+k}| / (N·CG),   backward_k = |W_{−k}| / (N·CG)
//! ```
//! so `y + jz = r e^{+jωt}` (forward circular whirl of radius r) reads `forward = r`.

use super::SignalError;
use num_complex::{Complex32, Complex64};
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;
use std::sync::Arc;

/// Spectral window.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Window {
    /// `w = 1`: exact for tones on bins, worst leakage.
    Rectangular,
    /// `w = 0.5 − 0.5 cos(2πn/N)`; CG = 0.5.
    #[default]
    Hann,
    /// Five-term flat-top (`a = 0.21557895, 0.41663158, 0.277263158, 0.083578947,
    /// 0.006947368`); CG = a₀; scalloping loss < 0.01 dB.
    FlatTop,
}

impl Window {
    /// The periodic window `w_n`, n = 0..N−1.
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        let x = |i: usize| TAU * i as f64 / n as f64;
        match self {
            Window::Rectangular => vec![1.0; n],
            Window::Hann => (0..n).map(|i| 0.5 - 0.5 * x(i).cos()).collect(),
            Window::FlatTop => {
                const A: [f64; 5] = [
                    0.21557895,
                    0.41663158,
                    0.277263158,
                    0.083578947,
                    0.006947368,
                ];
                (0..n)
                    .map(|i| {
                        let t = x(i);
                        A[0] - A[1] * t.cos() + A[2] * (2.0 * t).cos() - A[3] * (3.0 * t).cos()
                            + A[4] * (4.0 * t).cos()
                    })
                    .collect()
            }
        }
    }
}

/// A single-sided amplitude spectrum (see the module conventions).
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    /// Bin spacing `fs/N` in Hz.
    pub df_hz: f64,
    /// Amplitudes `A_k`, k = 0..=N/2, in the unit of the input (m).
    pub amplitudes: Vec<f64>,
    /// The window used.
    pub window: Window,
}

impl Spectrum {
    /// Frequency of bin k in Hz.
    pub fn frequency(&self, k: usize) -> f64 {
        k as f64 * self.df_hz
    }

    /// Amplitude at the bin nearest to `f_hz` (`None` outside 0..fs/2).
    pub fn amplitude_at(&self, f_hz: f64) -> Option<f64> {
        let k = (f_hz / self.df_hz).round();
        if k.is_finite() && k >= 0.0 && (k as usize) < self.amplitudes.len() {
            Some(self.amplitudes[k as usize])
        } else {
            None
        }
    }
}

/// Full (two-sided, complex) spectrum of `y + j·z`: forward and backward precession lines.
#[derive(Clone, Debug, PartialEq)]
pub struct FullSpectrum {
    /// Bin spacing in Hz.
    pub df_hz: f64,
    /// Radius of the forward circular component at `+k·df`, k = 0..=N/2.
    pub forward: Vec<f64>,
    /// Radius of the backward circular component at `−k·df`, k = 0..=N/2.
    pub backward: Vec<f64>,
}

struct WindowCache {
    n: usize,
    window: Window,
    coeffs: Vec<f64>,
    sum: f64,
}

/// Holds FFT plans, window tables and scratch buffers; reuse one planner for many spectra.
///
/// Plans are cached per length (a short `Vec`, so behaviour is deterministic); the
/// scratch and input buffers grow to the largest length seen and are then reused.
///
/// Each plan comes from its own fresh `RealFftPlanner`: RustFFT's planner builds a length's
/// algorithm from the sub-FFTs it has already cached, so in a shared planner the plan (and
/// the result's last bits) for length 4608 depended on whether 3456 had been planned before
/// (2266 of 2305 bins differed). Fresh planners make a spectrum a function of its input
/// alone, so a reused planner gives the same bytes as a new one.
pub struct SpectrumPlanner {
    forward: Vec<(usize, Arc<dyn RealToComplex<f64>>)>,
    /// Single-precision plans, for [`SpectrumPlanner::centred_power_spectrum_f32_into`].
    forward_f32: Vec<(usize, Arc<dyn RealToComplex<f32>>)>,
    inverse: Vec<(usize, Arc<dyn ComplexToReal<f64>>)>,
    windows: Vec<WindowCache>,
    input: Vec<f64>,
    scratch: Vec<Complex64>,
    spec: Vec<Complex64>,
    input_f32: Vec<f32>,
    scratch_f32: Vec<Complex32>,
    spec_f32: Vec<Complex32>,
}

impl Default for SpectrumPlanner {
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for SpectrumPlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpectrumPlanner")
            .field(
                "forward_lengths",
                &self.forward.iter().map(|p| p.0).collect::<Vec<_>>(),
            )
            .field(
                "inverse_lengths",
                &self.inverse.iter().map(|p| p.0).collect::<Vec<_>>(),
            )
            .finish()
    }
}

impl SpectrumPlanner {
    /// An empty planner.
    pub fn new() -> Self {
        SpectrumPlanner {
            forward: Vec::new(),
            forward_f32: Vec::new(),
            input_f32: Vec::new(),
            scratch_f32: Vec::new(),
            spec_f32: Vec::new(),
            inverse: Vec::new(),
            windows: Vec::new(),
            input: Vec::new(),
            scratch: Vec::new(),
            spec: Vec::new(),
        }
    }

    fn forward_plan(&mut self, n: usize) -> Arc<dyn RealToComplex<f64>> {
        cached_plan(&mut self.forward, n, || {
            shared_plan(&SHARED_FORWARD, n, || {
                RealFftPlanner::<f64>::new().plan_fft_forward(n)
            })
        })
    }

    fn forward_plan_f32(&mut self, n: usize) -> Arc<dyn RealToComplex<f32>> {
        cached_plan(&mut self.forward_f32, n, || {
            shared_plan(&SHARED_FORWARD_F32, n, || {
                RealFftPlanner::<f32>::new().plan_fft_forward(n)
            })
        })
    }

    /// The inverse real FFT of length `n`, from this planner's cache or the process-wide
    /// one (a few lengths kept): the same plan a fresh `RealFftPlanner` makes.
    pub(crate) fn inverse_plan(&mut self, n: usize) -> Arc<dyn ComplexToReal<f64>> {
        cached_plan(&mut self.inverse, n, || {
            shared_plan(&SHARED_INVERSE, n, || {
                RealFftPlanner::<f64>::new().plan_fft_inverse(n)
            })
        })
    }

    /// Window coefficients and their sum for length n (cached).
    fn window(&mut self, n: usize, window: Window) -> (&[f64], f64) {
        let i = match self
            .windows
            .iter()
            .position(|w| w.n == n && w.window == window)
        {
            Some(i) => i,
            None => {
                let coeffs = window.coefficients(n);
                let sum = coeffs.iter().sum();
                self.windows.push(WindowCache {
                    n,
                    window,
                    coeffs,
                    sum,
                });
                self.windows.len() - 1
            }
        };
        let w = &self.windows[i];
        (&w.coeffs, w.sum)
    }

    /// Unnormalised forward real DFT of `x` (no window) into `out` (length N/2 + 1).
    ///
    /// ```text
    /// out_k = Σ_n x_n e^{−j2πkn/N}
    /// ```
    /// An empty `x` gives an empty `out`.
    pub fn forward_into(&mut self, x: &[f64], out: &mut Vec<Complex64>) {
        self.transform(x, None, out);
    }

    fn transform(&mut self, x: &[f64], window: Option<Window>, out: &mut Vec<Complex64>) {
        self.transform_about(x, 0.0, window, out);
    }

    /// [`SpectrumPlanner::transform`] of `x − mean` (`mean = 0`: of `x` itself, no
    /// subtraction on the order-spectrum path).
    fn transform_about(
        &mut self,
        x: &[f64],
        mean: f64,
        window: Option<Window>,
        out: &mut Vec<Complex64>,
    ) {
        let n = x.len();
        if n == 0 {
            out.clear();
            return;
        }
        let plan = self.forward_plan(n);
        let mut input = std::mem::take(&mut self.input);
        input.clear();
        match (window, mean == 0.0) {
            (None | Some(Window::Rectangular), true) => input.extend_from_slice(x),
            (None | Some(Window::Rectangular), false) => input.extend(x.iter().map(|a| a - mean)),
            (Some(w), centred) => {
                let (coeffs, _) = self.window(n, w);
                if centred {
                    input.extend(x.iter().zip(coeffs).map(|(a, b)| a * b));
                } else {
                    input.extend(x.iter().zip(coeffs).map(|(a, b)| (a - mean) * b));
                }
            }
        }
        // Every bin is written by the transform: resize (zero-fill) only on a length change.
        if out.len() != n / 2 + 1 {
            out.clear();
            out.resize(n / 2 + 1, Complex64::new(0.0, 0.0));
        }
        let need = plan.get_scratch_len();
        if self.scratch.len() < need {
            self.scratch.resize(need, Complex64::new(0.0, 0.0));
        }
        // Lengths are consistent by construction, so the only error path cannot occur; an
        // error would leave `out` with stale values rather than panic.
        let _ = plan.process_with_scratch(&mut input, out, &mut self.scratch[..need]);
        self.input = input;
    }

    /// Unnormalised inverse real DFT of a half spectrum of a length-`n` signal into `out`.
    ///
    /// ```text
    /// out_m = Σ_{k=−N/2}^{N/2} X_k e^{+j2πkm/N}      (divide by N to invert forward_into)
    /// ```
    /// The imaginary parts of bin 0 (and bin N/2 for even n) are ignored. `spec` is used
    /// as scratch and is overwritten. Requires `spec.len() == n/2 + 1`; otherwise `out`
    /// is left empty.
    pub fn inverse_into(&mut self, spec: &mut [Complex64], n: usize, out: &mut Vec<f64>) {
        if n == 0 || spec.len() != n / 2 + 1 {
            out.clear();
            return;
        }
        spec[0].im = 0.0;
        if n.is_multiple_of(2) {
            spec[n / 2].im = 0.0;
        }
        let plan = self.inverse_plan(n);
        // Every sample is written by the transform: zero-fill only on a length change.
        if out.len() != n {
            out.clear();
            out.resize(n, 0.0);
        }
        let need = plan.get_scratch_len();
        if self.scratch.len() < need {
            self.scratch.resize(need, Complex64::new(0.0, 0.0));
        }
        let _ = plan.process_with_scratch(spec, out, &mut self.scratch[..need]);
    }

    /// Single-sided, coherent-gain-corrected amplitude spectrum of `x` sampled at `fs_hz`.
    pub fn amplitude_spectrum(
        &mut self,
        x: &[f64],
        fs_hz: f64,
        window: Window,
    ) -> Result<Spectrum, SignalError> {
        check_input(x, fs_hz)?;
        let n = x.len();
        let mut spec = std::mem::take(&mut self.spec);
        self.transform(x, Some(window), &mut spec);
        let sum = self.window_sum(n, window);
        let amplitudes = spec
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let edge = k == 0 || (n.is_multiple_of(2) && k == n / 2);
                c.norm() * if edge { 1.0 } else { 2.0 } / sum
            })
            .collect();
        self.spec = spec;
        Ok(Spectrum {
            df_hz: fs_hz / n as f64,
            amplitudes,
            window,
        })
    }

    /// Squared single-sided amplitude spectrum of `x` less its mean, windowed: squaring
    /// [`SpectrumPlanner::amplitude_spectrum`] of the centred `x` gives the same numbers to
    /// round-off, without the square root per bin or the intermediate vectors. Returns the
    /// bin width (Hz); `out` gets N/2 + 1 values.
    ///
    /// ```text
    /// P_k = (g_k |X_k| / Σ w)²,  X = DFT(w · (x − x̄)),  g_k = 1 at k = 0 and N/2, else 2
    /// ```
    pub fn centred_power_spectrum_into(
        &mut self,
        x: &[f64],
        fs_hz: f64,
        window: Window,
        out: &mut Vec<f64>,
    ) -> Result<f64, SignalError> {
        check_input(x, fs_hz)?;
        let n = x.len();
        let mean = super::reduce::sum(x) / n as f64;
        let sum = self.window_sum(n, window);
        let mut spec = std::mem::take(&mut self.spec);
        self.transform_about(x, mean, Some(window), &mut spec);
        // |X|² directly: no hypot per bin (a third of the estimator's time before).
        one_sided_power_into(&spec, n, sum, 1.0, Complex64::norm_sqr, out);
        self.spec = spec;
        Ok(fs_hz / n as f64)
    }

    /// [`SpectrumPlanner::centred_power_spectrum_into`] with the transform in single
    /// precision: the centred, windowed samples are rounded to f32, transformed, and the
    /// power `P_k` is formed in f64. Same formula, same bins; each bin within ≈ 1e−6 of the
    /// strongest bin's power of the double-precision spectrum (tested).
    ///
    /// For the speed estimator, which needs line frequencies, not a deep noise floor: the
    /// f32 transform of 2^16 samples takes 108 µs against 180 µs, and the Hann-interpolated
    /// line frequencies move by ≤ 2.6e−9 relative (1,588 held-out records, speed estimated),
    /// below the interpolation's own bias (4e−11 on a noise-free record, up to 1e−5 with
    /// noise). The single-precision round-off floor (≈ −140 dB of the strongest bin) lies
    /// far below the lines the estimator uses (≥ 1 % of the strongest line's amplitude).
    pub fn centred_power_spectrum_f32_into(
        &mut self,
        x: &[f64],
        fs_hz: f64,
        window: Window,
        out: &mut Vec<f64>,
    ) -> Result<f64, SignalError> {
        // One pass gives the mean, the range for the scale below and the finiteness check:
        // a NaN or an infinity makes the sum non-finite, and only then are the samples
        // searched for the one to name ([`check_input`]).
        check_length_and_rate(x, fs_hz)?;
        let n = x.len();
        let (total, lo, hi) = super::reduce::sum_min_max(x);
        if !total.is_finite() {
            check_input(x, fs_hz)?;
            return Err(SignalError::Invalid(format!(
                "the samples are too large to sum (Σx = {total})"
            )));
        }
        let mean = total / n as f64;
        let sum = self.window_sum(n, window);
        let plan = self.forward_plan_f32(n);
        // A power-of-two scale brings the centred samples to [−1, 1] before the rounding
        // to f32, so that no record overflows or underflows single precision whatever its
        // unit; being a power of two, it changes no rounding and is undone exactly.
        let amp = (hi - mean).max(mean - lo);
        let scale = if amp > 0.0 {
            2f64.powi(-(amp.log2().ceil().clamp(-1000.0, 1000.0) as i32))
        } else {
            1.0
        };
        let mut input = std::mem::take(&mut self.input_f32);
        input.clear();
        let (coeffs, _) = self.window(n, window);
        input.extend(
            x.iter()
                .zip(coeffs)
                .map(|(a, b)| ((a - mean) * b * scale) as f32),
        );
        let mut spec = std::mem::take(&mut self.spec_f32);
        if spec.len() != n / 2 + 1 {
            spec.clear();
            spec.resize(n / 2 + 1, Complex32::new(0.0, 0.0));
        }
        let need = plan.get_scratch_len();
        if self.scratch_f32.len() < need {
            self.scratch_f32.resize(need, Complex32::new(0.0, 0.0));
        }
        // Lengths are consistent by construction (see `transform_about`).
        let _ = plan.process_with_scratch(&mut input, &mut spec, &mut self.scratch_f32[..need]);
        let power = |c: &Complex32| {
            let (re, im) = (c.re as f64, c.im as f64);
            re * re + im * im
        };
        one_sided_power_into(&spec, n, sum, (scale * scale).recip(), power, out);
        self.input_f32 = input;
        self.spec_f32 = spec;
        Ok(fs_hz / n as f64)
    }

    /// Single-sided amplitude spectrum (0-peak) of `x` sampled at `fs_hz` over the last whole
    /// number of periods of `f_ref_hz`, rectangular window, mean removed: a line at
    /// k·f_ref/n with n dividing the number of periods R falls exactly on a bin, so its
    /// amplitude reads true. Returns `(f_hz, amplitude)` per bin, k = 0..=N/2.
    ///
    /// R is the largest multiple of 60 ([`choose_revolutions`] of the order spectrum) when
    /// at least 60 periods are available, else every whole period (at least one); the
    /// segment is at least 8 samples. With `f_ref_hz ≤ 0` (unknown speed) the whole record
    /// is used. Fewer than 8 samples, a non-positive or non-finite `fs_hz` or a non-finite
    /// sample give an empty spectrum.
    ///
    /// [`choose_revolutions`]: super::order::choose_revolutions
    pub fn line_spectrum(&mut self, x: &[f64], fs_hz: f64, f_ref_hz: f64) -> Vec<(f64, f64)> {
        if x.len() < 8 || !(fs_hz.is_finite() && fs_hz > 0.0) {
            return Vec::new();
        }
        let mut n = x.len();
        if f_ref_hz > 0.0 {
            let revs = (x.len() as f64 * f_ref_hz / fs_hz).floor() as usize;
            let revs = if revs >= 60 {
                super::order::choose_revolutions(revs)
            } else {
                revs.max(1)
            };
            n = ((revs as f64 * fs_hz / f_ref_hz).round() as usize).clamp(8, x.len());
        }
        let seg = &x[x.len() - n..];
        let mean = seg.iter().sum::<f64>() / n as f64;
        let centred: Vec<f64> = seg.iter().map(|v| v - mean).collect();
        match self.amplitude_spectrum(&centred, fs_hz, Window::Rectangular) {
            Ok(s) => s
                .amplitudes
                .iter()
                .enumerate()
                .map(|(k, &a)| (k as f64 * fs_hz / n as f64, a))
                .collect(),
            Err(_) => Vec::new(),
        }
    }

    fn window_sum(&mut self, n: usize, window: Window) -> f64 {
        match window {
            Window::Rectangular => n as f64,
            w => self.window(n, w).1,
        }
    }

    /// Full spectrum of `y + j·z` (forward and backward precession lines), coherent-gain
    /// corrected so that a circular whirl of radius r reads r.
    pub fn full_spectrum(
        &mut self,
        y: &[f64],
        z: &[f64],
        fs_hz: f64,
        window: Window,
    ) -> Result<FullSpectrum, SignalError> {
        check_input(y, fs_hz)?;
        if z.len() != y.len() {
            return Err(SignalError::Invalid(format!(
                "y has {} samples, z has {}",
                y.len(),
                z.len()
            )));
        }
        check_input(z, fs_hz)?;
        let n = y.len();
        let mut ys = Vec::new();
        let mut zs = Vec::new();
        self.transform(y, Some(window), &mut ys);
        self.transform(z, Some(window), &mut zs);
        let sum = self.window_sum(n, window);
        let j = Complex64::new(0.0, 1.0);
        let forward = ys
            .iter()
            .zip(&zs)
            .map(|(a, b)| (a + j * b).norm() / sum)
            .collect();
        let backward = ys
            .iter()
            .zip(&zs)
            .map(|(a, b)| (a.conj() + j * b.conj()).norm() / sum)
            .collect();
        Ok(FullSpectrum {
            df_hz: fs_hz / n as f64,
            forward,
            backward,
        })
    }
}

/// Plans kept across planners, most recently used first, at most [`SHARED_PLANS`] of a
/// kind. A planner lives for one diagnosis or one signal, and making its plans (the
/// twiddles' sines and cosines) was a quarter of a 2^16-sample `diagnose` call.
type SharedPlans<T> = std::sync::Mutex<Vec<(usize, Arc<T>)>>;

/// How many plans of a kind [`shared_plan`] keeps: the lengths of a few record shapes
/// (a 2^16 plan holds about 1.5 MiB of twiddles), not one per record of a sweep whose
/// resampled lengths all differ.
const SHARED_PLANS: usize = 24;

static SHARED_FORWARD: SharedPlans<dyn RealToComplex<f64>> = std::sync::Mutex::new(Vec::new());
static SHARED_FORWARD_F32: SharedPlans<dyn RealToComplex<f32>> = std::sync::Mutex::new(Vec::new());
static SHARED_INVERSE: SharedPlans<dyn ComplexToReal<f64>> = std::sync::Mutex::new(Vec::new());

/// The plan for length `n` from the process-wide `shared` list, made by `make` when absent.
/// Each plan comes from its own fresh planner (see [`SpectrumPlanner`]), so a plan is a
/// function of `n` alone and sharing it changes no output bit. The lock is held for the
/// lookup only; a plan is made outside it (two threads may both make one; either is kept).
fn shared_plan<T: ?Sized>(
    shared: &SharedPlans<T>,
    n: usize,
    make: impl FnOnce() -> Arc<T>,
) -> Arc<T> {
    // A poisoned lock only means another thread panicked while holding it; the list of
    // finished plans is still valid.
    let lookup = |list: &mut Vec<(usize, Arc<T>)>| {
        let i = list.iter().position(|(m, _)| *m == n)?;
        let hit = list.remove(i);
        let p = Arc::clone(&hit.1);
        list.insert(0, hit);
        Some(p)
    };
    if let Some(p) = lookup(&mut shared.lock().unwrap_or_else(|e| e.into_inner())) {
        return p;
    }
    let p = make();
    let mut list = shared.lock().unwrap_or_else(|e| e.into_inner());
    if lookup(&mut list).is_none() {
        list.insert(0, (n, Arc::clone(&p)));
        list.truncate(SHARED_PLANS);
    }
    p
}

/// The plan for length `n` from `cache`, made by `make` (and kept) on first use.
fn cached_plan<T: ?Sized>(
    cache: &mut Vec<(usize, Arc<T>)>,
    n: usize,
    make: impl FnOnce() -> Arc<T>,
) -> Arc<T> {
    if let Some((_, p)) = cache.iter().find(|(m, _)| *m == n) {
        return Arc::clone(p);
    }
    let p = make();
    cache.push((n, Arc::clone(&p)));
    p
}

/// The single-sided power of the half spectrum `spec` of a length-`n` record into `out`,
/// from each bin's |X_k|² (`norm_sqr`) and the window sum Σw:
/// `P_k = g_k² |X_k|² · unscale / (Σw)²`, g_k = 1 at k = 0 and N/2, else 2 (`unscale`
/// undoes a scaling of the samples). One factor for every bin, then the edge bins: no
/// branch per bin in the loop.
fn one_sided_power_into<C>(
    spec: &[C],
    n: usize,
    window_sum: f64,
    unscale: f64,
    norm_sqr: impl Fn(&C) -> f64,
    out: &mut Vec<f64>,
) {
    let inner = (2.0 / window_sum).powi(2) * unscale;
    let edge = (1.0 / window_sum).powi(2) * unscale;
    out.clear();
    out.extend(spec.iter().map(|c| norm_sqr(c) * inner));
    if let Some(first) = spec.first() {
        out[0] = norm_sqr(first) * edge;
    }
    if n.is_multiple_of(2) && n / 2 < spec.len() {
        out[n / 2] = norm_sqr(&spec[n / 2]) * edge;
    }
}

fn check_input(x: &[f64], fs_hz: f64) -> Result<(), SignalError> {
    check_length_and_rate(x, fs_hz)?;
    if let Some(k) = x.iter().position(|v| !v.is_finite()) {
        return Err(SignalError::Invalid(format!("sample {k} is not finite")));
    }
    Ok(())
}

/// [`check_input`] without the scan for non-finite samples.
fn check_length_and_rate(x: &[f64], fs_hz: f64) -> Result<(), SignalError> {
    if x.len() < 2 {
        return Err(SignalError::TooShort(format!(
            "a spectrum needs ≥ 2 samples, got {}",
            x.len()
        )));
    }
    if !(fs_hz.is_finite() && fs_hz > 0.0) {
        return Err(SignalError::Invalid(format!(
            "sampling rate must be > 0 Hz, got {fs_hz}"
        )));
    }
    Ok(())
}

/// [`SpectrumPlanner::line_spectrum`] with a planner of its own: for a single spectrum;
/// reuse one planner for many.
pub fn line_spectrum(x: &[f64], fs_hz: f64, f_ref_hz: f64) -> Vec<(f64, f64)> {
    SpectrumPlanner::new().line_spectrum(x, fs_hz, f_ref_hz)
}
