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

/// Which rotor the dataset varies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorSource {
    /// Preset name.
    #[serde(default)]
    pub preset: Option<String>,
    /// Rotor file path (relative to the spec file).
    #[serde(default)]
    pub model: Option<String>,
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

impl GenerationSpec {
    /// Parse TOML; `origin` names the file in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, super::DatasetError> {
        let spec: Self = toml::from_str(text)
            .map_err(|e| super::DatasetError::Spec(format!("{origin}: {e}")))?;
        spec.validate()
            .map_err(|e| super::DatasetError::Spec(format!("{origin}: {e}")))?;
        Ok(spec)
    }

    /// Check every constraint; messages name the key.
    pub fn validate(&self) -> Result<(), String> {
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
        if self.rotor.preset.is_some() == self.rotor.model.is_some() {
            return Err("rotor must give exactly one of `preset` and `model`".into());
        }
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
        self.confounders.validate(m.fs_hz)
    }
}
