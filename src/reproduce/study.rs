//! The damping study that settles c_bl, and the paper's Fig. 4 (tight rotor).

use super::{
    case_sim_params, case_spec, cases, form_matches, motion_of, DampingScope, ReproduceError,
    ReproduceParams,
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

/// Scan c_bl values × scopes × laws; each row runs the 14 cases.
pub fn damping_study(
    values: &[f64],
    scopes: &[DampingScope],
    laws: &[LooseLaw],
    base: &ReproduceParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<StudyRow>, ReproduceError> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    base.validate()?;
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
                ..base.clone()
            };
            let model = case_spec(c, &p)?.validate()?;
            let r = simulate(&model, &case_sim_params(c.rpm, &p))?;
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
