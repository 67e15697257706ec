//! Stage 2: Nelder–Mead over (log10 k_b1/k_b, log10 δ1) on the rotor model from the stage-1
//! estimate, each evaluation a short simulation at the measured speed whose looseness
//! features are compared with the measured ones.

use super::{Estimate, IdentifyError};
use crate::features::{Feature, FeatureConfig, FeatureExtractor, FeatureVector};
use serde::Serialize;

/// The longest stage-2 time budget [`refine`] accepts (s).
pub const MAX_BUDGET_S: f64 = 3600.0;

/// Check a stage-2 time budget: in (0, [`MAX_BUDGET_S`]] s. [`refine`] calls it; a caller
/// may call it first to refuse a bad budget before stage 1.
pub fn check_budget(budget_s: f64) -> Result<(), IdentifyError> {
    if budget_s.is_finite() && budget_s > 0.0 && budget_s <= MAX_BUDGET_S {
        Ok(())
    } else {
        Err(IdentifyError::Input(format!(
            "budget must be in (0, {MAX_BUDGET_S}] s, got {budget_s}"
        )))
    }
}

/// Stage-2 result.
#[derive(Debug, Clone, Serialize)]
pub struct Refinement {
    /// Fitted k_b1/k_b.
    pub kb1_ratio: f64,
    /// Fitted δ1 (m).
    pub delta1_m: f64,
    /// c_bl of every simulation (N·s/m: stage 1's estimate, not fitted).
    pub cbl_ns_m: f64,
    /// Feature distance at the start and at the optimum.
    pub residual_start: f64,
    /// Residual at the optimum.
    pub residual: f64,
    /// Simulations run.
    pub evaluations: usize,
    /// Wall time (s).
    pub wall_s: f64,
}

const FIT_FEATURES: [Feature; 10] = [
    Feature::Family2,
    Feature::Family3,
    Feature::Family4,
    Feature::Family5,
    Feature::Family6,
    Feature::Ratio2x,
    Feature::Ratio3x,
    Feature::Ratio4x,
    Feature::TruncationIndex,
    Feature::PeakToPeak,
];

/// The fitted vector of a record: the looseness ratios as they stand and the size of the
/// vibration, ln(pp / 1 µm) alone, or against a tight reference (`reference`) the change
/// ln(pp / pp_ref) and ln(A(1) / A_ref(1)).
fn fit_vector(fv: &FeatureVector, reference: Option<&FeatureVector>) -> Vec<f64> {
    let get = |v: &FeatureVector, f: Feature| v.get(f).unwrap_or(0.0).max(1e-12);
    let mut out: Vec<f64> = FIT_FEATURES
        .iter()
        .map(|&f| match (f, reference) {
            (Feature::PeakToPeak, None) => (get(fv, f) * 1e6).ln(),
            (Feature::PeakToPeak, Some(r)) => (get(fv, f) / get(r, f)).ln(),
            _ => fv.get(f).unwrap_or(0.0),
        })
        .collect();
    if let Some(r) = reference {
        out.push((get(fv, Feature::Amp1x) / get(r, Feature::Amp1x)).ln());
    }
    out
}

/// The machine's tight state, for a stage 2 that fits the change from it: the features of
/// a record of the same machine with its bolts tight (a twin's stored record). The forward
/// model's own tight simulation at the measured speed is its counterpart, so what the rotor
/// file gets wrong about the vibration's size (unbalance, gains, bearings) cancels to first
/// order.
#[derive(Debug, Clone)]
pub struct TightReference {
    /// Features of the tight record.
    pub measured: FeatureVector,
}

/// The looseness of one stage-2 forward simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitParams {
    /// Speed (rev/min).
    pub rpm: f64,
    /// k_b1/k_b.
    pub kb1_ratio: f64,
    /// Clearance δ1 (m).
    pub delta1_m: f64,
    /// Damping of the loose link c_bl (N·s/m).
    pub cbl_ns_m: f64,
}

/// Simulate `base` with the looseness of `fit` (300 settling and 60 recorded revolutions
/// at 64 samples per revolution, the reduced solver): the stage-2 forward model.
pub fn simulate_fit(
    base: &crate::model::RotorSpec,
    fit: &FitParams,
) -> Result<crate::dynamics::Response, IdentifyError> {
    let FitParams {
        rpm,
        kb1_ratio: ratio,
        delta1_m: delta1,
        cbl_ns_m: cbl,
    } = *fit;
    let mut spec = base.clone();
    crate::dynamics::LooseOverrides {
        kb1_ratio: Some(ratio),
        delta1: Some(delta1),
        cbl: Some(cbl),
        ..Default::default()
    }
    .apply(&mut spec)
    .map_err(IdentifyError::Overrides)?;
    let model = spec.validate()?;
    let p = crate::dynamics::SimParams {
        // The reduced basis: 3.6× the full modal map on a 2 s loose case, the node-6 p-p
        // within 5.5e-4 of it on the paper's periodic cases (benches/README.md).
        solver: crate::dynamics::Solver::Reduced,
        ..crate::reproduce::case_sim_params(
            rpm,
            &crate::reproduce::ReproduceParams {
                settle_revs: 300,
                record_revs: 60,
                steps_per_rev: 256,
                ..Default::default()
            },
        )
    };
    let p = p.validate().map_err(IdentifyError::Simulation)?;
    crate::dynamics::simulate(&model, &p).map_err(IdentifyError::Simulation)
}

/// Where stage 2 starts and how long it may search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineParams {
    /// Start k_b1/k_b (stage 1's estimate).
    pub kb1_ratio: f64,
    /// Start δ1 (m).
    pub delta1_m: f64,
    /// c_bl of every simulation (N·s/m; stage 1's estimate).
    pub cbl_ns_m: f64,
    /// Time budget (s), checked by [`check_budget`].
    pub budget_s: f64,
}

impl RefineParams {
    /// Stage 2 from the stage-1 estimates (`kb1_ratio`, `delta1_m`, `cbl_ns_m`; NaN for
    /// one that is missing) with a time budget.
    pub fn from_estimates(estimates: &[Estimate], budget_s: f64) -> Self {
        let get = |n: &str| {
            estimates
                .iter()
                .find(|e| e.name == n)
                .map_or(f64::NAN, |e| e.value)
        };
        Self {
            kb1_ratio: get("kb1_ratio"),
            delta1_m: get("delta1_m"),
            cbl_ns_m: get("cbl_ns_m"),
            budget_s,
        }
    }
}

/// Stage 2: refine (k_b1/k_b, δ1) by Nelder–Mead on simulations of `base` at the measured
/// speed; `progress(evaluations, elapsed_s)` after each simulation.
pub fn refine(
    base: &crate::model::RotorSpec,
    measured: &FeatureVector,
    params: &RefineParams,
    progress: &dyn Fn(usize, f64),
) -> Result<Refinement, IdentifyError> {
    refine_against(base, measured, None, params, progress)
}

/// [`refine`], with the machine's tight record when it is known: the objective is then the
/// distance of the looseness ratios and of the change in size, ln(pp/pp_tight) and
/// ln(A(1)/A_tight(1)), measured against simulated (`base` simulated tight, k_b1/k_b = 1, at
/// the measured speed: one more simulation).
pub fn refine_against(
    base: &crate::model::RotorSpec,
    measured: &FeatureVector,
    tight: Option<&TightReference>,
    params: &RefineParams,
    progress: &dyn Fn(usize, f64),
) -> Result<Refinement, IdentifyError> {
    let RefineParams {
        kb1_ratio: start_ratio,
        delta1_m: start_delta1,
        cbl_ns_m: cbl,
        budget_s,
    } = *params;
    let start = (start_ratio, start_delta1);
    check_budget(budget_s)?;
    let t0 = std::time::Instant::now();
    let rpm = measured.speed.speed_hz * 60.0;
    let simulated_features = |ratio: f64, delta1: f64| -> Option<FeatureVector> {
        let fit = FitParams {
            rpm,
            kb1_ratio: ratio,
            delta1_m: delta1,
            cbl_ns_m: cbl,
        };
        let sig = simulate_fit(base, &fit).ok()?.to_signal().ok()?;
        FeatureExtractor::new(FeatureConfig::default())
            .ok()?
            .extract(&sig)
            .ok()
    };
    // The model's tight state at this speed (δ1 does not act at k_b1/k_b = 1).
    let simulated_tight = match tight {
        Some(_) => Some(simulated_features(1.0, 1e-4).ok_or_else(|| {
            IdentifyError::Input(format!(
                "the rotor model's tight response at {rpm:.0} rev/min could not be simulated"
            ))
        })?),
        None => None,
    };
    let target = fit_vector(measured, tight.map(|t| &t.measured));
    let evaluations = std::cell::Cell::new(0usize);
    let eval = |x: [f64; 2]| -> f64 {
        evaluations.set(evaluations.get() + 1);
        progress(evaluations.get(), t0.elapsed().as_secs_f64());
        let ratio = 10f64.powf(x[0].clamp(-4.0, 0.0));
        let delta1 = 10f64.powf(x[1].clamp(-6.0, -2.0));
        let Some(fv) = simulated_features(ratio, delta1) else {
            return f64::INFINITY;
        };
        fit_vector(&fv, simulated_tight.as_ref())
            .iter()
            .zip(&target)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    // A coarse grid (k_b1/k_b 1e-4…1 in half decades × δ1 5 µm…1 mm) against local minima,
    // then Nelder–Mead (coefficients 1, 2, 0.5, 0.5) in log10 space from the best of the grid
    // and the stage-1 start.
    let mut x0 = [start.0.max(1e-4).log10(), start.1.max(1e-6).log10()];
    let mut f0 = eval(x0);
    // The start's residual, simulated once (the grid may replace x0 and f0 below).
    let residual_start = f0;
    'grid: for i in 0..9 {
        for j in 0..5 {
            if t0.elapsed().as_secs_f64() > 0.5 * budget_s {
                break 'grid;
            }
            let x = [-4.0 + 0.5 * i as f64, -5.3 + 0.575 * j as f64];
            let fx = eval(x);
            if fx < f0 {
                x0 = x;
                f0 = fx;
            }
        }
    }
    let mut objective = |x: [f64; 2]| eval(x);
    let keep_going = || t0.elapsed().as_secs_f64() < budget_s && evaluations.get() < 400;
    let options = crate::optimize::NelderMeadOptions::default();
    let mut best =
        crate::optimize::nelder_mead_2d(&mut objective, x0, Some(f0), &options, &keep_going);
    // Restart from the optimum with a fresh simplex while that still gains: where δ1 exceeds
    // the pedestal's travel the objective is flat along δ1 and the first simplex collapses
    // across the valley before it reaches its floor.
    for _ in 0..3 {
        if !keep_going() {
            break;
        }
        let again = crate::optimize::nelder_mead_2d(
            &mut objective,
            best.x,
            Some(best.f),
            &options,
            &keep_going,
        );
        let gained = best.f - again.f > options.rel_tol * best.f.abs().max(1e-9);
        if again.f < best.f {
            best = again;
        }
        if !gained {
            break;
        }
    }
    Ok(Refinement {
        kb1_ratio: 10f64.powf(best.x[0].clamp(-4.0, 0.0)),
        delta1_m: 10f64.powf(best.x[1].clamp(-6.0, -2.0)),
        cbl_ns_m: cbl,
        residual_start,
        residual: best.f,
        evaluations: evaluations.get(),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
