//! The public looseness rule, as a baseline every learned model is compared against.
//!
//! ```text
//! n = [A_2X / RMS > t] + [A_3X / RMS > t]          (t = 0.3)
//! n = 0 ⇒ tight,   n = 1 ⇒ looseness (class `one_line_class`),   n = 2 ⇒ severe
//! ```
//! The rule cannot tell `slight` from `moderate`; by default one line maps to `moderate`.
//! An absent ratio (NaN) counts as "no line".
//!
//! # References
//! The usual field rule for mechanical looseness (2X/3X harmonics above about 30 % of the
//! overall level), e.g. ISO 13373-3 guidance and vendor vibration charts.

use super::{ClassifyError, Scaler};
use crate::features::Feature;
use serde::{Deserialize, Serialize};

/// What the rule needs: the names of the two ratio features (harmonic amplitude divided
/// by the signal RMS, same units), the threshold and the class each outcome maps to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaselineParams {
    /// Feature holding `A_2X / RMS` (default `h2x_over_rms`).
    pub h2x_feature: String,
    /// Feature holding `A_3X / RMS` (default `h3x_over_rms`).
    pub h3x_feature: String,
    /// Threshold `t` on each ratio (default 0.3).
    pub threshold: f64,
    /// Class for no line above `t` (default `tight`).
    pub no_line_class: String,
    /// Class for one line above `t` (default `moderate`).
    pub one_line_class: String,
    /// Class for both lines above `t` (default `severe`).
    pub two_lines_class: String,
}

impl Default for BaselineParams {
    fn default() -> Self {
        BaselineParams {
            h2x_feature: Feature::H2xOverRms.name().into(),
            h3x_feature: Feature::H3xOverRms.name().into(),
            threshold: 0.3,
            no_line_class: "tight".into(),
            one_line_class: "moderate".into(),
            two_lines_class: "severe".into(),
        }
    }
}

/// The rule resolved against a feature list, a label list and the scaler: it compares the
/// standardised features with the threshold carried into standardised units,
/// `t_z = (t − μ_j)/σ_j`, so it runs on the same input as every other model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaselineRule {
    /// The parameters it was built from.
    pub params: BaselineParams,
    /// Column of the 2X ratio.
    pub h2x_index: usize,
    /// Column of the 3X ratio.
    pub h3x_index: usize,
    /// Thresholds in standardised units for the 2X and 3X columns.
    pub threshold_z: [f64; 2],
    /// Label indices for 0, 1 and 2 lines.
    pub classes: [usize; 3],
    /// Number of classes.
    pub n_classes: usize,
}

impl BaselineRule {
    /// Resolve the rule. Fails naming the missing feature or class.
    pub fn new(
        params: &BaselineParams,
        feature_names: &[String],
        label_names: &[String],
        scaler: &Scaler,
    ) -> Result<Self, ClassifyError> {
        if !(params.threshold.is_finite() && params.threshold > 0.0) {
            return Err(ClassifyError::Params(format!(
                "baseline threshold must be > 0, got {}",
                params.threshold
            )));
        }
        let col = |name: &str| {
            feature_names.iter().position(|f| f == name).ok_or_else(|| {
                ClassifyError::Params(format!(
                    "the baseline rule needs feature `{name}`, which the dataset does not have"
                ))
            })
        };
        let class = |name: &str| {
            label_names.iter().position(|f| f == name).ok_or_else(|| {
                ClassifyError::Params(format!("baseline class `{name}` is not a label"))
            })
        };
        let h2x_index = col(&params.h2x_feature)?;
        let h3x_index = col(&params.h3x_feature)?;
        Ok(BaselineRule {
            params: params.clone(),
            h2x_index,
            h3x_index,
            threshold_z: [
                scaler.z(h2x_index, params.threshold),
                scaler.z(h3x_index, params.threshold),
            ],
            classes: [
                class(&params.no_line_class)?,
                class(&params.one_line_class)?,
                class(&params.two_lines_class)?,
            ],
            n_classes: label_names.len(),
        })
    }

    /// The class for one standardised row. A NaN-imputed feature sits at the training
    /// mean (z = 0), so it counts as a line only when the mean itself exceeds `t`.
    pub fn classify_row(&self, z: &[f64]) -> usize {
        let above = |j: usize, t: f64| z.get(j).is_some_and(|&v| v > t);
        let lines = usize::from(above(self.h2x_index, self.threshold_z[0]))
            + usize::from(above(self.h3x_index, self.threshold_z[1]));
        self.classes[lines]
    }
}
