//! Time integration against closed forms (a), the frequency-domain solution (a), and the
//! two solver paths against each other (independent implementations of the same map).

use nalgebra::{DMatrix, DVector};
use rotordx::dynamics::*;
// Validate-then-simulate, shadowing the glob import.
use crate::common::{simulate, simulate_system};
use rotordx::fe::{assemble, LinkStiffness, LooseLink, System};
use rotordx::model::{presets, LooseLaw};
use std::f64::consts::PI;

/// A system with `n` DOFs and the given diagonal matrices (no gyroscopics).
fn diag_system(m: &[f64], c: &[f64], k: &[f64]) -> System {
    let n = m.len();
    System {
        m: DMatrix::from_diagonal(&DVector::from_column_slice(m)),
        c: DMatrix::from_diagonal(&DVector::from_column_slice(c)),
        g: DMatrix::zeros(n, n),
        k: DMatrix::from_diagonal(&DVector::from_column_slice(k)),
        f_static: DVector::zeros(n),
        loose: None,
        unbalances: vec![],
        harmonic_loads: vec![],
        half_bandwidth: 0,
        shaft_yz: vec![],
    }
}

fn params(rpm: f64, steps_per_rev: usize, settle: f64, duration: f64, fs: f64) -> SimParams {
    SimParams {
        speed: SpeedProfile::Constant(rpm),
        steps_per_rev,
        settle_s: settle,
        duration_s: duration,
        fs_hz: fs,
        ..SimParams::default()
    }
}

/// Reference: step load on a damped SDOF from rest,
/// q(t) = q_s [1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t)].
fn sdof_step_error(steps_per_rev: usize, solver: Solver) -> f64 {
    let (m, k, zeta, f0): (f64, f64, f64, f64) = (2.0, 8.0e4, 0.02, 10.0);
    let wn: f64 = (k / m).sqrt();
    let mut sys = diag_system(&[m], &[2.0 * zeta * (k * m).sqrt()], &[k]);
    sys.f_static[0] = f0;
    // "speed" only sets dt here: 1 rev = one natural period.
    let rpm = wn * 30.0 / PI;
    let mut p = params(rpm, steps_per_rev, 0.0, 0.2, 1000.0);
    p.solver = solver;
    let r = simulate_system(&sys, &[("q".into(), 0)], &p).unwrap();
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let qs = f0 / k;
    let mut err: f64 = 0.0;
    for (j, y) in r.channels[0].iter().enumerate() {
        let t = r.time(j);
        let exact = qs
            * (1.0
                - (-zeta * wn * t).exp()
                    * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()));
        err = err.max((y - exact).abs());
    }
    err / qs
}

#[test]
fn sdof_step_response_matches_closed_form_with_second_order_convergence() {
    for solver in [Solver::Reference, Solver::Modal] {
        let e1 = sdof_step_error(64, solver);
        let e2 = sdof_step_error(128, solver);
        let e3 = sdof_step_error(256, solver);
        assert!(e3 < 2e-3, "{solver:?}: error {e3}");
        let order = ((e1 / e2).log2() + (e2 / e3).log2()) / 2.0;
        assert!(
            (order - 2.0).abs() < 0.1,
            "{solver:?}: measured order {order} ({e1}, {e2}, {e3})"
        );
    }
}

/// Reference: forced steady state of an isotropic 2-DOF (y, z) oscillator under a rotating
/// unbalance, amplitude m r Ω² / √((k − mΩ²)² + (cΩ)²).
#[test]
fn unbalance_steady_state_matches_closed_form() {
    let (m, k, c, mr) = (5.0, 2.0e6, 300.0, 1e-3);
    let mut sys = diag_system(&[m, m], &[c, c], &[k, k]);
    sys.unbalances.push(rotordx::fe::UnbalanceLoad {
        y: 0,
        z: 1,
        mr,
        phase: 0.3,
    });
    let rpm = 5000.0;
    let w = rpm * PI / 30.0;
    let exact = mr * w * w / ((k - m * w * w).powi(2) + (c * w).powi(2)).sqrt();
    let mut p = params(rpm, 1024, 0.0, 0.1, 20000.0);
    p.initial = InitialState::LinearSteadyState;
    let r = simulate_system(&sys, &[("y".into(), 0), ("z".into(), 1)], &p).unwrap();
    // Discrete steady state differs from the continuous one by O((Ω dt)²).
    assert!(
        (r.peak_to_peak(0) / 2.0 - exact).abs() / exact < 2e-4,
        "{} vs {exact}",
        r.peak_to_peak(0) / 2.0
    );
    assert!((r.peak_to_peak(1) / 2.0 - exact).abs() / exact < 2e-4);
    // Frequency-domain solve of the same system agrees too.
    let x = harmonic_response(&sys, w).unwrap();
    assert!((x[0].norm() - exact).abs() / exact < 1e-12);
}

/// Reference: average acceleration conserves E = ½q̇ᵀMq̇ + ½qᵀKq of an undamped linear system
/// to round-off (no numerical dissipation).
#[test]
fn average_acceleration_conserves_energy() {
    let model = presets::ma2011();
    let mut sys = assemble(&model, LinkStiffness::Tight);
    sys.c.fill(0.0);
    let n = sys.len();
    let stepper =
        LinearNewmark::new(&sys, 400.0, NewmarkParams::AVERAGE_ACCELERATION, 2e-5).unwrap();
    let mut q = DVector::from_fn(n, |i, _| 1e-6 * ((i * 7 % 11) as f64 - 5.0));
    let mut v = DVector::zeros(n);
    let zero = DVector::zeros(n);
    let energy = |q: &DVector<f64>, v: &DVector<f64>| {
        0.5 * v.dot(&(&sys.m * v)) + 0.5 * q.dot(&(&sys.k * q))
    };
    let e0 = energy(&q, &v);
    for _ in 0..10_000 {
        let (q1, v1) = stepper.step(&q, &v, &zero, &zero);
        q = q1;
        v = v1;
    }
    let e1 = energy(&q, &v);
    assert!(
        (e1 - e0).abs() / e0 < 1e-9,
        "energy drift {}",
        (e1 - e0) / e0
    );
}

/// A 1-DOF pedestal on the loose link (no shaft): mass m, link law with k_b, k_b1, δ1.
fn bilinear_sdof(m: f64, kb: f64, kb1: f64, delta1: f64, law: LooseLaw) -> System {
    let mut sys = diag_system(&[m], &[0.0], &[kb]);
    sys.loose = Some(LooseLink {
        dof: 0,
        pedestal: 0,
        kb,
        kb1,
        delta1,
        law,
        k_in_matrix: kb,
    });
    sys
}

/// Reference: exact piecewise-harmonic solution of the undamped bilinear oscillator released
/// from y = −A: in y < 0 it swings at ω_b = √(k_b/m), in 0 ≤ y ≤ δ1 at ω₁ = √(k_b1/m);
/// period T = π/ω_b + π/ω₁.
#[test]
fn bilinear_oscillator_matches_piecewise_exact_solution() {
    let (m, kb, kb1, delta1, amp): (f64, f64, f64, f64, f64) = (1.0, 1.0e4, 1.0e3, 1.0, 0.01);
    let (wb, w1) = ((kb / m).sqrt(), (kb1 / m).sqrt());
    let exact = |t: f64| {
        let period = PI / wb + PI / w1;
        let mut tau = t % period;
        // Start at −A with zero velocity: a quarter of the stiff swing to reach 0.
        let quarter = PI / (2.0 * wb);
        if tau < quarter {
            return -amp * (wb * tau).cos();
        }
        tau -= quarter;
        if tau < PI / w1 {
            return amp * wb / w1 * (w1 * tau).sin();
        }
        tau -= PI / w1;
        -amp * (wb * tau).sin()
    };
    for solver in [Solver::Reference, Solver::Modal] {
        let sys = bilinear_sdof(m, kb, kb1, delta1, LooseLaw::Continuous);
        let period = PI / wb + PI / w1;
        let mut p = params(wb * 30.0 / PI, 2000, 0.0, 4.0 * period, 2000.0);
        p.initial = InitialState::Given {
            q: vec![-amp],
            v: vec![0.0],
        };
        p.solver = solver;
        let r = simulate_system(&sys, &[("y".into(), 0)], &p).unwrap();
        let mut err: f64 = 0.0;
        for (j, y) in r.channels[0].iter().enumerate() {
            err = err.max((y - exact(r.time(j))).abs());
        }
        let switches = r.stats.regime_switches;
        assert!(switches >= 6, "{solver:?}: only {switches} switches");
        assert!(err / (amp * wb / w1) < 2e-3, "{solver:?}: max error {err}");
    }
}

/// Reference: with k_b1 = k_b the loose link is linear, so the response equals the model
/// without a looseness table (same damping) to round-off.
#[test]
fn tight_loose_link_equals_linear_model() {
    let mut spec = presets::spec("ma2011").unwrap();
    let ped = &mut spec.pedestals[0];
    let l = ped.looseness.as_mut().unwrap();
    l.kb1_n_m = ped.ky_n_m;
    let cbl = l.cbl_ns_m;
    let loose = spec.validate().unwrap();
    let mut lin = spec.clone();
    lin.pedestals[0].looseness = None;
    lin.pedestals[0].cy_ns_m = cbl;
    let lin = lin.validate().unwrap();
    let p = params(4000.0, 256, 0.0, 0.3, 5000.0);
    for solver in [Solver::Reference, Solver::Modal] {
        let p = SimParams {
            solver,
            ..p.clone()
        };
        let a = simulate(&loose, &p).unwrap();
        let b = simulate(&lin, &p).unwrap();
        let scale = a.channels[0].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (x, y) in a.channels[0].iter().zip(&b.channels[0]) {
            assert!((x - y).abs() <= 1e-9 * scale, "{solver:?}");
        }
    }
}

/// Reference: the frequency-domain solution of (K − Ω²M + iΩ(C + ΩG)) X = F.
#[test]
fn preset_tight_steady_state_matches_frequency_domain() {
    let mut spec = presets::spec("ma2011").unwrap();
    spec.pedestals[0].looseness.as_mut().unwrap().kb1_n_m = 4e7;
    let model = spec.validate().unwrap();
    let rpm = 4000.0;
    let sys = assemble(&model, LinkStiffness::Tight);
    let x = harmonic_response(&sys, rpm * PI / 30.0).unwrap();
    let dof = model.probe_dof(&model.probes[0]);
    let pp_exact = 2.0 * x[dof].norm();
    // From rest: the transient must die out within the settle time.
    let r = simulate(&model, &params(rpm, 512, 1.5, 0.3, 20480.0)).unwrap();
    let pp = r.peak_to_peak(0);
    assert!(
        (pp - pp_exact).abs() / pp_exact < 2e-3,
        "time domain {pp} vs frequency domain {pp_exact}"
    );
}

#[test]
fn force_laws_are_continuous_with_finite_difference_tangent() {
    let law = LoosePedestal {
        kb: 4e7,
        kb1: 2.2e5,
        delta1: 1e-3,
        law: LooseLaw::Continuous,
    };
    for y0 in [0.0, 1e-3] {
        let h = 1e-12;
        let (a, b) = (law.force(y0 - h), law.force(y0 + h));
        // Continuous: |ΔF| ≤ (k_b + k_b1)·h across the kink, no jump.
        assert!(
            (a - b).abs() <= 1.0001 * (law.kb + law.kb1) * h,
            "continuous law jumps at {y0}: {}",
            a - b
        );
    }
    let secant = LoosePedestal {
        law: LooseLaw::Secant,
        ..law
    };
    let jump = secant.force(1e-3 + 1e-12) - secant.force(1e-3);
    assert!(
        (jump - (4e7 - 2.2e5) * 1e-3).abs() < 1e-3,
        "secant jump {jump}"
    );
    for l in [law, secant] {
        for y in [-2e-3, -1e-6, 1e-6, 5e-4, 0.999e-3, 1.001e-3, 3e-3] {
            let h = 1e-9;
            let fd = (l.force(y + h) - l.force(y - h)) / (2.0 * h);
            assert!(
                (fd - l.tangent(y)).abs() < 1e-6 * l.kb,
                "tangent at {y}: {fd} vs {}",
                l.tangent(y)
            );
        }
    }
}

fn preset_case(kb: f64, kb1: f64, delta1: f64, cbl: f64) -> rotordx::model::Model {
    let mut spec = presets::spec("ma2011").unwrap();
    LooseOverrides {
        kb: Some(kb),
        kb1: Some(kb1),
        delta1: Some(delta1),
        cbl: Some(cbl),
        ..Default::default()
    }
    .apply(&mut spec)
    .unwrap();
    spec.validate().unwrap()
}

fn max_diff(a: &[f64], b: &[f64]) -> (f64, f64) {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    (diff, scale)
}

/// Independent implementations of the same discrete map (LU step vs diagonalised map) agree
/// to round-off on tight and subharmonic cases over the whole run, with identical counters.
/// The impacting case (k_b = 4e8, δ1 = 8 µm, Table 7) is chaotic: round-off differences grow
/// exponentially (measured: 2e-16 m at 0.01 s, 2e-12 m at 0.1 s), so the paths agree to
/// round-off over the first 0.05 s and statistically (p-p within 5 %) over 0.6 s.
#[test]
fn modal_map_equals_reference_on_tight_subharmonic_and_impacting_cases() {
    let cases = [
        ("tight", preset_case(4e7, 4e7, 1e-3, 2e5)),
        ("P-3", preset_case(4e7, 2.2e5, 1e-3, 2e3)),
        ("impacting", preset_case(4e8, 2.2e5, 8e-6, 2e3)),
    ];
    for (name, model) in &cases {
        let p = params(4000.0, 512, 0.0, 0.6, 10240.0);
        let a = simulate(
            model,
            &SimParams {
                solver: Solver::Reference,
                ..p.clone()
            },
        )
        .unwrap();
        let b = simulate(
            model,
            &SimParams {
                solver: Solver::Modal,
                ..p.clone()
            },
        )
        .unwrap();
        assert_eq!(b.solver, Solver::Modal);
        assert_eq!(a.stats.steps, b.stats.steps, "{name}");
        if *name == "impacting" {
            let early = 512; // 0.05 s at 10240 Hz
            let (diff, scale) = max_diff(&a.channels[0][..early], &b.channels[0][..early]);
            assert!(
                diff <= 1e-8 * scale,
                "{name}: early difference {diff} vs scale {scale}"
            );
            let (ppa, ppb) = (a.peak_to_peak(0), b.peak_to_peak(0));
            assert!((ppa - ppb).abs() < 0.05 * ppa, "{name}: p-p {ppa} vs {ppb}");
            assert_eq!(
                a.contact,
                Some(true),
                "the impacting case must reach the bolt head"
            );
            assert!(a.stats.regime_switches > 100);
        } else {
            let (diff, scale) = max_diff(&a.channels[0], &b.channels[0]);
            assert!(
                diff <= 1e-9 * scale,
                "{name}: max difference {diff} vs scale {scale}"
            );
            assert_eq!(
                a.stats,
                Stats {
                    factorizations: a.stats.factorizations,
                    ..b.stats
                },
                "{name}"
            );
        }
    }
}

#[test]
fn secant_law_is_handled_on_the_jump() {
    let mut spec = presets::spec("ma2011").unwrap();
    LooseOverrides {
        kb: Some(4e8),
        kb1: Some(2.2e5),
        delta1: Some(8e-6),
        cbl: Some(2e3),
        law: Some(LooseLaw::Secant),
        ..Default::default()
    }
    .apply(&mut spec)
    .unwrap();
    let model = spec.validate().unwrap();
    let p = params(4000.0, 512, 0.0, 0.3, 10240.0);
    let a = simulate(
        &model,
        &SimParams {
            solver: Solver::Reference,
            ..p.clone()
        },
    )
    .unwrap();
    let b = simulate(
        &model,
        &SimParams {
            solver: Solver::Modal,
            ..p
        },
    )
    .unwrap();
    assert!(a.channels[0].iter().all(|v| v.is_finite()));
    assert!(
        a.stats.boundary_steps > 0 && b.stats.boundary_steps > 0,
        "the jump must be met"
    );
    // Chaotic like the continuous case: round-off agreement early, statistics later.
    let (diff, scale) = max_diff(&a.channels[0][..400], &b.channels[0][..400]);
    assert!(diff <= 1e-8 * scale, "secant: early difference {diff}");
    assert!((a.peak_to_peak(0) - b.peak_to_peak(0)).abs() < 0.05 * a.peak_to_peak(0));
}

#[test]
fn counters_are_pinned_for_a_tight_run() {
    // Constant speed, 0.1 s at 4000 rev/min and 512 steps/rev: 6.67 revolutions → 3414 steps
    // (+2 for the interpolation stencil); the tight link never changes stiffness, but regime
    // labels still switch at each zero crossing of y_b.
    let mut spec = presets::spec("ma2011").unwrap();
    spec.pedestals[0].looseness.as_mut().unwrap().kb1_n_m = 4e7;
    let model = spec.validate().unwrap();
    let p = params(4000.0, 512, 0.0, 0.1, 10240.0);
    let r = simulate(
        &model,
        &SimParams {
            solver: Solver::Reference,
            ..p
        },
    )
    .unwrap();
    let dt = 2.0 * PI / (4000.0 * PI / 30.0 * 512.0);
    let expected_steps = ((0.1 - 1.0 / 10240.0) / dt).ceil() as usize + 2;
    assert!(
        r.stats.steps.abs_diff(expected_steps) <= 2,
        "{} vs {expected_steps}",
        r.stats.steps
    );
    assert!(r.stats.factorizations <= 3);
    assert_eq!(r.len(), 1024);
}

#[test]
fn speed_ramp_runs_on_the_reference_path() {
    let model = presets::ma2011();
    let p = SimParams {
        speed: SpeedProfile::Ramp {
            from: 1000.0,
            to: 2000.0,
        },
        steps_per_rev: 64,
        settle_s: 0.0,
        duration_s: 0.3,
        fs_hz: 2000.0,
        ..SimParams::default()
    };
    let r = simulate(&model, &p).unwrap();
    assert_eq!(r.solver, Solver::Reference);
    assert!(r.stats.factorizations > 100, "a ramp refactorises per step");
    let modal = SimParams {
        solver: Solver::Modal,
        ..p
    };
    assert!(simulate(&model, &modal).is_err());
}

#[test]
fn divergence_and_bad_parameters_are_errors() {
    let mut spec = presets::spec("ma2011").unwrap();
    spec.unbalances[0].mr_kg_m = 1e12;
    let model = spec.validate().unwrap();
    let e = simulate(&model, &params(4000.0, 64, 0.0, 0.05, 1000.0)).unwrap_err();
    assert!(matches!(e, DynamicsError::Diverged { .. }), "{e}");
    assert!(e.to_string().contains("step"), "{e}");
    let bad = SimParams {
        steps_per_rev: 4,
        ..SimParams::default()
    };
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("steps_per_rev"));
    let bad = SimParams {
        fs_hz: 1e9,
        ..SimParams::default()
    };
    assert!(bad.validate().unwrap_err().to_string().starts_with("fs"));
    let bad = SimParams {
        newmark: NewmarkParams {
            beta: 0.1,
            gamma: 0.5,
        },
        ..SimParams::default()
    };
    assert!(bad.validate().unwrap_err().to_string().starts_with("beta"));
}

/// Reference: a pure tone through the recorder's 4-point interpolation (error O(dt⁴)).
#[test]
fn recorder_resamples_with_fourth_order_accuracy() {
    let (dt, f) = (1e-4, 50.0);
    let mut rec = Recorder::new(1, dt, 0.013, 3000.0, 500);
    let mut n = 0;
    while !rec.done() {
        if rec.wants(n) {
            rec.push(n, &[(2.0 * PI * f * n as f64 * dt).sin()]);
        }
        n += 1;
    }
    let out = rec.finish();
    for (j, v) in out[0].iter().enumerate() {
        let t = 0.013 + j as f64 / 3000.0;
        assert!((v - (2.0 * PI * f * t).sin()).abs() < 1e-6, "sample {j}");
    }
}

/// Reference: `simulate` of each model on its own (its own eigen-decomposition). One map
/// shared across k_b1/k_b and δ1 values (`LawSweep`) gives the same samples bit for bit; a
/// model with another c_bl (a different linear part) falls back to a fresh simulation.
#[test]
fn law_sweep_shares_one_map_and_matches_simulate() {
    let base = presets::spec("ma2011").unwrap();
    let p = params(4000.0, 256, 0.2, 0.1, 5000.0).validate().unwrap();
    let sweep = LawSweep::new(&base.clone().validate().unwrap(), &p).expect("a modal map");
    for (ratio, delta1, cbl) in [
        (0.3, None, None),
        (0.0055, None, None),
        (0.02, Some(5e-5), None),
        (0.02, None, Some(3e3)),
    ] {
        let mut spec = base.clone();
        let kb = spec.pedestals[0].ky_n_m;
        let l = spec.pedestals[0].looseness.as_mut().unwrap();
        l.kb1_n_m = ratio * kb;
        if let Some(d) = delta1 {
            l.delta1_m = d;
        }
        if let Some(c) = cbl {
            l.cbl_ns_m = c;
        }
        let model = spec.validate().unwrap();
        assert_eq!(sweep.reuses(&model), cbl.is_none(), "c_bl {cbl:?}");
        let shared = sweep.simulate(&model, &p).unwrap();
        let own = rotordx::dynamics::simulate(&model, &p).unwrap();
        assert_eq!(
            shared.channels, own.channels,
            "k_b1/k_b {ratio}, δ1 {delta1:?}, c_bl {cbl:?}"
        );
    }
}

/// A response of three probes becomes a [`rotordx::signal::Signal`] (the third channel was
/// a second `z`, a duplicate name the signal refuses): `y`, `z`, `ch3`, and the features
/// read the first two exactly as from the two-probe response.
#[test]
fn a_three_probe_response_becomes_a_signal_with_unique_names() {
    let model = presets::ma2011();
    let run = |probes: &[&str]| {
        let p = SimParams {
            speed: SpeedProfile::Constant(4000.0),
            settle_s: 0.2,
            duration_s: 0.5,
            probes: probes.iter().map(|p| p.to_string()).collect(),
            ..SimParams::default()
        };
        simulate(&model, &p).unwrap().to_signal().unwrap()
    };
    let three = run(&["n6y", "n6z", "ped_left_y"]);
    let names: Vec<&str> = three.channels().iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["y", "z", "ch3"]);
    let two = run(&["n6y", "n6z"]);
    let cfg = rotordx::features::FeatureConfig::default();
    let f3 = rotordx::features::extract(&three, &cfg).unwrap();
    let f2 = rotordx::features::extract(&two, &cfg).unwrap();
    let bits = |f: &rotordx::features::FeatureVector| {
        f.iter()
            .map(|(_, v)| v.map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&f3), bits(&f2));
}
