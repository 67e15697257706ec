//! Rotor families (`models/rotors/*.toml`, the presets beside `ma2011`): each validates,
//! keeps the diagnosis convention, and has the property that defines it.
//!
//! Kinds of reference: (a) an independent method — the exact Euler–Bernoulli frequency
//! equation of a uniform beam with a mid-span point mass on spring–mass–spring supports,
//! solved by bisection, for `flexible_long`; for the other families the property that
//! defines them, computed with the project's modal module (undamped 1X critical speeds).

use crate::common::rel;
use nalgebra::Matrix5;
use rotordx::fe::{assemble, LinkStiffness};
use rotordx::modal::{self, critical_speeds, undamped_natural_frequencies, Whirl};
use rotordx::model::{presets, Model, RotorSpec};

/// The running range every training spec draws from (rev/min).
const RPM_RANGE: (f64, f64) = (1500.0, 7000.0);

fn family(name: &str) -> (RotorSpec, Model) {
    let spec = presets::spec(name).unwrap();
    let model = spec.clone().validate().unwrap();
    (spec, model)
}

/// Undamped 1X critical speeds (tight loose link) in `[lo, hi]` rev/min.
fn criticals(model: &Model, lo: f64, hi: f64, step: f64) -> Vec<modal::CriticalSpeed> {
    let sys = assemble(model, LinkStiffness::Tight).undamped();
    critical_speeds(&sys, lo, hi, step).unwrap()
}

fn first_forward(model: &Model, lo: f64, hi: f64, step: f64) -> f64 {
    criticals(model, lo, hi, step)
        .into_iter()
        .find(|c| c.whirl == Whirl::Forward)
        .unwrap_or_else(|| panic!("{}: no forward critical in {lo}–{hi}", model.name))
        .rpm
}

#[test]
fn every_family_validates_and_keeps_the_diagnosis_convention() {
    assert!(
        presets::NAMES.len() >= 5,
        "at least four families besides ma2011"
    );
    for name in presets::NAMES {
        let (spec, model) = family(name);
        assert_eq!(spec.name, *name);
        // The loose pedestal is the left one, pedestals[0].
        let left = spec.pedestals.first().unwrap();
        assert!(
            left.looseness.is_some(),
            "{name}: pedestals[0] must be loose"
        );
        let journal = spec
            .bearings
            .iter()
            .find(|b| b.pedestal.as_deref() == Some(left.name.as_str()))
            .unwrap_or_else(|| panic!("{name}: no bearing on the loose pedestal"))
            .node;
        for (probe, dir) in [("n6y", "y"), ("n6z", "z")] {
            let p = spec
                .probes
                .iter()
                .find(|p| p.name == probe)
                .unwrap_or_else(|| panic!("{name}: no probe {probe}"));
            assert_eq!(p.node, Some(journal), "{name}: {probe} on the left journal");
            assert_eq!(p.dir, dir);
        }
        // Left is left: the loose pedestal's journal is the leftmost bearing on a pedestal.
        let leftmost = spec
            .bearings
            .iter()
            .filter(|b| b.pedestal.is_some())
            .map(|b| b.node)
            .min()
            .unwrap();
        assert_eq!(journal, leftmost, "{name}");
        // Realistic industrial values (the ranges of the brief).
        for b in spec.bearings.iter().filter(|b| b.pedestal.is_some()) {
            for k in [b.kyy_n_m, b.kzz_n_m] {
                assert!((1e7..=1e9).contains(&k), "{name}: bearing k {k}");
            }
        }
        for p in &spec.pedestals {
            assert!((10.0..=200.0).contains(&p.mass_kg), "{name}: pedestal mass");
            for k in [p.ky_n_m, p.kz_n_m] {
                assert!((1e6..=1e9).contains(&k), "{name}: foundation k {k}");
            }
        }
        assert!(!model.unbalances.is_empty(), "{name}: needs an unbalance");
    }
}

/// Determinant of the 5×5 boundary-condition matrix of the symmetric mode of a uniform
/// Euler–Bernoulli beam of span `l` with a point mass `m_disc` at mid-span, each end on a
/// bearing spring `kb` to a pedestal mass `mp` on a foundation spring `kf`, at ω (rad/s):
///
/// ```text
/// w = A cosh βx + B sinh βx + C cos βx + D sin βx,   β⁴ = ρA ω² / EI,   x ∈ [0, l/2]
/// x = 0:    w'' = 0,   EI w''' + kb (w − p) = 0,   (kf + kb − mp ω²) p − kb w = 0
/// x = l/2:  w' = 0,    EI w''' + (m_disc/2) ω² w = 0
/// ```
/// (the point mass is halved by the symmetry plane; its inertias do not enter because the
/// slope vanishes there). Rows are scaled to O(1) entries.
#[allow(clippy::too_many_arguments)]
fn beam_det(w: f64, ei: f64, rho_a: f64, l: f64, m_disc: f64, kb: f64, kf: f64, mp: f64) -> f64 {
    let beta = (rho_a * w * w / ei).powf(0.25);
    let h = l / 2.0;
    let (ch, sh, c, s) = (
        (beta * h).cosh(),
        (beta * h).sinh(),
        (beta * h).cos(),
        (beta * h).sin(),
    );
    let eb3 = ei * beta.powi(3);
    let q = m_disc / 2.0 * w * w / eb3;
    let a = kb / eb3;
    Matrix5::from_row_slice(&[
        1.0,
        0.0,
        -1.0,
        0.0,
        0.0, //
        a,
        1.0,
        a,
        -1.0,
        -a, //
        -1.0,
        0.0,
        -1.0,
        0.0,
        (kf + kb - mp * w * w) / kb, //
        sh,
        ch,
        -s,
        c,
        0.0, //
        sh + q * ch,
        ch + q * sh,
        s + q * c,
        -c + q * s,
        0.0,
    ])
    .determinant()
}

/// Lowest root of `f` above `w0`, scanning in steps of `dw`, then bisection.
fn lowest_root(f: impl Fn(f64) -> f64, w0: f64, dw: f64) -> f64 {
    let mut a = w0;
    while f(a).signum() == f(a + dw).signum() {
        a += dw;
        assert!(a < 1e5, "no root");
    }
    let (mut lo, mut hi) = (a, a + dw);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid).signum() == f(lo).signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Reference (a): the exact frequency equation above. The FE model adds shear and rotary
/// inertia (Timoshenko) and, when spinning, the shaft's own gyroscopic moments; for a span of
/// 30 diameters these lower the first frequency by about 0.1 % (measured: 14.731 vs 14.748 Hz).
#[test]
fn flexible_long_first_mode_matches_the_beam_closed_form() {
    let (spec, model) = family("flexible_long");
    // The closed form applies: one uniform segment between bearings at the shaft ends, one
    // disc at mid-span, identical isotropic supports.
    assert_eq!(spec.shaft.len(), 1);
    let seg = &spec.shaft[0];
    assert_eq!(seg.inner_diameter_m, 0.0);
    let x = &spec.nodes.x_m;
    let l = x[x.len() - 1] - x[0];
    let disc = &spec.discs[0];
    assert_eq!(spec.discs.len(), 1);
    assert!(
        (x[disc.node - 1] - l / 2.0).abs() < 1e-12,
        "disc at mid-span"
    );
    let sup: Vec<_> = spec
        .bearings
        .iter()
        .filter(|b| b.pedestal.is_some())
        .collect();
    assert_eq!(
        (sup[0].node, sup[1].node),
        (1, x.len()),
        "bearings at the shaft ends"
    );
    for b in &spec.bearings {
        assert_eq!(b.kyy_n_m, b.kzz_n_m, "isotropic bearings");
        assert_eq!(
            b.kyy_n_m,
            if b.pedestal.is_some() {
                sup[0].kyy_n_m
            } else {
                0.0
            }
        );
    }
    let (p0, p1) = (&spec.pedestals[0], &spec.pedestals[1]);
    assert!(p0.ky_n_m == p0.kz_n_m && p0.ky_n_m == p1.ky_n_m && p1.ky_n_m == p1.kz_n_m);
    assert_eq!(p0.mass_kg, p1.mass_kg);
    let mat = &spec.materials[0];
    let d = seg.outer_diameter_m;
    let ei = mat.youngs_modulus_pa * std::f64::consts::PI * d.powi(4) / 64.0;
    let rho_a = mat.density_kg_m3 * std::f64::consts::PI * d * d / 4.0;
    let exact = lowest_root(
        |w| {
            beam_det(
                w,
                ei,
                rho_a,
                l,
                disc.mass_kg,
                sup[0].kyy_n_m,
                p0.ky_n_m,
                p0.mass_kg,
            )
        },
        5.0,
        0.5,
    );
    // The determinant itself: rigid supports and no disc give pinned–pinned (π/l)²√(EI/ρA).
    let pinned = lowest_root(
        |w| beam_det(w, ei, rho_a, l, 0.0, 1e16, 1e16, 0.0),
        5.0,
        0.5,
    );
    let pp = (std::f64::consts::PI / l).powi(2) * (ei / rho_a).sqrt();
    assert!(rel(pinned, pp) < 1e-9, "{pinned} vs {pp}");
    let exact_hz = exact / std::f64::consts::TAU;
    let sys = assemble(&model, LinkStiffness::Tight);
    let f = undamped_natural_frequencies(&sys).unwrap();
    // y and z give the same first frequency (isotropic).
    assert!(
        rel(f[0], exact_hz) < 3e-3,
        "FE {} Hz vs exact {exact_hz} Hz",
        f[0]
    );
    assert!(
        rel(f[1], exact_hz) < 3e-3,
        "FE {} Hz vs exact {exact_hz} Hz",
        f[1]
    );
    let crit = first_forward(&model, 0.0, 2000.0, 50.0);
    let exact_rpm = modal::rad_s_to_rpm(exact);
    eprintln!(
        "flexible_long: exact {exact_hz:.4} Hz = {exact_rpm:.1} rev/min; FE {:.4}, {:.4} Hz; 1X forward {crit:.1} rev/min",
        f[0], f[1]
    );
    assert!(rel(crit, exact_rpm) < 3e-3, "{crit} vs {exact_rpm} rev/min");
    // The property that defines the family: the first critical lies below the range.
    assert!(crit < RPM_RANGE.0, "{crit}");
}

/// A stiff rotor runs far below its first critical: above 2 × 7000 rev/min, also with the
/// loose pedestal at the low end of train.toml's k_b range for this family (5e7 N/m).
#[test]
fn stiff_short_first_critical_is_far_above_the_range() {
    let (spec, model) = family("stiff_short");
    let c = first_forward(&model, 0.0, 40_000.0, 500.0);
    assert!(c > 2.0 * RPM_RANGE.1, "{c}");
    assert!(
        criticals(&model, 0.0, RPM_RANGE.1 * 1.5, 250.0).is_empty(),
        "no 1X critical of either whirl up to 1.5 × the range"
    );
    let mut soft = spec.clone();
    soft.pedestals[0].ky_n_m = 5e7;
    soft.pedestals[0].looseness.as_mut().unwrap().kb1_n_m = 5e7 * 0.0055;
    let c_soft = first_forward(&soft.validate().unwrap(), 0.0, 40_000.0, 500.0);
    assert!(c_soft > 1.5 * RPM_RANGE.1 && c_soft < c, "{c_soft} vs {c}");
}

/// An overhung fan: the wheel sits outboard of both bearings, and its large polar inertia on
/// the tilting overhang splits the first mode strongly (forward stiffened, backward softened).
#[test]
fn overhung_fan_disc_is_outboard_and_gyroscopically_split() {
    let (spec, model) = family("overhung_fan");
    let x = |node: usize| spec.nodes.x_m[node - 1];
    let fan = spec
        .discs
        .iter()
        .max_by(|a, b| a.mass_kg.total_cmp(&b.mass_kg))
        .unwrap();
    let brg_max = spec
        .bearings
        .iter()
        .map(|b| x(b.node))
        .fold(f64::MIN, f64::max);
    assert!(
        x(fan.node) > brg_max + 0.1,
        "the wheel overhangs the bearings"
    );
    assert!(fan.polar_inertia_kg_m2 > fan.diametral_inertia_kg_m2);
    let cs = criticals(&model, 0.0, 12_000.0, 100.0);
    let fwd = cs.iter().find(|c| c.whirl == Whirl::Forward).unwrap().rpm;
    let bwd = cs.iter().find(|c| c.whirl == Whirl::Backward).unwrap().rpm;
    assert!(fwd > 1.3 * bwd, "forward {fwd} vs backward {bwd}");
    // Without the gyroscopic moment (I_p → 0) the split collapses to the support anisotropy.
    let mut flat = spec.clone();
    for d in &mut flat.discs {
        d.polar_inertia_kg_m2 = 0.0;
    }
    let cs0 = criticals(&flat.validate().unwrap(), 0.0, 12_000.0, 100.0);
    let f0 = cs0.iter().find(|c| c.whirl == Whirl::Forward).unwrap().rpm;
    let b0 = cs0.iter().find(|c| c.whirl == Whirl::Backward).unwrap().rpm;
    assert!(f0 / b0 < fwd / bwd, "{f0}/{b0} vs {fwd}/{bwd}");
}

/// Two impellers between the bearings, both carrying unbalance; the first forward critical
/// lies inside the running range and the second above it.
#[test]
fn two_disc_has_two_unbalanced_impellers_between_the_bearings() {
    let (spec, model) = family("two_disc");
    let x = |node: usize| spec.nodes.x_m[node - 1];
    let brg: Vec<f64> = spec.bearings.iter().map(|b| x(b.node)).collect();
    let (lo, hi) = (brg[0].min(brg[1]), brg[0].max(brg[1]));
    let inboard: Vec<_> = spec
        .discs
        .iter()
        .filter(|d| x(d.node) > lo && x(d.node) < hi)
        .collect();
    assert_eq!(inboard.len(), 2);
    for d in &inboard {
        assert!(spec.unbalances.iter().any(|u| u.node == d.node));
    }
    let fwd: Vec<f64> = criticals(&model, 0.0, 12_000.0, 100.0)
        .into_iter()
        .filter(|c| c.whirl == Whirl::Forward)
        .map(|c| c.rpm)
        .collect();
    assert!(fwd[0] > RPM_RANGE.0 && fwd[0] < RPM_RANGE.1, "{fwd:?}");
    assert!(fwd[1] > RPM_RANGE.1, "{fwd:?}");
}

/// A soft foundation: the first critical lies in the running range, and it is a foundation
/// mode — with rigid foundation links (×1000) it rises by more than 30 %.
#[test]
fn soft_foundation_first_critical_is_a_foundation_mode_in_the_range() {
    let (spec, model) = family("soft_foundation");
    let kb_min = spec
        .bearings
        .iter()
        .map(|b| b.kyy_n_m.min(b.kzz_n_m))
        .fold(f64::MAX, f64::min);
    for p in &spec.pedestals {
        assert!(
            p.ky_n_m.max(p.kz_n_m) < kb_min / 10.0,
            "foundation ≪ bearings"
        );
    }
    let c = first_forward(&model, 0.0, 12_000.0, 100.0);
    assert!(c > RPM_RANGE.0 && c < RPM_RANGE.1, "{c}");
    let mut rigid = spec.clone();
    for p in &mut rigid.pedestals {
        p.ky_n_m *= 1000.0;
        p.kz_n_m *= 1000.0;
        if let Some(l) = &mut p.looseness {
            l.kb1_n_m *= 1000.0;
        }
    }
    let c_rigid = first_forward(&rigid.validate().unwrap(), 0.0, 20_000.0, 100.0);
    assert!(c_rigid > 1.3 * c, "{c_rigid} vs {c}");
}

/// Every preset has its line in the rotor README (what it represents, its critical speeds).
#[test]
fn readme_lists_every_family() {
    let readme = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/rotors/README.md"
    ))
    .unwrap();
    for name in presets::NAMES {
        assert!(
            readme.contains(&format!("`{name}`")),
            "README misses {name}"
        );
    }
}

/// Jeffcott estimate of a between-bearing rotor's first critical speed (rev/min): a central
/// mass `m` (kg) on a simply supported shaft of stiffness 48 EI / L³, in series with its two
/// supports, each a bearing `kb` in series with a foundation `kf`:
///
/// ```text
/// 1/k = L³/(48 EI) + 1/(2 k_s),   k_s = kb kf / (kb + kf),   ω = √(k/m)
/// ```
fn jeffcott_rpm(ei: f64, l: f64, kb: f64, kf: f64, m: f64) -> f64 {
    let ks = kb * kf / (kb + kf);
    let k = 1.0 / (l.powi(3) / (48.0 * ei) + 1.0 / (2.0 * ks));
    (k / m).sqrt() * 60.0 / std::f64::consts::TAU
}

/// A motor rotor on ball bearings: its two lowest 1X criticals are the core's bending modes
/// in z and y, within 8 % of the Jeffcott estimate (core mass plus 17/35 of the span's shaft
/// mass on the 80 mm shaft), just above the running range with the file's bedplate.
#[test]
fn motor_rolling_first_criticals_match_the_jeffcott_estimate() {
    let (spec, model) = family("motor_rolling");
    let ei = 2.07e11 * std::f64::consts::PI * 0.08f64.powi(4) / 64.0;
    let span = 0.70;
    let shaft_mass = 7850.0 * std::f64::consts::PI * 0.04f64.powi(2) * span;
    let core: f64 = spec
        .discs
        .iter()
        .filter(|d| d.name.as_deref().is_some_and(|n| n.starts_with("core")))
        .map(|d| d.mass_kg)
        .sum();
    assert!(rel(core, 54.0) < 1e-12, "{core}");
    let m = core + 17.0 / 35.0 * shaft_mass;
    let (b, p) = (&spec.bearings[0], &spec.pedestals[0]);
    let want_z = jeffcott_rpm(ei, span, b.kzz_n_m, p.kz_n_m, m);
    let want_y = jeffcott_rpm(ei, span, b.kyy_n_m, p.ky_n_m, m);
    let cs = criticals(&model, 0.0, 12_000.0, 50.0);
    assert!(cs.len() >= 2, "{cs:?}");
    let (lo, hi) = (cs[0].rpm.min(cs[1].rpm), cs[0].rpm.max(cs[1].rpm));
    assert!(rel(lo, want_z) < 0.08, "{lo} vs {want_z}");
    assert!(rel(hi, want_y) < 0.08, "{hi} vs {want_y}");
    assert!(lo > RPM_RANGE.1, "{lo}");
}

/// A blower on anisotropic oil-film bearings and frame: the first bending mode lies in the
/// running range and splits by more than 10 % between its soft (z) and stiff (y) directions;
/// with the supports made isotropic (z values set to the y ones) the split collapses to the
/// gyroscopic one, under 5 %.
#[test]
fn blower_flexible_first_mode_is_in_the_range_and_split_by_its_supports() {
    let (spec, model) = family("blower_flexible");
    let split = |m: &Model| {
        let cs = criticals(m, 0.0, 12_000.0, 50.0);
        assert!(cs.len() >= 2, "{cs:?}");
        (cs[0].rpm, cs[1].rpm)
    };
    let (a, b) = split(&model);
    assert!(a > RPM_RANGE.0 && b < RPM_RANGE.1, "{a} {b}");
    assert!(b > 1.1 * a, "{a} {b}");
    let mut iso = spec.clone();
    for br in &mut iso.bearings {
        br.kzz_n_m = br.kyy_n_m;
        br.czz_ns_m = br.cyy_ns_m;
    }
    for p in &mut iso.pedestals {
        p.kz_n_m = p.ky_n_m;
    }
    let (a0, b0) = split(&iso.validate().unwrap());
    assert!(b0 < 1.05 * a0, "{a0} {b0}");
}
