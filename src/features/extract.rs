//! Extraction: the settings, the reusable extractor and the intermediate analysis.

use super::orbit::shape_in;
use super::waveform::{self, stats_in, truncation_in, Extent};
use super::{ellipse, line_stats, stats, Feature, FeatureError, FeatureVector, FEATURES};
use crate::signal::order::gcd;
use crate::signal::{
    classify_motion, estimate_speed_in, AngleDomain, MotionConfig, MotionForm, MotionReport,
    OrderSpectrum, PoincareSection, RotorSpeed, Signal, SignalError, SpectrumPlanner, SpeedScratch,
    SpeedSearch, SpeedSource,
};
use serde::{Deserialize, Serialize};

/// Settings of the feature extraction (checked by [`FeatureConfig::validate`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FeatureConfig {
    /// Vertical channel name; default the channel `y`, else the first channel.
    pub y_channel: Option<String>,
    /// Horizontal channel name; default the channel `z`, else the other channel of a
    /// two-channel signal, else none.
    pub z_channel: Option<String>,
    /// Use the z channel (false: y-only features even if z exists).
    pub use_z: bool,
    /// Speed override in Hz (the CLI's `--rpm`/60); default: the signal's, else estimated.
    pub speed_hz: Option<f64>,
    /// Transient cut at the start of the record (s).
    pub transient_s: f64,
    /// Speed search when the speed is estimated.
    pub speed_search: SpeedSearch,
    /// Motion-form classifier tolerances.
    pub motion: MotionConfig,
    /// Section points per revolution (must divide the samples per revolution; 8 always does).
    pub section_phases: usize,
    /// λ of the spectral-threshold denoising (× median bin power).
    pub denoise_threshold: f64,
    /// ε, the trough band of the truncation index (fraction of p-p).
    pub trough_band: f64,
}

impl Default for FeatureConfig {
    fn default() -> Self {
        FeatureConfig {
            y_channel: None,
            z_channel: None,
            use_z: true,
            speed_hz: None,
            transient_s: 0.0,
            speed_search: SpeedSearch::default(),
            motion: MotionConfig::default(),
            section_phases: 8,
            denoise_threshold: 20.0,
            trough_band: 0.05,
        }
    }
}

impl FeatureConfig {
    /// The default configuration reading the channels and the speed a user names (the
    /// CLI's `--y`, `--z` and `--rpm`): `rpm` in rev/min, stored as `speed_hz = rpm / 60`.
    pub fn for_channels(
        y_channel: Option<String>,
        z_channel: Option<String>,
        rpm: Option<f64>,
    ) -> Self {
        FeatureConfig {
            y_channel,
            z_channel,
            speed_hz: rpm.map(|r| r / 60.0),
            ..Self::default()
        }
    }

    /// Check every value; the error names the key and the constraint.
    pub fn validate(&self) -> Result<(), FeatureError> {
        let bad = |key, constraint: String| Err(FeatureError::InvalidConfig { key, constraint });
        if let Some(s) = self.speed_hz {
            if !(s.is_finite() && s > 0.0) {
                return bad("speed_hz", format!("must be > 0 Hz, got {s}"));
            }
        }
        if !(self.transient_s.is_finite() && self.transient_s >= 0.0) {
            return bad(
                "transient_s",
                format!("must be ≥ 0 s, got {}", self.transient_s),
            );
        }
        if !matches!(self.section_phases, 1 | 2 | 4 | 8) {
            return bad(
                "section_phases",
                format!("must be 1, 2, 4 or 8, got {}", self.section_phases),
            );
        }
        if !(self.denoise_threshold.is_finite() && self.denoise_threshold >= 1.0) {
            return bad(
                "denoise_threshold",
                format!("must be ≥ 1, got {}", self.denoise_threshold),
            );
        }
        if !(self.trough_band > 0.0 && self.trough_band < 0.5) {
            return bad(
                "trough_band",
                format!("must be in (0, 0.5), got {}", self.trough_band),
            );
        }
        let m = &self.motion;
        if !(1..=12).contains(&m.max_period) {
            return bad(
                "motion.max_period",
                format!("must be in 1..=12, got {}", m.max_period),
            );
        }
        if !(m.rel_tol > 0.0 && m.rel_tol < 1.0) {
            return bad(
                "motion.rel_tol",
                format!("must be in (0, 1), got {}", m.rel_tol),
            );
        }
        if !(m.quantile > 0.0 && m.quantile <= 1.0) {
            return bad(
                "motion.quantile",
                format!("must be in (0, 1], got {}", m.quantile),
            );
        }
        if !(m.noise_factor.is_finite() && m.noise_factor >= 0.0) || m.min_pairs == 0 || m.n_c == 0
        {
            return bad(
                "motion",
                "noise_factor ≥ 0, min_pairs ≥ 1 and n_c ≥ 1 required".into(),
            );
        }
        let s = &self.speed_search;
        if !(s.min_hz > 0.0 && s.max_hz > s.min_hz && s.min_line_ratio > 0.0) {
            return bad(
                "speed_search",
                format!("needs 0 < min_hz < max_hz, min_line_ratio > 0, got {s:?}"),
            );
        }
        Ok(())
    }
}

/// The intermediate products of an extraction (for plots and reports).
#[derive(Clone, Debug)]
pub struct Analysis {
    /// Speed used.
    pub speed: RotorSpeed,
    /// Name of the y channel.
    pub y_channel: String,
    /// Name of the z channel, if used.
    pub z_channel: Option<String>,
    /// The resampled y (and z) channels.
    pub angle: AngleDomain,
    /// Order spectrum of y.
    pub order_y: OrderSpectrum,
    /// Order spectrum of z.
    pub order_z: Option<OrderSpectrum>,
    /// Denoised y (angle domain).
    pub clean_y: Vec<f64>,
    /// Denoised z (angle domain).
    pub clean_z: Option<Vec<f64>>,
    /// Poincaré section of the denoised channels.
    pub section: PoincareSection,
    /// Motion classification.
    pub motion: MotionReport,
}

/// Extracts features with reused FFT plans and buffers.
#[derive(Debug)]
pub struct FeatureExtractor {
    cfg: FeatureConfig,
    planner: SpectrumPlanner,
    /// The last analysis; its buffers are reused by the next one.
    work: Analysis,
    power: Vec<f64>,
    spec: Vec<num_complex::Complex64>,
    /// The speed estimator's spectra, reused.
    speed_scratch: SpeedScratch,
    /// The estimator's runner-up speed of the last signal (Hz, score ratio), when the
    /// speed was estimated.
    speed_alternative: Option<(f64, f64)>,
}

impl Analysis {
    fn empty() -> Self {
        let order = OrderSpectrum {
            revolutions: 0,
            samples_per_rev: 0,
            phasors: Vec::new(),
        };
        Analysis {
            speed: RotorSpeed::given_hz(1.0),
            y_channel: String::new(),
            z_channel: None,
            angle: AngleDomain {
                speed_hz: 1.0,
                samples_per_rev: 0,
                revolutions: 0,
                start_s: 0.0,
                channels: Vec::new(),
            },
            order_y: order.clone(),
            order_z: None,
            clean_y: Vec::new(),
            clean_z: None,
            section: PoincareSection {
                revolutions: 0,
                phases: 1,
                dims: 1,
                points: Vec::new(),
                diameter: 0.0,
                noise_rms: 0.0,
            },
            motion: MotionReport {
                form: MotionForm::Periodic(1),
                k01: 0.0,
                tolerance: 0.0,
                return_ratio: 0.0,
                clusters: 0,
            },
        }
    }
}

/// Extract the feature vector of `signal` (a one-off [`FeatureExtractor`]).
pub fn extract(signal: &Signal, cfg: &FeatureConfig) -> Result<FeatureVector, FeatureError> {
    FeatureExtractor::new(cfg.clone())?.extract(signal)
}

/// Indices of the y (vertical) and z (horizontal) channels of `signal` that `cfg` selects:
/// the named ones (an error lists the channels when a name is missing), else the defaults by
/// name ([`crate::signal::default_channels`]); z only when `cfg.use_z`.
pub fn channel_indices(
    signal: &Signal,
    cfg: &FeatureConfig,
) -> Result<(usize, Option<usize>), FeatureError> {
    let chans = signal.channels();
    let find = |name: &str| {
        chans
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| FeatureError::MissingChannel {
                name: name.to_string(),
                available: chans
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    };
    let names: Vec<&str> = chans.iter().map(|c| c.name.as_str()).collect();
    let y = match &cfg.y_channel {
        Some(n) => find(n)?,
        None => crate::signal::default_vertical(&names),
    };
    let z = if !cfg.use_z {
        None
    } else if let Some(n) = &cfg.z_channel {
        Some(find(n)?)
    } else {
        crate::signal::default_horizontal(&names, y)
    };
    Ok((y, z.filter(|&z| z != y)))
}

impl FeatureExtractor {
    /// Validate `cfg` and prepare an extractor.
    pub fn new(cfg: FeatureConfig) -> Result<Self, FeatureError> {
        cfg.validate()?;
        Ok(FeatureExtractor {
            cfg,
            planner: SpectrumPlanner::new(),
            work: Analysis::empty(),
            power: Vec::new(),
            spec: Vec::new(),
            speed_scratch: SpeedScratch::default(),
            speed_alternative: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &FeatureConfig {
        &self.cfg
    }

    /// Resample, analyse and classify (everything but the feature arithmetic).
    pub fn analyse(&mut self, signal: &Signal) -> Result<Analysis, FeatureError> {
        self.run(signal)?;
        Ok(self.work.clone())
    }

    /// When the last signal's speed was estimated: the estimator's runner-up reading at an
    /// integer ratio of the chosen speed, as (Hz, score over the chosen one's); see
    /// [`crate::signal::SpeedEstimate::alternative`].
    pub fn speed_alternative(&self) -> Option<(f64, f64)> {
        self.speed_alternative
    }

    /// Extract the feature vector of `signal` (no large allocation once the extractor is
    /// warm: all buffers of the previous call are reused).
    pub fn extract(&mut self, signal: &Signal) -> Result<FeatureVector, FeatureError> {
        self.run(signal)?;
        Ok(self.features_of(&self.work))
    }

    /// Fill `self.work`.
    fn run(&mut self, signal: &Signal) -> Result<(), FeatureError> {
        let (yi, zi) = channel_indices(signal, &self.cfg)?;
        self.speed_alternative = None;
        let speed = if let Some(hz) = self.cfg.speed_hz {
            RotorSpeed::given_hz(hz)
        } else if let Some(s) = signal.speed() {
            *s
        } else {
            let mut xs: Vec<&[f64]> = vec![&signal.channels()[yi].samples_m];
            if let Some(z) = zi {
                xs.push(&signal.channels()[z].samples_m);
            }
            let est = estimate_speed_in(
                &mut self.planner,
                &mut self.speed_scratch,
                &xs,
                signal.fs_hz(),
                &self.cfg.speed_search,
            )?;
            self.speed_alternative = est.alternative;
            RotorSpeed::unreferenced(
                est.speed_hz,
                signal.t0_s(),
                SpeedSource::Estimated {
                    confidence: est.confidence,
                },
            )
        };
        let idx: Vec<usize> = std::iter::once(yi).chain(zi).collect();
        let w = &mut self.work;
        w.angle
            .resample_from(signal, &idx, &speed, self.cfg.transient_s)?;
        let need = 1 + self.cfg.motion.min_pairs;
        if w.angle.revolutions < need {
            // Whole multiples of 6 (12, 60) revolutions are analysed, so that every k/n line
            // falls on a bin: name the record length that is enough.
            let enough = (need..)
                .find(|&a| crate::signal::order::choose_revolutions(a) >= need)
                .unwrap_or(need);
            let cut = if self.cfg.transient_s > 0.0 {
                " after the transient cut"
            } else {
                ""
            };
            // An estimated speed is named: read at a subharmonic, a record has fewer
            // revolutions than it really holds.
            let at = match speed.source {
                SpeedSource::Estimated { .. } => format!(
                    " at the estimated {:.0} rev/min ({})",
                    speed.rpm(),
                    crate::features::ESTIMATED_SPEED_HINT
                ),
                _ => String::new(),
            };
            return Err(SignalError::TooShort(format!(
                "{} whole revolutions usable{cut}{at}; features need ≥ {need}, which takes a record of ≥ {enough} whole revolutions (≥ 60 recommended)",
                w.angle.revolutions
            ))
            .into());
        }
        let (r, m) = (w.angle.revolutions, w.angle.samples_per_rev);
        let lambda = self.cfg.denoise_threshold;
        w.order_y
            .compute_from(&mut self.planner, &w.angle.channels[0], r, m);
        let (mut noise, _) = w.order_y.denoise_into(
            &mut self.planner,
            lambda,
            &mut w.clean_y,
            &mut self.power,
            &mut self.spec,
        );
        if zi.is_some() {
            let oz = w.order_z.get_or_insert_with(|| w.order_y.clone());
            oz.compute_from(&mut self.planner, &w.angle.channels[1], r, m);
            let cz = w.clean_z.get_or_insert_with(Vec::new);
            let (nz, _) = oz.denoise_into(
                &mut self.planner,
                lambda,
                cz,
                &mut self.power,
                &mut self.spec,
            );
            noise = noise.max(nz);
        } else {
            w.order_z = None;
            w.clean_z = None;
        }
        let section = {
            let mut chans: Vec<&[f64]> = vec![&w.clean_y];
            if let Some(cz) = &w.clean_z {
                chans.push(cz);
            }
            PoincareSection::from_angle_domain(&chans, m, self.cfg.section_phases, noise)?
        };
        w.motion = classify_motion(&section, &self.cfg.motion)?;
        w.section = section;
        w.speed = speed;
        w.y_channel.clone_from(&signal.channels()[yi].name);
        w.z_channel = zi.map(|z| signal.channels()[z].name.clone());
        Ok(())
    }

    /// The feature vector of an [`Analysis`].
    pub fn features_of(&self, a: &Analysis) -> FeatureVector {
        use Feature as F;
        let mut v = vec![f64::NAN; FEATURES.len()];
        let y: &[f64] = a.angle.channels.first().map_or(&[], Vec::as_slice);
        let st = stats(y);
        v[F::PeakToPeak as usize] = st.pp;
        v[F::Rms as usize] = st.rms;
        v[F::MeanOffset as usize] = waveform::ratio(st.mean, st.pp);
        v[F::Kurtosis as usize] = st.kurtosis_excess;
        v[F::Skewness as usize] = st.skewness;
        v[F::Crest as usize] = st.crest;
        v[F::ShapeFactor as usize] = st.shape;
        v[F::Impulse as usize] = st.impulse;

        let o = &a.order_y;
        let c1 = o.phasor(1, 1);
        let a1 = c1.norm();
        v[F::Amp1x as usize] = a1;
        v[F::Phase1x as usize] = if a1 > 0.0 { c1.arg() } else { 0.0 };
        v[F::Ratio2x as usize] = waveform::ratio(o.amplitude(2, 1), a1);
        v[F::Ratio3x as usize] = waveform::ratio(o.amplitude(3, 1), a1);
        v[F::Ratio4x as usize] = waveform::ratio(o.amplitude(4, 1), a1);
        v[F::H2xOverRms as usize] = waveform::ratio(o.amplitude(2, 1), st.rms);
        v[F::H3xOverRms as usize] = waveform::ratio(o.amplitude(3, 1), st.rms);
        let mut dominant = (1usize, 0.0f64);
        for n in 2..=6usize {
            let e: f64 = (1..5 * n)
                .filter(|&k| gcd(k, n) == 1)
                .map(|k| o.amplitude(k, n).powi(2))
                .sum();
            let s = waveform::ratio(e.sqrt(), a1);
            v[F::Sub2 as usize + n - 2] = s;
            if s > dominant.1 {
                dominant = (n, s);
            }
        }
        v[F::DominantSub as usize] = if dominant.1 >= 0.05 {
            dominant.0 as f64
        } else {
            1.0
        };

        let ly = line_stats(o, Some(a.speed.speed_hz));
        v[F::NlScore as usize] = ly.neg_log10_p;
        v[F::NlRatio as usize] = ly.nonlinear_ratio;
        v[F::HarmonicRatio as usize] = ly.harmonic_ratio;
        v[F::FractionalRatio as usize] = ly.fractional_ratio;
        for (i, r) in ly.family_ratio.iter().enumerate() {
            v[F::Family2 as usize + i] = *r;
        }
        v[F::Ratio5x as usize] = waveform::ratio(o.amplitude(5, 1), a1);
        v[F::Ratio6x as usize] = waveform::ratio(o.amplitude(6, 1), a1);
        v[F::Phase2Cos as usize] = ly.phase2.0;
        v[F::Phase2Sin as usize] = ly.phase2.1;
        v[F::Phase3Cos as usize] = ly.phase3.0;
        v[F::Phase3Sin as usize] = ly.phase3.1;
        let clean_y = Extent::of(&a.clean_y);
        let cst = stats_in(&a.clean_y, clean_y);
        v[F::CleanSkewness as usize] = cst.skewness;
        v[F::CleanKurtosis as usize] = cst.kurtosis_excess;
        v[F::LineSnrDb as usize] = ly.one_x_db;
        v[F::NlFracScore as usize] = ly.fractional_neg_log10_p;
        v[F::NlUpperScore as usize] = ly.upper_harmonic_neg_log10_p;
        v[F::UpperFlatness as usize] = ly.upper_flatness;

        let tr = truncation_in(&a.clean_y, self.cfg.trough_band, clean_y);
        v[F::TruncAsymmetry as usize] = tr.asymmetry;
        v[F::TruncDwell as usize] = tr.trough_dwell;
        v[F::TruncationIndex as usize] = tr.index;

        let (h, c) = entropy_and_centroid(o);
        v[F::SpectralEntropy as usize] = h;
        v[F::SpectralCentroid as usize] = c;
        v[F::MotionCode as usize] = a.motion.form.code();
        v[F::ZeroOneK as usize] = if a.motion.k01.is_finite() {
            a.motion.k01
        } else {
            0.0
        };

        if let (Some(oz), Some(cz)) = (&a.order_z, &a.clean_z) {
            let e = ellipse(c1, oz.phasor(1, 1));
            v[F::OrbitSemiMajor as usize] = e.semi_major;
            v[F::OrbitSemiMinor as usize] = e.semi_minor;
            v[F::OrbitEllipticity as usize] = e.ellipticity;
            v[F::OrbitInclination as usize] = e.inclination;
            v[F::OrbitPrecession as usize] = e.precession;
            // Both clean channels hold the R·M points of the angle grid.
            let clean_z = Extent::of(cz);
            debug_assert_eq!(cz.len(), a.clean_y.len());
            let s = shape_in(
                &a.clean_y,
                cz,
                a.angle.revolutions,
                (clean_y.mean, clean_z.mean),
            );
            v[F::OrbitArea as usize] = s.area;
            v[F::OrbitPcaAspect as usize] = s.pca_aspect;
            v[F::OrbitLoops as usize] = s.loops;
            v[F::OrbitFigure8 as usize] = s.figure8;
            let lz = line_stats(oz, Some(a.speed.speed_hz));
            v[F::NlScoreZ as usize] = lz.neg_log10_p;
            v[F::NlRatioZ as usize] = lz.nonlinear_ratio;
            v[F::FractionalRatioZ as usize] = lz.fractional_ratio;
            v[F::TruncationIndexZ as usize] =
                truncation_in(cz, self.cfg.trough_band, clean_z).index;
            v[F::YzDistortionDb as usize] =
                20.0 * ((ly.nonlinear_ratio + 1e-3) / (lz.nonlinear_ratio + 1e-3)).log10();
            v[F::YzOneXRatio as usize] = waveform::ratio(a1, oz.phasor(1, 1).norm());
            v[F::NlFracScoreZ as usize] = lz.fractional_neg_log10_p;
            v[F::NlUpperScoreZ as usize] = lz.upper_harmonic_neg_log10_p;
        }
        FeatureVector {
            values: v,
            speed: a.speed,
            motion: a.motion.clone(),
            revolutions: a.angle.revolutions,
            samples_per_rev: a.angle.samples_per_rev,
            y_channel: a.y_channel.clone(),
            z_channel: a.z_channel.clone(),
        }
    }
}

/// Spectral entropy (600 bands of 1/60 order over 0–10X) and centroid of an order spectrum.
///
/// ```text
/// band(j) = round(60·j/R) ∈ 1..=600,  P_b = Σ_{band(j)=b} |c_j|²/2,  p_b = P_b / Σ P_b
/// H = −Σ p_b ln p_b / ln 600,      centroid = Σ_j (j/R) P_j / Σ_j P_j  (same bins)
/// ```
/// With R a multiple of 60 every band holds R/60 bins, so H does not depend on the record
/// length, and orders do not depend on fs.
pub fn entropy_and_centroid(o: &OrderSpectrum) -> (f64, f64) {
    const BANDS: usize = 600;
    let rev = o.revolutions.max(1);
    let mut bands = [0.0f64; BANDS];
    let (mut total, mut moment) = (0.0, 0.0);
    for j in 1..o.phasors.len() {
        let b = (120 * j + rev) / (2 * rev); // round(60 j / R), ties up
        if b > BANDS {
            break;
        }
        if b == 0 {
            continue;
        }
        let p = o.power(j);
        bands[b - 1] += p;
        total += p;
        moment += o.order(j) * p;
    }
    if !(total.is_finite() && total > 0.0) {
        return (0.0, 0.0);
    }
    let h: f64 = bands
        .iter()
        .filter(|&&p| p > 0.0)
        .map(|&p| {
            let q = p / total;
            -q * q.ln()
        })
        .sum();
    (h / (BANDS as f64).ln(), moment / total)
}
