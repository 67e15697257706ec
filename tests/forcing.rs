//! Synchronous fault forces (2X misalignment-like, static preload) and the loose-link labels.
//! References: (a) the linear frequency-domain solution at 2Ω (an independent dense complex
//! solve, not the time integrator); (a) a linear static solve with the soft link; (a) the
//! link law `LoosePedestal::force` applied to the recorded pedestal trajectory.

use rotordx::dynamics::*;
// Validate-then-simulate, shadowing the glob import.
use crate::common::simulate_system;
use rotordx::fe::{assemble, HarmonicLoad, LinkStiffness, System};
use rotordx::model::{presets, Dir, Model};
use std::f64::consts::PI;

fn model(kb1_ratio: f64, delta1: Option<f64>) -> Model {
    let mut spec = presets::spec("ma2011").unwrap();
    LooseOverrides {
        kb1_ratio: Some(kb1_ratio),
        delta1,
        ..Default::default()
    }
    .apply(&mut spec)
    .unwrap();
    spec.validate().unwrap()
}

/// Complex amplitude of order `h` by a direct DFT over whole revolutions: x = Re(X e^{ihΩt}).
fn line(x: &[f64], fs: f64, t0: f64, omega: f64, h: f64) -> num_complex::Complex64 {
    let n = x.len() as f64;
    x.iter()
        .enumerate()
        .map(|(j, v)| {
            let t = t0 + j as f64 / fs;
            num_complex::Complex64::from_polar(2.0 * v / n, -h * omega * t)
        })
        .sum()
}

/// A tight machine with a 2X force at the coupling (node 1) of 0.3·m r Ω² shows, at every probe,
/// the 2X line of the linear frequency-domain solution (K − 4Ω²M + 2iΩ(C + ΩG)) X₂ = F₂,
/// within 2 %, on both solver paths; the 1X line is still the unbalance response.
#[test]
fn two_x_force_line_matches_frequency_domain_response() {
    let m = model(1.0, None);
    let rpm = 3000.0;
    let omega = rpm * PI / 30.0;
    let mut sys = assemble(&m, LinkStiffness::Tight);
    let f_ub: f64 = sys.unbalances.iter().map(|u| u.mr).sum::<f64>() * omega * omega;
    let (y, z) = sys.shaft_yz[0];
    sys.harmonic_loads.push(HarmonicLoad {
        y,
        z,
        order: 2,
        amplitude: 0.3 * f_ub,
        phase: 0.7,
    });
    let x2 = harmonic_response_order(&sys, omega, 2).unwrap();
    let x1 = harmonic_response(&sys, omega).unwrap();
    let probes = resolve_probes(&m, &[]).unwrap();
    // 50 Hz: 128 samples per revolution, 10 whole revolutions after 40 revolutions of settling.
    let fs = 6400.0;
    let mut runs = Vec::new();
    for solver in [Solver::Modal, Solver::Reference] {
        let p = SimParams {
            speed: SpeedProfile::Constant(rpm),
            steps_per_rev: 512,
            settle_s: 0.8,
            duration_s: 0.2,
            fs_hz: fs,
            initial: InitialState::LinearSteadyState,
            solver,
            probes: vec![],
            ..SimParams::default()
        };
        let r = simulate_system(&sys, &probes, &p).unwrap();
        assert_eq!(r.solver, solver);
        let biggest = probes
            .iter()
            .map(|(_, d)| x2[*d].norm())
            .fold(0.0, f64::max);
        for (k, (name, dof)) in probes.iter().enumerate() {
            let want2 = x2[*dof].norm();
            if want2 < 1e-3 * biggest {
                continue;
            }
            let got2 = line(&r.channels[k], fs, r.t0, omega, 2.0).norm();
            let e2 = (got2 - want2).abs() / want2;
            assert!(
                e2 < 0.02,
                "{solver:?} {name}: 2X {got2:e} vs {want2:e} ({e2:.2e})"
            );
            let got1 = line(&r.channels[k], fs, r.t0, omega, 1.0).norm();
            let e1 = (got1 - x1[*dof].norm()).abs() / x1[*dof].norm();
            assert!(e1 < 0.02, "{solver:?} {name}: 1X error {e1:.2e}");
            eprintln!("{solver:?} {name}: 2X rel. error {e2:.2e}, 1X {e1:.2e}");
        }
        runs.push(r);
    }
    // Both paths integrate the same discrete map from the same state: equal to round-off.
    for (a, b) in runs[0].channels.iter().zip(&runs[1].channels) {
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = a
            .iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        eprintln!("modal vs reference: {:.1e} of the amplitude", worst / scale);
        assert!(
            worst < 1e-9 * scale,
            "modal vs reference: {worst:e} of {scale:e}"
        );
    }
}

fn loose_probe(m: &Model, sys: &System) -> Vec<(String, usize)> {
    let _ = m;
    vec![("yb".into(), sys.loose.unwrap().dof)]
}

fn run(sys: &System, probes: &[(String, usize)], solver: Solver, rpm: f64) -> Response {
    // fs = the integration rate and settle on the step grid: the outputs are the step values.
    let spr = 256;
    let rev = 60.0 / rpm;
    let p = SimParams {
        speed: SpeedProfile::Constant(rpm),
        steps_per_rev: spr,
        settle_s: 100.0 * rev,
        duration_s: 20.0 * rev,
        fs_hz: spr as f64 / rev,
        solver,
        ..SimParams::default()
    };
    simulate_system(sys, probes, &p).unwrap()
}

/// k_b1 = k_b: the link is linear, F = k_b·y, so k_eq = k_b (1 %), on both paths.
#[test]
fn tight_link_has_keq_equal_to_kb() {
    let m = model(1.0, None);
    let sys = assemble(&m, LinkStiffness::Tight);
    let kb = sys.loose.unwrap().kb;
    for solver in [Solver::Modal, Solver::Reference] {
        let r = run(&sys, &loose_probe(&m, &sys), solver, 4000.0);
        let s = r.link_stats.unwrap();
        let e = (s.keq_n_m - kb).abs() / kb;
        eprintln!("{solver:?}: tight k_eq/k_b − 1 = {e:.2e}");
        assert!(e < 0.01, "{solver:?}: k_eq {} vs k_b {kb}", s.keq_n_m);
        assert_eq!(s.steps, 19 * 256, "whole revolutions within (n_out − 1)/fs");
    }
}

/// A static upward force on the loose pedestal holds it at δ1/2 in a 2 mm clearance (from a
/// linear static solve with the soft link, K_soft q = f_static + F e): it never leaves the
/// soft regime, so soft_fraction = 1, contact_fraction = 0 and k_eq = k_b1 (1 %).
#[test]
fn pedestal_inside_the_clearance_has_keq_equal_to_kb1() {
    let delta1 = 2e-3;
    let m = model(0.2, Some(delta1));
    let mut sys = assemble(&m, LinkStiffness::Tight);
    let link = sys.loose.unwrap();
    let soft = assemble(&m, LinkStiffness::Soft);
    let ksoft = soft.k.clone().lu();
    let mut e = nalgebra::DVector::zeros(sys.len());
    e[link.dof] = 1.0;
    let y_unit = ksoft.solve(&e).unwrap()[link.dof];
    let y_grav = ksoft.solve(&sys.f_static).unwrap()[link.dof];
    let amplitude = (0.5 * delta1 - y_grav) / y_unit;
    sys.harmonic_loads.push(HarmonicLoad {
        y: link.dof,
        z: m.dofs.pedestal(link.pedestal, Dir::Z),
        order: 0,
        amplitude,
        phase: 0.0,
    });
    for solver in [Solver::Modal, Solver::Reference] {
        let r = run(&sys, &loose_probe(&m, &sys), solver, 3000.0);
        let s = r.link_stats.unwrap();
        assert_eq!(s.soft_fraction, 1.0, "{solver:?}: {s:?}");
        assert_eq!(s.contact_fraction, 0.0, "{solver:?}: {s:?}");
        assert!((s.mean_y_m - 0.5 * delta1).abs() < 0.05 * delta1, "{s:?}");
        let err = (s.keq_n_m - link.kb1).abs() / link.kb1;
        eprintln!("{solver:?}: soft k_eq/k_b1 − 1 = {err:.2e}");
        assert!(
            err < 0.01,
            "{solver:?}: k_eq {} vs k_b1 {}",
            s.keq_n_m,
            link.kb1
        );
    }
}

/// A loose pedestal that switches regimes: the in-loop labels equal the same statistics
/// computed from the recorded trajectory with `LoosePedestal::force` (continuous law, so the
/// force is single-valued), and k_eq lies strictly between k_b1 and k_b.
#[test]
fn loose_link_labels_match_the_recorded_trajectory() {
    let m = model(0.02, Some(2e-5));
    let sys = assemble(&m, LinkStiffness::Tight);
    let l = sys.loose.unwrap();
    let law = LoosePedestal {
        kb: l.kb,
        kb1: l.kb1,
        delta1: l.delta1,
        law: l.law,
    };
    let r = run(&sys, &loose_probe(&m, &sys), Solver::Modal, 4000.0);
    let s = r.link_stats.unwrap();
    let y = &r.channels[0][..s.steps];
    let n = y.len() as f64;
    let my = y.iter().sum::<f64>() / n;
    let f: Vec<f64> = y.iter().map(|&v| law.force(v)).collect();
    let mf = f.iter().sum::<f64>() / n;
    let cov = y
        .iter()
        .zip(&f)
        .map(|(a, b)| (a - my) * (b - mf))
        .sum::<f64>()
        / n;
    let var = y.iter().map(|a| (a - my).powi(2)).sum::<f64>() / n;
    let keq = cov / var;
    let soft = y.iter().filter(|&&v| (0.0..=l.delta1).contains(&v)).count() as f64 / n;
    let contact = y.iter().filter(|&&v| v > l.delta1).count() as f64 / n;
    eprintln!("loose: {s:?}, trajectory k_eq {keq:e}");
    assert!(s.soft_fraction > 0.05 && s.soft_fraction < 0.95, "{s:?}");
    assert!(
        (s.keq_n_m - keq).abs() < 1e-3 * keq,
        "{} vs {keq}",
        s.keq_n_m
    );
    assert!((s.soft_fraction - soft).abs() <= 2.0 / n);
    assert!((s.contact_fraction - contact).abs() <= 2.0 / n);
    assert!(keq > l.kb1 && keq < l.kb, "{keq:e}");
}
