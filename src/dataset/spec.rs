//! Generation specs (`datasets/specs/*.toml`): the raw TOML mirror and its validation.

// File and option data reach this module: no panicking shortcuts (RELIABILITY.md).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use serde::{Deserialize, Serialize};

/// A sampled quantity: a fixed value, `{ uniform = [lo, hi] }` or `{ log_uniform = [lo, hi] }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged, deny_unknown_fields)]
pub enum Dist {
    /// Always this value.
    Fixed(f64),
    /// Uniform on [lo, hi).
    Uniform {
        /// [lo, hi].
        uniform: [f64; 2],
    },
    /// Log-uniform on [lo, hi), 0 < lo.
    LogUniform {
        /// [lo, hi].
        log_uniform: [f64; 2],
    },
}

impl Dist {
    /// Draw a value.
    pub fn sample(&self, rng: &mut crate::rng::Rng) -> f64 {
        match *self {
            Dist::Fixed(v) => v,
            Dist::Uniform { uniform: [a, b] } => rng.range(a, b),
            Dist::LogUniform {
                log_uniform: [a, b],
            } => rng.log_range(a, b),
        }
    }

    /// Smallest and largest possible values.
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            Dist::Fixed(v) => (v, v),
            Dist::Uniform { uniform: [a, b] }
            | Dist::LogUniform {
                log_uniform: [a, b],
            } => (a, b),
        }
    }

    pub(crate) fn check(&self, key: &str, lo: f64, hi: f64) -> Result<(), String> {
        let (a, b) = self.bounds();
        if !(a.is_finite() && b.is_finite()) || a > b {
            return Err(format!(
                "{key} must have finite bounds lo ≤ hi, got [{a}, {b}]"
            ));
        }
        if a < lo || b > hi {
            return Err(format!("{key} must lie in [{lo}, {hi}], got [{a}, {b}]"));
        }
        if matches!(self, Dist::LogUniform { .. }) && a <= 0.0 {
            return Err(format!("{key} log_uniform needs lo > 0, got {a}"));
        }
        Ok(())
    }
}

/// Which rotor(s) the dataset varies: one `preset` or `model`, or a list of families.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorSource {
    /// Preset name.
    #[serde(default)]
    pub preset: Option<String>,
    /// Rotor file path (relative to the spec file).
    #[serde(default)]
    pub model: Option<String>,
    /// Rotor families (`[[rotor.family]]`), drawn per machine with their weights; empty =
    /// the single `preset`/`model` (written only when given, so old specs keep their bytes).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub family: Vec<FamilySpec>,
}

/// One rotor family of a multi-family spec.
///
/// A machine (group) picks family k with probability `weight_k / Σ weight`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamilySpec {
    /// Preset name (exactly one of `preset` and `model`); also the family label.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// Rotor file path relative to the spec; the label is the file stem.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// Relative weight (> 0).
    pub weight: f64,
    /// k_b of the loose pedestal for this family (N/m), replacing `fault.kb_n_m`: a stiff
    /// plinth and a steel frame do not share one range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kb_n_m: Option<Dist>,
    /// Gravity along −y (m/s²) for this family, replacing the rotor file's (0 = off). The
    /// weight preloads the pedestals into the stiff (y < 0) side of the loose link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_m_s2: Option<f64>,
}

impl FamilySpec {
    /// The family label written to `labels.csv`: the preset name or the model file stem.
    pub fn label(&self) -> String {
        match (&self.preset, &self.model) {
            (Some(p), _) => p.clone(),
            (None, Some(m)) => std::path::Path::new(m)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| m.clone()),
            (None, None) => String::new(),
        }
    }
}

impl RotorSource {
    /// The family label of a single-rotor source (preset name or model file stem).
    pub fn single_label(&self) -> String {
        FamilySpec {
            preset: self.preset.clone(),
            model: self.model.clone(),
            weight: 1.0,
            kb_n_m: None,
            gravity_m_s2: None,
        }
        .label()
    }
}

/// Relative weights of the severity classes when sampling k_b1/k_b.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeverityWeights {
    /// k_b1/k_b ≥ 0.5 (half of these exactly 1).
    pub tight: f64,
    /// [0.05, 0.5).
    pub slight: f64,
    /// [0.01, 0.05).
    pub moderate: f64,
    /// [ratio_min, 0.01).
    pub severe: f64,
}

/// Fault parameter distributions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// Class weights for k_b1/k_b (log-uniform within each class).
    pub severity_weights: SeverityWeights,
    /// Smallest k_b1/k_b (severe class lower bound).
    pub kb1_ratio_min: f64,
    /// k_b (N/m).
    pub kb_n_m: Dist,
    /// δ1 (m).
    pub delta1_m: Dist,
    /// c_bl (N·s/m).
    pub cbl_ns_m: Dist,
}

/// Operating conditions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperationSpec {
    /// Speed (rev/min).
    pub rpm: Dist,
    /// Unbalance magnitude relative to the rotor file's.
    pub unbalance_scale: Dist,
    /// Unbalance phase (rad).
    pub unbalance_phase_rad: Dist,
    /// Which disc carries the unbalance (default `file`: the rotor file's unbalances).
    #[serde(default, skip_serializing_if = "UnbalanceLocation::is_file")]
    pub unbalance_location: UnbalanceLocation,
}

/// Axial location of the unbalance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UnbalanceLocation {
    /// The rotor file's unbalances, as written.
    #[default]
    File,
    /// Per signal, the file's total m·r (times `unbalance_scale`) sits on one disc drawn
    /// uniformly among the rotor's discs, at the first unbalance's phase.
    Disc,
}

impl UnbalanceLocation {
    /// True for the default.
    pub fn is_file(&self) -> bool {
        *self == Self::File
    }
}

/// Machine-to-machine variation: each a ± relative half-range, uniform.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariationSpec {
    /// Disc masses and inertias.
    pub disc_mass: f64,
    /// Bearing stiffness coefficients.
    pub bearing_stiffness: f64,
    /// Bearing damping coefficients.
    pub bearing_damping: f64,
    /// Pedestal masses.
    pub pedestal_mass: f64,
    /// Runs (fault states) per simulated machine: they share a `group`.
    pub runs_per_machine: usize,
    /// Per-item independent variation on top of the common factors above
    /// (`[variation.each]`); absent = none (today's behaviour and bytes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub each: Option<EachVariation>,
    /// Baseline pairs: the runs of a machine share their operation and measurement draws
    /// (k_b, δ1, c_bl, speed, unbalance, SNR, gains, runout) and only k_b1 differs; the
    /// first run of each machine is healthy (k_b1 = k_b), the record a condition monitor
    /// keeps as its baseline. Default false (independent runs, today's bytes).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub baseline_pairs: bool,
    /// Service drift between a machine's baseline run and its later runs
    /// (`[variation.pair_drift]`, with `baseline_pairs` only); absent = none (the runs share
    /// every operation and measurement draw, today's bytes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pair_drift: Option<PairDrift>,
}

/// What ordinary service changes between two records of a healthy machine: each later run
/// of a baseline-pair machine draws its own factors (uniform, ± half-ranges) on the values
/// it shares with the baseline run:
///
/// ```text
/// m·r  → m·r · (1 + U(±unbalance_scale)),   φ_u → φ_u + U(±unbalance_phase_deg)
/// n    → n · (1 + U(±rpm))                  (speed, rev/min)
/// k_b  → k_b,j · (1 + U(±bearing_stiffness)) (every bearing coefficient, one factor: temperature)
/// g_c  → g_c · (1 + U(±gain))               (each probe's gain)
/// ```
/// and, with probability `confounders_redraw`, its own machine-level confounders (2X force,
/// bow, slow roll, glitch: a misalignment that comes or goes). The noise is new in every run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairDrift {
    /// Relative half-range of the unbalance magnitude change.
    #[serde(default)]
    pub unbalance_scale: f64,
    /// Half-range of the unbalance phase change (degrees).
    #[serde(default)]
    pub unbalance_phase_deg: f64,
    /// Relative half-range of the speed change.
    #[serde(default)]
    pub rpm: f64,
    /// Relative half-range of the bearing stiffness change (all coefficients, one factor).
    #[serde(default)]
    pub bearing_stiffness: f64,
    /// Relative half-range of each probe's gain change.
    #[serde(default)]
    pub gain: f64,
    /// Probability that a later run draws its own machine-level confounders.
    #[serde(default)]
    pub confounders_redraw: f64,
}

/// Per-item machine variation: every value a ± relative half-range, one uniform draw per
/// item (and per coefficient), multiplied on the common factor of `[variation]`:
///
/// ```text
/// m_disc,i = m_file,i · f_disc · (1 + U(±disc_mass)),   I_i likewise · (1 + U(±disc_inertia))
/// k_yy,j  = k_file · f_k · (1 + U(±bearing_stiffness)),  k_zz,j with its own draw; c alike
/// ```
/// Missing keys are 0 (no variation).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EachVariation {
    /// Each disc's mass (its inertias follow).
    #[serde(default)]
    pub disc_mass: f64,
    /// Each disc's I_p and I_d (one draw per disc: radius of gyration), on top of the mass.
    #[serde(default)]
    pub disc_inertia: f64,
    /// Each shaft segment's outer and inner diameter.
    #[serde(default)]
    pub shaft_diameter: f64,
    /// Each bearing's k_yy and k_zz, drawn separately (k_yz, k_zy keep the common factor).
    #[serde(default)]
    pub bearing_stiffness: f64,
    /// Each bearing's c_yy and c_zz, drawn separately.
    #[serde(default)]
    pub bearing_damping: f64,
    /// Each pedestal's mass.
    #[serde(default)]
    pub pedestal_mass: f64,
    /// Each pedestal's foundation stiffness, y and z drawn separately; the loose pedestal's
    /// vertical k_b is the fault parameter (`fault.kb_n_m`) and is not varied here.
    #[serde(default)]
    pub foundation_stiffness: f64,
}

/// Measurement realism.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementSpec {
    /// Sampling rate (Hz).
    pub fs_hz: f64,
    /// Record length (s).
    pub record_s: f64,
    /// Revolutions simulated and discarded before the record.
    pub settle_revs: f64,
    /// Integration steps per revolution.
    pub steps_per_rev: usize,
    /// Additive white noise SNR (dB, relative to the signal's AC RMS).
    pub snr_db: Dist,
    /// Sensor gain error: ± relative half-range.
    pub gain_error: f64,
    /// DC bias: ± half-range (µm).
    pub dc_bias_um: f64,
    /// Slow runout: amplitude up to this (µm), at 0.1–1 Hz.
    pub runout_um: f64,
    /// Fraction of signals with the vertical channel only.
    pub y_only_fraction: f64,
    /// Simulation path: `full` (default: the modal map, or the reference path where it is
    /// unavailable) or `reduced` ([`crate::dynamics::Solver::Reduced`], opt-in). Left out of
    /// the serialised spec when `full`, so existing specs keep their bytes.
    #[serde(default, skip_serializing_if = "SpecSolver::is_full")]
    pub solver: SpecSolver,
}

/// The simulation path of a generation spec (`measurement.solver`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SpecSolver {
    /// The full modal map ([`crate::dynamics::Solver::Auto`]).
    #[default]
    Full,
    /// The reduced basis ([`crate::dynamics::Solver::Reduced`]).
    Reduced,
}

impl SpecSolver {
    /// True for the default.
    pub fn is_full(&self) -> bool {
        *self == Self::Full
    }

    /// The dynamics solver it selects.
    pub fn solver(self) -> crate::dynamics::Solver {
        match self {
            Self::Full => crate::dynamics::Solver::Auto,
            Self::Reduced => crate::dynamics::Solver::Reduced,
        }
    }
}

/// A generation spec file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenerationSpec {
    /// Must be 1.
    pub schema_version: u32,
    /// Dataset name.
    pub name: String,
    /// Number of signals.
    pub signals: usize,
    /// Master seed.
    pub seed: u64,
    /// Base rotor.
    pub rotor: RotorSource,
    /// Fault distributions.
    pub fault: FaultSpec,
    /// Operating conditions.
    pub operation: OperationSpec,
    /// Machine variation.
    pub variation: VariationSpec,
    /// Measurement realism.
    pub measurement: MeasurementSpec,
    /// Confounders (2X, bow, probe runout, wander, coloured noise, …); all off by default,
    /// and then not written back (old specs keep their bytes).
    #[serde(default, skip_serializing_if = "super::ConfounderSpec::is_off")]
    pub confounders: super::ConfounderSpec,
}

/// A [`GenerationSpec`] that passed [`GenerationSpec::validate`]: what [`crate::dataset::generate`]
/// takes. It reads as the spec (`Deref`); to change a field, take the spec out
/// ([`ValidGenerationSpec::into_inner`]) and validate it again.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct ValidGenerationSpec(GenerationSpec);

impl std::ops::Deref for ValidGenerationSpec {
    type Target = GenerationSpec;
    fn deref(&self) -> &GenerationSpec {
        &self.0
    }
}

impl ValidGenerationSpec {
    /// The spec, to change and validate again.
    pub fn into_inner(self) -> GenerationSpec {
        self.0
    }
}

impl GenerationSpec {
    /// Parse TOML and check it; `origin` names the file in errors.
    pub fn from_toml_str(
        text: &str,
        origin: &str,
    ) -> Result<ValidGenerationSpec, super::DatasetError> {
        let file = |cause: crate::error::Cause| super::DatasetError::SpecFile {
            origin: origin.to_string(),
            cause,
        };
        let spec: Self = toml::from_str(text).map_err(|e| file(Box::new(e)))?;
        spec.validate().map_err(|e| file(Box::new(e)))
    }

    /// Check every constraint (messages name the key): the way to the
    /// [`ValidGenerationSpec`] that generation takes.
    pub fn validate(self) -> Result<ValidGenerationSpec, super::SpecError> {
        self.check()?;
        Ok(ValidGenerationSpec(self))
    }

    fn check(&self) -> Result<(), String> {
        if self.schema_version != 1 {
            return Err(format!(
                "schema_version must be 1, got {}",
                self.schema_version
            ));
        }
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(format!(
                "name must be ASCII letters, digits, `_` or `-`, got `{}`",
                self.name
            ));
        }
        if self.signals == 0 || self.signals > 10_000_000 {
            return Err(format!(
                "signals must be in 1..=10000000, got {}",
                self.signals
            ));
        }
        self.validate_rotor()?;
        let f = &self.fault;
        let w = f.severity_weights;
        for (k, v) in [
            ("tight", w.tight),
            ("slight", w.slight),
            ("moderate", w.moderate),
            ("severe", w.severe),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("fault.severity_weights.{k} must be ≥ 0, got {v}"));
            }
        }
        if w.tight + w.slight + w.moderate + w.severe <= 0.0 {
            return Err("fault.severity_weights must not all be 0".into());
        }
        if !(f.kb1_ratio_min > 0.0 && f.kb1_ratio_min < 0.01) {
            return Err(format!(
                "fault.kb1_ratio_min must be in (0, 0.01), got {}",
                f.kb1_ratio_min
            ));
        }
        f.kb_n_m.check("fault.kb_n_m", 1e3, 1e12)?;
        f.delta1_m.check("fault.delta1_m", 1e-9, 1e-1)?;
        f.cbl_ns_m.check("fault.cbl_ns_m", 0.0, 1e8)?;
        let o = &self.operation;
        o.rpm.check("operation.rpm", 100.0, 30_000.0)?;
        o.unbalance_scale
            .check("operation.unbalance_scale", 0.0, 100.0)?;
        o.unbalance_phase_rad
            .check("operation.unbalance_phase_rad", -10.0, 10.0)?;
        let v = &self.variation;
        for (k, x) in [
            ("variation.disc_mass", v.disc_mass),
            ("variation.bearing_stiffness", v.bearing_stiffness),
            ("variation.bearing_damping", v.bearing_damping),
            ("variation.pedestal_mass", v.pedestal_mass),
        ] {
            if !(x.is_finite() && (0.0..0.9).contains(&x)) {
                return Err(format!("{k} must be in [0, 0.9), got {x}"));
            }
        }
        if v.runs_per_machine == 0 {
            return Err("variation.runs_per_machine must be ≥ 1".into());
        }
        if let Some(d) = &v.pair_drift {
            if !v.baseline_pairs {
                return Err("variation.pair_drift needs variation.baseline_pairs = true".into());
            }
            for (k, x, hi) in [
                ("unbalance_scale", d.unbalance_scale, 0.9),
                ("unbalance_phase_deg", d.unbalance_phase_deg, 180.0),
                ("rpm", d.rpm, 0.2),
                ("bearing_stiffness", d.bearing_stiffness, 0.9),
                ("gain", d.gain, 0.9),
                ("confounders_redraw", d.confounders_redraw, 1.0),
            ] {
                if !(x.is_finite() && (0.0..=hi).contains(&x)) {
                    return Err(format!(
                        "variation.pair_drift.{k} must be in [0, {hi}], got {x}"
                    ));
                }
            }
        }
        if let Some(e) = &v.each {
            for (k, x) in [
                ("disc_mass", e.disc_mass),
                ("disc_inertia", e.disc_inertia),
                ("shaft_diameter", e.shaft_diameter),
                ("bearing_stiffness", e.bearing_stiffness),
                ("bearing_damping", e.bearing_damping),
                ("pedestal_mass", e.pedestal_mass),
                ("foundation_stiffness", e.foundation_stiffness),
            ] {
                if !(x.is_finite() && (0.0..0.9).contains(&x)) {
                    return Err(format!("variation.each.{k} must be in [0, 0.9), got {x}"));
                }
            }
        }
        let m = &self.measurement;
        if !(m.fs_hz.is_finite() && m.fs_hz >= 100.0 && m.fs_hz <= 1e6) {
            return Err(format!(
                "measurement.fs_hz must be in [100, 1e6], got {}",
                m.fs_hz
            ));
        }
        let (_, rpm_hi) = o.rpm.bounds();
        if m.fs_hz < 2.5 * 10.0 * rpm_hi / 60.0 {
            return Err(format!(
                "measurement.fs_hz = {} does not resolve 10X at {rpm_hi} rev/min (needs ≥ {:.0} Hz)",
                m.fs_hz,
                2.5 * 10.0 * rpm_hi / 60.0
            ));
        }
        if !(m.record_s.is_finite() && m.record_s > 0.0 && m.record_s <= 600.0) {
            return Err(format!(
                "measurement.record_s must be in (0, 600], got {}",
                m.record_s
            ));
        }
        if !(m.settle_revs.is_finite() && (0.0..=100_000.0).contains(&m.settle_revs)) {
            return Err(format!(
                "measurement.settle_revs must be in [0, 100000], got {}",
                m.settle_revs
            ));
        }
        if !(32..=4096).contains(&m.steps_per_rev) {
            return Err(format!(
                "measurement.steps_per_rev must be in 32..=4096, got {}",
                m.steps_per_rev
            ));
        }
        // The samples are taken from the integration steps, so the slowest speed's step
        // rate bounds the sampling rate (checked here, not at the first slow signal).
        let rpm_lo = self.operation.rpm.bounds().0;
        let rate = m.steps_per_rev as f64 * rpm_lo / 60.0;
        if rpm_lo > 0.0 && m.fs_hz > rate {
            return Err(format!(
                "measurement.fs_hz {} Hz exceeds the integration rate at the slowest speed ({rpm_lo} rev/min × {} steps per revolution = {rate:.1} Hz): raise measurement.steps_per_rev to at least {} or lower fs_hz",
                m.fs_hz,
                m.steps_per_rev,
                (m.fs_hz * 60.0 / rpm_lo).ceil()
            ));
        }
        m.snr_db.check("measurement.snr_db", -20.0, 200.0)?;
        for (k, x) in [
            ("measurement.gain_error", m.gain_error),
            ("measurement.dc_bias_um", m.dc_bias_um),
            ("measurement.runout_um", m.runout_um),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(format!("{k} must be ≥ 0, got {x}"));
            }
        }
        if !(0.0..=1.0).contains(&m.y_only_fraction) {
            return Err(format!(
                "measurement.y_only_fraction must be in [0, 1], got {}",
                m.y_only_fraction
            ));
        }
        self.confounders.validate(m.fs_hz).map_err(|e| e.0)
    }

    /// `[rotor]`: exactly one of `preset`, `model` and a non-empty `[[rotor.family]]` list.
    fn validate_rotor(&self) -> Result<(), String> {
        let r = &self.rotor;
        let given = usize::from(r.preset.is_some())
            + usize::from(r.model.is_some())
            + usize::from(!r.family.is_empty());
        if given != 1 {
            return Err(
                "rotor must give exactly one of `preset`, `model` and `[[rotor.family]]`".into(),
            );
        }
        let mut labels = std::collections::BTreeSet::new();
        for (i, f) in r.family.iter().enumerate() {
            let key = format!("rotor.family[{i}]");
            if f.preset.is_some() == f.model.is_some() {
                return Err(format!(
                    "{key} must give exactly one of `preset` and `model`"
                ));
            }
            if !(f.weight.is_finite() && f.weight > 0.0) {
                return Err(format!("{key}.weight must be > 0, got {}", f.weight));
            }
            let label = f.label();
            // The label is a CSV field of labels.csv.
            if label.is_empty()
                || !label
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
            {
                return Err(format!(
                    "{key}: family label `{label}` (preset name or model file stem) must be ASCII letters, digits, `_`, `-` or `.`"
                ));
            }
            if !labels.insert(label.clone()) {
                return Err(format!("{key}: family `{label}` is listed twice"));
            }
            if let Some(kb) = &f.kb_n_m {
                kb.check(&format!("{key}.kb_n_m"), 1e3, 1e12)?;
            }
            if let Some(g) = f.gravity_m_s2 {
                if !(g.is_finite() && (0.0..=100.0).contains(&g)) {
                    return Err(format!("{key}.gravity_m_s2 must be in [0, 100], got {g}"));
                }
            }
        }
        Ok(())
    }
}
