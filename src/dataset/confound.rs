//! Confounders: what makes a healthy machine's signal other than a pure 1X sine, and the
//! physics labels the simulator knows but a measurement cannot (`[confounders]` of a
//! generation spec; every option off by default, and then nothing here runs: old specs give
//! today's bytes).
//!
//! Forces (in the simulation, both solver paths):
//! ```text
//! misalignment  F₂ = r₂·Σ m r Ω²  at the coupling node, rotating at 2X, phase φ₂  (HarmonicLoad)
//! bow           F₁ = k_s·b       at the bow node, rotating at 1X, phase φ_b
//!               k_s = 1 / (K⁻¹)_yy at that node (tight system): the force that deflects the
//!               node statically by b vertically, so the slow-roll (Ω → 0) response there is
//!               the bow b (horizontally F₁·(K⁻¹)_zz: the supports' anisotropy)
//! ```
//! Measurement (added to the probe signal after the existing gain, bias, slow drift and white
//! noise of `[measurement]`, which are reused and unchanged):
//! ```text
//! shaft angle    θ_j = Ω·(t_settle + m + t_j + δ(t_j))          (δ = 0, m = 0 without wander)
//! speed wander   Ω(t) = Ω₀(1 + ε sin(2πf_w t + ψ)),  δ(t) = ε/(2πf_w)·(cos ψ − cos(2πf_w t + ψ))
//!                applied as an angle-domain time warp of the simulated record: x_m(t) = x(t + δ(t))
//! probe at ψ_p   (y: ψ_p = 0, z: ψ_p = π/2, the track seen a quarter turn later), α = θ − ψ_p:
//! slow roll      a₁ cos(α + φ₁) + a₂ cos(2α + φ₂)
//! glitch         g·exp(−w(α − α_g)² / (2σ²)),  w(·) wraps to (−π, π], σ = glitch_width_deg
//! pink noise     PSD ∝ 1/f from 1/T to fs/2, RMS = AC RMS(clean) / 10^(SNR/20)
//! band noise     flat PSD on [f_lo, f_hi], RMS likewise
//! line pickup    Σ_{k=1..K} (A/k) cos(2π k f_line t + φ_k)   (same on both channels)
//! quantisation   x ← q·round(x/q), last
//! keyphasor      5 V while θ mod 2π < 0.02·2π, else 0 V (the examples' tacho convention)
//! ```
//! The speed wander is a time warp, not a simulated speed profile: the modal map (the fast
//! path, ~10× the reference) needs a constant speed, and at ±0.5 % the response amplitude
//! changes by well under the wander itself, so the warp keeps the physics that matters (a
//! frequency-modulated spectrum, smeared orders) at no simulation cost. The simulated record
//! is lengthened by 2m, m = ε/(πf_w) + 12/fs, so the warp never reads outside it; samples
//! between grid points come from a Lanczos (a = 8) windowed-sinc interpolation.
//!
//! Random streams (see [`crate::rng::Rng`]): machine draws (misalignment, bow, probe runout,
//! glitch) on (seed, group, 5); signal draws (wander, noise levels, pickup, quantisation) on
//! (seed, id, 6); pink noise samples on (seed, id, 7); band noise on (seed, id, 8). Streams
//! 1–4 (the existing draws) are untouched.

// Spec data reaches this module: no panicking shortcuts (RELIABILITY.md).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use super::{DatasetError, Dist, GenerationSpec, SignalPlan};
use crate::dynamics::{resolve_probes, simulate, simulate_system, LinkStats, Response, SimParams};
use crate::fe::{assemble, HarmonicLoad, LinkStiffness};
use crate::model::Model;
use crate::rng::Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// The `[confounders]` table of a generation spec. Every default is "off".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConfounderSpec {
    /// 2X force at the coupling relative to the unbalance force Σ m r Ω² (default 0 = off).
    pub misalignment_2x: Dist,
    /// Node (1-based) of the coupling that carries the 2X force (default 1).
    pub coupling_node: usize,
    /// Shaft bow b (µm) at the bow node, a rotating 1X force k_s·b (default 0 = off).
    pub bow_um: Dist,
    /// Node (1-based) of the bow; 0 = the first unbalance's node (default 0).
    pub bow_node: usize,
    /// Probe slow-roll runout at 1X (µm), per machine (default 0 = off).
    pub slow_roll_1x_um: Dist,
    /// Probe slow-roll runout at 2X (µm), per machine (default 0 = off).
    pub slow_roll_2x_um: Dist,
    /// Once-per-rev glitch height (µm), per machine (default 0 = off).
    pub glitch_um: Dist,
    /// Glitch width σ (degrees of shaft angle) (default 3).
    pub glitch_width_deg: f64,
    /// Relative speed wander amplitude ε, e.g. 0.005 for ±0.5 % (default 0 = off).
    pub speed_wander: Dist,
    /// Wander frequency f_w (Hz) (default 0.2–1 Hz).
    pub speed_wander_hz: Dist,
    /// Store a once-per-rev keyphasor column (`keyphasor_V`) with the signals (default false).
    pub keyphasor: bool,
    /// 1/f noise SNR (dB re the clean AC RMS); absent = off.
    pub pink_snr_db: Option<Dist>,
    /// Band-limited noise SNR (dB re the clean AC RMS); absent = off.
    pub band_snr_db: Option<Dist>,
    /// Band of the band-limited noise (Hz) (default [500, 2000]).
    pub band_hz: [f64; 2],
    /// Line-frequency pickup amplitude A of the fundamental (µm) (default 0 = off).
    pub line_pickup_um: Dist,
    /// Mains frequencies to draw from (Hz) (default [50, 60]).
    pub line_hz: Vec<f64>,
    /// Harmonics K of the pickup, amplitudes A/k (default 3).
    pub line_harmonics: usize,
    /// ADC step q (µm) (default 0 = off).
    pub quantisation_um: Dist,
    /// Fraction of machines that carry confounders at all (default 1); the others are
    /// measured clean, so a training set holds both (drawn per machine on stream 7).
    pub machine_fraction: f64,
}

impl Default for ConfounderSpec {
    fn default() -> Self {
        Self {
            misalignment_2x: Dist::Fixed(0.0),
            coupling_node: 1,
            bow_um: Dist::Fixed(0.0),
            bow_node: 0,
            slow_roll_1x_um: Dist::Fixed(0.0),
            slow_roll_2x_um: Dist::Fixed(0.0),
            glitch_um: Dist::Fixed(0.0),
            glitch_width_deg: 3.0,
            speed_wander: Dist::Fixed(0.0),
            speed_wander_hz: Dist::Uniform {
                uniform: [0.2, 1.0],
            },
            keyphasor: false,
            pink_snr_db: None,
            band_snr_db: None,
            band_hz: [500.0, 2000.0],
            line_pickup_um: Dist::Fixed(0.0),
            line_hz: vec![50.0, 60.0],
            line_harmonics: 3,
            quantisation_um: Dist::Fixed(0.0),
            machine_fraction: 1.0,
        }
    }
}

impl ConfounderSpec {
    /// True when every option is at its default (then no confounder code runs).
    pub fn is_off(&self) -> bool {
        *self == Self::default()
    }

    /// Check every constraint; messages name the key. `fs_hz` is the sampling rate.
    pub fn validate(&self, fs_hz: f64) -> Result<(), super::SpecError> {
        self.misalignment_2x
            .check("confounders.misalignment_2x", 0.0, 5.0)?;
        self.bow_um.check("confounders.bow_um", 0.0, 1000.0)?;
        self.slow_roll_1x_um
            .check("confounders.slow_roll_1x_um", 0.0, 1000.0)?;
        self.slow_roll_2x_um
            .check("confounders.slow_roll_2x_um", 0.0, 1000.0)?;
        self.glitch_um.check("confounders.glitch_um", 0.0, 1000.0)?;
        if !(0.0..=1.0).contains(&self.machine_fraction) {
            return Err(format!(
                "confounders.machine_fraction must be in [0, 1], got {}",
                self.machine_fraction
            )
            .into());
        }
        self.speed_wander
            .check("confounders.speed_wander", 0.0, 0.1)?;
        self.speed_wander_hz
            .check("confounders.speed_wander_hz", 0.01, 100.0)?;
        let (whz, _) = self.speed_wander_hz.bounds();
        if whz <= 0.0 {
            return Err(format!("confounders.speed_wander_hz must be > 0 Hz, got {whz}").into());
        }
        if let Some(d) = &self.pink_snr_db {
            d.check("confounders.pink_snr_db", -20.0, 200.0)?;
        }
        if let Some(d) = &self.band_snr_db {
            d.check("confounders.band_snr_db", -20.0, 200.0)?;
        }
        self.line_pickup_um
            .check("confounders.line_pickup_um", 0.0, 1000.0)?;
        self.quantisation_um
            .check("confounders.quantisation_um", 0.0, 1000.0)?;
        if self.coupling_node == 0 {
            return Err("confounders.coupling_node is 1-based, got 0".into());
        }
        let w = self.glitch_width_deg;
        if !(w.is_finite() && w > 0.0 && w <= 90.0) {
            return Err(format!("confounders.glitch_width_deg must be in (0, 90], got {w}").into());
        }
        // Band and mains frequencies only matter (and are only checked) when their option is
        // on: a default must never refuse a spec (e.g. one sampled below 4 kHz).
        let [lo, hi] = self.band_hz;
        if self.band_snr_db.is_some()
            && !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi && hi <= 0.5 * fs_hz)
        {
            return Err(format!(
                "confounders.band_hz must satisfy 0 ≤ lo < hi ≤ fs/2 = {}, got [{lo}, {hi}]",
                0.5 * fs_hz
            )
            .into());
        }
        if self.line_hz.is_empty() {
            return Err("confounders.line_hz must list at least one frequency".into());
        }
        if !(1..=50).contains(&self.line_harmonics) {
            return Err(format!(
                "confounders.line_harmonics must be in 1..=50, got {}",
                self.line_harmonics
            )
            .into());
        }
        let pickup = self.line_pickup_um.bounds().1 > 0.0;
        for f in self.line_hz.iter().filter(|_| pickup) {
            if !(f.is_finite() && *f > 0.0 && *f < 0.5 * fs_hz) {
                return Err(format!(
                    "confounders.line_hz entries must be in (0, fs/2 = {}), got {f}",
                    0.5 * fs_hz
                )
                .into());
            }
        }
        Ok(())
    }
}

/// Everything drawn for the confounders of one signal (SI units, radians).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfounderPlan {
    /// |F_2X| / Σ m r Ω².
    pub misalignment_2x: f64,
    /// Phase φ₂ of the 2X force (rad).
    pub misalignment_phase_rad: f64,
    /// Bow b (m).
    pub bow_m: f64,
    /// Bow phase (rad).
    pub bow_phase_rad: f64,
    /// Slow-roll 1X amplitude (m) and phase (rad).
    pub slow_roll_1x: [f64; 2],
    /// Slow-roll 2X amplitude (m) and phase (rad).
    pub slow_roll_2x: [f64; 2],
    /// Glitch height (m), angle α_g (rad) and width σ (rad).
    pub glitch: [f64; 3],
    /// Speed wander ε, frequency f_w (Hz), phase ψ (rad).
    pub speed_wander: [f64; 3],
    /// A keyphasor column is stored.
    pub keyphasor: bool,
    /// 1/f noise SNR (dB), None = off.
    pub pink_snr_db: Option<f64>,
    /// Band-limited noise SNR (dB), None = off.
    pub band_snr_db: Option<f64>,
    /// Band (Hz).
    pub band_hz: [f64; 2],
    /// Line pickup amplitude (m) of the fundamental and line frequency (Hz).
    pub line: [f64; 2],
    /// Pickup phases φ_k (rad), k = 1..=K.
    pub line_phase_rad: Vec<f64>,
    /// ADC step (m), 0 = off.
    pub quantisation_m: f64,
    /// The simulated force amplitudes (N): 2X misalignment F₂ and bow F_b (filled in by the
    /// simulation, which knows the rotor).
    #[serde(default)]
    pub forces_n: [f64; 2],
}

/// Draw the confounders of signal `id` of machine `group` (None when the spec has none).
pub fn plan(spec: &GenerationSpec, id: usize, group: u64) -> Option<ConfounderPlan> {
    let c = &spec.confounders;
    if c.is_off() {
        return None;
    }
    let mut mr = Rng::new(spec.seed, group, 5);
    let misalignment_2x = c.misalignment_2x.sample(&mut mr);
    let misalignment_phase_rad = mr.range(0.0, TAU);
    let bow_m = c.bow_um.sample(&mut mr) * 1e-6;
    let bow_phase_rad = mr.range(0.0, TAU);
    let slow_roll_1x = [c.slow_roll_1x_um.sample(&mut mr) * 1e-6, mr.range(0.0, TAU)];
    let slow_roll_2x = [c.slow_roll_2x_um.sample(&mut mr) * 1e-6, mr.range(0.0, TAU)];
    let glitch = [
        c.glitch_um.sample(&mut mr) * 1e-6,
        mr.range(0.0, TAU),
        c.glitch_width_deg.to_radians(),
    ];
    let mut r = Rng::new(spec.seed, id as u64, 6);
    let speed_wander = [
        c.speed_wander.sample(&mut r),
        c.speed_wander_hz.sample(&mut r),
        r.range(0.0, TAU),
    ];
    let pink_snr_db = c.pink_snr_db.map(|d| d.sample(&mut r));
    let band_snr_db = c.band_snr_db.map(|d| d.sample(&mut r));
    let line_um = c.line_pickup_um.sample(&mut r);
    let line_hz = c
        .line_hz
        .get(r.below(c.line_hz.len()))
        .copied()
        .unwrap_or(50.0);
    let line_phase_rad = (0..c.line_harmonics).map(|_| r.range(0.0, TAU)).collect();
    let quantisation_m = c.quantisation_um.sample(&mut r) * 1e-6;
    if c.machine_fraction < 1.0 && !Rng::new(spec.seed, group, 7).chance(c.machine_fraction) {
        return Some(ConfounderPlan {
            misalignment_2x: 0.0,
            misalignment_phase_rad,
            bow_m: 0.0,
            bow_phase_rad,
            slow_roll_1x: [0.0, slow_roll_1x[1]],
            slow_roll_2x: [0.0, slow_roll_2x[1]],
            glitch: [0.0, glitch[1], glitch[2]],
            speed_wander: [0.0, speed_wander[1], speed_wander[2]],
            keyphasor: c.keyphasor,
            pink_snr_db: None,
            band_snr_db: None,
            band_hz: c.band_hz,
            line: [0.0, line_hz],
            line_phase_rad,
            quantisation_m: 0.0,
            forces_n: [0.0; 2],
        });
    }
    Some(ConfounderPlan {
        misalignment_2x,
        misalignment_phase_rad,
        bow_m,
        bow_phase_rad,
        slow_roll_1x,
        slow_roll_2x,
        glitch,
        speed_wander,
        keyphasor: c.keyphasor,
        pink_snr_db,
        band_snr_db,
        band_hz: c.band_hz,
        line: [line_um * 1e-6, line_hz],
        line_phase_rad,
        quantisation_m,
        forces_n: [0.0; 2],
    })
}

impl ConfounderPlan {
    /// Time-warp margin m (s) at each end of the simulated record (0 without wander).
    pub fn margin_s(&self, fs: f64) -> f64 {
        let [eps, fw, _] = self.speed_wander;
        if eps > 0.0 {
            eps / (PI * fw) + 12.0 / fs
        } else {
            0.0
        }
    }

    /// Warp δ(t) (s) of the record time t.
    fn warp(&self, t: f64) -> f64 {
        let [eps, fw, psi] = self.speed_wander;
        if eps > 0.0 {
            eps / (TAU * fw) * (psi.cos() - (TAU * fw * t + psi).cos())
        } else {
            0.0
        }
    }

    /// Shaft angle θ (rad) at record time t: Ω·(t0 + m + t + δ(t)), t0 = the simulated
    /// time of the first recorded sample.
    fn angle(&self, omega: f64, t0: f64, fs: f64, t: f64) -> f64 {
        omega * (t0 + self.margin_s(fs) + t + self.warp(t))
    }
}

fn err(id: usize, key: &str, msg: String) -> DatasetError {
    DatasetError::Spec(format!("signal {id}: confounders.{key}: {msg}"))
}

/// Simulate a plan: plain [`simulate`] without confounders; otherwise with the 2X and bow
/// forces on the assembled system (their amplitudes are written to `forces_n`) and the record
/// lengthened by the warp margin.
pub fn simulate_plan(
    model: &Model,
    params: &SimParams,
    p: &mut SignalPlan,
    spec: &GenerationSpec,
) -> Result<Response, DatasetError> {
    let (id, rpm) = (p.id, p.rpm);
    let sim_err = |e| DatasetError::Simulation { id, source: e };
    let Some(c) = p.confounders.as_mut() else {
        return simulate(model, &params.clone().validate().map_err(sim_err)?).map_err(sim_err);
    };
    let mut params = params.clone();
    params.duration_s += 2.0 * c.margin_s(params.fs_hz);
    let params = params.validate().map_err(sim_err)?;
    let mut sys = assemble(model, LinkStiffness::Tight);
    let omega = crate::modal::rpm_to_rad_s(rpm);
    let node_dofs = |key: &str, node: usize| -> Result<(usize, usize), DatasetError> {
        node.checked_sub(1)
            .and_then(|i| sys.shaft_yz.get(i).copied())
            .ok_or_else(|| {
                err(
                    id,
                    key,
                    format!(
                        "node {node} is not a shaft node (1..={})",
                        sys.shaft_yz.len()
                    ),
                )
            })
    };
    if c.misalignment_2x > 0.0 {
        let (y, z) = node_dofs("coupling_node", spec.confounders.coupling_node)?;
        let f_ub: f64 = model.unbalances.iter().map(|u| u.mr.abs()).sum::<f64>() * omega * omega;
        c.forces_n[0] = c.misalignment_2x * f_ub;
        sys.harmonic_loads.push(HarmonicLoad {
            y,
            z,
            order: 2,
            amplitude: c.forces_n[0],
            phase: c.misalignment_phase_rad,
        });
    }
    if c.bow_m > 0.0 {
        let node = match spec.confounders.bow_node {
            0 => model
                .unbalances
                .first()
                .map(|u| u.node + 1)
                .ok_or_else(|| err(id, "bow_node", "0 needs an unbalance in the rotor".into()))?,
            n => n,
        };
        let (y, z) = node_dofs("bow_node", node)?;
        let mut e = nalgebra::DVector::zeros(sys.len());
        if let Some(v) = e.get_mut(y) {
            *v = 1.0;
        }
        let flex = sys
            .k
            .clone()
            .lu()
            .solve(&e)
            .and_then(|x| x.get(y).copied())
            .filter(|f| f.is_finite() && *f > 0.0)
            .ok_or_else(|| err(id, "bow_um", "the stiffness matrix is singular".into()))?;
        c.forces_n[1] = c.bow_m / flex;
        sys.harmonic_loads.push(HarmonicLoad {
            y,
            z,
            order: 1,
            amplitude: c.forces_n[1],
            phase: c.bow_phase_rad,
        });
    }
    let probes = resolve_probes(model, &params.probes).map_err(sim_err)?;
    simulate_system(&sys, &probes, &params).map_err(sim_err)
}

/// Half-width of the Lanczos window (taps).
const LANCZOS_A: f64 = 8.0;

/// The Lanczos-8 kernel L(x) = 8 sin(πx) sin(πx/8) / (πx)² for |x| < 8, else 0 (L(0) = 1):
/// the reference form of the weights [`interpolate`] computes tap by tap.
#[cfg(test)]
fn lanczos(x: f64) -> f64 {
    const A: f64 = LANCZOS_A;
    if x.abs() < 1e-12 {
        1.0
    } else if x.abs() >= A {
        0.0
    } else {
        let px = PI * x;
        A * px.sin() * (px / A).sin() / (px * px)
    }
}

/// (sin, cos) of mπ/8, m = 0..16: the turn of the window factor from one tap to the next.
fn tap_turns() -> [(f64, f64); 16] {
    std::array::from_fn(|m| (m as f64 * PI / LANCZOS_A).sin_cos())
}

/// Band-limited value of `x` at fractional sample index u: Σ L(u − k) x_k / Σ L(u − k) over
/// the 16 taps k = ⌊u⌋ − 7 … ⌊u⌋ + 8 inside `x`. With f = u − ⌊u⌋ the tap x = f + 7 − n
/// (n = 0..16) has sin(πx) = (−1)^(7−n) sin(πf) and sin(πx/8) = sin θ₀ cos(nπ/8) −
/// cos θ₀ sin(nπ/8), θ₀ = π(f + 7)/8, so a sample takes two sines and one cosine, not 32
/// sines (the warp of a speed-wander record was 10 % of a twin's CPU).
fn interpolate(x: &[f64], u: f64, turns: &[(f64, f64); 16]) -> f64 {
    let floor = u.floor();
    let f = u - floor;
    let k0 = floor as i64;
    let sin_pf = (PI * f).sin();
    let (s0, c0) = (PI * (f + 7.0) / LANCZOS_A).sin_cos();
    let mut s = 0.0;
    let mut w = 0.0;
    for (n, &(sm, cm)) in turns.iter().enumerate() {
        let Some(v) = usize::try_from(k0 - 7 + n as i64)
            .ok()
            .and_then(|k| x.get(k))
        else {
            continue;
        };
        let xk = f + 7.0 - n as f64;
        let l = if xk.abs() < 1e-12 {
            1.0
        } else if xk.abs() >= LANCZOS_A {
            0.0
        } else {
            let sign = if n % 2 == 1 { 1.0 } else { -1.0 };
            let px = PI * xk;
            LANCZOS_A * sign * sin_pf * (s0 * cm - c0 * sm) / (px * px)
        };
        s += l * v;
        w += l;
    }
    if w != 0.0 {
        s / w
    } else {
        0.0
    }
}

/// The clean record of `n_out` samples: the simulated channels as they are without wander,
/// else read at the warped times m + t_j + δ(t_j).
pub fn clean_channels(
    channels: Vec<Vec<f64>>,
    fs: f64,
    n_out: usize,
    p: &SignalPlan,
) -> Vec<Vec<f64>> {
    let Some(c) = p.confounders.as_ref().filter(|c| c.speed_wander[0] > 0.0) else {
        return channels;
    };
    let m = c.margin_s(fs);
    let turns = tap_turns();
    // The warped read times, shared by the channels.
    let at: Vec<f64> = (0..n_out)
        .map(|j| {
            let t = j as f64 / fs;
            (m + t + c.warp(t)) * fs
        })
        .collect();
    channels
        .iter()
        .map(|x| at.iter().map(|&u| interpolate(x, u, &turns)).collect())
        .collect()
}

/// Coloured Gaussian noise of `n` samples with amplitude spectrum `shape(f)` (zero at DC),
/// scaled to RMS `sigma` (an inverse real FFT of random complex bins).
fn shaped_noise(
    n: usize,
    fs: f64,
    rng: &mut Rng,
    sigma: f64,
    shape: impl Fn(f64) -> f64,
) -> Vec<f64> {
    if n < 4 || sigma <= 0.0 {
        return vec![0.0; n];
    }
    // From the process-wide plans (a few lengths kept): planning an inverse FFT of a
    // record's length (often Bluestein's) cost 7 % of a twin's CPU when done per signal.
    let inv = crate::signal::SpectrumPlanner::new().inverse_plan(n);
    let mut spec = inv.make_input_vec();
    let bins = spec.len();
    for (k, b) in spec.iter_mut().enumerate() {
        let f = k as f64 * fs / n as f64;
        let a = if k == 0 { 0.0 } else { shape(f) };
        let im = if k + 1 == bins && n.is_multiple_of(2) {
            0.0
        } else {
            rng.normal()
        };
        *b = num_complex::Complex64::new(a * rng.normal(), a * im);
    }
    let mut out = inv.make_output_vec();
    if inv.process(&mut spec, &mut out).is_err() {
        return vec![0.0; n];
    }
    let mean = out.iter().sum::<f64>() / n as f64;
    let rms = (out.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    if rms > 0.0 {
        out.iter().map(|v| (v - mean) * sigma / rms).collect()
    } else {
        vec![0.0; n]
    }
}

fn ac_rms(x: &[f64]) -> f64 {
    let n = x.len().max(1) as f64;
    let mean = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt()
}

/// Add the measurement confounders to the measured channels (y, then z); `clean` gives the
/// noise reference levels, `t0` the simulated time of the first sample. A no-op without
/// confounders.
pub fn add_measurement(
    spec: &GenerationSpec,
    p: &SignalPlan,
    measured: &mut [Vec<f64>],
    clean: &[Vec<f64>],
    fs: f64,
    t0: f64,
) {
    let Some(c) = &p.confounders else { return };
    let omega = crate::modal::rpm_to_rad_s(p.rpm);
    let mut pink_rng = Rng::new(spec.seed, p.id as u64, 7);
    let mut band_rng = Rng::new(spec.seed, p.id as u64, 8);
    for (ch, (x, x0)) in measured.iter_mut().zip(clean).enumerate() {
        let n = x.len();
        let psi = if ch == 0 { 0.0 } else { 0.5 * PI };
        let rms = ac_rms(x0);
        let pink = c.pink_snr_db.map(|snr| {
            shaped_noise(n, fs, &mut pink_rng, rms / 10f64.powf(snr / 20.0), |f| {
                1.0 / f.sqrt()
            })
        });
        let [lo, hi] = c.band_hz;
        let band = c.band_snr_db.map(|snr| {
            shaped_noise(n, fs, &mut band_rng, rms / 10f64.powf(snr / 20.0), |f| {
                if (lo..=hi).contains(&f) {
                    1.0
                } else {
                    0.0
                }
            })
        });
        let [a1, p1] = c.slow_roll_1x;
        let [a2, p2] = c.slow_roll_2x;
        let [g, ag, sg] = c.glitch;
        // The shaft angle is needed only by a slow-roll or glitch term drawn on this machine.
        let by_angle = a1 != 0.0 || a2 != 0.0 || g > 0.0;
        for (j, v) in x.iter_mut().enumerate() {
            let t = j as f64 / fs;
            let a = if by_angle {
                c.angle(omega, t0, fs, t) - psi
            } else {
                0.0
            };
            let mut add = if by_angle {
                a1 * (a + p1).cos() + a2 * (2.0 * a + p2).cos()
            } else {
                0.0
            };
            if g > 0.0 {
                let d = (a - ag + PI).rem_euclid(TAU) - PI;
                add += g * (-d * d / (2.0 * sg * sg)).exp();
            }
            let [al, fl] = c.line;
            if al > 0.0 {
                for (k, ph) in c.line_phase_rad.iter().enumerate() {
                    let h = (k + 1) as f64;
                    add += al / h * (TAU * h * fl * t + ph).cos();
                }
            }
            if let Some(s) = pink.as_ref().and_then(|s| s.get(j)) {
                add += s;
            }
            if let Some(s) = band.as_ref().and_then(|s| s.get(j)) {
                add += s;
            }
            *v += add;
            if c.quantisation_m > 0.0 {
                *v = c.quantisation_m * (*v / c.quantisation_m).round();
            }
        }
    }
}

/// The keyphasor trace (V) of a plan with `keyphasor = true`: 5 V while the shaft angle is in
/// the first 2 % of a revolution (`t0` as for [`add_measurement`]).
pub fn keyphasor(p: &SignalPlan, n: usize, fs: f64, t0: f64) -> Option<Vec<f64>> {
    let c = p.confounders.as_ref().filter(|c| c.keyphasor)?;
    let omega = crate::modal::rpm_to_rad_s(p.rpm);
    Some(
        (0..n)
            .map(|j| {
                let th = c.angle(omega, t0, fs, j as f64 / fs).rem_euclid(TAU);
                if th < 0.02 * TAU {
                    5.0
                } else {
                    0.0
                }
            })
            .collect(),
    )
}

/// Physics labels of one signal (what the simulator knows of the loose link).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhysicsLabels {
    /// Fraction of the record with 0 ≤ y ≤ δ1.
    #[serde(with = "nan_f64")]
    pub soft_fraction: f64,
    /// Fraction of the record with y > δ1.
    #[serde(with = "nan_f64")]
    pub contact_fraction: f64,
    /// k_eq = ⟨F·ỹ⟩/⟨ỹ²⟩ (N/m).
    #[serde(with = "nan_f64")]
    pub kb_eq_n_m: f64,
    /// k_eq / k_b.
    #[serde(with = "nan_f64")]
    pub kb_eq_ratio: f64,
    /// 1 − k_eq/k_b.
    #[serde(with = "nan_f64")]
    pub stiffness_loss: f64,
}

impl PhysicsLabels {
    /// From the loose-link statistics of a run and the link's k_b (N/m).
    pub fn new(s: &LinkStats, kb: f64) -> Self {
        let ratio = s.keq_n_m / kb;
        Self {
            soft_fraction: s.soft_fraction,
            contact_fraction: s.contact_fraction,
            kb_eq_n_m: s.keq_n_m,
            kb_eq_ratio: ratio,
            stiffness_loss: 1.0 - ratio,
        }
    }

    /// All NaN (no loose link, or an old record).
    pub const ABSENT: Self = Self {
        soft_fraction: f64::NAN,
        contact_fraction: f64::NAN,
        kb_eq_n_m: f64::NAN,
        kb_eq_ratio: f64::NAN,
        stiffness_loss: f64::NAN,
    };
}

mod nan_f64 {
    //! JSON has no NaN: written as null.
    use serde::{Deserialize, Deserializer, Serializer};
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_some(v)
        } else {
            s.serialize_none()
        }
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// The `params.csv` columns of the confounders (appended when the spec has any).
pub const PARAMS_COLUMNS: &str = "misalignment_2x,misalignment_phase_rad,misalignment_force_n,bow_um,bow_phase_rad,bow_force_n,slow_roll_1x_um,slow_roll_1x_phase_rad,slow_roll_2x_um,slow_roll_2x_phase_rad,glitch_um,glitch_angle_rad,glitch_width_rad,speed_wander,speed_wander_hz,keyphasor,pink_snr_db,band_snr_db,band_lo_hz,band_hi_hz,line_pickup_um,line_hz,quantisation_um";

/// The `params.csv` values of a plan's confounders, in [`PARAMS_COLUMNS`] order.
pub fn params_row(c: &ConfounderPlan, fmt: impl Fn(f64) -> String) -> String {
    let opt = |v: Option<f64>| v.map(&fmt).unwrap_or_else(|| "NaN".into());
    [
        fmt(c.misalignment_2x),
        fmt(c.misalignment_phase_rad),
        fmt(c.forces_n[0]),
        fmt(c.bow_m * 1e6),
        fmt(c.bow_phase_rad),
        fmt(c.forces_n[1]),
        fmt(c.slow_roll_1x[0] * 1e6),
        fmt(c.slow_roll_1x[1]),
        fmt(c.slow_roll_2x[0] * 1e6),
        fmt(c.slow_roll_2x[1]),
        fmt(c.glitch[0] * 1e6),
        fmt(c.glitch[1]),
        fmt(c.glitch[2]),
        fmt(c.speed_wander[0]),
        fmt(c.speed_wander[1]),
        c.keyphasor.to_string(),
        opt(c.pink_snr_db),
        opt(c.band_snr_db),
        fmt(c.band_hz[0]),
        fmt(c.band_hz[1]),
        fmt(c.line[0] * 1e6),
        fmt(c.line[1]),
        fmt(c.quantisation_m * 1e6),
    ]
    .join(",")
}

/// The `labels.csv` values appended for a record: the
/// [`PHYSICS_LABEL_COLUMNS`](super::PHYSICS_LABEL_COLUMNS), then the
/// [`CONFOUNDER_LABEL_COLUMNS`](super::CONFOUNDER_LABEL_COLUMNS) (0 when off), in their
/// order. The probe runout summary is the largest slow-roll deviation a₁ + a₂ + g.
pub fn labels_row(
    phys: &PhysicsLabels,
    c: Option<&ConfounderPlan>,
    fmt: impl Fn(f64) -> String,
) -> String {
    let (mis, bow, runout, wander) = c
        .map(|c| {
            (
                c.misalignment_2x,
                c.bow_m * 1e6,
                (c.slow_roll_1x[0] + c.slow_roll_2x[0] + c.glitch[0]) * 1e6,
                c.speed_wander[0],
            )
        })
        .unwrap_or((0.0, 0.0, 0.0, 0.0));
    [
        fmt(phys.soft_fraction),
        fmt(phys.contact_fraction),
        fmt(phys.kb_eq_n_m),
        fmt(phys.kb_eq_ratio),
        fmt(phys.stiffness_loss),
        fmt(mis),
        fmt(bow),
        fmt(runout),
        fmt(wander),
    ]
    .join(",")
}

#[cfg(test)]
#[allow(clippy::indexing_slicing)]
mod tests {
    use super::*;

    /// The tap-by-tap weights of `interpolate` are the Lanczos-8 kernel evaluated directly:
    /// on a record of unit samples the interpolated value is Σ L / Σ L = 1, and on a record
    /// that is zero but for sample k it is L(u − k) / Σ L, both checked against `lanczos`
    /// at fractional positions across the record, its edges included.
    #[test]
    fn interpolation_weights_are_the_lanczos_kernel() {
        let turns = tap_turns();
        let n = 40;
        for &u in &[0.0f64, 0.37, 3.5, 12.999, 19.25, 20.0, 33.6, 39.0] {
            let k0 = u.floor() as i64;
            let taps: Vec<usize> = ((k0 - 7)..=(k0 + 8))
                .filter_map(|k| usize::try_from(k).ok().filter(|&k| k < n))
                .collect();
            let total: f64 = taps.iter().map(|&k| lanczos(u - k as f64)).sum();
            let ones = vec![1.0; n];
            assert!((interpolate(&ones, u, &turns) - 1.0).abs() < 1e-14, "u {u}");
            for &k in &taps {
                let mut x = vec![0.0; n];
                x[k] = 1.0;
                let want = lanczos(u - k as f64) / total;
                let got = interpolate(&x, u, &turns);
                assert!(
                    (got - want).abs() < 1e-13,
                    "u {u}, tap {k}: {got} vs {want}"
                );
            }
        }
    }

    /// A band-limited tone read between its samples: the value of the tone itself (to the
    /// 16-tap window's accuracy) away from the record's edges.
    #[test]
    fn interpolation_reads_a_tone_between_samples() {
        let turns = tap_turns();
        let f = 0.07; // cycles per sample, well inside the band
        let x: Vec<f64> = (0..400).map(|k| (TAU * f * k as f64).sin()).collect();
        for j in 0..100 {
            let u = 100.0 + 2.013 * j as f64;
            let got = interpolate(&x, u, &turns);
            assert!((got - (TAU * f * u).sin()).abs() < 2e-3, "u {u}: {got}");
        }
    }

    /// One value per physics and confounder column, the physics in their column order.
    #[test]
    fn labels_row_fills_the_appended_columns() {
        let phys = PhysicsLabels {
            soft_fraction: 1.0,
            contact_fraction: 2.0,
            kb_eq_n_m: 3.0,
            kb_eq_ratio: 4.0,
            stiffness_loss: 5.0,
        };
        let row = labels_row(&phys, None, |v| format!("{v}"));
        let fields: Vec<&str> = row.split(',').collect();
        let n_phys = super::super::PHYSICS_LABEL_COLUMNS.len();
        assert_eq!(
            fields.len(),
            n_phys + super::super::CONFOUNDER_LABEL_COLUMNS.len()
        );
        assert_eq!(fields[..n_phys], ["1", "2", "3", "4", "5"]);
        assert!(fields[n_phys..].iter().all(|f| *f == "0"), "{row}");
    }
}
