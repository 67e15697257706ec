//! The parameters of a diagnosis ([`DiagnoseParams`], checked once into
//! [`ValidDiagnoseParams`]) and the spin sense: what a caller chooses, apart from how it is
//! used.

use super::*;

/// Options of a diagnosis.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DiagnoseParams {
    /// Vertical channel name (default: `y`, `<x>_y`, or the only channel).
    pub y: Option<String>,
    /// Horizontal channel name (optional).
    pub z: Option<String>,
    /// Speed (rev/min) if known.
    pub rpm: Option<f64>,
    /// Analyse only the last N revolutions.
    pub last_revs: Option<usize>,
    /// The rotor's spin sense relative to the channels.
    pub spin: SpinSense,
    /// Where the two probes point ([`ProbeFrame`]); `None` = vertical (`y`) and horizontal
    /// (`z`), as the training machines. The record is rotated into that frame before
    /// anything else.
    pub probe_frame: Option<ProbeFrame>,
}

/// The rotor's spin sense relative to the y (vertical) and z (horizontal) channels. The
/// training machines turn from +y towards +z.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum SpinSense {
    /// Unknown: a loose or suspect reading of a backward-whirling record (1X ellipse
    /// b/a ≥ 0.2) is also read mirrored, and withdrawn when the mirror image is tight.
    #[default]
    Auto,
    /// From +y towards +z, as the training machines: a backward 1X whirl is taken as it
    /// stands (a looseness cue).
    YToZ,
    /// From +z towards +y: z is negated before the analysis.
    ZToY,
}

/// Speeds (rev/min) a diagnosis accepts: slower machines give too few revolutions per
/// record, faster ones are beyond every rotor the model was trained on by a wide margin.
pub const RPM_RANGE: std::ops::RangeInclusive<f64> = 100.0..=30000.0;

/// Checked [`DiagnoseParams`], the only form the diagnosis functions accept (linfa's
/// `Params → check() → ValidParams` pattern): made by [`DiagnoseParams::validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidDiagnoseParams(DiagnoseParams);

impl ValidDiagnoseParams {
    /// The checked parameters.
    pub fn params(&self) -> &DiagnoseParams {
        &self.0
    }
}

impl std::ops::Deref for ValidDiagnoseParams {
    type Target = DiagnoseParams;
    fn deref(&self) -> &DiagnoseParams {
        &self.0
    }
}

impl Default for ValidDiagnoseParams {
    /// The default parameters (no speed, no window), valid by construction.
    fn default() -> Self {
        ValidDiagnoseParams(DiagnoseParams::default())
    }
}

impl DiagnoseParams {
    /// Check the parameters: `rpm` in [`RPM_RANGE`], `last_revs` ≥ 1.
    pub fn validate(self) -> Result<ValidDiagnoseParams, DiagnoseError> {
        if let Some(r) = self.rpm {
            if !(r.is_finite() && RPM_RANGE.contains(&r)) {
                return Err(DiagnoseError::Input(format!(
                    "rpm must be in {}–{} rev/min, got {r}",
                    RPM_RANGE.start(),
                    RPM_RANGE.end()
                )));
            }
        }
        if self.last_revs == Some(0) {
            return Err(DiagnoseError::Input("last_revs must be ≥ 1".into()));
        }
        Ok(ValidDiagnoseParams(self))
    }
}
