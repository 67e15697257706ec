//! Calibration of a model parameter (a disc mass, the bearing stiffness) to a measured first
//! forward critical speed; the calibrated value is an output, never written back.

use super::{critical_speeds, ModalError, Whirl};
use crate::fe::{assemble, LinkStiffness};
use crate::model::{Model, RotorSpec};
use serde::Serialize;

/// What calibration adjusts.
#[derive(Debug, Clone, PartialEq)]
pub enum CalibrationTarget {
    /// The mass of disc `index` (0-based); inertias scale with it.
    DiscMass(usize),
    /// k_yy and k_zz of every bearing, scaled by a common factor.
    BearingStiffnessScale,
}

/// Result of a calibration: the adjusted value is an output, never written back to the file.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// Calibrated value (kg for a disc mass, −/factor for a stiffness scale).
    pub value: f64,
    /// First forward critical speed achieved (rev/min).
    pub achieved_rpm: f64,
    /// Bisection iterations.
    pub iterations: usize,
}

/// First forward undamped 1X critical speed of a model (tight loose-link), in `[lo, hi]` rev/min.
pub fn first_forward_critical(model: &Model, lo: f64, hi: f64) -> Result<Option<f64>, ModalError> {
    let sys = assemble(model, LinkStiffness::Tight).undamped();
    Ok(critical_speeds(&sys, lo, hi, (hi - lo) / 40.0)?
        .into_iter()
        .find(|c| c.whirl == Whirl::Forward)
        .map(|c| c.rpm))
}

/// Find the parameter value that puts the first forward critical speed at `target_rpm`
/// (bisection on a bracket of ×0.2…×5 of the current value; the critical speed decreases
/// monotonically with disc mass and increases with bearing stiffness).
pub fn calibrate(
    spec: &RotorSpec,
    target: &CalibrationTarget,
    target_rpm: f64,
) -> Result<Calibration, ModalError> {
    let apply = |v: f64| -> Result<Model, ModalError> {
        let mut s = spec.clone();
        match target {
            CalibrationTarget::DiscMass(i) => {
                let d = s.discs.get_mut(*i).ok_or_else(|| {
                    ModalError::Invalid(format!("calibration disc index {i} out of range"))
                })?;
                let f = v / d.mass_kg;
                d.mass_kg = v;
                d.polar_inertia_kg_m2 *= f;
                d.diametral_inertia_kg_m2 *= f;
            }
            CalibrationTarget::BearingStiffnessScale => {
                for b in &mut s.bearings {
                    b.kyy_n_m *= v;
                    b.kzz_n_m *= v;
                }
            }
        }
        Ok(s.validate()?)
    };
    let base = match target {
        CalibrationTarget::DiscMass(i) => {
            spec.discs.get(*i).map(|d| d.mass_kg).ok_or_else(|| {
                ModalError::Invalid(format!("calibration disc index {i} out of range"))
            })?
        }
        CalibrationTarget::BearingStiffnessScale => 1.0,
    };
    let (lo_rpm, hi_rpm) = (target_rpm * 0.2, target_rpm * 3.0);
    let crit = |v: f64| -> Result<f64, ModalError> {
        first_forward_critical(&apply(v)?, lo_rpm, hi_rpm)?.ok_or_else(|| {
            ModalError::Invalid(format!(
                "no forward critical speed in {lo_rpm:.0}–{hi_rpm:.0} rev/min"
            ))
        })
    };
    let increasing = matches!(target, CalibrationTarget::BearingStiffnessScale);
    let (mut a, mut b) = (base * 0.2, base * 5.0);
    let mut it = 0;
    let mut rpm = crit(base)?;
    let mut v = base;
    while (rpm - target_rpm).abs() > 1e-5 * target_rpm && it < 60 {
        v = 0.5 * (a + b);
        rpm = crit(v)?;
        if (rpm > target_rpm) ^ increasing {
            a = v;
        } else {
            b = v;
        }
        it += 1;
    }
    Ok(Calibration {
        value: v,
        achieved_rpm: rpm,
        iterations: it,
    })
}
