//! The damping study that settles c_bl, and the paper's Fig. 4 (tight rotor).

use super::{
    case_sim_params, case_spec, cases, form_matches, motion_of, DampingScope, ReproduceError,
    ReproduceParams, ValidReproduceParams,
};
use crate::dynamics::{simulate, LooseOverrides};
use crate::model::{presets, LooseLaw};
use serde::Serialize;

/// One row of the damping study.
#[derive(Debug, Clone, Serialize)]
pub struct StudyRow {
    /// c_bl (N·s/m).
    pub cbl: f64,
    /// Scope.
    pub scope: DampingScope,
    /// Law.
    pub law: LooseLaw,
    /// Matched motion forms (of 14).
    pub matched: usize,
    /// Our forms in case order.
    pub forms: Vec<String>,
}

/// Scan c_bl values × scopes × laws; each row runs the 14 cases. Every c_bl must be a
/// finite number ≥ 0 N·s/m.
pub fn damping_study(
    values: &[f64],
    scopes: &[DampingScope],
    laws: &[LooseLaw],
    base: &ValidReproduceParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<StudyRow>, ReproduceError> {
    if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
        return Err(ReproduceError::Param(crate::error::ParamError::new(
            "values",
            "every studied value",
            format!("must be ≥ 0 N·s/m, got {v}"),
        )));
    }
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let mut jobs = Vec::new();
    for &scope in scopes {
        for &law in laws {
            for &cbl in values {
                for (i, c) in cases(base.reading).into_iter().enumerate() {
                    jobs.push((scope, law, cbl, i, c));
                }
            }
        }
    }
    let done = AtomicUsize::new(0);
    let total = jobs.len();
    let results: Result<Vec<(usize, String, bool)>, ReproduceError> = jobs
        .par_iter()
        .map(|(scope, law, cbl, i, c)| {
            let p = ReproduceParams {
                cbl: *cbl,
                scope: *scope,
                law: *law,
                ..ReproduceParams::clone(base)
            };
            let model = case_spec(c, &p)?.validate()?;
            let r = simulate(&model, &case_sim_params(c.rpm, &p).validate()?)?;
            let (form, _) = motion_of(&r, p.samples_per_rev)?;
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok((*i, form.to_string(), form_matches(c.paper_form, form)))
        })
        .collect();
    let results = results?;
    let n = cases(base.reading).len();
    Ok(results
        .chunks(n)
        .zip(jobs.chunks(n))
        .map(|(res, job)| StudyRow {
            cbl: job[0].2,
            scope: job[0].0,
            law: job[0].1,
            matched: res.iter().filter(|r| r.2).count(),
            forms: res.iter().map(|r| r.1.clone()).collect(),
        })
        .collect())
}

/// The c_bl values of the damping study (decades around the literal 2e5).
pub const STUDY_VALUES: [f64; 10] = [2e5, 5e4, 2e4, 1e4, 5e3, 3e3, 2e3, 1.5e3, 1e3, 5e2];

/// The c_bl values of the all-pedestal-links arm of the full study.
pub const ALL_LINKS_VALUES: [f64; 5] = [2e5, 2e4, 5e3, 2e3, 1e3];

/// What `reproduce --study` adds to the report: the damping study and the alternative
/// readings of the paper.
#[derive(Debug, Clone, Serialize)]
pub struct FullStudy {
    /// [`STUDY_VALUES`] × the loose link × (continuous, secant), then
    /// [`ALL_LINKS_VALUES`] × all pedestal links × continuous.
    pub rows: Vec<StudyRow>,
    /// (reading, matched motion forms): the text values first (`matched` of the base run),
    /// then Table 4 with k_b1 = 2e5 and Table 6 with k_b = 4e7 as printed.
    pub readings: Vec<(String, usize)>,
}

/// The full study design around a reproduction run with `params` that matched `matched`
/// motion forms; `progress(done, total)` over all its simulations.
pub fn full_study(
    params: &ValidReproduceParams,
    matched: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<FullStudy, ReproduceError> {
    let n = cases(params.reading).len();
    let arm1 = STUDY_VALUES.len() * n * 2;
    let arm2 = ALL_LINKS_VALUES.len() * n;
    let total = arm1 + arm2 + 2 * n;
    let mut rows = damping_study(
        &STUDY_VALUES,
        &[DampingScope::LooseLink],
        &[LooseLaw::Continuous, LooseLaw::Secant],
        params,
        &|d, _| progress(d, total),
    )?;
    rows.extend(damping_study(
        &ALL_LINKS_VALUES,
        &[DampingScope::AllPedestalLinks],
        &[LooseLaw::Continuous],
        params,
        &|d, _| progress(arm1 + d, total),
    )?);
    let mut readings = vec![(
        "text values (k_b1 = 2.2e5, Table 6 k_b = 4e6)".to_string(),
        matched,
    )];
    for (k, (name, reading)) in [
        (
            "Table 4 with k_b1 = 2e5 (as printed in Table 4)",
            super::Reading {
                table4_kb1_2e5: true,
                ..Default::default()
            },
        ),
        (
            "Table 6 with k_b = 4e7 (as printed in Table 6)",
            super::Reading {
                table6_kb_4e7: true,
                ..Default::default()
            },
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let p = ReproduceParams {
            reading,
            ..ReproduceParams::clone(params)
        }
        .validate()?;
        let res = super::reproduce(&p, &|d, _| progress(arm1 + arm2 + k * n + d, total))?;
        readings.push((
            name.to_string(),
            res.iter().filter(|(c, _)| c.matched).count(),
        ));
    }
    Ok(FullStudy { rows, readings })
}

/// Fig. 4: p-p (µm) of every shaft node's vertical response at the given speeds, tight rotor
/// (k_b = k_b1 = 4e7), from the frequency-domain unbalance solution.
pub fn fig4(rpms: &[f64]) -> Result<Vec<(f64, Vec<f64>)>, ReproduceError> {
    let mut spec = presets::spec("ma2011")?;
    LooseOverrides {
        kb1: Some(4e7),
        ..Default::default()
    }
    .apply(&mut spec)?;
    let model = spec.validate()?;
    let sys = crate::fe::assemble(&model, crate::fe::LinkStiffness::Tight);
    rpms.iter()
        .map(|&rpm| {
            let x = crate::dynamics::harmonic_response(&sys, crate::modal::rpm_to_rad_s(rpm))?;
            Ok((
                rpm,
                sys.shaft_yz
                    .iter()
                    .map(|&(y, _)| 2.0 * x[y].norm() * 1e6)
                    .collect(),
            ))
        })
        .collect()
}
