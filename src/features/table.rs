//! The feature table: each feature's name, unit and definition, in vector order.

use serde::Serialize;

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
    Phase1x => "phase_1x_rad", "rad", "1X phase φ in y ≈ A(1) cos(θ + φ), θ the shaft angle from the keyphasor (a given speed: from t = 0; an estimated one: from the record start), in (−π, π]";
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
        Feature::model_input_features()
            .into_iter()
            .map(|f| f.name().to_string())
            .collect()
    }

    /// The features of [`Feature::model_inputs`], in vector order.
    pub fn model_input_features() -> Vec<Feature> {
        FEATURES
            .iter()
            .filter(|d| !d.feature.is_scale_dependent())
            .map(|d| d.feature)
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
