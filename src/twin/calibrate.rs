//! Calibration of a twin on a tight record: the linear harmonic response of the rotor file
//! fitted to the record's 1X vectors at node 6 (y and z).
//!
//! ```text
//! measured   Y, Z = c_R of the order spectra of y and z (1X phasors, m; angle origin of the
//!                   analysis: the keyphasor, or t = 0 of a given speed)
//! model      Ŷ = u · H_y(k_b),  Ẑ = u · r · H_z(k_b)
//!            H = probe DOFs of (K(k_b) − Ω²M + iΩ(C + ΩG))⁻¹ F₁   (the file's unbalance, scale 1)
//!            u = s e^{iφ}: the unbalance relative to the file's (scale s, added phase φ)
//!            r = g_z / g_y: the probes' gain ratio, bounded to 1 ± 2·gain_error
//! fit        min over log k_b ∈ [k_file/100, 100 k_file], r:  |Y − Ŷ|² + |Z − Ẑ|²
//!            (u in closed form: u = (H_y* Y + r H_z* Z) / (|H_y|² + r² |H_z|²))
//! ```
//! The file's other values are not exact for the machine in front of the user: the fit is
//! repeated on [`MC_MACHINES`] machines drawn with the twin's per-item variation (bearings
//! ±40 %, foundations ±50 %, discs ±15 %, …), and the estimate is the median of those fits,
//! its uncertainty their spread (half the 16–84 % range, in log k_b and log s) combined
//! with the noise of the 1X vectors (σ² from the order-spectrum floor next to 1X) and the
//! probe gain bound (s is known only up to the absolute gain g_y ∈ 1 ± gain_error).
//!
//! A record is refused when it is not linear (the confounder-proof line evidence of
//! [`crate::classify::RobustEvidence`] present: fractional or 3X–6X lines), when its
//! speed is not the `--rpm` given (±2 %), when the file's linear model is unstable there,
//! and when the best fit leaves more than [`MAX_RELATIVE_RESIDUAL`] of the 1X response
//! unexplained (the record is not this design, or not at this speed).

#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use super::{check_speed_range, twin_spec, TwinDraws, TwinError, TwinRotor};
use crate::dataset::{self, Dist, Family};
use crate::dynamics::harmonic_response;
use crate::fe::{assemble, LinkStiffness};
use crate::model::RotorSpec;
use num_complex::Complex64;
use std::path::PathBuf;

/// Machines drawn around the file for the uncertainty of the fit.
pub const MC_MACHINES: usize = 24;

/// Largest unexplained fraction √(Σ|residual|² / Σ|measured|²) of an accepted fit.
pub const MAX_RELATIVE_RESIDUAL: f64 = 0.35;

/// Largest relative difference between `--rpm` and the record's own speed.
pub const MAX_SPEED_MISMATCH: f64 = 0.02;

/// Relative spread of the generated speeds around the record's.
pub const RPM_SPREAD: f64 = 0.01;

/// What to calibrate on.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationParams {
    /// The tight record (CSV, as `diagnose` reads it; y and z channels picked by name).
    pub baseline: PathBuf,
    /// Its speed (rev/min), if known (else the tacho column or the estimate).
    pub rpm: Option<f64>,
}

/// A fitted value with its standard uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// Value.
    pub value: f64,
    /// Standard uncertainty (same unit), or for a log-scale value the factor `exp(σ_ln)`.
    pub sigma: f64,
}

/// The linearity test of the baseline record.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LinearityCheck {
    /// Largest −log₁₀ p of the fractional-line test (y, z).
    pub fractional_score: f64,
    /// Largest −log₁₀ p of the 3X–6X test (y, z).
    pub upper_harmonic_score: f64,
    /// Whether the record has fractional (sub-harmonic) lines, −log₁₀ p ≥
    /// [`crate::diagnose::LOOSE_BASELINE_FRACTIONAL_SCORE`] (the threshold at which
    /// `diagnose --baseline` refuses a baseline): no linear machine makes them, so the
    /// record is not tight.
    pub nonlinear: bool,
    /// Whether it has 3X–6X lines only: accepted, with a warning (a healthy machine with a
    /// misalignment or a glitch shows them; 1 of the 30 held-out `overhung_fan` baselines of
    /// `examples/calibrated_twin_study.rs` did, at score 300).
    pub upper_lines_only: bool,
}

/// The calibration result.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Calibration {
    /// Speed of the record (rev/min).
    pub rpm: f64,
    /// Sampling rate (Hz) and length (s) of the record.
    pub fs_hz: f64,
    /// Record length (s).
    pub record_s: f64,
    /// 1X signal-to-noise of the record, as the generator's SNR (dB, AC RMS over noise).
    pub snr_db: f64,
    /// k_b of the loose pedestal (N/m); `sigma` is the factor of one standard uncertainty.
    pub kb_n_m: Estimate,
    /// Unbalance relative to the file's (scale); `sigma` a factor.
    pub unbalance_scale: Estimate,
    /// Unbalance phase added to the file's (rad), at the analysis' angle origin.
    pub unbalance_phase_rad: Estimate,
    /// Probe gain ratio g_z/g_y.
    pub gain_ratio: Estimate,
    /// Unexplained fraction of the 1X response at the nominal file's best fit.
    pub relative_residual: f64,
    /// The linearity test.
    pub linearity: LinearityCheck,
    /// Whether the record had a z channel.
    pub has_z: bool,
}

impl Calibration {
    /// One line per fitted value (the CLI prints them; the artifact keeps them).
    pub fn summary(&self) -> Vec<String> {
        vec![
            format!(
                "record: {:.0} rev/min, {:.0} Hz, {:.2} s, SNR {:.1} dB, {}",
                self.rpm,
                self.fs_hz,
                self.record_s,
                self.snr_db,
                if self.has_z { "y and z" } else { "y only" }
            ),
            if self.linearity.upper_lines_only {
                format!(
                    "linear: no fractional lines (score {:.1}), but 3X–6X lines (score {:.1}): accepted, as a misalignment or a glitch makes them on a tight machine; if the machine was not tight then, the twin's k_b is that of the loose machine",
                    self.linearity.fractional_score,
                    self.linearity.upper_harmonic_score,
                )
            } else {
                format!(
                    "linear: fractional-line score {:.1}, 3X–6X score {:.1} (< {} : no looseness lines)",
                    self.linearity.fractional_score,
                    self.linearity.upper_harmonic_score,
                    crate::classify::ROBUST_EVIDENCE_SCORE
                )
            },
            format!(
                "k_b = {:.3e} N/m (×/÷ {:.2}, 1σ)",
                self.kb_n_m.value, self.kb_n_m.sigma
            ),
            format!(
                "unbalance = {:.3} × the file's (×/÷ {:.2}), phase {:+.2} rad (± {:.2}; angle origin of the record)",
                self.unbalance_scale.value,
                self.unbalance_scale.sigma,
                self.unbalance_phase_rad.value,
                self.unbalance_phase_rad.sigma
            ),
            format!(
                "probe gain ratio g_z/g_y = {:.3} ± {:.3}",
                self.gain_ratio.value, self.gain_ratio.sigma
            ),
            format!(
                "unexplained 1X response at the file's values: {:.1} %",
                100.0 * self.relative_residual
            ),
        ]
    }

    /// The rotor file with the calibrated values put in: k_b of the loose pedestal (its
    /// vertical foundation link, as generation sets it) and every unbalance scaled by the
    /// fitted scale. The phase stays the file's (it is fitted at the record's angle origin,
    /// which a simulation does not share). `identify --refine` with a calibrated twin
    /// simulates this machine.
    pub fn calibrated_spec(&self, file: &RotorSpec) -> RotorSpec {
        let mut s = file.clone();
        if let Some(p) = s.pedestals.first_mut() {
            p.ky_n_m = self.kb_n_m.value;
        }
        for u in &mut s.unbalances {
            u.mr_kg_m *= self.unbalance_scale.value;
        }
        s
    }

    /// The twin's draws around the calibrated values: the record's speed ± [`RPM_SPREAD`],
    /// rate, length and SNR (± 3 dB); k_b and the unbalance scale log-uniform over ± 2σ
    /// (at least ± 0.1 decade); the unbalance on the file's discs; any phase (the
    /// generated records' angle origin is not the record's); the gain error as the
    /// training spec's.
    pub fn draws(&self, _rotor: &TwinRotor) -> TwinDraws {
        let band = |e: &Estimate| {
            let f = e.sigma.powi(2).max(10f64.powf(0.1));
            Dist::LogUniform {
                log_uniform: [e.value / f, e.value * f],
            }
        };
        TwinDraws {
            rpm: Dist::Uniform {
                uniform: [self.rpm * (1.0 - RPM_SPREAD), self.rpm * (1.0 + RPM_SPREAD)],
            },
            kb_n_m: band(&self.kb_n_m),
            unbalance_scale: Some(band(&self.unbalance_scale)),
            unbalance_phase_rad: None,
            snr_db: Some(Dist::Uniform {
                uniform: [
                    (self.snr_db - 3.0).clamp(-20.0, 197.0),
                    (self.snr_db + 3.0).clamp(-17.0, 200.0),
                ],
            }),
            fs_hz: Some(self.fs_hz),
            record_s: Some(self.record_s),
            gain_error: None,
            unbalance_as_file: true,
        }
    }
}

fn refuse(p: &CalibrationParams, message: impl Into<String>) -> TwinError {
    TwinError::Baseline {
        path: p.baseline.display().to_string(),
        message: message.into(),
        cause: None,
    }
}

/// [`refuse`] with the underlying error as the source (`message` may be empty).
fn refuse_cause(
    p: &CalibrationParams,
    message: impl Into<String>,
    cause: impl Into<crate::error::Cause>,
) -> TwinError {
    TwinError::Baseline {
        path: p.baseline.display().to_string(),
        message: message.into(),
        cause: Some(cause.into()),
    }
}

/// The measured 1X phasors, their noise and the record's facts.
struct Measured {
    rpm: f64,
    fs_hz: f64,
    record_s: f64,
    y: Complex64,
    z: Option<Complex64>,
    noise_var: f64,
    snr_db: f64,
    linearity: LinearityCheck,
    /// The record as read (the twin stores it as its baseline).
    record: crate::signal::Signal,
}

/// Mean |c_j|² of the order-spectrum bins near 1X (orders 0.5–1.5 without the 1X bin and
/// its two neighbours): the variance of the 1X phasor estimate.
fn floor_near_1x(o: &crate::signal::OrderSpectrum) -> f64 {
    let r = o.revolutions;
    let (mut s, mut n) = (0.0, 0usize);
    for j in (r / 2)..=(r + r / 2) {
        if j + 2 >= r && j <= r + 2 {
            continue;
        }
        if let Some(c) = o.phasors.get(j) {
            s += c.norm_sqr();
            n += 1;
        }
    }
    s / n.max(1) as f64
}

fn measure(p: &CalibrationParams) -> Result<Measured, TwinError> {
    let origin = p.baseline.display().to_string();
    let bytes = std::fs::read(&p.baseline).map_err(|source| TwinError::Read {
        path: origin.clone(),
        source,
    })?;
    let signal = crate::signal::read_csv(&bytes, &origin, &crate::signal::ReadOptions::default())
        .map_err(|e| refuse_cause(p, "", e))?;
    let mut ex = dataset::dataset_extractor()?;
    // The record's own speed (tacho or estimate), to check a given --rpm against.
    let own = ex.analyse(&signal)?;
    let own_rpm = own.speed.rpm();
    let rpm = match p.rpm {
        Some(r) => {
            if !(r.is_finite() && r > 0.0) {
                return Err(TwinError::Params(crate::error::ParamError::new(
                    "rpm",
                    "the baseline's speed",
                    format!("must be > 0, got {r}"),
                )));
            }
            if ((own_rpm - r) / r).abs() > MAX_SPEED_MISMATCH {
                return Err(refuse(
                    p,
                    format!(
                        "the record runs at {own_rpm:.0} rev/min, not the {r:.0} rev/min given (more than {:.0} % apart): a baseline of another speed",
                        100.0 * MAX_SPEED_MISMATCH
                    ),
                ));
            }
            r
        }
        None => own_rpm,
    };
    let signal = signal
        .with_speed(crate::signal::RotorSpeed::given_rpm(rpm))
        .map_err(|e| refuse_cause(p, "", e))?;
    let a = ex.analyse(&signal)?;
    let fv = ex.features_of(&a);
    // The channels analysed, vertical first: what the twin keeps of the record.
    let analysed: Vec<crate::signal::Channel> = std::iter::once(fv.y_channel.as_str())
        .chain(fv.z_channel.as_deref())
        .filter_map(|n| signal.channels().iter().find(|c| c.name == n).cloned())
        .collect();
    let record = crate::signal::Signal::new(signal.fs_hz(), signal.t0_s(), analysed)
        .map_err(|e| refuse_cause(p, "", e))?;
    let ev = crate::classify::RobustEvidence::from_features(|f| fv.get(f));
    let linearity = LinearityCheck {
        fractional_score: ev.fractional_score,
        upper_harmonic_score: ev.upper_harmonic_score,
        nonlinear: ev.present
            && ev.fractional_score >= crate::diagnose::LOOSE_BASELINE_FRACTIONAL_SCORE,
        upper_lines_only: ev.present
            && ev.fractional_score < crate::diagnose::LOOSE_BASELINE_FRACTIONAL_SCORE,
    };
    let r = a.order_y.revolutions;
    let y = a
        .order_y
        .phasors
        .get(r)
        .copied()
        .ok_or_else(|| refuse(p, "too short for a 1X phasor"))?;
    let z = a.order_z.as_ref().and_then(|o| o.phasors.get(r).copied());
    let mut noise_var = floor_near_1x(&a.order_y);
    if let Some(oz) = &a.order_z {
        noise_var = 0.5 * (noise_var + floor_near_1x(oz));
    }
    // The generator's SNR is AC RMS over white-noise RMS; from the y channel's samples.
    let yc = signal
        .channels()
        .first()
        .map(|c| c.samples_m.clone())
        .unwrap_or_default();
    let mean = yc.iter().sum::<f64>() / yc.len().max(1) as f64;
    let rms = (yc.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / yc.len().max(1) as f64).sqrt();
    // Floor per bin (|c|² = 4σ²/N for white noise of variance σ² over N samples, one-sided):
    let n_samples = (r * a.order_y.samples_per_rev) as f64;
    let sigma_noise = (noise_var * n_samples / 4.0).sqrt();
    let snr_db = 20.0 * (rms / sigma_noise.max(f64::MIN_POSITIVE)).log10();
    Ok(Measured {
        rpm,
        fs_hz: signal.fs_hz(),
        record_s: signal.duration_s(),
        y,
        z,
        noise_var,
        snr_db: snr_db.clamp(-20.0, 200.0),
        linearity,
        record,
    })
}

/// The 1X receptances (y, z at node 6) of `spec` with k_b set, per unit of the file's
/// unbalance, at Ω.
fn receptance(
    spec: &RotorSpec,
    kb: f64,
    omega: f64,
    probes: (usize, usize),
) -> Result<(Complex64, Complex64), TwinError> {
    let mut s = spec.clone();
    if let Some(p) = s.pedestals.first_mut() {
        p.ky_n_m = kb;
        if let Some(l) = p.looseness.as_mut() {
            // Tight: the loose law at its healthy end (k_b1 = k_b).
            l.kb1_n_m = kb;
        }
    }
    let model = s.validate().map_err(|source| TwinError::Rotor {
        path: spec.name.clone(),
        source,
    })?;
    let sys = assemble(&model, LinkStiffness::Tight);
    let x = harmonic_response(&sys, omega)?;
    let get = |i: usize| x.get(i).copied().unwrap_or_default();
    Ok((get(probes.0), get(probes.1)))
}

/// One fit: (log k_b, u, r, residual²).
fn fit_one(
    spec: &RotorSpec,
    m: &Measured,
    probes: (usize, usize),
    kb_file: f64,
    r_bound: f64,
) -> Result<(f64, Complex64, f64, f64), TwinError> {
    let omega = crate::modal::rpm_to_rad_s(m.rpm);
    let cost = |hy: Complex64, hz: Complex64| -> (Complex64, f64, f64) {
        let mut best = (Complex64::default(), 1.0, f64::INFINITY);
        let steps = if m.z.is_some() { 21 } else { 1 };
        for k in 0..steps {
            let r = if steps == 1 {
                1.0
            } else {
                1.0 - r_bound + 2.0 * r_bound * k as f64 / (steps - 1) as f64
            };
            let (num, den) = match m.z {
                Some(z) => (
                    hy.conj() * m.y + hz.conj() * z * r,
                    hy.norm_sqr() + r * r * hz.norm_sqr(),
                ),
                None => (hy.conj() * m.y, hy.norm_sqr()),
            };
            let u = num / den.max(f64::MIN_POSITIVE);
            let res = (m.y - u * hy).norm_sqr() + m.z.map_or(0.0, |z| (z - u * r * hz).norm_sqr());
            if res < best.2 {
                best = (u, r, res);
            }
        }
        best
    };
    // Coarse grid over ± 2 decades, then golden-section refinement around the best cell.
    let (lo, hi) = ((kb_file / 100.0).ln(), (kb_file * 100.0).ln());
    let n = 41;
    let mut grid = Vec::with_capacity(n);
    for k in 0..n {
        let lk = lo + (hi - lo) * k as f64 / (n - 1) as f64;
        let (hy, hz) = receptance(spec, lk.exp(), omega, probes)?;
        grid.push((lk, cost(hy, hz)));
    }
    let best = grid
        .iter()
        .enumerate()
        .min_by(|a, b| a.1 .1 .2.total_cmp(&b.1 .1 .2))
        .map_or(0, |(i, _)| i);
    let step = (hi - lo) / (n - 1) as f64;
    let at = |i: usize| grid.get(i).map_or(lo, |g| g.0);
    let (mut a, mut b) = (at(best).max(lo + step) - step, (at(best) + step).min(hi));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let eval = |lk: f64| -> Result<(Complex64, f64, f64), TwinError> {
        let (hy, hz) = receptance(spec, lk.exp(), omega, probes)?;
        Ok(cost(hy, hz))
    };
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (eval(c)?, eval(d)?);
    for _ in 0..24 {
        if fc.2 < fd.2 {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = eval(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = eval(d)?;
        }
    }
    let (lk, (u, r, res)) = if fc.2 < fd.2 { (c, fc) } else { (d, fd) };
    Ok((lk, u, r, res))
}

/// Half the 16–84 % range of `v` (a robust σ), and the median.
fn median_sigma(v: &mut [f64]) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let pos = p * (v.len().saturating_sub(1)) as f64;
        let i = pos.floor() as usize;
        let f = pos - pos.floor();
        let a = v.get(i).copied().unwrap_or(f64::NAN);
        let b = v.get(i + 1).copied().unwrap_or(a);
        a * (1.0 - f) + b * f
    };
    (q(0.5), 0.5 * (q(0.84) - q(0.16)))
}

/// Calibrate the rotor file on a tight record (module docs).
pub fn calibrate(rotor: &TwinRotor, p: &CalibrationParams) -> Result<Calibration, TwinError> {
    calibrate_keeping_record(rotor, p).map(|(c, _)| c)
}

/// [`calibrate`], and the record as read (what a calibrated twin stores as its baseline).
pub(crate) fn calibrate_keeping_record(
    rotor: &TwinRotor,
    p: &CalibrationParams,
) -> Result<(Calibration, crate::signal::Signal), TwinError> {
    let m = measure(p)?;
    if m.linearity.nonlinear {
        return Err(refuse(
            p,
            format!(
                "not a linear record (fractional-line score {:.1} ≥ {}, 3X–6X score {:.1}): a baseline must be recorded tight; this one already shows sub-harmonic looseness lines",
                m.linearity.fractional_score,
                crate::diagnose::LOOSE_BASELINE_FRACTIONAL_SCORE,
                m.linearity.upper_harmonic_score
            ),
        ));
    }
    check_speed_range(rotor, m.rpm, m.rpm).map_err(|e| {
        refuse_cause(
            p,
            format!("its speed {:.0} rev/min cannot be simulated", m.rpm),
            e,
        )
    })?;
    let dofs = crate::dynamics::resolve_probes(&rotor.model, &["n6y".into(), "n6z".into()])?;
    let dof = |k: usize| dofs.get(k).map_or(0, |d| d.1);
    let probes = (dof(0), dof(1));
    let gain_error = 0.05;
    let r_bound = 2.0 * gain_error;
    let kb_file = rotor.kb_n_m();
    let measured_power = m.y.norm_sqr() + m.z.map_or(0.0, |z| z.norm_sqr());
    // The nominal file's fit: the residual test.
    let (_, _, _, res0) = fit_one(&rotor.spec, &m, probes, kb_file, r_bound)?;
    let relative_residual = (res0 / measured_power.max(f64::MIN_POSITIVE)).sqrt();
    // The same fit on machines drawn around the file (the twin's per-item variation).
    let spec = twin_spec(
        rotor,
        &TwinDraws::design(rotor, m.rpm, m.rpm),
        MC_MACHINES * 4,
        1,
    )?;
    let families = vec![Family::single("calibration", rotor.spec.clone())];
    let mut fits = Vec::with_capacity(MC_MACHINES + 1);
    for machine in 0..MC_MACHINES {
        let plan = dataset::plan(&spec, &families, machine * spec.variation.runs_per_machine)?;
        let mut plan = plan;
        plan.kb1_ratio = 1.0;
        plan.unbalance_scale = 1.0;
        plan.unbalance_phase_rad = 0.0;
        plan.unbalance_node = None;
        let drawn = dataset::plan_rotor(&rotor.spec, &plan)?;
        fits.push(fit_one(&drawn, &m, probes, kb_file, r_bound)?);
    }
    let best_res = fits.iter().map(|f| f.3).fold(res0, f64::min);
    if (best_res / measured_power.max(f64::MIN_POSITIVE)).sqrt() > MAX_RELATIVE_RESIDUAL {
        return Err(refuse(
            p,
            format!(
                "the rotor file {} cannot reproduce the record's 1X response at {:.0} rev/min ({:.0} % unexplained at best, {:.0} % allowed): is this record of this machine, at this speed?",
                rotor.file_name,
                m.rpm,
                100.0 * (best_res / measured_power).sqrt(),
                100.0 * MAX_RELATIVE_RESIDUAL
            ),
        ));
    }
    let mut lk: Vec<f64> = fits.iter().map(|f| f.0).collect();
    let mut ls: Vec<f64> = fits.iter().map(|f| f.1.norm().max(1e-300).ln()).collect();
    // Phases unwrapped around the first fit's.
    let ph0 = fits.first().map_or(0.0, |f| f.1.arg());
    let mut ph: Vec<f64> = fits
        .iter()
        .map(|f| {
            let d = f.1.arg() - ph0;
            ph0 + (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI
        })
        .collect();
    let mut rr: Vec<f64> = fits.iter().map(|f| f.2).collect();
    let (lk_med, lk_sig) = median_sigma(&mut lk);
    let (ls_med, ls_sig) = median_sigma(&mut ls);
    let (ph_med, ph_sig) = median_sigma(&mut ph);
    let (r_med, r_sig) = median_sigma(&mut rr);
    // Noise of the 1X vectors: relative σ of the phasor, σ_c/|c| (both channels pooled).
    let rel_noise = (m.noise_var / (measured_power / if m.z.is_some() { 2.0 } else { 1.0 }))
        .sqrt()
        .min(1.0);
    let ls_sig = (ls_sig.powi(2) + rel_noise.powi(2) + gain_error.powi(2) / 3.0).sqrt();
    let lk_sig = (lk_sig.powi(2) + rel_noise.powi(2)).sqrt();
    let calibration = Calibration {
        rpm: m.rpm,
        fs_hz: m.fs_hz,
        record_s: m.record_s,
        snr_db: m.snr_db,
        kb_n_m: Estimate {
            value: lk_med.exp(),
            sigma: lk_sig.exp(),
        },
        unbalance_scale: Estimate {
            value: ls_med.exp(),
            sigma: ls_sig.exp(),
        },
        unbalance_phase_rad: Estimate {
            value: (ph_med + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI,
            sigma: (ph_sig.powi(2) + rel_noise.powi(2)).sqrt(),
        },
        gain_ratio: Estimate {
            value: r_med,
            sigma: r_sig.max(2.0 * r_bound / 21.0 / 12f64.sqrt()),
        },
        relative_residual,
        linearity: m.linearity,
        has_z: m.z.is_some(),
    };
    Ok((calibration, m.record))
}
