//! The reduced modal analysis ([`ModalMethod::Reduced`], the `rotordx modal` default) against
//! the full state-space eigen-decomposition and against an independent exact method: each
//! full eigenvalue polished by nonlinear inverse iteration on `(λ²M + λD + K)x = 0`
//! ([`refine_mode`], which drives the smallest singular value of Q(λ) to round-off).

use rotordx::fe::{assemble, LinkStiffness};
use rotordx::modal::*;

#[test]
fn reduced_campbell_and_critical_speeds_match_the_full_decomposition() {
    let model = rotordx::model::presets::ma2011();
    let sys = assemble(&model, LinkStiffness::Tight);
    let params = ModalParams::default().validate().unwrap();
    assert!(matches!(params.method, ModalMethod::Reduced { .. }));
    let red = analyse(&model, &params).unwrap();
    let f_max = red.campbell_f_max_hz.unwrap();
    assert!((f_max - 4.0 * 8000.0 / 60.0).abs() < 1e-9);
    let two_pi = 2.0 * std::f64::consts::PI;
    let (mut worst_full, mut worst_exact, mut worst_full_vs_exact) = (0.0f64, 0.0f64, 0.0f64);
    // Every tenth speed of the grid (0, 1000, …, 8000 rev/min).
    for (i, &rpm) in red.campbell.rpm.iter().enumerate().step_by(10) {
        let w = rpm_to_rad_s(rpm);
        let a = state_matrix(&sys, w).unwrap();
        let e = rotordx::linalg::eig(&a).unwrap();
        let reduced = &red.campbell.modes[i];
        assert!(reduced.iter().all(|m| m.omega_d <= two_pi * f_max));
        let n = sys.len();
        for (k, l) in e.values.iter().enumerate() {
            let zeta = -l.re / l.norm();
            // The lightly damped modes the Campbell figure draws, inside the basis' range.
            if !(l.im > 0.0 && l.im < 0.98 * two_pi * f_max && zeta < CRITICAL_DAMPING_CUTOFF) {
                continue;
            }
            let x = e.vectors.column(k).rows(0, n).into_owned();
            let (exact, _) = refine_mode(&sys, w, *l, &x);
            let r = reduced
                .iter()
                .min_by(|p, q| {
                    (p.omega_d - l.im)
                        .abs()
                        .total_cmp(&(q.omega_d - l.im).abs())
                })
                .expect("a reduced mode");
            worst_full = worst_full.max((r.omega_d - l.im).abs() / l.im);
            worst_exact = worst_exact.max((r.omega_d - exact.im).abs() / exact.im);
            worst_full_vs_exact = worst_full_vs_exact.max((l.im - exact.im).abs() / exact.im);
            assert!(
                (r.damping_ratio - zeta).abs() < 1e-4,
                "{rpm} rev/min, {:.1} Hz: ζ {} vs {zeta}",
                l.im / two_pi,
                r.damping_ratio
            );
        }
        // No spurious reduced modes: each has a full partner.
        for r in reduced
            .iter()
            .filter(|m| m.damping_ratio < CRITICAL_DAMPING_CUTOFF)
        {
            let near = e
                .values
                .iter()
                .map(|l| (l.im - r.omega_d).abs() / r.omega_d)
                .fold(f64::INFINITY, f64::min);
            assert!(
                near < 1e-4,
                "{rpm} rev/min: reduced mode {:.2} Hz has no full partner ({near:.1e})",
                r.freq_hz()
            );
        }
    }
    eprintln!(
        "Campbell: reduced vs full eig {worst_full:.2e}, reduced vs exact {worst_exact:.2e}, full eig vs exact {worst_full_vs_exact:.2e}"
    );
    assert!(worst_full < 1e-4 && worst_exact < 1e-4);
    // Critical speeds: the same crossings, within 1e-4 relative (the full path's own
    // eigenvalue error is a few 1e-5, printed above).
    let full = |s: &rotordx::fe::System| critical_speeds(s, 0.0, 8000.0, 100.0).unwrap();
    for (list, reference) in [
        (&red.critical_speeds, full(&sys.undamped())),
        (&red.damped_critical_speeds, full(&sys)),
    ] {
        assert_eq!(list.len(), reference.len());
        for (a, b) in list.iter().zip(&reference) {
            let d = (a.rpm - b.rpm).abs() / b.rpm;
            eprintln!(
                "critical speed {:.2} vs full {:.2} rev/min ({d:.1e})",
                a.rpm, b.rpm
            );
            assert!(d < 1e-4, "{} vs {}", a.rpm, b.rpm);
            assert_eq!(a.whirl, b.whirl);
        }
    }
}

#[test]
fn full_method_is_the_reference_path() {
    let model = rotordx::model::presets::ma2011();
    let p = ModalParams {
        rpm_hi: 2000.0,
        rpm_step: 1000.0,
        method: ModalMethod::Full,
        ..ModalParams::default()
    }
    .validate()
    .unwrap();
    let r = analyse(&model, &p).unwrap();
    assert!(r.campbell_f_max_hz.is_none());
    let sys = assemble(&model, LinkStiffness::Tight);
    let m = modes(&sys, rpm_to_rad_s(1000.0)).unwrap();
    assert_eq!(r.campbell.modes[1].len(), m.len());
    // A basis below the speed range is refused with a clear error.
    let red = ReducedModal::new(&sys, 10.0, 2.0).unwrap();
    assert!(critical_speeds_in(&sys, Some(&red), 0.0, 8000.0, 100.0).is_err());
}

/// The default parameters pass their own check, so `ValidModalParams::default()` is valid.
#[test]
fn default_modal_params_are_valid() {
    assert_eq!(
        ModalParams::default().validate().unwrap(),
        rotordx::modal::ValidModalParams::default()
    );
    let bad = ModalParams {
        rpm_step: 0.0,
        ..ModalParams::default()
    };
    assert!(bad.validate().is_err());
}
