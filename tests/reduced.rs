//! The reduced solver ([`Solver::Reduced`]) against its oracle, the full modal map (itself
//! equal to the reference LU Newmark path to 1e-9, tests/dynamics.rs): node-6 vertical
//! peak-to-peak within 0.5 % and the same motion form (Poincaré classification of
//! `reproduce`) on the paper's 14 cases and on ten machines drawn from the training spec's
//! families; with every mode kept it is the full map to round-off.
//!
//! Chaotic responses (the paper's Table 7) are the exception to the p-p bound: their p-p over
//! a finite record is a statistic of a trajectory that any perturbation changes, round-off
//! included: the reference LU path, an exact integration of the same discrete map, differs
//! from the full modal map by 0.34 % there (benches/README.md). For them the test asks for the
//! same form and p-p within 2 %, and checks that the reference path's own spread is of that
//! order (above 0.05 %), i.e. that the difference is sensitivity, not truncation.

use rotordx::dataset::{families, plan, plan_rotor, GenerationSpec};
use rotordx::dynamics::*;
// Validate-then-simulate, shadowing the glob import.
use crate::common::simulate;
use rotordx::fe::{assemble, LinkStiffness};
use rotordx::model::presets;
use rotordx::reproduce::{case_sim_params, case_spec, cases, motion_of, ReproduceParams};
use std::path::Path;

fn loose_ma2011(kb1: f64) -> rotordx::model::Model {
    let mut spec = presets::spec("ma2011").unwrap();
    LooseOverrides {
        kb1: Some(kb1),
        ..Default::default()
    }
    .apply(&mut spec)
    .unwrap();
    spec.validate().unwrap()
}

fn rel_max_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn reduced_with_every_mode_kept_is_the_full_map() {
    // A cut-off above every mode: the basis spans R^n and the Galerkin projection is exact,
    // so only round-off separates the two constructions (1e-9 of the response).
    let model = loose_ma2011(2.2e5);
    let sys = assemble(&model, LinkStiffness::Tight);
    let params = SimParams {
        settle_s: 0.0,
        duration_s: 0.3,
        probes: vec!["n6y".into(), "n6z".into()],
        solver: Solver::Modal,
        ..SimParams::default()
    };
    let probes = resolve_probes(&model, &params.probes).unwrap();
    let full = ModalMap::new(&sys, &params)
        .unwrap()
        .run(&probes, &params)
        .unwrap();
    let all = Reduction {
        harmonics: 1.0,
        factor: 1e6,
        static_order: 2,
    };
    let map = ModalMap::reduced(&sys, &params, &all).unwrap();
    assert_eq!(map.solver(), Solver::Reduced);
    let red = map.run(&probes, &params).unwrap();
    assert_eq!(red.solver, Solver::Reduced);
    for c in 0..2 {
        let d = rel_max_diff(&red.channels[c], &full.channels[c]);
        assert!(d < 1e-8, "channel {c}: relative difference {d:.2e}");
    }
    assert_eq!(red.contact, full.contact);
    assert_eq!(red.stats.regime_switches, full.stats.regime_switches);
}

/// (p-p relative error, full form, reduced form, full modes, reduced modes).
fn compare(model: &rotordx::model::Model, params: &SimParams, spr: usize) -> (f64, String, String) {
    let full = simulate(
        model,
        &SimParams {
            solver: Solver::Modal,
            ..params.clone()
        },
    )
    .unwrap();
    let red = simulate(
        model,
        &SimParams {
            solver: Solver::Reduced,
            ..params.clone()
        },
    )
    .unwrap();
    let (pf, pr) = (full.peak_to_peak(0), red.peak_to_peak(0));
    let (ff, _) = motion_of(&full, spr).unwrap();
    let (fr, _) = motion_of(&red, spr).unwrap();
    if ff.to_string() == "chaos" || ff.to_string() == "QP" {
        let reference = simulate(
            model,
            &SimParams {
                solver: Solver::Reference,
                ..params.clone()
            },
        )
        .unwrap();
        let spread = (reference.peak_to_peak(0) - pf).abs() / pf;
        eprintln!("  {ff}: reference LU vs full map p-p spread {spread:.3e}");
        assert!(
            spread > 5e-4,
            "a non-periodic case with a round-off-stable p-p: {spread:.2e}"
        );
    }
    ((pr - pf).abs() / pf, ff.to_string(), fr.to_string())
}

/// Print every row (name, p-p error, full-map form, reduced form) and the worst error,
/// then assert each within [`bound`] and with the same motion form.
fn assert_within_bounds(rows: &[(String, f64, String, String)]) {
    let mut worst: f64 = 0.0;
    for (name, e, ff, fr) in rows {
        eprintln!("{name}: p-p error {e:.3e}, form {ff} / {fr}");
        worst = worst.max(*e);
    }
    eprintln!("worst p-p error {worst:.3e}");
    for (name, e, ff, fr) in rows {
        assert!(*e < bound(ff), "{name}: p-p error {e:.2e}");
        assert_eq!(ff, fr, "{name}: motion form");
    }
}

/// The p-p bound: 0.5 %, or 2 % for a chaotic or quasi-periodic response (module doc).
fn bound(form: &str) -> f64 {
    if form == "chaos" || form == "QP" {
        2e-2
    } else {
        5e-3
    }
}

#[test]
fn reduced_matches_the_full_map_on_the_paper_cases() {
    use rayon::prelude::*;
    let p = ReproduceParams::default();
    let cs = cases(p.reading);
    assert_eq!(cs.len(), 14);
    let rows: Vec<_> = cs
        .par_iter()
        .map(|c| {
            let model = case_spec(c, &p).unwrap().validate().unwrap();
            let (e, ff, fr) = compare(&model, &case_sim_params(c.rpm, &p), p.samples_per_rev);
            (format!("table {} {}", c.table, c.case), e, ff, fr)
        })
        .collect();
    assert_within_bounds(&rows);
}

#[test]
fn reduced_matches_the_full_map_on_training_machines() {
    let text = std::fs::read_to_string("datasets/specs/train.toml").unwrap();
    let spec = GenerationSpec::from_toml_str(&text, "train.toml").unwrap();
    let fams = families(&spec, Path::new("datasets/specs")).unwrap();
    // Ten machines (one fault state each), seeded: signal ids 4·(37 j + 5) + j mod 4.
    let ids: Vec<usize> = (0..10).map(|j| 4 * (37 * j + 5) + j % 4).collect();
    check_machines(&spec, &fams, &ids);
}

#[test]
fn reduced_meets_the_bound_on_a_stiff_pedestal() {
    // datasets/specs/tiny.toml signal 16: ma2011, 2788 rev/min, k_b = 2.1e8 N/m, P-1 — the
    // machine that showed 0.63 % with κ = 4 (the switching rings modes above the cut-off).
    let text = std::fs::read_to_string("datasets/specs/tiny.toml").unwrap();
    let spec = GenerationSpec::from_toml_str(&text, "tiny.toml").unwrap();
    let fams = families(&spec, Path::new("datasets/specs")).unwrap();
    check_machines(&spec, &fams, &[16]);
}

fn check_machines(spec: &GenerationSpec, fams: &[rotordx::dataset::Family], ids: &[usize]) {
    use rayon::prelude::*;
    let rp = ReproduceParams {
        settle_revs: 400,
        steps_per_rev: 256,
        ..ReproduceParams::default()
    };
    let rows: Vec<_> = ids
        .par_iter()
        .map(|&id| {
            let pl = plan(spec, fams, id).unwrap();
            let k = pl.machine.as_ref().map_or(0, |m| m.family_index);
            let model = plan_rotor(&fams[k].rotor, &pl).unwrap().validate().unwrap();
            let (e, ff, fr) = compare(&model, &case_sim_params(pl.rpm, &rp), rp.samples_per_rev);
            (
                format!(
                    "signal {id} ({}, {:.0} rev/min, kb1/kb {:.2e})",
                    fams[k].label, pl.rpm, pl.kb1_ratio
                ),
                e,
                ff,
                fr,
            )
        })
        .collect();
    assert_within_bounds(&rows);
}
