//! The modal analysis of a model as the `modal` command runs it: checked parameters, the
//! Campbell diagram and critical speeds over a speed range, and its report.

use super::{
    campbell, critical_speeds, critical_speeds_in, rpm_to_rad_s, undamped_natural_frequencies,
    Campbell, CriticalSpeed, ModalError, ReducedModal, Whirl,
};
use crate::fe::{assemble, LinkStiffness};
use crate::model::Model;
use serde::Serialize;

/// Parameters of a modal analysis (validated by [`ModalParams::validate`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ModalParams {
    /// Campbell / critical-speed range start (rev/min).
    pub rpm_lo: f64,
    /// Range end (rev/min).
    pub rpm_hi: f64,
    /// Grid step (rev/min).
    pub rpm_step: f64,
    /// Which stiffness the loose link takes.
    pub link: LinkStiffness,
    /// Full state-space eigen-decompositions, or a reduced basis (the default).
    pub method: ModalMethod,
}

/// How [`analyse`] computes the modes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum ModalMethod {
    /// Every mode from the full 2n×2n state matrix at each speed (the reference).
    Full,
    /// A [`ReducedModal`] valid to `f_max = 4 · rpm_hi / 60` (the Campbell figure's range),
    /// cut-off `factor · f_max`: the Campbell diagram lists the modes below f_max only.
    Reduced {
        /// Cut-off over f_max (≥ 1).
        factor: f64,
    },
}

/// The reduced method's default cut-off factor (tests/modal_reduced.rs: frequencies within
/// 1e-4 of the full decomposition, critical speeds within 1e-5).
pub const REDUCED_MODAL_FACTOR: f64 = 4.0;

impl Default for ModalParams {
    fn default() -> Self {
        Self {
            rpm_lo: 0.0,
            rpm_hi: 8000.0,
            rpm_step: 100.0,
            link: LinkStiffness::Tight,
            method: ModalMethod::Reduced {
                factor: REDUCED_MODAL_FACTOR,
            },
        }
    }
}

/// Checked [`ModalParams`], the form [`analyse`] accepts: made by
/// [`ModalParams::validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidModalParams(ModalParams);

impl std::ops::Deref for ValidModalParams {
    type Target = ModalParams;
    fn deref(&self) -> &ModalParams {
        &self.0
    }
}

impl Default for ValidModalParams {
    /// The default speed range and method, valid by construction (tested).
    fn default() -> Self {
        ValidModalParams(ModalParams::default())
    }
}

impl ModalParams {
    /// Check the speed range.
    pub fn validate(self) -> Result<ValidModalParams, ModalError> {
        if !(self.rpm_lo.is_finite() && self.rpm_hi.is_finite() && self.rpm_step.is_finite()) {
            return Err(ModalError::Invalid("speed range must be finite".into()));
        }
        if self.rpm_lo < 0.0 || self.rpm_hi <= self.rpm_lo || self.rpm_step <= 0.0 {
            return Err(ModalError::Param(crate::error::ParamError::new(
                "speeds",
                "the speed range",
                format!(
                    "must be LO:HI:STEP with 0 ≤ LO < HI and STEP > 0, got {}:{}:{}",
                    self.rpm_lo, self.rpm_hi, self.rpm_step
                ),
            )));
        }
        if (self.rpm_hi - self.rpm_lo) / self.rpm_step > 10_000.0 {
            return Err(ModalError::Param(crate::error::ParamError::new(
                "speeds",
                "the speed range",
                format!(
                    "gives more than 10000 speeds ({}:{}:{}); use a larger STEP",
                    self.rpm_lo, self.rpm_hi, self.rpm_step
                ),
            )));
        }
        Ok(ValidModalParams(self))
    }

    /// The speed grid (rev/min).
    pub fn grid(&self) -> Vec<f64> {
        let n = ((self.rpm_hi - self.rpm_lo) / self.rpm_step).round() as usize;
        (0..=n)
            .map(|i| (self.rpm_lo + i as f64 * self.rpm_step).min(self.rpm_hi))
            .collect()
    }
}

/// Everything `rotordx modal` reports.
#[derive(Debug, Clone, Serialize)]
pub struct ModalReport {
    /// Model name.
    pub model: String,
    /// Undamped natural frequencies at 0 rev/min (Hz), ascending.
    pub natural_frequencies_hz: Vec<f64>,
    /// Undamped 1X critical speeds (C = 0, gyroscopics kept), ascending: the classical
    /// critical-speed map, and the definition behind the paper's 4135 rev/min.
    pub critical_speeds: Vec<CriticalSpeed>,
    /// Damped 1X critical speeds (ω_d(Ω) = Ω with the full C), ascending. The bearings'
    /// large damping (c·ω ≈ k) stiffens the supports, so these lie above the undamped ones.
    pub damped_critical_speeds: Vec<CriticalSpeed>,
    /// The Campbell diagram.
    pub campbell: Campbell,
    /// With the reduced method: the Campbell diagram lists only the modes below this
    /// frequency (Hz), where the basis is valid.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub campbell_f_max_hz: Option<f64>,
}

/// Run the modal analysis of a model.
pub fn analyse(model: &Model, params: &ValidModalParams) -> Result<ModalReport, ModalError> {
    let sys = assemble(model, params.link);
    let grid = params.grid();
    let (lo, hi, step) = (params.rpm_lo, params.rpm_hi, params.rpm_step);
    let ModalMethod::Reduced { factor } = params.method else {
        return Ok(ModalReport {
            model: model.name.clone(),
            natural_frequencies_hz: undamped_natural_frequencies(&sys)?,
            critical_speeds: critical_speeds(&sys.undamped(), lo, hi, step)?,
            damped_critical_speeds: critical_speeds(&sys, lo, hi, step)?,
            campbell: campbell(&sys, &grid)?,
            campbell_f_max_hz: None,
        });
    };
    let f_max = 4.0 * hi / 60.0;
    let undamped = sys.undamped();
    let (red_u, red) = (
        ReducedModal::new(&undamped, f_max, factor)?,
        ReducedModal::new(&sys, f_max, factor)?,
    );
    let campbell = {
        use rayon::prelude::*;
        let modes: Result<Vec<_>, _> = grid
            .par_iter()
            .map(|&r| red.modes(&sys, rpm_to_rad_s(r), false))
            .collect();
        Campbell {
            rpm: grid.clone(),
            modes: modes?,
        }
    };
    Ok(ModalReport {
        model: model.name.clone(),
        natural_frequencies_hz: undamped_natural_frequencies(&sys)?,
        critical_speeds: critical_speeds_in(&undamped, Some(&red_u), lo, hi, step)?,
        damped_critical_speeds: critical_speeds_in(&sys, Some(&red), lo, hi, step)?,
        campbell,
        campbell_f_max_hz: Some(f_max),
    })
}

impl ModalReport {
    /// Plain-text table (engineering units: Hz, rev/min).
    pub fn to_table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "rotor: {}", self.model);
        if let Some(f) = self.campbell_f_max_hz {
            let _ = writeln!(
                s,
                "(reduced modal basis: modes below {f:.0} Hz; `--full` for every mode)"
            );
        }
        let _ = writeln!(s, "\nundamped natural frequencies at 0 rev/min (Hz):");
        for (i, f) in self.natural_frequencies_hz.iter().take(10).enumerate() {
            let _ = writeln!(s, "  {:>2}  {:>10.2}", i + 1, f);
        }
        for (title, list) in [
            (
                "undamped 1X critical speeds (rev/min)",
                &self.critical_speeds,
            ),
            (
                "damped 1X critical speeds (rev/min)",
                &self.damped_critical_speeds,
            ),
        ] {
            let _ = writeln!(s, "\n{title}:");
            if list.is_empty() {
                let _ = writeln!(s, "  none in range");
            }
            for c in list {
                let w = match c.whirl {
                    Whirl::Forward => "forward",
                    Whirl::Backward => "backward",
                };
                let _ = writeln!(s, "  {:>10.1}  {:<8}  ζ = {:.4}", c.rpm, w, c.damping_ratio);
            }
        }
        s
    }
}
