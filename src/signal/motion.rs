//! Poincaré sections and the motion-form classifier (P-n, quasi-periodic, chaotic).
//!
//! # Poincaré section
//! The angle-domain signal (constant-angle resampling, [`super::AngleDomain`]) starts at a
//! strobe time, so the once-per-revolution section is simply every M-th point: the values
//! at the exact strobe times `t_i = t_start + i/speed_hz`, interpolated by the resampler,
//! after the transient cut. The section used for classification holds, per revolution, the
//! points at `phases` (default 8) equally spaced shaft angles: `phases` Poincaré sections at
//! once, which prevents a coincidence at one angle (two branches of a P-2 orbit crossing at
//! θ = 0) from hiding a period.
//!
//! # Classification ([`classify_motion`])
//! ```text
//! D      = diagonal of the bounding box of the whole trajectory (the attractor diameter)
//! tol    = rel_tol·D + noise_factor·√(2·dims)·σ_noise            rel_tol = 0.01 (d/100)
//! d_i(n) = ( (1/phases) Σ_phases ‖p_{i+n} − p_i‖² )^½            i = 0 .. revs−n−1
//! P-n    ⇔ n is the smallest n ≤ 12 with quantile_0.95{ d_i(k·n) } ≤ tol for k = 1, 2, 3
//! ```
//! (the multiples 2n and 3n are checked when the record has `3n + 8` revolutions; they
//! reject a quasi-periodic orbit whose rotation number is within tol of p/n, which drifts
//! away at the multiples).
//! σ_noise is the estimated noise left in the section (0 for exact data; the feature
//! extractor denoises by spectral thresholding first and estimates what remains).
//! A period n can only be tested with at least `min_pairs` = 8 returns, i.e. `n + 8`
//! revolutions; a P-12 claim needs ≥ 20 revolutions after the transient cut. The 0–1 test
//! needs ≥ 100 strobed samples to be reliable (≥ 300 recommended).
//!
//! If no period ≤ 12 fits, the **0–1 test for chaos** (Gottwald & Melbourne 2004, 2009,
//! correlation method with the oscillatory-term correction) is applied to the strobed
//! first coordinate: `K > 0.5` ⇒ chaotic, otherwise quasi-periodic. The number of distinct
//! clusters of the strobed points at radius tol ("cluster dispersion") is reported as
//! supporting evidence: a finite cluster count ≤ 12 would have been a period; QP and chaos
//! both give many. For P-n motion K is reported as 0 (the test is not run).
//!
//! # References
//! G. A. Gottwald, I. Melbourne, "A new test for chaos in deterministic systems",
//! Proc. R. Soc. A 460 (2004) 603–611; "On the implementation of the 0–1 test for chaos",
//! SIAM J. Appl. Dyn. Syst. 8 (2009) 129–145.

use super::SignalError;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::f64::consts::PI;
use std::fmt;

/// Motion form of a steady response.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MotionForm {
    /// Period-n motion (n = 1..=12 revolutions): displayed `P-n`.
    Periodic(u8),
    /// Quasi-periodic: displayed `QP`.
    QuasiPeriodic,
    /// Chaotic: displayed `chaos`.
    Chaotic,
}

impl MotionForm {
    /// Numeric code used in the feature vector: n for P-n, 13 for QP, 14 for chaos.
    pub fn code(self) -> f64 {
        match self {
            MotionForm::Periodic(n) => n as f64,
            MotionForm::QuasiPeriodic => 13.0,
            MotionForm::Chaotic => 14.0,
        }
    }
}

impl fmt::Display for MotionForm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // `pad`: a width in the format (a table column) applies as to a string.
        match self {
            MotionForm::Periodic(n) => f.pad(&format!("P-{n}")),
            MotionForm::QuasiPeriodic => f.pad("QP"),
            MotionForm::Chaotic => f.pad("chaos"),
        }
    }
}

impl std::str::FromStr for MotionForm {
    type Err = crate::error::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "QP" => Ok(MotionForm::QuasiPeriodic),
            "chaos" => Ok(MotionForm::Chaotic),
            _ => s
                .strip_prefix("P-")
                .and_then(|n| n.parse::<u8>().ok())
                .filter(|n| (1..=12).contains(n))
                .map(MotionForm::Periodic)
                .ok_or_else(|| {
                    format!("unknown motion form `{s}` (expected P-1..P-12, QP or chaos)")
                })
                .map_err(Into::into),
        }
    }
}

impl Serialize for MotionForm {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for MotionForm {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// Strobed points: per revolution, `phases` points of `dims` coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct PoincareSection {
    /// Number of revolutions (strobes).
    pub revolutions: usize,
    /// Points per revolution (equally spaced shaft angles; phase 0 is the strobe).
    pub phases: usize,
    /// Coordinates per point (1 for y only, 2 for (y, z)).
    pub dims: usize,
    /// `[rev][phase][dim]`, row-major, metres.
    pub points: Vec<f64>,
    /// Attractor diameter D (same unit as the points).
    pub diameter: f64,
    /// Estimated RMS noise per coordinate left in the points.
    pub noise_rms: f64,
}

impl PoincareSection {
    /// A section from raw parts; checks sizes and finiteness.
    pub fn new(
        points: Vec<f64>,
        phases: usize,
        dims: usize,
        diameter: f64,
        noise_rms: f64,
    ) -> Result<Self, SignalError> {
        let per = phases * dims;
        if per == 0 || !points.len().is_multiple_of(per) {
            return Err(SignalError::Invalid(format!(
                "{} section values are not a whole number of revolutions of {phases} phases × {dims} dims",
                points.len()
            )));
        }
        if points.iter().any(|v| !v.is_finite())
            || !diameter.is_finite()
            || diameter < 0.0
            || !(noise_rms.is_finite() && noise_rms >= 0.0)
        {
            return Err(SignalError::Invalid(
                "section values, diameter and noise must be finite".into(),
            ));
        }
        Ok(PoincareSection {
            revolutions: points.len() / per,
            phases,
            dims,
            points,
            diameter,
            noise_rms,
        })
    }

    /// A one-phase section from strobed points `[rev][dim]`; D is their bounding-box diagonal.
    pub fn from_points(points: Vec<f64>, dims: usize) -> Result<Self, SignalError> {
        let d = bbox_diagonal(&points, dims.max(1));
        Self::new(points, 1, dims, d, 0.0)
    }

    /// The section of angle-domain channels (`samples_per_rev` points per revolution, first
    /// point a strobe) at `phases` angles per revolution; `phases` must divide
    /// `samples_per_rev`. D is the bounding-box diagonal of the whole trajectory.
    pub fn from_angle_domain(
        channels: &[&[f64]],
        samples_per_rev: usize,
        phases: usize,
        noise_rms: f64,
    ) -> Result<Self, SignalError> {
        let dims = channels.len();
        if dims == 0
            || phases == 0
            || samples_per_rev == 0
            || !samples_per_rev.is_multiple_of(phases)
        {
            return Err(SignalError::Invalid(format!(
                "section needs ≥ 1 channel and phases ({phases}) dividing samples per revolution ({samples_per_rev})"
            )));
        }
        let len = channels[0].len();
        if channels.iter().any(|c| c.len() != len) {
            return Err(SignalError::Invalid(
                "section channels differ in length".into(),
            ));
        }
        let revs = len / samples_per_rev;
        let step = samples_per_rev / phases;
        let mut points = Vec::with_capacity(revs * phases * dims);
        for r in 0..revs {
            for p in 0..phases {
                let m = r * samples_per_rev + p * step;
                points.extend(channels.iter().map(|c| c[m]));
            }
        }
        let mut diameter = 0.0;
        for c in channels {
            let (lo, hi) = super::reduce::min_max(c);
            if hi >= lo {
                diameter += (hi - lo) * (hi - lo);
            }
        }
        let diameter = f64::sqrt(diameter);
        Self::new(
            points,
            phases,
            dims,
            if diameter.is_finite() { diameter } else { 0.0 },
            noise_rms,
        )
    }

    /// All `phases × dims` values of revolution i.
    ///
    /// # Panics
    /// If `i >= self.revolutions` (a programmer error).
    pub fn revolution(&self, i: usize) -> &[f64] {
        let per = self.phases * self.dims;
        &self.points[i * per..(i + 1) * per]
    }

    /// The strobed point (phase 0) of revolution i: `dims` coordinates.
    ///
    /// # Panics
    /// If `i >= self.revolutions` (a programmer error).
    pub fn strobe(&self, i: usize) -> &[f64] {
        &self.revolution(i)[..self.dims]
    }
}

fn bbox_diagonal(points: &[f64], dims: usize) -> f64 {
    let mut sum = 0.0;
    for d in 0..dims {
        let (lo, hi) = points
            .iter()
            .skip(d)
            .step_by(dims)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if hi >= lo {
            sum += (hi - lo).powi(2);
        }
    }
    sum.sqrt()
}

/// Tolerances of [`classify_motion`] (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionConfig {
    /// Largest period tested (≤ 12).
    pub max_period: usize,
    /// Return tolerance relative to the attractor diameter (0.01 = d/100).
    pub rel_tol: f64,
    /// Multiplier of the noise allowance `√(2·dims)·σ_noise`.
    pub noise_factor: f64,
    /// Quantile of the return distances compared with the tolerance.
    pub quantile: f64,
    /// Minimum number of returns to test a period.
    pub min_pairs: usize,
    /// K above which the motion is chaotic.
    pub chaos_threshold: f64,
    /// Number of frequencies c of the 0–1 test.
    pub n_c: usize,
}

impl Default for MotionConfig {
    fn default() -> Self {
        MotionConfig {
            max_period: 12,
            rel_tol: 0.01,
            noise_factor: 2.0,
            quantile: 0.95,
            min_pairs: 8,
            chaos_threshold: 0.5,
            n_c: 32,
        }
    }
}

/// Result of [`classify_motion`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionReport {
    /// The motion form.
    pub form: MotionForm,
    /// 0–1 test K of the strobed first coordinate when no period fits (NaN when fewer
    /// than 10 strobes); 0 for P-n motion, whose regularity the return test has shown
    /// (on an exactly periodic, e.g. constant, strobe sequence the finite-N estimate of K
    /// is degenerate: it correlates round-off).
    pub k01: f64,
    /// Return tolerance used (same unit as the points).
    pub tolerance: f64,
    /// Smallest 95 % return distance over the tested periods, divided by the tolerance
    /// (≤ 1 for P-n).
    pub return_ratio: f64,
    /// Distinct clusters of strobed points at radius `tolerance`.
    pub clusters: usize,
}

/// Classify the motion form of a Poincaré section (module docs).
pub fn classify_motion(
    section: &PoincareSection,
    cfg: &MotionConfig,
) -> Result<MotionReport, SignalError> {
    let valid = (1..=12).contains(&cfg.max_period)
        && cfg.rel_tol.is_finite()
        && cfg.rel_tol > 0.0
        && cfg.noise_factor.is_finite()
        && cfg.noise_factor >= 0.0
        && cfg.quantile > 0.0
        && cfg.quantile <= 1.0
        && cfg.min_pairs > 0
        && cfg.n_c > 0;
    if !valid {
        return Err(SignalError::Invalid(format!(
            "motion config out of range: {cfg:?}"
        )));
    }
    let revs = section.revolutions;
    if revs < 1 + cfg.min_pairs {
        return Err(SignalError::TooShort(format!(
            "{revs} strobed revolutions; at least {} are needed to test period 1",
            1 + cfg.min_pairs
        )));
    }
    let tol = cfg.rel_tol * section.diameter
        + cfg.noise_factor * (2.0 * section.dims as f64).sqrt() * section.noise_rms;
    let mut dist = Vec::with_capacity(revs);
    // 95 % return distance at `lag`, relative to the tolerance.
    let mut ratio_at = |lag: usize| {
        dist.clear();
        for i in 0..revs - lag {
            let (a, b) = (section.revolution(i), section.revolution(i + lag));
            let d2: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
            dist.push((d2 / section.phases as f64).sqrt());
        }
        let q = quantile(&mut dist, cfg.quantile);
        if tol > 0.0 {
            q / tol
        } else if q == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    };
    let mut best_ratio = f64::INFINITY;
    let mut form = None;
    for n in 1..=cfg.max_period {
        if revs < n + cfg.min_pairs {
            break;
        }
        // A period must also hold at 2n and 3n (when testable): a quasi-periodic orbit
        // whose rotation number is close to p/n drifts away at the multiples.
        let ratio = (1..=3)
            .map(|k| k * n)
            .filter(|&lag| lag == n || revs >= lag + cfg.min_pairs)
            .map(&mut ratio_at)
            .fold(0.0, f64::max);
        best_ratio = best_ratio.min(ratio);
        if ratio <= 1.0 {
            form = Some(MotionForm::Periodic(n as u8));
            break;
        }
    }
    let clusters = count_clusters(section, tol);
    let (form, k01) = match form {
        Some(f) => (f, 0.0),
        None => {
            let strobes: Vec<f64> = (0..revs).map(|i| section.strobe(i)[0]).collect();
            let k01 = zero_one_test(&strobes, cfg.n_c);
            let form = if k01 > cfg.chaos_threshold {
                MotionForm::Chaotic
            } else {
                MotionForm::QuasiPeriodic
            };
            (form, k01)
        }
    };
    Ok(MotionReport {
        form,
        k01,
        tolerance: tol,
        return_ratio: best_ratio,
        clusters,
    })
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    let (_, x, _) = v.select_nth_unstable_by(k, f64::total_cmp);
    *x
}

/// Leader clustering of the strobed points at radius `tol` (capped at 4096 clusters).
fn count_clusters(section: &PoincareSection, tol: f64) -> usize {
    let mut centres: Vec<&[f64]> = Vec::new();
    let t2 = tol * tol;
    for i in 0..section.revolutions {
        let p = section.strobe(i);
        let near = centres
            .iter()
            .any(|c| c.iter().zip(p).map(|(a, b)| (a - b) * (a - b)).sum::<f64>() <= t2);
        if !near {
            if centres.len() >= 4096 {
                return centres.len();
            }
            centres.push(p);
        }
    }
    centres.len()
}

/// The 0–1 test for chaos: K ∈ [−1, 1], ≈ 0 for regular and ≈ 1 for chaotic series.
///
/// ```text
/// φ_j centred;  p_c(n) = Σ_{j≤n} φ_j cos(jc),  q_c(n) = Σ_{j≤n} φ_j sin(jc)
/// M_c(n) = 1/(N−n) Σ_j [(p_c(j+n) − p_c(j))² + (q_c(j+n) − q_c(j))²],  n = 1..N/10
/// D_c(n) = M_c(n) − ⟨φ⟩² (1 − cos nc)/(1 − cos c)      (⟨φ⟩ = 0 after centring)
/// K_c    = corr(n, D_c(n));   K = median over c ∈ (π/5, 4π/5)
/// ```
/// The `n_c` frequencies are a deterministic low-discrepancy (golden-ratio) sequence in
/// (π/5, 4π/5). Returns NaN for fewer than 10 samples or non-finite input, 0 for a
/// constant series.
pub fn zero_one_test(phi: &[f64], n_c: usize) -> f64 {
    let n = phi.len();
    if n < 10 || n_c == 0 || phi.iter().any(|v| !v.is_finite()) {
        return f64::NAN;
    }
    let mean = phi.iter().sum::<f64>() / n as f64;
    let x: Vec<f64> = phi.iter().map(|v| v - mean).collect();
    let var = x.iter().map(|v| v * v).sum::<f64>() / n as f64;
    let scale = phi.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if var <= (1e-12 * scale).powi(2) {
        return 0.0; // a constant series is regular; its K would only correlate round-off
    }
    let ncut = (n / 10).max(3);
    let mut ks = Vec::with_capacity(n_c);
    let mut p = vec![0.0; n + 1];
    let mut q = vec![0.0; n + 1];
    let mut m = vec![0.0; ncut];
    let golden = 0.618_033_988_749_894_9;
    let xi_mean = (ncut as f64 + 1.0) / 2.0;
    let xi_var: f64 = (1..=ncut).map(|i| (i as f64 - xi_mean).powi(2)).sum();
    for c_idx in 0..n_c {
        let frac = (0.5 + c_idx as f64 * golden).fract();
        let c = PI / 5.0 + 0.6 * PI * frac;
        let (sc, cc) = c.sin_cos();
        // Rotate incrementally: (cos jc, sin jc).
        let (mut cj, mut sj) = (1.0f64, 0.0f64);
        for j in 0..n {
            let (nc, ns) = (cj * cc - sj * sc, sj * cc + cj * sc);
            cj = nc;
            sj = ns;
            p[j + 1] = p[j] + x[j] * cj;
            q[j + 1] = q[j] + x[j] * sj;
        }
        for (lag0, mv) in m.iter_mut().enumerate() {
            let lag = lag0 + 1;
            *mv = (lagged_sq_diff(&p, lag) + lagged_sq_diff(&q, lag)) / (n + 1 - lag) as f64;
        }
        let m_mean = m.iter().sum::<f64>() / ncut as f64;
        let (mut cov, mut var) = (0.0, 0.0);
        for (i, mv) in m.iter().enumerate() {
            let d = mv - m_mean;
            cov += (i as f64 + 1.0 - xi_mean) * d;
            var += d * d;
        }
        ks.push(if var > 0.0 {
            cov / (xi_var * var).sqrt()
        } else {
            0.0
        });
    }
    ks.sort_by(f64::total_cmp);
    let h = ks.len() / 2;
    if ks.len() % 2 == 1 {
        ks[h]
    } else {
        0.5 * (ks[h - 1] + ks[h])
    }
}

/// `Σ_j (x[j + lag] − x[j])²` with four independent accumulators (breaks the add chain).
fn lagged_sq_diff(x: &[f64], lag: usize) -> f64 {
    if lag >= x.len() {
        return 0.0;
    }
    let (a, b) = (&x[lag..], &x[..x.len() - lag]);
    let mut acc = [0.0f64; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (u, v) in (&mut ca).zip(&mut cb) {
        for k in 0..4 {
            let d = u[k] - v[k];
            acc[k] += d * d;
        }
    }
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(u, v)| (u - v) * (u - v))
        .sum();
    acc[0] + acc[1] + acc[2] + acc[3] + tail
}
