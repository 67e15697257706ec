//! The feature vector: values in table order, with the speed and motion they came from.

use super::{Feature, FEATURES, FEATURE_SET_VERSION};
use crate::signal::{MotionForm, MotionReport, RotorSpeed};
use std::fmt;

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
    pub(super) values: Vec<f64>,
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
