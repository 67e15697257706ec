//! Finite elements and modal analysis against closed forms (reference kind (a): analytic).

use crate::common::*;
use rotordx::fe::element::{Section, ShaftMatrices};
use rotordx::fe::{assemble, LinkStiffness};
use rotordx::modal::{self, natural_frequencies, Whirl};
use rotordx::model::{Dir, DiscSpec};
use std::f64::consts::PI;

fn g_of(e: f64, nu: f64) -> f64 {
    e / (2.0 * (1.0 + nu))
}

/// Reference: closed-form Timoshenko element stiffness (Przemieniecki), independent of the
/// quadrature that builds the element.
#[test]
fn element_stiffness_matches_closed_form() {
    for (l, d) in [(0.05, 0.04), (0.3, 0.02), (0.02, 0.1)] {
        let sec = Section::tube(d, 0.0);
        let g = g_of(STEEL_E, STEEL_NU);
        let m = ShaftMatrices::new(l, sec, STEEL_E, g, STEEL_RHO, 0.886);
        let k = ShaftMatrices::closed_form_stiffness(l, STEEL_E * sec.inertia, m.phi);
        let scale = k.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        for r in 0..4 {
            for c in 0..4 {
                assert!(
                    (m.stiffness[r][c] - k[r][c]).abs() < 1e-12 * scale,
                    "({r},{c})"
                );
            }
        }
        // Translational mass sums to the element mass in each plane (rigid translation).
        let total: f64 = [0, 2]
            .iter()
            .flat_map(|&r| [0, 2].map(|c| m.mass_translational[r][c]))
            .sum();
        assert!(rel(total, STEEL_RHO * sec.area * l) < 1e-12);
    }
}

fn pinned_pinned_frequencies(length: f64, d: f64, n_el: usize, kappa: Option<f64>) -> Vec<f64> {
    let model = uniform_shaft(length, d, n_el, STEEL_RHO, kappa)
        .validate()
        .unwrap();
    let sys = assemble(&model, LinkStiffness::Tight);
    let dm = &model.dofs;
    let fixed = [
        dm.node(0, Dir::Y),
        dm.node(0, Dir::Z),
        dm.node(n_el, Dir::Y),
        dm.node(n_el, Dir::Z),
    ];
    let s = sys.constrained(&fixed);
    natural_frequencies(&s.m, &s.k).unwrap()
}

/// Reference: Euler–Bernoulli pinned–pinned beam, ω_n = (nπ/L)² √(EI/ρA).
#[test]
fn slender_pinned_beam_matches_euler_bernoulli() {
    let (l, d) = (1.0, 0.005);
    let sec = Section::tube(d, 0.0);
    let f = pinned_pinned_frequencies(l, d, 12, None);
    for n in 1..=3 {
        let w =
            (n as f64 * PI / l).powi(2) * (STEEL_E * sec.inertia / (STEEL_RHO * sec.area)).sqrt();
        let exact = w / (2.0 * PI);
        // y and z planes give the same frequency twice.
        let fe = f[2 * (n - 1)];
        assert!(rel(fe, exact) < 1e-3, "mode {n}: {fe} vs {exact}");
        assert!(rel(f[2 * n - 1], exact) < 1e-3);
    }
}

/// Reference: exact Timoshenko pinned–pinned frequencies, the lower root of
/// (ρAω² − κGAk²)(ρIω² − EIk² − κGA) + (κGAk)² = 0 with k = nπ/L.
#[test]
fn stubby_pinned_beam_matches_timoshenko_and_is_below_euler_bernoulli() {
    let (l, d, kappa) = (0.4, 0.1, 0.886);
    let sec = Section::tube(d, 0.0);
    let (a, i) = (sec.area, sec.inertia);
    let g = g_of(STEEL_E, STEEL_NU);
    let f = pinned_pinned_frequencies(l, d, 40, Some(kappa));
    for n in 1..=2 {
        let k = n as f64 * PI / l;
        let (ra, ri, kga, ei) = (STEEL_RHO * a, STEEL_RHO * i, kappa * g * a, STEEL_E * i);
        // Quadratic in x = ω²: (ra x − kga k²)(ri x − ei k² − kga) + kga² k² = 0
        let qa = ra * ri;
        let qb = -(ra * (ei * k * k + kga) + ri * kga * k * k);
        let qc = kga * k * k * (ei * k * k + kga) - kga * kga * k * k;
        let x = (-qb - (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let exact = x.sqrt() / (2.0 * PI);
        let eb = k * k * (ei / ra).sqrt() / (2.0 * PI);
        let fe = f[2 * (n - 1)];
        assert!(
            rel(fe, exact) < 1e-3,
            "mode {n}: FE {fe} vs Timoshenko {exact}"
        );
        assert!(
            exact < 0.97 * eb,
            "shear must lower mode {n} noticeably: {exact} vs EB {eb}"
        );
    }
}

/// Reference: a free–free beam has 2 rigid-body modes per plane and its first flexible
/// frequency follows (β₁L)² √(EI/ρAL⁴) with β₁L = 4.730041.
#[test]
fn free_free_beam_has_rigid_body_modes() {
    let (l, d) = (1.0, 0.01);
    let model = uniform_shaft(l, d, 16, STEEL_RHO, None).validate().unwrap();
    let sys = assemble(&model, LinkStiffness::Tight);
    let f = natural_frequencies(&sys.m, &sys.k).unwrap();
    let sec = Section::tube(d, 0.0);
    let exact = 4.730041f64.powi(2)
        * (STEEL_E * sec.inertia / (STEEL_RHO * sec.area * l.powi(4))).sqrt()
        / (2.0 * PI);
    for (i, fi) in f.iter().take(4).enumerate() {
        assert!(*fi < 1e-4 * exact, "rigid mode {i} at {fi} Hz");
    }
    assert!(rel(f[4], exact) < 2e-3, "{} vs {exact}", f[4]);
}

/// Reference: Jeffcott rotor, disc on a (nearly) massless pinned–pinned shaft at mid-span:
/// ω = √(k/m), k = 1/(L³/48EI + L/4κGA). The shaft density is 10⁻⁴ of steel (mass ratio ~10⁻⁵,
/// frequency effect ~10⁻⁵); far lighter makes M so ill-conditioned that round-off dominates.
#[test]
fn jeffcott_disc_matches_sqrt_k_over_m() {
    let (l, d, mass, kappa) = (0.6, 0.02, 10.0, 0.886);
    let mut spec = uniform_shaft(l, d, 8, STEEL_RHO * 1e-4, Some(kappa));
    spec.discs.push(DiscSpec {
        name: None,
        node: 5,
        mass_kg: mass,
        polar_inertia_kg_m2: 0.0,
        diametral_inertia_kg_m2: 0.0,
    });
    let model = spec.validate().unwrap();
    let sys = assemble(&model, LinkStiffness::Tight);
    let dm = &model.dofs;
    let s = sys.constrained(&[
        dm.node(0, Dir::Y),
        dm.node(0, Dir::Z),
        dm.node(8, Dir::Y),
        dm.node(8, Dir::Z),
    ]);
    let f = natural_frequencies(&s.m, &s.k).unwrap();
    let sec = Section::tube(d, 0.0);
    let g = g_of(STEEL_E, STEEL_NU);
    let k = 1.0 / (l.powi(3) / (48.0 * STEEL_E * sec.inertia) + l / (4.0 * kappa * g * sec.area));
    let exact = (k / mass).sqrt() / (2.0 * PI);
    let flexible: Vec<f64> = f.into_iter().filter(|v| *v > 1e-3 * exact).collect();
    assert!(rel(flexible[0], exact) < 1e-4, "{} vs {exact}", flexible[0]);
    assert!(rel(flexible[1], exact) < 1e-4);
}

/// Reference: overhung disc on a massless cantilever. With r = y + iz, φ = θy + iθz and
/// signed whirl ω (ω > 0 forward), the tip equations give the closed-form characteristic
/// polynomial (k₁₁ − mω²)(k₂₂ − I_d ω² + I_p Ω ω) − k₁₂² = 0, whose roots we find by
/// bisection independently of the FE code.
#[test]
fn overhung_disc_gyroscopic_split_matches_closed_form() {
    let (l, d, kappa) = (0.5, 0.03, 0.886);
    let (mass, ip, id) = (8.0, 0.12, 0.06);
    let mut spec = uniform_shaft(l, d, 4, STEEL_RHO * 1e-4, Some(kappa));
    spec.discs.push(DiscSpec {
        name: None,
        node: 5,
        mass_kg: mass,
        polar_inertia_kg_m2: ip,
        diametral_inertia_kg_m2: id,
    });
    let model = spec.validate().unwrap();
    let sys = assemble(&model, LinkStiffness::Tight);
    let dm = &model.dofs;
    let fixed: Vec<usize> = [Dir::Y, Dir::Z, Dir::ThetaY, Dir::ThetaZ]
        .iter()
        .map(|&dir| dm.node(0, dir))
        .collect();
    let s = sys.constrained(&fixed);
    // Tip stiffness of a clamped Timoshenko beam (the element is exact in statics).
    let sec = Section::tube(d, 0.0);
    let g = g_of(STEEL_E, STEEL_NU);
    let phi = 12.0 * STEEL_E * sec.inertia / (kappa * g * sec.area * l * l);
    let kk = ShaftMatrices::closed_form_stiffness(l, STEEL_E * sec.inertia, phi);
    let (k11, k12, k22) = (kk[2][2], kk[2][3], kk[3][3]);
    let spin = 300.0;
    let char_poly = |w: f64| (k11 - mass * w * w) * (k22 - id * w * w + ip * spin * w) - k12 * k12;
    let root = |mut a: f64, mut b: f64| {
        for _ in 0..200 {
            let c = 0.5 * (a + b);
            if char_poly(a).signum() == char_poly(c).signum() {
                a = c
            } else {
                b = c
            }
        }
        0.5 * (a + b)
    };
    // Lowest forward (ω > 0) and backward (ω < 0) roots: scan for the first sign change.
    let first_root = |sign: f64| {
        let mut w = 1.0;
        while char_poly(sign * w).signum() == char_poly(sign * (w + 1.0)).signum() {
            w += 1.0;
        }
        root(sign * w, sign * (w + 1.0)).abs()
    };
    let (fw, bw) = (first_root(1.0), first_root(-1.0));
    assert!(fw > bw, "forward must be stiffened");
    let ms = modal::modes(&s, spin).unwrap();
    let forward = ms.iter().find(|m| m.whirl == Whirl::Forward).unwrap();
    let backward = ms.iter().find(|m| m.whirl == Whirl::Backward).unwrap();
    assert!(
        rel(forward.omega_d, fw) < 2e-4,
        "{} vs {fw}",
        forward.omega_d
    );
    assert!(
        rel(backward.omega_d, bw) < 2e-4,
        "{} vs {bw}",
        backward.omega_d
    );
}

/// Reference: the paper (Ma et al. 2011, §3): first critical speed 4135 rev/min; the
/// anisotropic supports split it into a backward crossing below the forward one.
#[test]
fn preset_first_forward_critical_is_4135_rpm() {
    let model = rotordx::model::presets::ma2011();
    let sys = assemble(&model, LinkStiffness::Tight);
    sys.check_invariants(&model).unwrap();
    let cs = modal::critical_speeds(&sys.undamped(), 1000.0, 8000.0, 200.0).unwrap();
    let fwd = cs.iter().find(|c| c.whirl == Whirl::Forward).unwrap();
    assert!(
        rel(fwd.rpm, 4135.0) < 3e-3,
        "first forward critical {}",
        fwd.rpm
    );
    let bwd = cs.iter().find(|c| c.whirl == Whirl::Backward).unwrap();
    assert!(
        bwd.rpm < fwd.rpm,
        "backward {} must lie below forward {}",
        bwd.rpm,
        fwd.rpm
    );
}

/// Calibration recovers a target and never touches the spec.
#[test]
fn calibration_hits_target_critical_speed() {
    let spec = rotordx::model::presets::spec("ma2011").unwrap();
    let before = spec.clone();
    let cal = modal::calibrate(&spec, &modal::CalibrationTarget::DiscMass(1), 4000.0).unwrap();
    assert!(rel(cal.achieved_rpm, 4000.0) < 1e-4);
    assert!(
        cal.value > 26.97,
        "a lower critical speed needs a heavier impeller, got {}",
        cal.value
    );
    assert_eq!(spec, before);
}

/// Property test (seeded): random valid rotors give M SPD, K and C symmetric, G skew.
#[test]
fn random_models_satisfy_matrix_invariants() {
    let mut rng = Rng::from_seed(0x5EED_0001);
    for case in 0..40 {
        let n_el = 2 + (rng.next_u64() % 10) as usize;
        let mut spec = uniform_shaft(
            rng.range(0.2, 2.0),
            rng.range(0.01, 0.2),
            n_el,
            rng.range(1000.0, 9000.0),
            None,
        );
        spec.shaft[0].inner_diameter_m = spec.shaft[0].outer_diameter_m * rng.range(0.0, 0.8);
        for b in &mut spec.bearings {
            b.kyy_n_m = rng.range(1e5, 1e9);
            b.kzz_n_m = rng.range(1e5, 1e9);
            b.cyy_ns_m = rng.range(0.0, 1e4);
            b.czz_ns_m = rng.range(0.0, 1e4);
        }
        spec.discs.push(DiscSpec {
            name: None,
            node: 1 + (rng.next_u64() as usize % (n_el + 1)),
            mass_kg: rng.range(0.1, 100.0),
            polar_inertia_kg_m2: rng.range(0.0, 1.0),
            diametral_inertia_kg_m2: rng.range(0.0, 0.5),
        });
        let model = spec.validate().unwrap();
        let sys = assemble(&model, LinkStiffness::Tight);
        sys.check_invariants(&model)
            .unwrap_or_else(|e| panic!("case {case}: {e}"));
        let n = sys.len();
        for i in 0..n {
            assert_eq!(sys.g[(i, i)], 0.0);
            for j in 0..n {
                assert!((sys.g[(i, j)] + sys.g[(j, i)]).abs() <= 1e-14 * sys.g.amax());
            }
        }
    }
}

/// Reference: Hutchinson (2001) closed form for a solid circle, 6(1+ν)²/(7+12ν+4ν²).
#[test]
fn default_shear_coefficient_is_hutchinsons() {
    let k = rotordx::model::hutchinson_shear_coefficient(0.3, 0.0);
    assert!((k - 10.14 / 10.96).abs() < 1e-12, "{k}");
}
