//! The looseness feature vector: named, ordered and versioned.
//!
//! ```text
//! Signal ─resolve y, z, speed→ AngleDomain (R whole revs × M samples/rev, after the transient cut)
//!        ─order spectra (y, z)→ amplitudes, ratios, entropy, centroid, 1X ellipse
//!        ─denoise (λ = 20 × median bin power)→ truncation, orbit shape, Poincaré section
//!        ─classify_motion→ motion form, 0–1 test K
//! ```
//!
//! # Definitions
//! `y` is the vertical channel (the one a loose pedestal truncates), `z` the horizontal one.
//! All waveform statistics are over the R analysed revolutions of the constant-angle
//! resampled `y` (uniform in time at constant speed). Orders are multiples of the rotor
//! speed X. `A(q)` is the single-sided amplitude of `y` at order q from the order
//! spectrum; `k·X/n` lines fall on bins when n divides R (R is a multiple of 60 whenever
//! ≥ 60 revolutions are available, see [`crate::signal::order`]).
//!
//! Each feature's formula is in [`FEATURES`] (also printed by `rotordx features --help`).
//!
//! **Truncation index.** No standard exists; rotordx defines
//! ```text
//! α  = (max + min − 2ȳ)/(max − min)                 midrange above the mean, per p-p
//! β  = fraction of samples with y ≤ min + ε·(max − min),  ε = 0.05
//! β₀ = arccos(1 − 2ε)/π = 0.143566                   β of a pure sine
//! β' = (β − β₀)/(1 − β₀)
//! TI = (α + β')/2
//! ```
//! on the denoised y. A sine gives TI = 0; clipping the troughs raises α (the mean moves
//! up relative to the midrange) and β (the waveform dwells at its floor): a sine clipped
//! at −A/2 gives α = 1 − 2(½ + (√3 − π/3)/(2π))/1.5 = 0.18800, β = ½ − asin(0.425)/π =
//! 0.36027, TI = 0.22051; a sine clipped at 0 (the lower half removed) gives α = 1 − 2/π =
//! 0.36338, β = ½ + asin(0.05)/π = 0.51592, TI = 0.39908. Clipping the peaks instead gives
//! TI < 0.
//!
//! **Absent features.** Orbit features need z; for a y-only signal they are absent (NaN in
//! [`FeatureVector::values`], `false` in [`FeatureVector::present`], `null` in JSON).

mod lines;
mod orbit;
mod waveform;

pub use lines::{line_stats, ln_gamma_q, LineStats};
pub use orbit::{ellipse, shape, Ellipse, Shape};
pub use waveform::{sine_trough_dwell, stats, truncation, Truncation, WaveformStats};

use crate::signal::{
    classify_motion, estimate_speed, AngleDomain, MotionConfig, MotionForm, MotionReport,
    OrderSpectrum, PoincareSection, RotorSpeed, Signal, SignalError, SpectrumPlanner, SpeedSearch,
    SpeedSource,
};
use serde::de::{MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// Version of the feature set: bumped whenever a feature is added, removed, reordered or
/// redefined. Classifier artifacts record it and refuse a mismatch.
pub const FEATURE_SET_VERSION: u32 = 5;

/// Errors of the feature stage.
#[derive(Debug, thiserror::Error)]
pub enum FeatureError {
    /// A configuration value violates its constraint.
    #[error("features.{key} {constraint}")]
    InvalidConfig {
        /// Key, e.g. `transient_s`.
        key: &'static str,
        /// Constraint and value.
        constraint: String,
    },
    /// A named channel is not in the signal.
    #[error("no channel `{name}` in the signal (channels: {available})")]
    MissingChannel {
        /// Requested name.
        name: String,
        /// Comma-separated channel names.
        available: String,
    },
    /// The signal stage failed (resampling, speed estimation, section).
    #[error(transparent)]
    Signal(#[from] SignalError),
    /// A serialised feature vector does not match this feature set.
    #[error("feature vector mismatch: {0}")]
    Mismatch(String),
}

impl FeatureError {
    /// Every feature error is caused by the signal or configuration given.
    pub fn is_input(&self) -> bool {
        true
    }
}

/// One entry of the feature list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct FeatureDef {
    /// The feature.
    #[serde(skip)]
    pub feature: Feature,
    /// snake_case name, with the unit suffix when it has one.
    pub name: &'static str,
    /// Unit (`m`, `rad`, `m²`, `` for dimensionless).
    pub unit: &'static str,
    /// One-line definition with the formula.
    pub definition: &'static str,
}

macro_rules! feature_set {
    ($( $variant:ident => $name:literal, $unit:literal, $def:literal; )*) => {
        /// The features, in vector order.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Feature { $( #[doc = $def] $variant, )* }

        /// Every feature in vector order with its name, unit and definition.
        pub const FEATURES: &[FeatureDef] = &[
            $( FeatureDef { feature: Feature::$variant, name: $name, unit: $unit, definition: $def }, )*
        ];
    };
}

feature_set! {
    PeakToPeak => "pp_m", "m", "peak-to-peak of y: max(y) − min(y)";
    Rms => "rms_m", "m", "RMS of the dynamic part: σ = √mean((y − ȳ)²)";
    MeanOffset => "mean_offset_rel", "", "mean relative to p-p: ȳ / pp (y's zero is the probe reference; a loose pedestal lifts the mean)";
    Amp1x => "amp_1x_m", "m", "1X amplitude A(1) of y from the order spectrum";
    Phase1x => "phase_1x_rad", "rad", "1X phase φ in y ≈ A(1) cos(θ + φ), θ the shaft angle from the keyphasor (or t = 0), in (−π, π]";
    Ratio2x => "ratio_2x", "", "A(2)/A(1)";
    Ratio3x => "ratio_3x", "", "A(3)/A(1)";
    Ratio4x => "ratio_4x", "", "A(4)/A(1)";
    Sub2 => "sub_ratio_2", "", "√Σ A(k/2)² / A(1) over k/2 < 5 with gcd(k,2) = 1 (X/2, 3X/2, …)";
    Sub3 => "sub_ratio_3", "", "√Σ A(k/3)² / A(1) over k/3 < 5 with gcd(k,3) = 1";
    Sub4 => "sub_ratio_4", "", "√Σ A(k/4)² / A(1) over k/4 < 5 with gcd(k,4) = 1";
    Sub5 => "sub_ratio_5", "", "√Σ A(k/5)² / A(1) over k/5 < 5 with gcd(k,5) = 1";
    Sub6 => "sub_ratio_6", "", "√Σ A(k/6)² / A(1) over k/6 < 5 with gcd(k,6) = 1";
    DominantSub => "dominant_sub_order", "", "n ∈ 2..6 with the largest sub_ratio_n if that ratio ≥ 0.05, else 1";
    TruncAsymmetry => "trunc_asymmetry", "", "α = (max + min − 2ȳ)/(max − min) of the denoised y";
    TruncDwell => "trunc_dwell", "", "β' = (β − β₀)/(1 − β₀), β = fraction of samples within 0.05·pp of min, β₀ = 0.143566 (sine)";
    TruncationIndex => "truncation_index", "", "TI = (α + β')/2: 0 for a sine, > 0 when the troughs are truncated";
    Kurtosis => "kurtosis_excess", "", "excess kurtosis E[(y−ȳ)⁴]/σ⁴ − 3 (0 for Gaussian, −1.5 for a sine)";
    Skewness => "skewness", "", "E[(y−ȳ)³]/σ³";
    Crest => "crest_factor", "", "max|y − ȳ| / σ (√2 for a sine)";
    ShapeFactor => "shape_factor", "", "σ / mean|y − ȳ| (π/(2√2) for a sine)";
    Impulse => "impulse_factor", "", "max|y − ȳ| / mean|y − ȳ| (π/2 for a sine)";
    SpectralEntropy => "spectral_entropy", "", "−Σ p_b ln p_b / ln 600, p_b the power share of y in 600 bands of 1/60 order centred on b/60, b = 1..600 (0–10X)";
    SpectralCentroid => "spectral_centroid_order", "", "Σ q P(q) / Σ P(q) of y over orders 0 < q ≤ 10";
    MotionCode => "motion_form_code", "", "motion form: n for P-n, 13 for QP, 14 for chaos";
    ZeroOneK => "zero_one_k", "", "0–1 test K (Gottwald–Melbourne) of the strobed y when no period ≤ 12 fits (≈0 QP, ≈1 chaos); 0 for P-n";
    H2xOverRms => "h2x_over_rms", "", "A(2)/σ: the 2X amplitude over the RMS (the public looseness rule flags > 0.3)";
    H3xOverRms => "h3x_over_rms", "", "A(3)/σ: the 3X amplitude over the RMS";
    NlScore => "nl_score", "", "−log₁₀ p of the line test on y: T = Σ_L P(q)/P₀ ~ Gamma(|L|, 1) on a linear machine (L = k/n ≠ 1, n ≤ 6, q ≤ 6; P₀ the floor between lines), capped at 300";
    NlRatio => "nl_ratio", "", "√Σ_L max(P(q) − P₀, 0) / (A(1)/√2): noise-corrected non-1X content of y relative to 1X";
    HarmonicRatio => "harmonic_ratio", "", "as nl_ratio over the integer harmonics 2X…6X only";
    FractionalRatio => "fractional_ratio", "", "as nl_ratio over the fractional lines k/n (n ≥ 2 in lowest terms) only";
    Family2 => "family_ratio_2", "", "as nl_ratio over the X/2 family (k/2, k odd)";
    Family3 => "family_ratio_3", "", "as nl_ratio over the X/3 family";
    Family4 => "family_ratio_4", "", "as nl_ratio over the X/4 family";
    Family5 => "family_ratio_5", "", "as nl_ratio over the X/5 family";
    Family6 => "family_ratio_6", "", "as nl_ratio over the X/6 family";
    Ratio5x => "ratio_5x", "", "A(5)/A(1)";
    Ratio6x => "ratio_6x", "", "A(6)/A(1)";
    Phase2Cos => "phase2_cos", "", "cos Δ₂, Δ₂ = arg c(2) − 2 arg c(1) (origin-free; 0 when 2X is within 6 dB of the floor)";
    Phase2Sin => "phase2_sin", "", "sin Δ₂";
    Phase3Cos => "phase3_cos", "", "cos Δ₃, Δ₃ = arg c(3) − 3 arg c(1)";
    Phase3Sin => "phase3_sin", "", "sin Δ₃";
    CleanSkewness => "clean_skewness", "", "skewness E[(y−ȳ)³]/σ³ of the denoised y (noise pulls the raw one towards 0)";
    CleanKurtosis => "clean_kurtosis", "", "excess kurtosis of the denoised y";
    NlFracScore => "nl_frac_score", "", "−log₁₀ p of the line test on y over the fractional lines k/n (n ≥ 2) only: no synchronous force or probe runout makes them";
    NlUpperScore => "nl_upper_score", "", "−log₁₀ p of the line test on y over the upper harmonics 3X…6X only: a 2X force or 1X/2X runout on a linear rotor makes none";
    UpperFlatness => "upper_flatness", "", "mean noise-corrected power per harmonic of y over 7X…12X / over 3X…6X: ≳ 0.3 is the flat comb of a once-per-revolution probe glitch (nl_upper_score is then 0), a support nonlinearity falls off";
    LineSnrDb => "line_snr_db", "", "10 log₁₀(P(1)/P₀): the record's 1X signal-to-floor ratio (report only; not a looseness sign)";
    OrbitSemiMajor => "orbit_semi_major_m", "m", "1X ellipse semi-major axis |F| + |B| from forward/backward phasors of y + jz";
    OrbitSemiMinor => "orbit_semi_minor_m", "m", "1X ellipse semi-minor axis ||F| − |B||";
    OrbitEllipticity => "orbit_ellipticity", "", "1X ellipse b/a ∈ [0, 1] (1 circle, 0 line)";
    OrbitInclination => "orbit_inclination_rad", "rad", "1X major-axis angle (arg F + arg B)/2 from +y towards +z, in [0, π)";
    OrbitPrecession => "orbit_precession", "", "sign(|F| − |B|): +1 forward, −1 backward, 0 line";
    OrbitArea => "orbit_area_m2", "m²", "signed orbit area per revolution ½∮(y dz − z dy) (πab for an ellipse, > 0 forward)";
    OrbitPcaAspect => "orbit_pca_aspect", "", "√(λ_min/λ_max) of the (y, z) covariance";
    OrbitLoops => "orbit_inner_loops", "", "sign changes of y·ż − z·ẏ (±5 % hysteresis) per revolution / 2";
    OrbitFigure8 => "orbit_figure8", "", "1 − |∮ h| / ∮ |h|, h = y·ż − z·ẏ: 0 convex orbit, 1 figure '8'";
    NlScoreZ => "nl_score_z", "", "nl_score of z";
    NlRatioZ => "nl_ratio_z", "", "nl_ratio of z";
    FractionalRatioZ => "fractional_ratio_z", "", "fractional_ratio of z";
    TruncationIndexZ => "truncation_index_z", "", "truncation index TI of the denoised z";
    YzDistortionDb => "yz_distortion_db", "", "20 log₁₀((nl_ratio + 10⁻³)/(nl_ratio_z + 10⁻³)): vertical looseness distorts y more than z";
    YzOneXRatio => "yz_1x_ratio", "", "A_y(1)/A_z(1): 1X amplitude ratio of the two probes";
    NlFracScoreZ => "nl_frac_score_z", "", "nl_frac_score of z";
    NlUpperScoreZ => "nl_upper_score_z", "", "nl_upper_score of z";
}

impl Feature {
    /// Position in the vector.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The feature's name.
    pub fn name(self) -> &'static str {
        FEATURES[self as usize].name
    }

    /// The feature's definition.
    pub fn def(self) -> &'static FeatureDef {
        &FEATURES[self as usize]
    }

    /// Whether the feature needs the z channel (orbit descriptors).
    pub fn requires_z(self) -> bool {
        self >= Feature::OrbitSemiMajor
    }

    /// Whether the feature depends on the vibration's absolute size, the probe's zero or
    /// the angle origin rather than on the waveform's shape. Such features stay in the
    /// report but are no model input: amplitude depends on unbalance and foundation, the
    /// DC level on the probe gap, the 1X phase on the keyphasor position — not on
    /// looseness — and a model that learns them does not carry over to another machine.
    pub fn is_scale_dependent(self) -> bool {
        matches!(
            self,
            Feature::PeakToPeak
                | Feature::Rms
                | Feature::MeanOffset
                | Feature::Amp1x
                | Feature::Phase1x
                | Feature::OrbitSemiMajor
                | Feature::OrbitSemiMinor
                | Feature::OrbitArea
                | Feature::LineSnrDb
        )
    }

    /// The names of the model-input features: every feature that is not
    /// [scale-dependent](Self::is_scale_dependent), in vector order.
    pub fn model_inputs() -> Vec<String> {
        FEATURES
            .iter()
            .filter(|d| !d.feature.is_scale_dependent())
            .map(|d| d.name.to_string())
            .collect()
    }

    /// The feature called `name`.
    pub fn from_name(name: &str) -> Option<Feature> {
        FEATURES.iter().find(|d| d.name == name).map(|d| d.feature)
    }
}

/// The feature list with definitions, for `rotordx features --help`.
pub fn definitions() -> &'static [FeatureDef] {
    FEATURES
}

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

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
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
        })
    }

    /// The configuration.
    pub fn config(&self) -> &FeatureConfig {
        &self.cfg
    }

    fn channels(&self, signal: &Signal) -> Result<(usize, Option<usize>), FeatureError> {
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
        let y = match &self.cfg.y_channel {
            Some(n) => find(n)?,
            None => chans.iter().position(|c| c.name == "y").unwrap_or(0),
        };
        let z = if !self.cfg.use_z {
            None
        } else if let Some(n) = &self.cfg.z_channel {
            Some(find(n)?)
        } else if let Some(i) = chans.iter().position(|c| c.name == "z") {
            Some(i)
        } else if chans.len() == 2 {
            Some(1 - y.min(1))
        } else {
            None
        };
        Ok((y, z.filter(|&z| z != y)))
    }

    /// Resample, analyse and classify (everything but the feature arithmetic).
    pub fn analyse(&mut self, signal: &Signal) -> Result<Analysis, FeatureError> {
        self.run(signal)?;
        Ok(self.work.clone())
    }

    /// Extract the feature vector of `signal` (no large allocation once the extractor is
    /// warm: all buffers of the previous call are reused).
    pub fn extract(&mut self, signal: &Signal) -> Result<FeatureVector, FeatureError> {
        self.run(signal)?;
        Ok(self.features_of(&self.work))
    }

    /// Fill `self.work`.
    fn run(&mut self, signal: &Signal) -> Result<(), FeatureError> {
        let (yi, zi) = self.channels(signal)?;
        let speed = if let Some(hz) = self.cfg.speed_hz {
            RotorSpeed::given_hz(hz)
        } else if let Some(s) = signal.speed() {
            *s
        } else {
            let mut xs: Vec<&[f64]> = vec![&signal.channels()[yi].samples_m];
            if let Some(z) = zi {
                xs.push(&signal.channels()[z].samples_m);
            }
            let est = estimate_speed(
                &mut self.planner,
                &xs,
                signal.fs_hz(),
                &self.cfg.speed_search,
            )?;
            RotorSpeed {
                speed_hz: est.speed_hz,
                angle_origin_s: 0.0,
                source: SpeedSource::Estimated {
                    confidence: est.confidence,
                },
            }
        };
        let idx: Vec<usize> = std::iter::once(yi).chain(zi).collect();
        let w = &mut self.work;
        w.angle
            .resample_from(signal, &idx, &speed, self.cfg.transient_s)?;
        let need = 1 + self.cfg.motion.min_pairs;
        if w.angle.revolutions < need {
            return Err(SignalError::TooShort(format!(
                "{} whole revolutions after the transient cut; features need ≥ {need} (≥ 60 recommended)",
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
        let cst = stats(&a.clean_y);
        v[F::CleanSkewness as usize] = cst.skewness;
        v[F::CleanKurtosis as usize] = cst.kurtosis_excess;
        v[F::LineSnrDb as usize] = ly.one_x_db;
        v[F::NlFracScore as usize] = ly.fractional_neg_log10_p;
        v[F::NlUpperScore as usize] = ly.upper_harmonic_neg_log10_p;
        v[F::UpperFlatness as usize] = ly.upper_flatness;

        let tr = truncation(&a.clean_y, self.cfg.trough_band);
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
            let s = shape(&a.clean_y, cz, a.angle.revolutions);
            v[F::OrbitArea as usize] = s.area;
            v[F::OrbitPcaAspect as usize] = s.pca_aspect;
            v[F::OrbitLoops as usize] = s.loops;
            v[F::OrbitFigure8 as usize] = s.figure8;
            let lz = line_stats(oz, Some(a.speed.speed_hz));
            v[F::NlScoreZ as usize] = lz.neg_log10_p;
            v[F::NlRatioZ as usize] = lz.nonlinear_ratio;
            v[F::FractionalRatioZ as usize] = lz.fractional_ratio;
            v[F::TruncationIndexZ as usize] = truncation(cz, self.cfg.trough_band).index;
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

/// A named, ordered, versioned feature vector.
///
/// `values()[i]` is feature `FEATURES[i]`; absent features (orbit features without z) are
/// NaN there and `false` in [`present`](Self::present). JSON (serde) form:
/// ```text
/// { "feature_set_version": 1, "speed": {...}, "motion": {...}, "revolutions": R,
///   "samples_per_rev": M, "y_channel": "y", "z_channel": "z" | null,
///   "features": { "pp_m": 1.2e-5, ..., "orbit_figure8": null } }     (in vector order)
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureVector {
    values: Vec<f64>,
    /// Speed used and its source.
    pub speed: RotorSpeed,
    /// Motion classification details.
    pub motion: MotionReport,
    /// R, whole revolutions analysed.
    pub revolutions: usize,
    /// M, samples per revolution after resampling.
    pub samples_per_rev: usize,
    /// y channel name.
    pub y_channel: String,
    /// z channel name, if used.
    pub z_channel: Option<String>,
}

impl FeatureVector {
    /// [`FEATURE_SET_VERSION`].
    pub fn version(&self) -> u32 {
        FEATURE_SET_VERSION
    }

    /// Values in [`FEATURES`] order; NaN where absent.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Presence mask in [`FEATURES`] order.
    pub fn present(&self) -> Vec<bool> {
        self.values.iter().map(|v| !v.is_nan()).collect()
    }

    /// The value of a feature, `None` if absent.
    pub fn get(&self, f: Feature) -> Option<f64> {
        let v = self.values[f as usize];
        (!v.is_nan()).then_some(v)
    }

    /// The value of the feature called `name`: `None` for an unknown name, `Some(None)` if
    /// absent.
    pub fn by_name(&self, name: &str) -> Option<Option<f64>> {
        Feature::from_name(name).map(|f| self.get(f))
    }

    /// (name, value) pairs in order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, Option<f64>)> + '_ {
        FEATURES
            .iter()
            .zip(&self.values)
            .map(|(d, v)| (d.name, (!v.is_nan()).then_some(*v)))
    }

    /// The motion form.
    pub fn motion_form(&self) -> MotionForm {
        self.motion.form
    }
}

impl fmt::Display for FeatureVector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "feature set v{}: speed {:.4} Hz ({:.1} rev/min, {}), {} revolutions × {} samples/rev",
            FEATURE_SET_VERSION,
            self.speed.speed_hz,
            self.speed.rpm(),
            self.speed.source,
            self.revolutions,
            self.samples_per_rev
        )?;
        writeln!(
            f,
            "channels: y = {}, z = {}",
            self.y_channel,
            self.z_channel.as_deref().unwrap_or("(none)")
        )?;
        writeln!(f, "motion form: {}", self.motion.form)?;
        for (d, v) in FEATURES.iter().zip(&self.values) {
            if v.is_nan() {
                writeln!(f, "{:<26} {:>14}  (no z channel)", d.name, "absent")?;
            } else {
                writeln!(f, "{:<26} {:>14.6e}  {}", d.name, v, d.unit)?;
            }
        }
        Ok(())
    }
}

/// The features as an ordered JSON object.
struct OrderedFeatures(Vec<(String, Option<f64>)>);

impl Serialize for OrderedFeatures {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for OrderedFeatures {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = OrderedFeatures;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an object of feature name → number or null")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = map.next_entry::<String, Option<f64>>()? {
                    out.push((k, v));
                }
                Ok(OrderedFeatures(out))
            }
        }
        d.deserialize_map(V)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Repr {
    feature_set_version: u32,
    speed: RotorSpeed,
    motion: MotionReport,
    revolutions: usize,
    samples_per_rev: usize,
    y_channel: String,
    z_channel: Option<String>,
    features: OrderedFeatures,
}

impl Serialize for FeatureVector {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut motion = self.motion.clone();
        if !motion.k01.is_finite() {
            motion.k01 = 0.0;
        }
        if !motion.return_ratio.is_finite() {
            motion.return_ratio = f64::MAX;
        }
        Repr {
            feature_set_version: FEATURE_SET_VERSION,
            speed: self.speed,
            motion,
            revolutions: self.revolutions,
            samples_per_rev: self.samples_per_rev,
            y_channel: self.y_channel.clone(),
            z_channel: self.z_channel.clone(),
            features: OrderedFeatures(self.iter().map(|(k, v)| (k.to_string(), v)).collect()),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for FeatureVector {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let r = Repr::deserialize(d)?;
        FeatureVector::try_from(r).map_err(serde::de::Error::custom)
    }
}

impl TryFrom<Repr> for FeatureVector {
    type Error = FeatureError;
    fn try_from(r: Repr) -> Result<Self, FeatureError> {
        if r.feature_set_version != FEATURE_SET_VERSION {
            return Err(FeatureError::Mismatch(format!(
                "feature set version {} (this build: {FEATURE_SET_VERSION})",
                r.feature_set_version
            )));
        }
        if r.features.0.len() != FEATURES.len() {
            return Err(FeatureError::Mismatch(format!(
                "{} features, expected {}",
                r.features.0.len(),
                FEATURES.len()
            )));
        }
        let mut values = Vec::with_capacity(FEATURES.len());
        for (i, ((k, v), d)) in r.features.0.iter().zip(FEATURES).enumerate() {
            if k != d.name {
                return Err(FeatureError::Mismatch(format!(
                    "feature {i} is `{k}`, expected `{}`",
                    d.name
                )));
            }
            values.push(v.unwrap_or(f64::NAN));
        }
        Ok(FeatureVector {
            values,
            speed: r.speed,
            motion: r.motion,
            revolutions: r.revolutions,
            samples_per_rev: r.samples_per_rev,
            y_channel: r.y_channel,
            z_channel: r.z_channel,
        })
    }
}
