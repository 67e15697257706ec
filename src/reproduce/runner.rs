//! Running one case: its rotor, simulation parameters, motion classification and result.

use super::{cases, form_matches, PaperCase, Reading, ReproduceError};
use crate::dynamics::{simulate, LooseOverrides, Response, SimParams, SpeedProfile};
use crate::model::{presets, LooseLaw, RotorSpec};
use crate::report::{dominant_lines, Line};
use crate::signal::motion::{classify_motion, MotionConfig, MotionForm, PoincareSection};
use crate::signal::spectrum::line_spectrum;
use serde::Serialize;

/// Where the study's damping goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum DampingScope {
    /// Only the loose link's c_bl.
    LooseLink,
    /// All pedestal foundation links (both pedestals, y and z) and c_bl.
    AllPedestalLinks,
}

/// Parameters of a reproduction run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReproduceParams {
    /// Damping of the loose link (N·s/m).
    pub cbl: f64,
    /// Where the damping applies.
    pub scope: DampingScope,
    /// Force law.
    pub law: LooseLaw,
    /// Revolutions discarded before the record.
    pub settle_revs: usize,
    /// Revolutions recorded (120 is divisible by 2–6, 8, 10, 12: every k·X/n line on a bin).
    pub record_revs: usize,
    /// Output samples per revolution.
    pub samples_per_rev: usize,
    /// Integration steps per revolution.
    pub steps_per_rev: usize,
    /// Paper reading.
    pub reading: Reading,
}

/// The damping value this project adopts for the loose link (from the damping study).
pub const CHOSEN_CBL: f64 = 2.0e3;

/// The fewest revolutions [`reproduce`] and the damping study discard before the record:
/// fewer leave the transient in the motion form.
pub const MIN_SETTLE_REVS: usize = 50;

impl ReproduceParams {
    /// Check the parameters of a reproduction run ([`reproduce`] and the damping study
    /// call it; a bifurcation sweep may settle for less): `settle_revs` ≥
    /// [`MIN_SETTLE_REVS`], `cbl` ≥ 0. The error names the key, the limit and the value.
    pub fn validate(self) -> Result<ValidReproduceParams, ReproduceError> {
        if self.settle_revs < MIN_SETTLE_REVS {
            return Err(ReproduceError::Invalid(format!(
                "settle-revs must be ≥ {MIN_SETTLE_REVS}, got {}",
                self.settle_revs
            )));
        }
        if !(self.cbl.is_finite() && self.cbl >= 0.0) {
            return Err(ReproduceError::Invalid(format!(
                "cbl must be ≥ 0 N·s/m, got {}",
                self.cbl
            )));
        }
        Ok(ValidReproduceParams(self))
    }
}

/// [`ReproduceParams`] that passed [`ReproduceParams::validate`]: what [`reproduce`] and
/// [`crate::reproduce::damping_study`] accept. It reads as the parameters (`Deref`) and
/// serialises as them.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct ValidReproduceParams(ReproduceParams);

impl std::ops::Deref for ValidReproduceParams {
    type Target = ReproduceParams;
    fn deref(&self) -> &ReproduceParams {
        &self.0
    }
}

impl ValidReproduceParams {
    /// The parameters, to derive others from (which are checked again).
    pub fn into_inner(self) -> ReproduceParams {
        self.0
    }
}

impl Default for ReproduceParams {
    fn default() -> Self {
        Self {
            cbl: CHOSEN_CBL,
            scope: DampingScope::LooseLink,
            law: LooseLaw::Continuous,
            settle_revs: 1000,
            record_revs: 120,
            samples_per_rev: 64,
            steps_per_rev: 512,
            reading: Reading::default(),
        }
    }
}

/// The outcome of one case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    /// Table.
    pub table: u8,
    /// Case label.
    pub case: String,
    /// Figure.
    pub figure: Option<String>,
    /// Parameters used.
    pub params: CaseParams,
    /// The paper's form.
    pub paper_form: String,
    /// Our form.
    pub form: String,
    /// Whether they match.
    pub matched: bool,
    /// The paper's p-p (µm).
    pub paper_pp_um: f64,
    /// Our node-6 vertical p-p (µm).
    pub pp_um: f64,
    /// Our p-p over the paper's.
    pub pp_ratio: f64,
    /// Strongest node-6 vertical spectral lines.
    pub lines: Vec<Line>,
    /// The paper's spectrum description.
    pub paper_spectrum: String,
    /// The paper's orbit description.
    pub paper_orbit: String,
    /// 0–1 test K, when computed.
    pub k01: Option<f64>,
    /// Whether the pedestal reached the bolt head.
    pub contact: bool,
}

/// Parameters of a case as run.
#[derive(Debug, Clone, Serialize)]
pub struct CaseParams {
    /// rev/min.
    pub rpm: f64,
    /// N/m.
    pub kb_n_m: f64,
    /// N/m.
    pub kb1_n_m: f64,
    /// k_b1/k_b.
    pub kb1_ratio: f64,
    /// µm.
    pub delta1_um: f64,
    /// N·s/m.
    pub cbl_ns_m: f64,
    /// Law.
    pub law: LooseLaw,
}

/// The preset spec with a case's parameters applied.
pub fn case_spec(case: &PaperCase, p: &ReproduceParams) -> Result<RotorSpec, ReproduceError> {
    let mut spec = presets::spec("ma2011")?;
    LooseOverrides {
        kb: Some(case.kb),
        kb1: Some(case.kb1),
        delta1: Some(case.delta1),
        cbl: Some(p.cbl),
        law: Some(p.law),
        ..Default::default()
    }
    .apply(&mut spec)?;
    if p.scope == DampingScope::AllPedestalLinks {
        for ped in &mut spec.pedestals {
            ped.cy_ns_m = p.cbl;
            ped.cz_ns_m = p.cbl;
        }
    }
    Ok(spec)
}

/// Classify a response recorded at `spr` samples per revolution from a strobe.
pub fn motion_of(r: &Response, spr: usize) -> Result<(MotionForm, Option<f64>), ReproduceError> {
    let y = r
        .channel("n6y")
        .map(|i| &r.channels[i][..])
        .unwrap_or(&r.channels[0]);
    let chans: Vec<&[f64]> = match r.channel("n6z") {
        Some(i) => vec![y, &r.channels[i]],
        None => vec![y],
    };
    let sec =
        PoincareSection::from_angle_domain(&chans, spr, 8, 0.0).map_err(ReproduceError::Motion)?;
    let rep = classify_motion(&sec, &MotionConfig::default()).map_err(ReproduceError::Motion)?;
    Ok((rep.form, rep.k01.is_finite().then_some(rep.k01)))
}

/// Simulation parameters of a case.
pub fn case_sim_params(rpm: f64, p: &ReproduceParams) -> SimParams {
    let rev = 60.0 / rpm;
    SimParams {
        speed: SpeedProfile::Constant(rpm),
        steps_per_rev: p.steps_per_rev,
        settle_s: p.settle_revs as f64 * rev,
        duration_s: p.record_revs as f64 * rev,
        fs_hz: p.samples_per_rev as f64 / rev,
        probes: vec!["n6y".into(), "n6z".into()],
        ..SimParams::default()
    }
}

/// Run one case.
pub fn run_case(
    case: &PaperCase,
    p: &ReproduceParams,
) -> Result<(CaseResult, Response), ReproduceError> {
    let model = case_spec(case, p)?.validate()?;
    let r = simulate(&model, &case_sim_params(case.rpm, p).validate()?)?;
    let (form, k01) = motion_of(&r, p.samples_per_rev)?;
    let pp_um = r.peak_to_peak(0) * 1e6;
    let f_rot = case.rpm / 60.0;
    Ok((
        CaseResult {
            table: case.table,
            case: case.case.to_string(),
            figure: case.figure.map(String::from),
            params: CaseParams {
                rpm: case.rpm,
                kb_n_m: case.kb,
                kb1_n_m: case.kb1,
                kb1_ratio: case.kb1 / case.kb,
                delta1_um: case.delta1 * 1e6,
                cbl_ns_m: p.cbl,
                law: p.law,
            },
            paper_form: case.paper_form.to_string(),
            form: form.to_string(),
            matched: form_matches(case.paper_form, form),
            paper_pp_um: case.paper_pp_um,
            pp_um,
            pp_ratio: pp_um / case.paper_pp_um,
            lines: dominant_lines(&line_spectrum(&r.channels[0], r.fs_hz, f_rot), f_rot, 5),
            paper_spectrum: case.paper_spectrum.to_string(),
            paper_orbit: case.paper_orbit.to_string(),
            k01,
            contact: r.contact.unwrap_or(false),
        },
        r,
    ))
}

/// Run all cases in parallel; `progress(done, total)` is called as cases finish.
pub fn reproduce(
    p: &ValidReproduceParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<(CaseResult, Response)>, ReproduceError> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let cs = cases(p.reading);
    let done = AtomicUsize::new(0);
    cs.par_iter()
        .map(|c| {
            let r = run_case(c, p);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, cs.len());
            r
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `settle_revs` below 50 or a negative `cbl` is refused by `validate`, the only way
    /// to the [`ValidReproduceParams`] that `reproduce` takes.
    #[test]
    fn reproduce_params_limits() {
        let ok = ReproduceParams {
            settle_revs: MIN_SETTLE_REVS,
            ..ReproduceParams::default()
        };
        assert!(ok.validate().is_ok());
        let short = ReproduceParams {
            settle_revs: MIN_SETTLE_REVS - 1,
            ..ReproduceParams::default()
        };
        let e = short.validate().unwrap_err().to_string();
        assert_eq!(e, "settle-revs must be ≥ 50, got 49");
        let negative = ReproduceParams {
            cbl: -1.0,
            ..ReproduceParams::default()
        };
        assert!(negative.validate().unwrap_err().to_string().contains("cbl"));
    }
}
