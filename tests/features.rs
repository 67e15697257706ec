//! Feature stage tests.
//!
//! References: (b) analytic values — moments of a sine, the hand-derived truncation
//! indices of clipped sines (formulas in `rotordx::features` docs, re-derived here), the
//! ellipse / Lissajous / hypotrochoid orbits, amplitude ratios of synthetic k/n·X lines;
//! the motion forms of synthetic P-n, QP and chaotic signals are known by construction.
//! No golden masters.

use crate::common::synth::{add_noise, line, sig_y, sig_yz, synth, Line};
use rotordx::features::*;
use rotordx::signal::{MotionForm, RotorSpeed, Signal, SpeedSource};
use std::f64::consts::{FRAC_PI_2, PI, SQRT_2, TAU};

fn given(s: Signal, speed: f64) -> Signal {
    s.with_speed(RotorSpeed::given_hz(speed)).unwrap()
}

fn fx(s: &Signal) -> FeatureVector {
    extract(s, &FeatureConfig::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn get(v: &FeatureVector, f: Feature) -> f64 {
    v.get(f).unwrap_or_else(|| panic!("{} absent", f.name()))
}

#[track_caller]
fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b} (tol {tol})");
}

#[test]
fn feature_list_is_named_ordered_and_documented() {
    assert_eq!(FEATURE_SET_VERSION, 5);
    let defs = definitions();
    assert_eq!(defs.len(), 66);
    for (i, d) in defs.iter().enumerate() {
        assert_eq!(d.feature.index(), i);
        assert_eq!(Feature::from_name(d.name), Some(d.feature));
        assert!(!d.definition.is_empty());
        assert!(
            defs[..i].iter().all(|o| o.name != d.name),
            "duplicate {}",
            d.name
        );
        let z_name =
            d.name.starts_with("orbit_") || d.name.starts_with("yz_") || d.name.ends_with("_z");
        assert_eq!(d.feature.requires_z(), z_name, "{}", d.name);
    }
    assert_eq!(defs[0].name, "pp_m");
    assert_eq!(Feature::TruncationIndex.name(), "truncation_index");
}

#[test]
fn sine_has_the_analytic_statistics() {
    // fs/speed = 256: exact resampling; A = 10 µm, offset 2 µm, phase 0.7.
    let (fs, f, a) = (12_800.0, 50.0, 10e-6);
    let y: Vec<f64> = synth(fs, f, 12_800 * 2, &[line(1.0, 1.0, a, 0.7)])
        .iter()
        .map(|v| v + 2e-6)
        .collect();
    let v = fx(&given(sig_y(fs, y), f));
    assert_eq!(v.revolutions, 60);
    close(get(&v, Feature::PeakToPeak), 2.0 * a, 1e-3 * a, "pp");
    close(get(&v, Feature::Rms), a / SQRT_2, 1e-9 * a, "rms");
    close(
        get(&v, Feature::MeanOffset),
        0.1,
        1e-4,
        "mean offset (sampled peaks)",
    );
    close(get(&v, Feature::Amp1x), a, 1e-9 * a, "1X");
    close(get(&v, Feature::Phase1x), 0.7, 1e-9, "phase");
    close(get(&v, Feature::Kurtosis), -1.5, 1e-6, "kurtosis");
    close(get(&v, Feature::Skewness), 0.0, 1e-6, "skewness");
    close(get(&v, Feature::Crest), SQRT_2, 1e-3, "crest");
    close(
        get(&v, Feature::ShapeFactor),
        PI / (2.0 * SQRT_2),
        1e-4,
        "shape",
    );
    close(get(&v, Feature::Impulse), FRAC_PI_2, 1e-3, "impulse");
    close(get(&v, Feature::Ratio2x), 0.0, 1e-9, "2X");
    close(get(&v, Feature::SpectralCentroid), 1.0, 1e-9, "centroid");
    close(
        get(&v, Feature::SpectralEntropy),
        0.0,
        1e-6,
        "entropy of one line",
    );
    close(get(&v, Feature::TruncationIndex), 0.0, 0.01, "TI");
    assert_eq!(get(&v, Feature::DominantSub), 1.0);
    assert_eq!(v.motion_form(), MotionForm::Periodic(1));
    // y-only: orbit features absent, and they say so.
    for d in definitions().iter().filter(|d| d.feature.requires_z()) {
        assert_eq!(v.get(d.feature), None, "{}", d.name);
    }
    assert_eq!(
        v.present().iter().filter(|p| !**p).count(),
        definitions()
            .iter()
            .filter(|d| d.feature.requires_z())
            .count()
    );
    assert!(v.to_string().contains("absent"));
}

/// Truncation-index reference values derived by hand (see the `features` module docs).
fn ti_reference(clip: Option<f64>, eps: f64) -> (f64, f64, f64) {
    let b0 = (1.0 - 2.0 * eps).acos() / PI;
    let (alpha, beta) = match clip {
        None => (0.0, b0),
        // y = max(sin θ, −c), 0 ≤ c < 1: clipped for sin θ < −c on an arc of length
        // π − 2 asin c; mean = (2 cos(asin c) − c(π − 2 asin c))/(2π).
        Some(c) => {
            let arc = PI - 2.0 * c.asin();
            let mean = (2.0 * (1.0 - c * c).sqrt() - c * arc) / TAU;
            let (lo, hi) = (-c, 1.0);
            let pp = hi - lo;
            let alpha = (hi + lo - 2.0 * mean) / pp;
            // within ε·pp of the floor: sin θ ≤ −c + ε·pp =: −s
            let s = c - eps * pp;
            let beta = 0.5 - s.asin() / PI;
            (alpha, beta)
        }
    };
    let bp = (beta - b0) / (1.0 - b0);
    (alpha, bp, 0.5 * (alpha + bp))
}

#[test]
fn truncation_index_of_sine_half_clipped_and_fully_clipped_sine() {
    // Hand values from the docs.
    let (a, _, ti) = ti_reference(Some(0.5), 0.05);
    close(a, 0.18800, 5e-5, "α half-clipped");
    close(ti, 0.22051, 5e-5, "TI half-clipped");
    let (a, _, ti) = ti_reference(Some(0.0), 0.05);
    close(a, 1.0 - 2.0 / PI, 1e-12, "α fully clipped");
    close(ti, 0.39908, 5e-5, "TI fully clipped");
    let (fs, f, amp) = (12_800.0, 50.0, 5e-6);
    for clip in [None, Some(0.5), Some(0.0)] {
        let y: Vec<f64> = synth(fs, f, 12_800 * 3, &[line(1.0, 1.0, 1.0, -FRAC_PI_2)])
            .iter()
            .map(|&s| amp * clip.map_or(s, |c| s.max(-c)))
            .collect();
        let v = fx(&given(sig_y(fs, y), f));
        let (alpha, bp, ti) = ti_reference(clip, 0.05);
        close(
            get(&v, Feature::TruncAsymmetry),
            alpha,
            2e-3,
            &format!("α {clip:?}"),
        );
        close(
            get(&v, Feature::TruncDwell),
            bp,
            0.01,
            &format!("β' {clip:?}"),
        );
        close(
            get(&v, Feature::TruncationIndex),
            ti,
            0.01,
            &format!("TI {clip:?}"),
        );
        assert_eq!(v.motion_form(), MotionForm::Periodic(1));
    }
    // Clipping the peaks instead gives a negative index.
    let y: Vec<f64> = synth(fs, f, 12_800, &[line(1.0, 1.0, 1.0, 0.0)])
        .iter()
        .map(|s| s.min(0.0))
        .collect();
    assert!(get(&fx(&given(sig_y(fs, y), f)), Feature::TruncationIndex) < -0.15);
}

#[test]
fn harmonic_and_subharmonic_ratios_are_exact_on_synthetic_lines() {
    let (fs, f) = (10_000.0, 200.0 / 3.0); // 150 samples/rev: cubic resampling
    let lines = [
        line(1.0, 1.0, 2.0, 0.0),
        line(2.0, 1.0, 0.5, 1.0),
        line(3.0, 1.0, 0.3, 2.0),
        line(4.0, 1.0, 0.1, 0.0),
        line(1.0, 2.0, 0.4, 0.5),
        line(3.0, 2.0, 0.2, 0.0),
        line(1.0, 3.0, 0.1, 0.0),
    ];
    let y: Vec<f64> = synth(fs, f, 1 << 16, &lines)
        .iter()
        .map(|v| v * 1e-6)
        .collect();
    let v = fx(&given(sig_y(fs, y), f));
    assert_eq!(v.revolutions, 420);
    close(get(&v, Feature::Amp1x), 2e-6, 1e-10, "1X");
    close(get(&v, Feature::Ratio2x), 0.25, 1e-4, "2X/1X");
    close(get(&v, Feature::Ratio3x), 0.15, 1e-4, "3X/1X");
    close(get(&v, Feature::Ratio4x), 0.05, 1e-4, "4X/1X");
    close(
        get(&v, Feature::Sub2),
        (0.16f64 + 0.04).sqrt() / 2.0,
        1e-4,
        "sub 2",
    );
    close(get(&v, Feature::Sub3), 0.05, 1e-4, "sub 3");
    close(
        get(&v, Feature::Sub4),
        0.0,
        1e-6,
        "sub 4 (X/2 belongs to n = 2)",
    );
    close(get(&v, Feature::Sub5), 0.0, 1e-6, "sub 5");
    close(
        get(&v, Feature::Sub6),
        0.0,
        1e-6,
        "sub 6 (X/3 and X/2 belong to 3 and 2)",
    );
    assert_eq!(get(&v, Feature::DominantSub), 2.0);
    assert_eq!(v.motion_form(), MotionForm::Periodic(6));
}

#[test]
fn orbit_descriptors_of_analytic_orbits() {
    let (fs, f, n) = (12_800.0, 50.0, 12_800 * 2);
    let th = |i: usize| TAU * f * i as f64 / fs;
    let (a, b, psi) = (3e-6, 1e-6, 0.6f64);
    for dir in [1.0, -1.0] {
        let y: Vec<f64> = (0..n)
            .map(|i| a * th(i).cos() * psi.cos() - dir * b * th(i).sin() * psi.sin())
            .collect();
        let z: Vec<f64> = (0..n)
            .map(|i| a * th(i).cos() * psi.sin() + dir * b * th(i).sin() * psi.cos())
            .collect();
        let v = fx(&given(sig_yz(fs, y, z), f));
        close(get(&v, Feature::OrbitSemiMajor), a, 1e-9 * a, "a");
        close(get(&v, Feature::OrbitSemiMinor), b, 1e-9 * a, "b");
        close(get(&v, Feature::OrbitEllipticity), b / a, 1e-9, "b/a");
        close(get(&v, Feature::OrbitInclination), psi, 1e-9, "ψ");
        assert_eq!(get(&v, Feature::OrbitPrecession), dir);
        close(
            get(&v, Feature::OrbitArea),
            dir * PI * a * b,
            1e-3 * PI * a * b,
            "area",
        );
        close(get(&v, Feature::OrbitPcaAspect), b / a, 1e-6, "PCA aspect");
        assert_eq!(get(&v, Feature::OrbitLoops), 0.0);
        close(get(&v, Feature::OrbitFigure8), 0.0, 1e-9, "figure 8");
        assert_eq!(v.motion_form(), MotionForm::Periodic(1));
    }
    // Lissajous 1:2 figure '8': y = a sin θ, z = b sin 2θ.
    let y: Vec<f64> = (0..n).map(|i| a * th(i).sin()).collect();
    let z: Vec<f64> = (0..n).map(|i| b * (2.0 * th(i)).sin()).collect();
    let v = fx(&given(sig_yz(fs, y, z), f));
    close(get(&v, Feature::OrbitFigure8), 1.0, 1e-6, "figure 8");
    close(get(&v, Feature::OrbitLoops), 1.0, 1e-9, "loops of an 8");
    close(get(&v, Feature::OrbitSemiMinor), 0.0, 1e-12, "1X is a line");
    assert_eq!(get(&v, Feature::OrbitPrecession), 0.0);
    close(
        get(&v, Feature::OrbitInclination),
        0.0,
        1e-9,
        "line along y",
    );
    // Hypotrochoid y + jz = e^{jθ} + 0.6 e^{−j2θ}: three inner loops.
    let y: Vec<f64> = (0..n)
        .map(|i| a * (th(i).cos() + 0.6 * (2.0 * th(i)).cos()))
        .collect();
    let z: Vec<f64> = (0..n)
        .map(|i| a * (th(i).sin() - 0.6 * (2.0 * th(i)).sin()))
        .collect();
    let v = fx(&given(sig_yz(fs, y, z), f));
    close(
        get(&v, Feature::OrbitLoops),
        3.0,
        1e-9,
        "hypotrochoid loops",
    );
    close(
        get(&v, Feature::OrbitEllipticity),
        1.0,
        1e-9,
        "1X is a circle",
    );
    assert_eq!(get(&v, Feature::OrbitPrecession), 1.0);
}

/// Cosine interpolation of a logistic-map (r = 4) sequence between strobe times: a signal
/// whose once-per-revolution samples are chaotic.
fn logistic_signal(fs: f64, f: f64, len: usize) -> Vec<f64> {
    let revs = (len as f64 / fs * f) as usize + 2;
    let mut x = 0.3;
    let seq: Vec<f64> = (0..revs + 100)
        .map(|_| {
            x = 4.0 * x * (1.0 - x);
            x
        })
        .skip(100)
        .collect();
    (0..len)
        .map(|i| {
            let u = i as f64 / fs * f;
            let r = u.floor() as usize;
            let p = u - r as f64;
            let w = 0.5 * (1.0 - (PI * p).cos());
            (TAU * u).cos() + seq[r] * (1.0 - w) + seq[r + 1] * w
        })
        .collect()
}

fn motion_cases() -> Vec<(&'static str, MotionForm, Vec<Line>)> {
    let golden = (5f64.sqrt() - 1.0) / 2.0;
    vec![
        (
            "P-1",
            MotionForm::Periodic(1),
            vec![
                line(1.0, 1.0, 1.0, 0.0),
                line(2.0, 1.0, 0.3, 1.0),
                line(3.0, 1.0, 0.1, 0.0),
            ],
        ),
        (
            "P-2",
            MotionForm::Periodic(2),
            vec![
                line(1.0, 1.0, 1.0, 0.0),
                line(1.0, 2.0, 0.8, 0.3),
                line(3.0, 2.0, 0.3, 1.0),
            ],
        ),
        (
            "P-3",
            MotionForm::Periodic(3),
            vec![
                line(1.0, 1.0, 1.0, 0.0),
                line(1.0, 3.0, 0.6, 0.0),
                line(2.0, 3.0, 0.4, 0.5),
                line(4.0, 3.0, 0.2, 0.0),
            ],
        ),
        (
            "P-5",
            MotionForm::Periodic(5),
            vec![
                line(1.0, 1.0, 1.0, 0.0),
                line(1.0, 5.0, 0.5, 0.2),
                line(3.0, 5.0, 0.3, 1.0),
                line(7.0, 5.0, 0.2, 0.0),
            ],
        ),
        (
            "P-6",
            MotionForm::Periodic(6),
            vec![
                line(1.0, 1.0, 1.0, 0.0),
                line(1.0, 6.0, 0.5, 0.0),
                line(5.0, 6.0, 0.3, 1.0),
                line(7.0, 6.0, 0.2, 0.0),
            ],
        ),
        (
            "QP",
            MotionForm::QuasiPeriodic,
            vec![
                line(1.0, 1.0, 1.0, 0.0),
                line(golden * golden, 1.0, 0.5, 0.0),
            ],
        ),
        // A weak tone at √2 − 1 ≈ 5/12 − 0.0025: its lag-12 return (0.03 of a turn of a
        // 0.1-amplitude circle) is within d/100, so only the lag-24/36 check rejects P-12.
        (
            "QP near 5/12",
            MotionForm::QuasiPeriodic,
            vec![
                line(1.0, 1.0, 1.0, 0.0),
                line(2f64.sqrt() - 1.0, 1.0, 0.1, 0.0),
            ],
        ),
    ]
}

#[test]
fn motion_forms_of_synthetic_signals_are_named_with_and_without_noise() {
    let (fs, f, len) = (7_000.0, 50.0, 7_000 * 10); // 140 samples/rev → M = 128, 500 revs → R = 480
    let mut failures = Vec::new();
    for (name, form, lines) in motion_cases() {
        for noise in [None, Some(20.0)] {
            let mut y = synth(fs, f, len, &lines);
            if let Some(db) = noise {
                add_noise(&mut y, db, 17);
            }
            let v = fx(&given(sig_y(fs, y), f));
            if v.motion_form() != form {
                failures.push(format!(
                    "{name} noise={noise:?}: got {} ({:?})",
                    v.motion_form(),
                    v.motion
                ));
            }
            assert_eq!(get(&v, Feature::MotionCode), v.motion_form().code());
        }
    }
    for noise in [None, Some(20.0)] {
        let mut y = logistic_signal(fs, f, len);
        if let Some(db) = noise {
            add_noise(&mut y, db, 23);
        }
        let v = fx(&given(sig_y(fs, y), f));
        if v.motion_form() != MotionForm::Chaotic {
            failures.push(format!(
                "chaos noise={noise:?}: got {} ({:?})",
                v.motion_form(),
                v.motion
            ));
        }
        assert!(get(&v, Feature::ZeroOneK) > 0.5);
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn two_channel_motion_forms_and_estimated_speed() {
    let (fs, f, len) = (6_400.0, 50.0, 6_400 * 8);
    let golden = (5f64.sqrt() - 1.0) / 2.0;
    for (form, k, n, amp) in [
        (MotionForm::Periodic(2), 1.0, 2.0, 1.5),
        (MotionForm::QuasiPeriodic, golden, 1.0, 0.5),
    ] {
        for noise in [None, Some(20.0)] {
            let mut y = synth(
                fs,
                f,
                len,
                &[line(1.0, 1.0, 1.0, 0.0), line(k, n, amp, 0.4)],
            );
            let mut z = synth(
                fs,
                f,
                len,
                &[line(1.0, 1.0, 0.8, -FRAC_PI_2), line(k, n, 0.5 * amp, 1.0)],
            );
            if let Some(db) = noise {
                add_noise(&mut y, db, 31);
                add_noise(&mut z, db, 37);
            }
            let s = sig_yz(fs, y.clone(), z.clone());
            let v = fx(&given(s.clone(), f));
            assert_eq!(
                v.motion_form(),
                form,
                "{form} noise={noise:?}: {:?}",
                v.motion
            );
            assert!(v.get(Feature::OrbitArea).is_some());
            if form == MotionForm::Periodic(2) {
                // No speed given: the comb search must see through the X/2 line 1.5× 1X.
                let v = fx(&s);
                assert!(matches!(v.speed.source, SpeedSource::Estimated { .. }));
                assert!((v.speed.speed_hz / f - 1.0).abs() < 1e-4, "{:?}", v.speed);
                assert_eq!(
                    v.motion_form(),
                    form,
                    "estimated speed, noise={noise:?}: {:?}",
                    v.motion
                );
            }
        }
    }
}

#[test]
fn spectral_entropy_does_not_drift_with_sampling_rate_or_length() {
    let lines = [
        line(1.0, 1.0, 1.0, 0.0),
        line(1.0, 3.0, 0.6, 0.0),
        line(2.0, 1.0, 0.4, 0.5),
        line(7.0, 3.0, 0.2, 0.0),
    ];
    let f = 50.0;
    let mut hs = Vec::new();
    let mut chaos = Vec::new();
    let mut cs = Vec::new();
    for (fs, revs) in [
        (6_400.0, 120usize),
        (6_400.0, 480),
        (9_000.0, 180),
        (12_800.0, 300),
        (5_000.0, 600),
    ] {
        let len = (fs / f) as usize * revs + 1;
        let v = fx(&given(sig_y(fs, synth(fs, f, len, &lines)), f));
        hs.push(get(&v, Feature::SpectralEntropy));
        cs.push(get(&v, Feature::SpectralCentroid));
        let v = fx(&given(sig_y(fs, logistic_signal(fs, f, len)), f));
        chaos.push(get(&v, Feature::SpectralEntropy));
    }
    for h in &hs {
        close(*h, hs[0], 1e-4, "entropy of a line spectrum");
    }
    assert!(hs[0] > 0.05 && hs[0] < 0.5, "{hs:?}");
    for c in &cs {
        close(*c, cs[0], 1e-6, "centroid of a line spectrum");
    }
    // A broadband (chaotic) spectrum: same entropy within a few percent.
    // A broadband (chaotic) spectrum: no trend beyond the estimator's scatter (the band
    // powers of a random spectrum fluctuate, more so with few bins per band): within 8 %
    // over 120..600 revolutions and 5 % from 180 revolutions up.
    let mean = chaos.iter().sum::<f64>() / chaos.len() as f64;
    for h in &chaos {
        close(*h, mean, 0.08 * mean, "entropy of a chaotic spectrum");
    }
    for h in &chaos[1..] {
        close(
            *h,
            chaos[1],
            0.05 * chaos[1],
            "entropy of a chaotic spectrum, R ≥ 180",
        );
    }
}

#[test]
fn json_and_text_forms() {
    let (fs, f) = (6_400.0, 50.0);
    let y = synth(fs, f, 6_400 * 2, &[line(1.0, 1.0, 1e-5, 0.0)]);
    let v = fx(&given(sig_y(fs, y), f));
    let json = serde_json::to_string(&v).unwrap();
    assert!(json.contains("\"feature_set_version\":5"), "{json}");
    assert!(json.contains("\"orbit_figure8\":null"), "{json}");
    assert!(json.contains("\"motion\":{\"form\":\"P-1\""), "{json}");
    let names: Vec<&str> = definitions().iter().map(|d| d.name).collect();
    let positions: Vec<usize> = names
        .iter()
        .map(|n| json.find(&format!("\"{n}\":")).unwrap())
        .collect();
    assert!(
        positions.windows(2).all(|w| w[0] < w[1]),
        "features out of order in JSON"
    );
    let back: FeatureVector = serde_json::from_str(&json).unwrap();
    assert_eq!(back.present(), v.present());
    for (a, b) in back.values().iter().zip(v.values()) {
        assert!(
            (a - b).abs() <= 1e-15 * b.abs() || (a.is_nan() && b.is_nan()),
            "{a} vs {b}"
        );
    }
    let bad = json.replace("\"feature_set_version\":5", "\"feature_set_version\":99");
    assert!(serde_json::from_str::<FeatureVector>(&bad).is_err());
    let bad = json.replace("\"pp_m\"", "\"peak\"");
    assert!(serde_json::from_str::<FeatureVector>(&bad).is_err());
    let text = v.to_string();
    for n in names {
        assert!(text.contains(n), "{n} missing from text");
    }
    assert!(text.contains("motion form: P-1"));
}

#[test]
fn bad_configuration_and_input_are_typed_errors() {
    let (fs, f) = (6_400.0, 50.0);
    let s = given(
        sig_y(fs, synth(fs, f, 6_400, &[line(1.0, 1.0, 1e-5, 0.0)])),
        f,
    );
    let cfg = |m: fn(&mut FeatureConfig)| {
        let mut c = FeatureConfig::default();
        m(&mut c);
        c
    };
    for c in [
        cfg(|c| c.speed_hz = Some(-1.0)),
        cfg(|c| c.transient_s = f64::NAN),
        cfg(|c| c.section_phases = 3),
        cfg(|c| c.trough_band = 0.7),
        cfg(|c| c.motion.max_period = 13),
        cfg(|c| c.denoise_threshold = 0.0),
    ] {
        let e = extract(&s, &c).unwrap_err();
        assert!(matches!(e, FeatureError::InvalidConfig { .. }), "{e}");
        assert!(e.to_string().starts_with("features."), "{e}");
    }
    let e = extract(&s, &cfg(|c| c.y_channel = Some("v".into()))).unwrap_err();
    assert!(
        matches!(e, FeatureError::MissingChannel { .. }) && e.to_string().contains("channels: y"),
        "{e}"
    );
    // 50 revolutions minus a 0.95 s transient leaves 2: too short.
    let e = extract(&s, &cfg(|c| c.transient_s = 0.95)).unwrap_err();
    assert!(e.to_string().contains("too short"), "{e}");
    // Undersampled: 20 samples per revolution.
    let e = extract(&s, &cfg(|c| c.speed_hz = Some(320.0))).unwrap_err();
    assert!(e.to_string().contains("undersampled"), "{e}");
    // The transient cut drops the start: a burst in the first 0.1 s does not change 1X.
    let mut y = synth(fs, f, 6_400 * 2, &[line(1.0, 1.0, 1e-5, 0.0)]);
    for v in y.iter_mut().take(640) {
        *v += 1e-4;
    }
    let v = extract(&given(sig_y(fs, y), f), &cfg(|c| c.transient_s = 0.1)).unwrap();
    close(
        get(&v, Feature::Amp1x),
        1e-5,
        1e-12,
        "1X after transient cut",
    );
    close(get(&v, Feature::MeanOffset), 0.0, 1e-9, "no burst left");
}

#[test]
fn extractor_reuses_plans_and_gives_identical_results() {
    let (fs, f) = (6_400.0, 50.0);
    let s = given(
        sig_yz(
            fs,
            synth(fs, f, 6_400 * 4, &[line(1.0, 1.0, 1e-5, 0.0)]),
            synth(fs, f, 6_400 * 4, &[line(1.0, 1.0, 1e-5, 1.0)]),
        ),
        f,
    );
    let mut ex = FeatureExtractor::new(FeatureConfig::default()).unwrap();
    let a = ex.extract(&s).unwrap();
    let b = ex.extract(&s).unwrap();
    assert_eq!(a.values(), b.values());
    let an = ex.analyse(&s).unwrap();
    assert_eq!(an.section.revolutions, an.angle.revolutions);
    assert_eq!(an.z_channel.as_deref(), Some("z"));
    // use_z = false: y-only features from a two-channel signal.
    let v = extract(
        &s,
        &FeatureConfig {
            use_z: false,
            ..FeatureConfig::default()
        },
    )
    .unwrap();
    assert_eq!(v.get(Feature::OrbitArea), None);
}

/// Reference: a fresh extractor per signal. One extractor reused across signals of
/// different lengths, rates, speeds, channel counts and motion forms gives the same bits
/// for every feature (buffers and FFT plans carry no state from one signal to the next).
#[test]
fn reused_extractor_is_bit_identical_to_fresh_ones() {
    let mut rng = crate::common::Rng::from_seed(77);
    let mut signals = Vec::new();
    for (i, (fs, rpm, revs, two, n)) in [
        (5_120.0, 4000.0, 60.0, true, 3.0),
        (10_240.0, 3000.0, 64.0, true, 2.0),
        (6_400.0, 5200.0, 80.0, false, 1.0),
        (5_120.0, 4000.0, 70.0, true, 5.0),
        (25_600.0, 6500.0, 61.0, true, 1.0),
        (10_000.0, 1800.0, 40.0, false, 4.0),
        (5_120.0, 4000.0, 60.0, true, 3.0),
    ]
    .into_iter()
    .enumerate()
    {
        let f = rpm / 60.0;
        let len = (revs * fs / f) as usize;
        let lines = [
            line(1.0, 1.0, 1e-5, rng.uniform()),
            line(1.0, n, 1.3e-5, rng.uniform()),
            line(2.0, n, 4e-6, rng.uniform()),
            line(2.0, 1.0, 1e-6, rng.uniform()),
        ];
        let mut y = synth(fs, f, len, &lines);
        add_noise(&mut y, 25.0, i as u64);
        let s = if two {
            let mut z = synth(fs, f, len, &[line(1.0, 1.0, 3e-6, 0.4)]);
            add_noise(&mut z, 25.0, 100 + i as u64);
            sig_yz(fs, y, z)
        } else {
            sig_y(fs, y)
        };
        // Every other signal has its speed estimated (the estimator's buffers too).
        signals.push(if i % 2 == 0 { given(s, f) } else { s });
    }
    let mut reused = FeatureExtractor::new(FeatureConfig::default()).unwrap();
    for (i, s) in signals.iter().enumerate() {
        let fresh = FeatureExtractor::new(FeatureConfig::default())
            .unwrap()
            .extract(s)
            .unwrap();
        let again = reused.extract(s).unwrap();
        let bits = |v: &FeatureVector| v.values().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&fresh), bits(&again), "signal {i}");
        assert_eq!(
            fresh.speed.speed_hz.to_bits(),
            again.speed.speed_hz.to_bits()
        );
    }
}

#[test]
fn config_deserialises_with_defaults_and_rejects_unknown_keys() {
    let c: FeatureConfig =
        serde_json::from_str(r#"{"speed_hz": 50.0, "motion": {"rel_tol": 0.02}}"#).unwrap();
    assert_eq!(c.speed_hz, Some(50.0));
    assert_eq!(c.motion.rel_tol, 0.02);
    assert_eq!(c.motion.max_period, 12);
    assert!(c.validate().is_ok());
    assert!(serde_json::from_str::<FeatureConfig>(r#"{"speed_rpm": 3000}"#).is_err());
}

/// The line test's false-alarm rate on linear signals is what its null distribution says,
/// and the confounder-proof subsets ignore 2X forcing while still seeing real
/// nonlinearity. Reference: under H₀ the score exceeds 3 with probability 10⁻³, so on 60
/// noisy 1X-only records at most a few may (P(≥ 3 of 60) < 10⁻⁴ for a calibrated test).
#[test]
fn line_test_subsets_are_calibrated_and_blind_to_a_2x_force() {
    let (fs, f) = (5_120.0, 4000.0 / 60.0);
    let n = 10_240;
    let mut exceed = [0usize; 3];
    for seed in 0..60u64 {
        let mut y = synth(fs, f, n, &[line(1.0, 1.0, 10.0, 0.3)]);
        add_noise(&mut y, 20.0, seed);
        let v = fx(&given(sig_y(fs, y), f));
        for (i, feat) in [
            Feature::NlScore,
            Feature::NlFracScore,
            Feature::NlUpperScore,
        ]
        .into_iter()
        .enumerate()
        {
            exceed[i] += usize::from(get(&v, feat) >= 3.0);
        }
    }
    assert!(
        exceed.iter().all(|&e| e <= 2),
        "linear records over 3: {exceed:?}"
    );

    // A strong 2X line (misalignment force or 2X runout) on a linear rotor.
    let mut y = synth(
        fs,
        f,
        n,
        &[line(1.0, 1.0, 10.0, 0.3), line(2.0, 1.0, 3.0, 1.1)],
    );
    add_noise(&mut y, 20.0, 99);
    let v = fx(&given(sig_y(fs, y), f));
    assert!(get(&v, Feature::NlScore) > 50.0, "the full test sees 2X");
    assert!(get(&v, Feature::NlFracScore) < 3.0, "no fractional line");
    assert!(get(&v, Feature::NlUpperScore) < 3.0, "no 3X…6X");

    // A half-wave truncated sine (contact nonlinearity): upper harmonics present.
    let mut y: Vec<f64> = synth(fs, f, n, &[line(1.0, 1.0, 10.0, 0.3)])
        .into_iter()
        .map(|v| v.max(-5.0))
        .collect();
    add_noise(&mut y, 20.0, 7);
    let v = fx(&given(sig_y(fs, y), f));
    assert!(get(&v, Feature::NlUpperScore) > 20.0);
    assert!(
        get(&v, Feature::UpperFlatness) < 0.3,
        "a clipped sine's harmonics fall off"
    );
    assert!(get(&v, Feature::NlFracScore) < 3.0);

    // A probe glitch: a 10° pulse once per revolution. Its harmonics are flat far beyond
    // 6X (a pulse of width w has |c_k| ∝ sinc(k·w/2), 0.90 at 12X), so the upper-harmonic
    // score is voided while the full test still sees them.
    let mut y = synth(fs, f, n, &[line(1.0, 1.0, 10.0, 0.3)]);
    for (i, v) in y.iter_mut().enumerate() {
        let angle = (TAU * f * i as f64 / fs).rem_euclid(TAU);
        let d = (angle - 1.0).abs().min(TAU - (angle - 1.0).abs());
        *v += 2.0 * (-0.5 * (d / 5f64.to_radians()).powi(2)).exp();
    }
    add_noise(&mut y, 20.0, 9);
    let v = fx(&given(sig_y(fs, y), f));
    assert!(
        get(&v, Feature::NlScore) > 20.0,
        "the full test sees the comb"
    );
    assert!(get(&v, Feature::UpperFlatness) >= 0.3);
    assert_eq!(get(&v, Feature::NlUpperScore), 0.0);
    assert!(get(&v, Feature::NlFracScore) < 3.0);

    // An X/2 line (period-2 motion).
    let mut y = synth(
        fs,
        f,
        n,
        &[line(1.0, 1.0, 10.0, 0.3), line(1.0, 2.0, 1.0, 0.0)],
    );
    add_noise(&mut y, 20.0, 8);
    let v = fx(&given(sig_y(fs, y), f));
    assert!(get(&v, Feature::NlFracScore) > 20.0);
    assert!(get(&v, Feature::NlUpperScore) < 3.0);
}

/// Whole multiples of 6 revolutions are analysed (so every k/n line, n ≤ 6, falls on a bin):
/// a record of 11 revolutions is refused with the length that is enough named, and a record of
/// that length is accepted.
#[test]
fn a_short_record_is_refused_with_the_length_that_is_enough() {
    let (fs, f) = (1280.0, 20.0); // 64 samples per revolution
                                  // N samples span (N − 1)/fs: one more sample than 64 per revolution closes the last one.
    let rec = |revs: usize| {
        let y = synth(fs, f, revs * 64 + 1, &[line(1.0, 1.0, 1e-5, 0.3)]);
        given(sig_y(fs, y), f)
    };
    let e = extract(&rec(11), &FeatureConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("≥ 12 whole revolutions"), "{e}");
    assert!(!e.contains("transient"), "no transient cut by default: {e}");
    if let Err(e) = extract(&rec(12), &FeatureConfig::default()) {
        panic!("12 whole revolutions refused: {e}");
    }
    assert!(!e.contains("estimated"), "the speed was given: {e}");
    // Speed estimated: the error names the speed it counted the revolutions at, since a
    // subharmonic reading halves them.
    let y = synth(fs, f, 11 * 64 + 1, &[line(1.0, 1.0, 1e-5, 0.3)]);
    let e = extract(&sig_y(fs, y), &FeatureConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("at the estimated 1200 rev/min"), "{e}");
    assert!(e.contains("give the speed if that is not it"), "{e}");
    assert!(!e.contains("--"), "the library names no option: {e}");
}

/// An estimated speed carries no angle reference, so the angle grid starts with the
/// record. A 12.5-revolution record whose clock starts at t = 2.0137 s holds 12 whole
/// revolutions (counting); a grid anchored at t = 0 would begin 0.66 revolution in and
/// keep 11, of which the analysis takes 6, too few for the features.
#[test]
fn an_estimated_speed_analyses_every_whole_revolution_of_a_late_starting_record() {
    let (fs, f) = (10_240.0, 25.0);
    let n = (12.5 * fs / f) as usize;
    let y = synth(
        fs,
        f,
        n,
        &[line(1.0, 1.0, 10.0, 0.2), line(2.0, 1.0, 3.0, 1.0)],
    );
    let z = synth(
        fs,
        f,
        n,
        &[line(1.0, 1.0, 8.0, -1.2), line(2.0, 1.0, 2.0, 0.1)],
    );
    let sig = Signal::new(
        fs,
        2.0137,
        vec![
            rotordx::signal::Channel::from_metres("y", rotordx::signal::LengthUnit::Um, y),
            rotordx::signal::Channel::from_metres("z", rotordx::signal::LengthUnit::Um, z),
        ],
    )
    .unwrap();
    let mut ex = FeatureExtractor::new(FeatureConfig::default()).unwrap();
    let a = ex.analyse(&sig).unwrap();
    assert!((a.speed.speed_hz / f - 1.0).abs() < 1e-3, "{:?}", a.speed);
    assert!(matches!(a.speed.source, SpeedSource::Estimated { .. }));
    assert_eq!(a.angle.revolutions, 12);
    assert!(
        (a.angle.start_s - 2.0137).abs() < 1.0 / fs,
        "{}",
        a.angle.start_s
    );
}

/// The CLI names its option where the library says "give the speed": a record too short at
/// its estimated speed (issue 30 item 6).
#[test]
fn the_cli_names_rpm_for_a_short_record_read_at_an_estimated_speed() {
    use std::fmt::Write;
    let (fs, f) = (1280.0, 20.0);
    let y = synth(fs, f, 11 * 64 + 1, &[line(1.0, 1.0, 1e-5, 0.3)]);
    let mut text = String::from("t_s,y_um\n");
    for (i, v) in y.iter().enumerate() {
        let _ = writeln!(text, "{},{}", i as f64 / fs, v * 1e6);
    }
    let path = crate::common::tmp_file("features", "short_estimated.csv");
    std::fs::write(&path, text).unwrap();
    let out = crate::common::bin()
        .arg("features")
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("at the estimated 1200 rev/min (give --rpm if that is not the speed)"),
        "{err}"
    );
}
