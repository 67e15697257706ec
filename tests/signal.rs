//! Signal stage tests.
//!
//! References, kept apart: (a) independent methods — a naive O(N²) DFT for every spectrum,
//! Parseval's theorem, closed-form tones and orbits; (b) analytic values — amplitudes and
//! phases of synthetic k/n·X lines, the logistic map at r = 4 (chaotic, Lyapunov ln 2).
//! No golden masters.

use crate::common::synth::{add_noise, line, sig_y, synth, Line};
use crate::common::Rng;
use num_complex::Complex64;
use proptest::prelude::*;
use rotordx::signal::*;
use std::f64::consts::{PI, TAU};

// ---------------------------------------------------------------- spectra (reference a)

fn naive_dft(x: &[f64], w: &[f64]) -> Vec<Complex64> {
    let n = x.len();
    (0..=n / 2)
        .map(|k| {
            (0..n)
                .map(|i| Complex64::from_polar(x[i] * w[i], -TAU * (k * i) as f64 / n as f64))
                .sum()
        })
        .collect()
}

/// Independent window formulas (periodic).
fn window_ref(win: Window, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = TAU * i as f64 / n as f64;
            match win {
                Window::Rectangular => 1.0,
                Window::Hann => (0.5 * t).sin().powi(2),
                Window::FlatTop => {
                    0.21557895 - 0.41663158 * t.cos() + 0.277263158 * (2.0 * t).cos()
                        - 0.083578947 * (3.0 * t).cos()
                        + 0.006947368 * (4.0 * t).cos()
                }
            }
        })
        .collect()
}

#[test]
fn amplitude_spectrum_matches_naive_dft_for_all_windows_and_lengths() {
    let mut planner = SpectrumPlanner::new();
    let mut rng = Rng::from_seed(7);
    for &n in &[64usize, 100, 127, 250] {
        let x: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        for win in [Window::Rectangular, Window::Hann, Window::FlatTop] {
            let w = window_ref(win, n);
            let sum: f64 = w.iter().sum();
            let reference = naive_dft(&x, &w);
            let s = planner.amplitude_spectrum(&x, 1000.0, win).unwrap();
            assert_eq!(s.amplitudes.len(), n / 2 + 1);
            assert!((s.df_hz - 1000.0 / n as f64).abs() < 1e-12);
            for (k, (a, r)) in s.amplitudes.iter().zip(&reference).enumerate() {
                let edge = k == 0 || (n % 2 == 0 && k == n / 2);
                let expect = r.norm() * if edge { 1.0 } else { 2.0 } / sum;
                assert!(
                    (a - expect).abs() < 1e-12 * (1.0 + expect),
                    "n={n} {win:?} k={k}: {a} vs {expect}"
                );
            }
        }
    }
}

#[test]
fn tone_of_amplitude_a_reads_a_with_every_window() {
    let mut planner = SpectrumPlanner::new();
    let (n, fs) = (1024usize, 1024.0);
    let x: Vec<f64> = (0..n)
        .map(|i| 3.5 * (TAU * 50.0 * i as f64 / fs + 0.7).cos())
        .collect();
    for win in [Window::Rectangular, Window::Hann, Window::FlatTop] {
        let s = planner.amplitude_spectrum(&x, fs, win).unwrap();
        assert!(
            (s.amplitudes[50] - 3.5).abs() < 1e-9,
            "{win:?}: {}",
            s.amplitudes[50]
        );
        assert!((s.amplitude_at(50.2).unwrap() - 3.5).abs() < 1e-9);
    }
    // Between bins the flat-top window still reads A (scalloping < 0.01 dB).
    let x: Vec<f64> = (0..n)
        .map(|i| 2.0 * (TAU * 50.5 * i as f64 / fs).cos())
        .collect();
    let s = planner.amplitude_spectrum(&x, fs, Window::FlatTop).unwrap();
    let peak = s.amplitudes[50].max(s.amplitudes[51]);
    assert!(
        (peak / 2.0 - 1.0).abs() < 2e-3,
        "flat-top between bins reads {peak}"
    );
}

#[test]
fn parseval_holds_for_the_rectangular_spectrum() {
    let mut planner = SpectrumPlanner::new();
    let mut rng = Rng::from_seed(11);
    for &n in &[256usize, 301] {
        let x: Vec<f64> = (0..n).map(|_| rng.normal() + 0.3).collect();
        let s = planner
            .amplitude_spectrum(&x, 1.0, Window::Rectangular)
            .unwrap();
        let ms = x.iter().map(|v| v * v).sum::<f64>() / n as f64;
        let mut sum = s.amplitudes[0].powi(2);
        for (k, a) in s.amplitudes.iter().enumerate().skip(1) {
            sum += if n % 2 == 0 && k == n / 2 {
                a * a
            } else {
                a * a / 2.0
            };
        }
        assert!((sum - ms).abs() < 1e-12 * ms, "n={n}: {sum} vs {ms}");
    }
}

#[test]
fn spectrum_rejects_bad_input_without_panicking() {
    let mut planner = SpectrumPlanner::new();
    assert!(planner.amplitude_spectrum(&[], 1.0, Window::Hann).is_err());
    assert!(planner
        .amplitude_spectrum(&[1.0], 1.0, Window::Hann)
        .is_err());
    assert!(planner
        .amplitude_spectrum(&[1.0, f64::NAN], 1.0, Window::Hann)
        .is_err());
    assert!(planner
        .amplitude_spectrum(&[1.0, 2.0], 0.0, Window::Hann)
        .is_err());
    assert!(planner
        .full_spectrum(&[1.0, 2.0], &[1.0], 1.0, Window::Hann)
        .is_err());
}

#[test]
fn full_spectrum_separates_forward_and_backward_whirl() {
    let mut planner = SpectrumPlanner::new();
    let (n, fs, f) = (512usize, 512.0, 20.0);
    let th = |i: usize| TAU * f * i as f64 / fs;
    // Ellipse with semi-axes a = 3 (along y), b = 1, forward: y = a cos θ, z = b sin θ.
    let y: Vec<f64> = (0..n).map(|i| 3.0 * th(i).cos()).collect();
    let z: Vec<f64> = (0..n).map(|i| 1.0 * th(i).sin()).collect();
    for win in [Window::Rectangular, Window::Hann] {
        let s = planner.full_spectrum(&y, &z, fs, win).unwrap();
        assert!(
            (s.forward[20] - 2.0).abs() < 1e-9,
            "forward (a+b)/2: {}",
            s.forward[20]
        );
        assert!(
            (s.backward[20] - 1.0).abs() < 1e-9,
            "backward (a−b)/2: {}",
            s.backward[20]
        );
    }
    let zb: Vec<f64> = z.iter().map(|v| -v).collect();
    let s = planner
        .full_spectrum(&y, &zb, fs, Window::Rectangular)
        .unwrap();
    assert!((s.forward[20] - 1.0).abs() < 1e-9 && (s.backward[20] - 2.0).abs() < 1e-9);
}

// ---------------------------------------------------------------- order analysis

#[test]
fn sample_and_revolution_counts_follow_the_documented_rules() {
    use rotordx::signal::order::{choose_revolutions, choose_samples_per_rev};
    assert_eq!(choose_revolutions(437), 420);
    assert_eq!(choose_revolutions(59), 48);
    assert_eq!(choose_revolutions(11), 6);
    assert_eq!(choose_revolutions(5), 4);
    assert_eq!(choose_revolutions(1), 1);
    assert_eq!(choose_samples_per_rev(150.0), Some(128));
    assert_eq!(choose_samples_per_rev(100.0), Some(96));
    assert_eq!(choose_samples_per_rev(75.0), Some(72));
    assert_eq!(choose_samples_per_rev(128.0), Some(128));
    assert_eq!(choose_samples_per_rev(1000.0), Some(128));
    assert_eq!(choose_samples_per_rev(64.0), Some(64));
    assert_eq!(choose_samples_per_rev(30.0), Some(24));
    assert_eq!(choose_samples_per_rev(20.0), None);
}

#[test]
fn order_spectrum_reads_amplitude_and_phase_of_k_over_n_lines() {
    // fs/speed = 150 (not a smooth number): exercises the cubic resampler.
    let (fs, speed) = (10_000.0, 200.0 / 3.0);
    let lines = [
        line(1.0, 1.0, 20e-6, 0.4),
        line(1.0, 2.0, 6e-6, -1.0),
        line(3.0, 2.0, 3e-6, 2.0),
        line(2.0, 1.0, 4e-6, 0.0),
        line(2.0, 5.0, 2e-6, 1.2),
        line(7.0, 6.0, 1e-6, -2.5),
    ];
    let y = synth(fs, speed, 1 << 16, &lines);
    let s = sig_y(fs, y)
        .with_speed(RotorSpeed::given_hz(speed))
        .unwrap();
    let ad = AngleDomain::resample(&s, &[0], s.speed().unwrap(), 0.0).unwrap();
    assert_eq!((ad.revolutions, ad.samples_per_rev), (420, 128));
    let mut planner = SpectrumPlanner::new();
    let o = ad.order_spectrum(&mut planner, 0).unwrap();
    for l in &lines {
        let (k, n) = (l.k as usize, l.n as usize);
        assert!(o.is_exact(n));
        let c = o.phasor(k, n);
        assert!(
            (c.norm() - l.amp).abs() < 1e-4 * 20e-6,
            "{k}/{n}: {} vs {}",
            c.norm(),
            l.amp
        );
        // Phase relative to t = 0; the window starts at a whole revolution, so the k/n line
        // has phase φ + 2π (k/n)·(revolutions skipped).
        let skipped = (ad.start_s * speed).round();
        let expect = (l.phase + TAU * l.k / l.n * skipped).rem_euclid(TAU);
        let d = (c.arg().rem_euclid(TAU) - expect).rem_euclid(TAU);
        assert!(
            d.min(TAU - d) < 1e-4,
            "{k}/{n} phase {} vs {expect}",
            c.arg()
        );
    }
    // Empty bins stay empty (leakage-free): a bin between lines.
    assert!(o.amplitude(5, 4) < 1e-9);
}

#[test]
fn resample_rejects_undersampled_and_short_records() {
    let s = sig_y(1000.0, vec![0.0; 1000]);
    let e = AngleDomain::resample(&s, &[0], &RotorSpeed::given_hz(50.0), 0.0).unwrap_err();
    assert!(matches!(e, SignalError::Undersampled { .. }), "{e}");
    let e = AngleDomain::resample(&s, &[0], &RotorSpeed::given_hz(0.5), 0.0).unwrap_err();
    assert!(matches!(e, SignalError::TooShort(_)), "{e}");
    assert!(AngleDomain::resample(&s, &[3], &RotorSpeed::given_hz(10.0), 0.0).is_err());
}

// ---------------------------------------------------------------- speed estimation

fn estimate(y: &[f64], fs: f64) -> SpeedEstimate {
    let mut planner = SpectrumPlanner::new();
    estimate_speed(&mut planner, &[y], fs, &SpeedSearch::default()).unwrap()
}

#[test]
fn speed_estimate_finds_1x_of_a_harmonic_series() {
    let (fs, speed) = (10_000.0, 4000.0 / 60.0);
    let mut y = synth(
        fs,
        speed,
        1 << 16,
        &[
            line(1.0, 1.0, 1.0, 0.0),
            line(2.0, 1.0, 0.3, 1.0),
            line(3.0, 1.0, 0.1, 2.0),
        ],
    );
    let e = estimate(&y, fs);
    assert!((e.speed_hz / speed - 1.0).abs() < 1e-5, "{e:?}");
    assert!(e.confidence > 0.6, "{e:?}");
    add_noise(&mut y, 20.0, 1);
    let e = estimate(&y, fs);
    assert!((e.speed_hz / speed - 1.0).abs() < 1e-4, "{e:?}");
}

#[test]
fn speed_estimate_is_not_fooled_by_a_strong_half_or_third_order_line() {
    let (fs, speed) = (8_000.0, 55.0);
    // X/2 at 1.8× the 1X line, with 3X/2 and 2X.
    let p2 = [
        line(1.0, 2.0, 1.8, 0.0),
        line(1.0, 1.0, 1.0, 0.5),
        line(3.0, 2.0, 0.5, 1.0),
        line(2.0, 1.0, 0.3, 0.0),
    ];
    // X/3 at 1.5× the 1X line, with 2X/3 and 4X/3.
    let p3 = [
        line(1.0, 3.0, 1.5, 0.0),
        line(2.0, 3.0, 0.4, 0.3),
        line(1.0, 1.0, 1.0, 0.0),
        line(4.0, 3.0, 0.3, 0.0),
    ];
    for (name, lines) in [("P-2", &p2[..]), ("P-3", &p3[..])] {
        for noisy in [false, true] {
            let mut y = synth(fs, speed, 1 << 16, lines);
            if noisy {
                add_noise(&mut y, 20.0, 5);
            }
            let e = estimate(&y, fs);
            assert!(
                (e.speed_hz / speed - 1.0).abs() < 1e-4,
                "{name} noisy={noisy}: {e:?}"
            );
            assert!(e.explained_fraction > 0.9, "{name}: {e:?}");
        }
    }
}

/// Lines of a period-`n` looseness response (n = 1 … 6) or, for `n = 0`, a quasi-periodic
/// one, shaped on the `ma2011` simulations (reproduce cases of Tables 2–4, 7; see the
/// module docs of `signal::speed`): the vertical channel carries the subharmonic family
/// `j·X/n` with the lowest tooth `sub` × the 1X line and decaying teeth, weak fractional
/// lines above 1X and weak 2X, 3X; the horizontal channel is the linear unbalance response,
/// a clean 1X (≈ 0.1 – 0.5 of the vertical 1X) with lines 100× weaker.
fn family(n: usize, sub: f64, rng: &mut Rng) -> (Vec<Line>, Vec<Line>) {
    let mut ph = || TAU * rng.uniform();
    let mut y = vec![
        line(1.0, 1.0, 1.0, ph()),
        line(2.0, 1.0, 0.1, ph()),
        line(3.0, 1.0, 0.05, ph()),
    ];
    let mut z = vec![line(1.0, 1.0, 0.3, ph()), line(2.0, 1.0, 0.003, ph())];
    if n == 0 {
        // Quasi-periodic: an incommensurate tone f1 = (√2 − 1)·X and its combinations.
        let r = std::f64::consts::SQRT_2 - 1.0;
        for (k, a) in [(r, 0.3), (1.0 - r, 0.15), (1.0 + r, 0.15), (2.0 * r, 0.05)] {
            y.push(line(k, 1.0, a, ph()));
            z.push(line(k, 1.0, 0.003, ph()));
        }
    }
    for j in 1..3 * n {
        if j % n == 0 {
            continue;
        }
        let a = if j < n {
            sub * 0.4f64.powi(j as i32 - 1)
        } else {
            0.15 * 0.5f64.powi((j - n - 1) as i32)
        };
        y.push(line(j as f64, n as f64, a, ph()));
        z.push(line(j as f64, n as f64, 0.002, ph()));
    }
    (y, z)
}

/// Reference: the speed the synthetic signal was built at (closed form). Without a given
/// speed the estimate is within 0.1 % for P-1 … P-6 and QP records, at 20–30 dB SNR,
/// fs 5.12 – 25.6 kHz, 1500 – 7000 rev/min, a subharmonic tooth up to 3× the 1X line,
/// on two channels and on the vertical channel alone.
#[test]
fn speed_estimate_finds_the_speed_of_every_motion_form_without_rpm() {
    let fss = [5120.0, 10_240.0, 12_800.0, 25_600.0];
    let rpms = [1500.0, 2600.0, 4000.0, 5300.0, 7000.0];
    let mut rng = Rng::from_seed(2024);
    let mut worst = [0.0f64; 7];
    let mut cases = 0;
    for (fi, n) in [1usize, 2, 3, 4, 5, 6, 0].into_iter().enumerate() {
        for (i, rpm) in rpms.into_iter().enumerate() {
            let fs = fss[(i + fi) % fss.len()];
            let snr = if (i + fi) % 2 == 0 { 20.0 } else { 30.0 };
            let sub = [0.5, 1.0, 2.0, 3.0, 1.5][i];
            let speed = rpm / 60.0;
            let (ly, lz) = family(n, sub, &mut rng);
            let len = (2.0 * fs) as usize;
            let mut y = synth(fs, speed, len, &ly);
            let mut z = synth(fs, speed, len, &lz);
            add_noise(&mut y, snr, 11 + i as u64);
            add_noise(&mut z, snr, 97 + i as u64);
            let mut planner = SpectrumPlanner::new();
            for chans in [vec![&y[..], &z[..]], vec![&y[..]]] {
                let e = estimate_speed(&mut planner, &chans, fs, &SpeedSearch::default()).unwrap();
                let err = (e.speed_hz / speed - 1.0).abs();
                worst[fi] = worst[fi].max(err);
                cases += 1;
                assert!(
                    err < 1e-3,
                    "P-{n} (0 = QP) at {rpm} rev/min, fs {fs}, {snr} dB, {} channel(s): {e:?}, true {speed} Hz",
                    chans.len()
                );
            }
        }
    }
    eprintln!("speed estimate: {cases} records, worst relative error P-1..P-6, QP: {worst:?}");
}

/// Reference: the simulation's own speed. Simulated `ma2011` responses of the paper's
/// P-2, P-3 (k_b1/k_b = 0.0055, 4000 rev/min) and P-5 cases, sampled at 10.24 kHz: the
/// estimate without a given speed is within 0.1 % on (y, z) and on y alone.
#[test]
fn speed_estimate_finds_the_speed_of_simulated_subharmonic_responses() {
    use crate::common::simulate;
    use rotordx::dynamics::{SimParams, SpeedProfile};
    use rotordx::reproduce::{case_spec, cases, Reading, ReproduceParams};
    let p = ReproduceParams::default();
    let mut planner = SpectrumPlanner::new();
    for c in cases(Reading::default())
        .into_iter()
        .filter(|c| c.table == 2 && c.paper_form != "P-1")
    {
        let model = case_spec(&c, &p).unwrap().validate().unwrap();
        let rev = 60.0 / c.rpm;
        let fs = 10_240.0;
        let sp = SimParams {
            speed: SpeedProfile::Constant(c.rpm),
            steps_per_rev: 256,
            settle_s: 600.0 * rev,
            duration_s: 1.5,
            fs_hz: fs,
            probes: vec!["n6y".into(), "n6z".into()],
            ..SimParams::default()
        };
        let r = simulate(&model, &sp).unwrap();
        let xs: Vec<&[f64]> = r.channels.iter().map(|c| &c[..]).collect();
        for chans in [&xs[..], &xs[..1]] {
            let e = estimate_speed(&mut planner, chans, fs, &SpeedSearch::default()).unwrap();
            assert!(
                (e.speed_hz * 60.0 / c.rpm - 1.0).abs() < 1e-3,
                "{} ({}), {} channel(s): {e:?}",
                c.case,
                c.paper_form,
                chans.len()
            );
        }
    }
}

proptest! {
    /// Reference: the decimal the speed was given as. A speed given in rev/min with up to
    /// 9 significant digits reads back exactly after the Hz conversion.
    #[test]
    fn rpm_reads_back_as_given(units in 1u64..3_000_000_000u64, scale in 0i32..6) {
        let rpm = units as f64 / 10f64.powi(scale);
        prop_assert_eq!(hz_to_rpm(rpm / 60.0), rpm);
        prop_assert_eq!(RotorSpeed::given_rpm(rpm).rpm(), rpm);
    }
}

#[test]
fn rpm_of_4000_is_4000() {
    // 4000/60·60 is not 4000 in binary floating point; the reading must be.
    assert_ne!(4000.0 / 60.0 * 60.0, 4000.0);
    assert_eq!(RotorSpeed::given_rpm(4000.0).rpm(), 4000.0);
    assert!(is_horizontal_name("z") && is_horizontal_name("n6z") && is_horizontal_name("brg_l_Z"));
    assert!(!is_horizontal_name("y") && !is_horizontal_name("n6y") && !is_horizontal_name("xyz"));
}

/// Reference: a new planner. A planner that has planned other lengths first (3456, the
/// inverse too) gives the same bits for length 4608 — RustFFT's shared planner did not.
#[test]
fn planner_history_does_not_change_a_spectrum() {
    let x: Vec<f64> = (0..4608)
        .map(|i| ((i * 7919 % 1000) as f64 * 1e-3).sin())
        .collect();
    let w: Vec<f64> = (0..3456).map(|i| (i as f64 * 0.1).cos()).collect();
    let bits = |v: &[Complex64]| {
        v.iter()
            .flat_map(|c| [c.re.to_bits(), c.im.to_bits()])
            .collect::<Vec<_>>()
    };
    let mut fresh = Vec::new();
    SpectrumPlanner::new().forward_into(&x, &mut fresh);
    let mut used = SpectrumPlanner::new();
    let (mut tmp, mut back, mut again) = (Vec::new(), Vec::new(), Vec::new());
    used.forward_into(&w, &mut tmp);
    used.inverse_into(&mut tmp, w.len(), &mut back);
    used.forward_into(&x, &mut again);
    assert_eq!(bits(&fresh), bits(&again));
}

#[test]
fn speed_estimate_fails_cleanly_on_silence() {
    let mut planner = SpectrumPlanner::new();
    let e = estimate_speed(
        &mut planner,
        &[&vec![0.0; 4096]],
        1000.0,
        &SpeedSearch::default(),
    );
    assert!(matches!(e, Err(SignalError::NoSpeed(_))));
}

#[test]
fn pulses_give_speed_and_origin() {
    let pulses: Vec<f64> = (0..10).map(|i| 0.013 + i as f64 * 0.02).collect();
    let (f, t0) = speed_from_pulses(&pulses).unwrap();
    assert!((f - 50.0).abs() < 1e-9 && (t0 - 0.013).abs() < 1e-12);
    assert!(speed_from_pulses(&[1.0]).is_none());
    assert!(speed_from_pulses(&[1.0, 1.0]).is_none());
}

// ---------------------------------------------------------------- motion form (section level)

#[test]
fn logistic_map_is_chaos_and_its_zero_one_k_is_near_one() {
    let mut x = 0.3;
    let pts: Vec<f64> = (0..1200)
        .map(|_| {
            x = 4.0 * x * (1.0 - x);
            x
        })
        .skip(200)
        .collect();
    let k = zero_one_test(&pts, 64);
    assert!(k > 0.8, "K = {k}");
    let sec = PoincareSection::from_points(pts.clone(), 1).unwrap();
    let r = classify_motion(&sec, &MotionConfig::default()).unwrap();
    assert_eq!(r.form, MotionForm::Chaotic, "{r:?}");
    // With 20 dB noise on the map output it is still chaos.
    let mut noisy = pts;
    add_noise(&mut noisy, 20.0, 3);
    let sec = PoincareSection::from_points(noisy, 1).unwrap();
    assert_eq!(
        classify_motion(&sec, &MotionConfig::default())
            .unwrap()
            .form,
        MotionForm::Chaotic
    );
}

#[test]
fn circle_rotation_is_quasi_periodic_and_cycles_are_periodic() {
    let rho = (5f64.sqrt() - 1.0) / 2.0;
    let pts: Vec<f64> = (0..600)
        .flat_map(|i| {
            let a = TAU * rho * i as f64;
            [a.cos(), a.sin()]
        })
        .collect();
    assert!(zero_one_test(&pts.iter().step_by(2).cloned().collect::<Vec<_>>(), 32) < 0.2);
    let r = classify_motion(
        &PoincareSection::from_points(pts, 2).unwrap(),
        &MotionConfig::default(),
    )
    .unwrap();
    assert_eq!(r.form, MotionForm::QuasiPeriodic, "{r:?}");
    for n in [1usize, 2, 3, 5, 6, 7, 12] {
        let pts: Vec<f64> = (0..300).map(|i| ((i % n) as f64 * 1.7).sin()).collect();
        let r = classify_motion(
            &PoincareSection::from_points(pts, 1).unwrap(),
            &MotionConfig::default(),
        )
        .unwrap();
        assert_eq!(r.form, MotionForm::Periodic(n as u8), "n = {n}: {r:?}");
        assert!(r.clusters <= n);
    }
}

#[test]
fn too_few_strobes_is_an_error() {
    let sec = PoincareSection::from_points(vec![1.0; 5], 1).unwrap();
    assert!(matches!(
        classify_motion(&sec, &MotionConfig::default()),
        Err(SignalError::TooShort(_))
    ));
    assert!(PoincareSection::new(vec![1.0; 5], 2, 1, 1.0, 0.0).is_err());
    assert!(zero_one_test(&[1.0; 5], 8).is_nan());
}

#[test]
fn motion_form_displays_parses_and_serialises_as_strings() {
    let forms = [
        MotionForm::Periodic(1),
        MotionForm::Periodic(12),
        MotionForm::QuasiPeriodic,
        MotionForm::Chaotic,
    ];
    let texts = ["P-1", "P-12", "QP", "chaos"];
    for (f, t) in forms.iter().zip(texts) {
        assert_eq!(f.to_string(), t);
        assert_eq!(t.parse::<MotionForm>().unwrap(), *f);
        assert_eq!(serde_json::to_string(f).unwrap(), format!("\"{t}\""));
        assert_eq!(
            serde_json::from_str::<MotionForm>(&format!("\"{t}\"")).unwrap(),
            *f
        );
    }
    assert!("P-13".parse::<MotionForm>().is_err());
    assert!("P-0".parse::<MotionForm>().is_err());
    assert!(serde_json::from_str::<MotionForm>("\"period-2\"").is_err());
    assert_eq!(MotionForm::Periodic(3).code(), 3.0);
}

// ---------------------------------------------------------------- CSV

fn read(text: &str) -> Result<Signal, SignalError> {
    read_csv(text.as_bytes(), "mem.csv", &ReadOptions::default())
}

#[track_caller]
fn err_at(text: &str, line: u64, column: usize) -> CsvProblem {
    let e = read(text).expect_err("should fail");
    let at = e.location().unwrap_or_else(|| panic!("no location in {e}"));
    assert_eq!(
        (at.file.as_str(), at.line, at.column),
        ("mem.csv", line, column),
        "{e}"
    );
    assert!(
        e.to_string()
            .starts_with(&format!("mem.csv:{line}:{column}: ")),
        "{e}"
    );
    e.csv_problem().unwrap().clone()
}

#[test]
fn csv_round_trip_preserves_samples_units_and_speed() {
    let fs = 2000.0;
    let y: Vec<f64> = (0..500).map(|i| 1e-5 * (i as f64 * 0.1).sin()).collect();
    let z: Vec<f64> = (0..500).map(|i| -2e-6 * (i as f64 * 0.1).cos()).collect();
    let s = Signal::new(
        fs,
        0.25,
        vec![
            Channel::from_metres("y", LengthUnit::Um, y),
            Channel::from_metres("z", LengthUnit::Mm, z),
        ],
    )
    .unwrap()
    .with_speed(RotorSpeed::given_hz(66.5))
    .unwrap();
    let mut buf = Vec::new();
    write_csv(&s, &mut buf, None).unwrap();
    let text = String::from_utf8(buf.clone()).unwrap();
    assert!(text.contains("t_s,y_um,z_mm\n"), "{text}");
    let r = read_csv(&buf, "rt", &ReadOptions::default()).unwrap();
    assert!((r.fs_hz() / fs - 1.0).abs() < 1e-9 && (r.t0_s() - 0.25).abs() < 1e-12);
    assert_eq!(r.len(), 500);
    for (a, b) in s.channels().iter().zip(r.channels()) {
        assert_eq!((&a.name, a.unit), (&b.name, b.unit));
        for (x, y) in a.samples_m.iter().zip(&b.samples_m) {
            assert!((x - y).abs() <= 1e-15 * x.abs().max(1e-9), "{x} vs {y}");
        }
    }
    assert_eq!(r.speed().unwrap().speed_hz, 66.5);
    assert_eq!(r.speed().unwrap().source, SpeedSource::Given);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.csv");
    save_csv(&s, &p, Some(LengthUnit::M)).unwrap();
    let r = load_csv(&p, &ReadOptions::default()).unwrap();
    assert_eq!(r.channels()[1].unit, LengthUnit::M);
    assert!(matches!(
        load_csv(&dir.path().join("missing.csv"), &ReadOptions::default()),
        Err(SignalError::Io { .. })
    ));
}

#[test]
fn csv_accepts_bom_semicolon_crlf_and_comments() {
    let plain = read("t_s,y_um\n0,1.5\n0.001,2\n0.002,2.5\n").unwrap();
    let variants = [
        "\u{feff}t_s,y_um\n0,1.5\n0.001,2\n0.002,2.5\n",
        "t_s;y_um\n0;1,5\n0,001;2\n0,002;2,5\n",
        "t_s,y_um\r\n0,1.5\r\n0.001,2\r\n0.002,2.5\r\n",
        "# a comment\n\nt_s,y_um\n# inside\n0,1.5\n0.001,2\n\n0.002,2.5\n# trailing",
        "t_s,y_mm\n0,0.0015\n0.001,0.002\n0.002,0.0025\n",
        " t_s , y_um \n 0 , 1.5 \n0.001,2\n0.002,2.5",
        "t_s\ty_um\n0\t1.5\n0.001\t2\n0.002\t2.5\n",
    ];
    for v in variants {
        let s = read(v).unwrap_or_else(|e| panic!("{v:?}: {e}"));
        assert_eq!(s.channels()[0].name, "y");
        for (a, b) in s.channels()[0]
            .samples_m
            .iter()
            .zip(&plain.channels()[0].samples_m)
        {
            assert!((a - b).abs() < 1e-18, "{v:?}");
        }
        assert!((s.fs_hz() - 1000.0).abs() < 1e-6);
    }
    assert!((plain.channels()[0].samples_m[0] - 1.5e-6).abs() < 1e-20);
}

#[test]
fn csv_errors_name_file_line_and_column() {
    assert_eq!(err_at("", 1, 1), CsvProblem::Empty);
    assert_eq!(err_at("# only a comment\n", 1, 1), CsvProblem::Empty);
    assert_eq!(err_at("t_s,y_um\n", 2, 1), CsvProblem::NoData);
    assert_eq!(err_at("t_s,y_um\n0,1\n", 2, 1), CsvProblem::TooFewRows);
    assert_eq!(
        err_at("t_s,y_um\n0,1\n0.001,abc\n", 3, 2),
        CsvProblem::NotANumber("abc".into())
    );
    assert_eq!(
        err_at("t_s,y_um\n0,1\n0.001,\n", 3, 2),
        CsvProblem::NotANumber("".into())
    );
    assert_eq!(
        err_at("t_s,y_um\n0,1\n0.001,NaN\n", 3, 2),
        CsvProblem::NonFinite("NaN".into())
    );
    assert_eq!(
        err_at("t_s,y_um\n0,1\ninf,1\n", 3, 1),
        CsvProblem::NonFinite("inf".into())
    );
    assert_eq!(
        err_at("t_s,y_um\n0,1\n0.001,-inf\n", 3, 2),
        CsvProblem::NonFinite("-inf".into())
    );
    assert!(matches!(
        err_at("t_s,y_um\n0,1\n0.002,1\n0.001,1\n", 4, 1),
        CsvProblem::TimeBackwards { .. }
    ));
    assert_eq!(
        err_at("t_s,y_um\n0,1\n0.001,1\n0.001,1\n", 4, 1),
        CsvProblem::DuplicateTime(0.001)
    );
    // A dropped sample in the middle of a uniform record.
    let mut t = String::from("t_s,y_um\n");
    for k in (0..20).filter(|&k| k != 10) {
        t.push_str(&format!("{},0\n", k as f64 * 1e-3));
    }
    assert!(
        matches!(err_at(&t, 12, 1), CsvProblem::NonUniform { .. }),
        "{t}"
    );
    assert_eq!(
        err_at("t_s,y_um\n0,1\n0.001,1,2\n", 3, 3),
        CsvProblem::FieldCount {
            expected: 2,
            found: 3
        }
    );
    assert_eq!(
        err_at("t_s,y_um,z_um\n0,1\n", 2, 3),
        CsvProblem::FieldCount {
            expected: 3,
            found: 2
        }
    );
    assert!(matches!(
        err_at("0,1\n0.001,2\n", 1, 1),
        CsvProblem::Header(_)
    ));
    assert!(matches!(
        err_at("rev,y_um\n0,1\n", 1, 1),
        CsvProblem::Header(_)
    ));
    assert!(matches!(
        err_at("t_s,y_um,y_mm\n0,1,1\n", 1, 3),
        CsvProblem::Header(_)
    ));
    assert!(matches!(
        err_at("t_s\n0\n0.001\n", 1, 2),
        CsvProblem::Header(_)
    ));
    assert!(matches!(
        err_at("t_s,y_V\n0,1\n", 1, 2),
        CsvProblem::UnknownUnit { .. }
    ));
    assert!(matches!(
        err_at("t_s,y\n0,1\n", 1, 2),
        CsvProblem::UnknownUnit { .. }
    ));
    // Errors after comment lines still point at the physical line.
    assert_eq!(
        err_at("# c\nt_s,y_um\n# c2\n0,1\n0.001,x\n", 5, 2),
        CsvProblem::NotANumber("x".into())
    );
    assert_eq!(
        err_at("t_s,y_um\r\n0,1\r\n0.001,x\r\n", 3, 2),
        CsvProblem::NotANumber("x".into())
    );
    assert!(matches!(
        err_at("# speed_hz = -3\nt_s,y_um\n0,1\n0.001,1\n", 1, 1),
        CsvProblem::SpeedComment(_)
    ));
    assert!(matches!(
        err_at("t_s,y_um,tacho\n0,1,0\n0.001,1,0\n", 1, 3),
        CsvProblem::TachoPulses(0)
    ));
}

#[test]
fn csv_refuses_velocity_and_acceleration_columns_with_advice() {
    for (h, q) in [
        ("y_mm_s", "velocity"),
        ("y_m_s", "velocity"),
        ("y_um_s", "velocity"),
        ("y_in_s", "velocity"),
        ("y_ips", "velocity"),
        ("y_mm/s", "velocity"),
        ("y_m_s2", "acceleration"),
        ("y_mm_s2", "acceleration"),
        ("y_g", "acceleration"),
        ("y_m/s2", "acceleration"),
    ] {
        let e = read(&format!("t_s,{h}\n0,1\n0.001,1\n")).unwrap_err();
        match e.csv_problem() {
            Some(CsvProblem::NotDisplacement { quantity, .. }) => assert_eq!(*quantity, q, "{h}"),
            other => panic!("{h}: {other:?}"),
        }
        let msg = e.to_string();
        assert!(msg.contains("integrate") && msg.contains("_um"), "{msg}");
        assert!(msg.starts_with("mem.csv:1:2: "), "{msg}");
    }
}

#[test]
fn csv_unit_override_applies_to_every_displacement_column() {
    let opts = ReadOptions {
        unit: Some(LengthUnit::Mm),
        ..ReadOptions::default()
    };
    let s = read_csv(b"t_s,y_um,probe\n0,1,2\n0.001,1,2\n", "o", &opts).unwrap();
    assert_eq!(s.channels()[0].name, "y");
    assert!((s.channels()[0].samples_m[0] - 1e-3).abs() < 1e-18);
    assert_eq!(s.channels()[1].name, "probe");
    assert!((s.channels()[1].samples_m[0] - 2e-3).abs() < 1e-18);
    // Velocity is refused even with an override.
    assert!(read_csv(b"t_s,y_mm_s\n0,1\n0.001,1\n", "o", &opts).is_err());
}

#[test]
fn csv_tacho_column_gives_the_speed_and_the_angle_origin() {
    let (fs, f) = (5000.0, 50.0);
    let mut text = String::from("t_s,y_um,tacho_V\n");
    for k in 0..5000 {
        let t = k as f64 / fs;
        let phase = ((t - 0.0031) * f).rem_euclid(1.0);
        let pulse = if phase < 0.1 { 5.0 } else { 0.0 };
        text.push_str(&format!("{t},{},{pulse}\n", (TAU * f * t).cos()));
    }
    let s = read(&text).unwrap();
    let sp = s.speed().unwrap();
    assert_eq!(sp.source, SpeedSource::Tacho);
    assert!((sp.speed_hz / f - 1.0).abs() < 1e-4, "{sp:?}");
    assert!(
        (sp.angle_origin_s - 0.0031).rem_euclid(1.0 / f) < 2.0 / fs,
        "{sp:?}"
    );
    assert_eq!(s.channels().len(), 1);
}

#[test]
fn csv_time_tolerance_accepts_rounded_stamps() {
    // Stamps rounded to 4 significant digits at fs = 3 kHz.
    let mut text = String::from("t_s,y_um\n");
    for k in 0..300 {
        text.push_str(&format!("{:.4e},{}\n", k as f64 / 3000.0, k % 7));
    }
    let s = read(&text).unwrap();
    assert!((s.fs_hz() / 3000.0 - 1.0).abs() < 1e-3);
    let strict = ReadOptions {
        time_tolerance: 1e-6,
        ..ReadOptions::default()
    };
    assert!(read_csv(text.as_bytes(), "x", &strict).is_err());
    let bad = ReadOptions {
        time_tolerance: 0.0,
        ..ReadOptions::default()
    };
    assert!(read_csv(text.as_bytes(), "x", &bad).is_err());
}

#[test]
fn signal_new_checks_its_invariants() {
    let c = |n: &str, v: Vec<f64>| Channel::from_metres(n, LengthUnit::Um, v);
    assert!(Signal::new(0.0, 0.0, vec![c("y", vec![0.0; 4])]).is_err());
    assert!(Signal::new(f64::NAN, 0.0, vec![c("y", vec![0.0; 4])]).is_err());
    assert!(Signal::new(1.0, 0.0, vec![]).is_err());
    assert!(Signal::new(1.0, 0.0, vec![c("y", vec![0.0])]).is_err());
    assert!(Signal::new(1.0, 0.0, vec![c("y", vec![0.0; 4]), c("z", vec![0.0; 3])]).is_err());
    assert!(Signal::new(1.0, 0.0, vec![c("y", vec![0.0; 4]), c("y", vec![0.0; 4])]).is_err());
    assert!(Signal::new(1.0, 0.0, vec![c("y", vec![0.0, f64::INFINITY])]).is_err());
    let s = Signal::new(10.0, 1.0, vec![c("y", vec![0.0; 11])]).unwrap();
    assert!(
        (s.duration_s() - 1.0).abs() < 1e-12
            && s.channel("y").is_some()
            && s.channel("z").is_none()
    );
    assert!(s.clone().with_speed(RotorSpeed::given_hz(-1.0)).is_err());
    assert!((RotorSpeed::given_rpm(3000.0).omega_rad_s() - 100.0 * PI).abs() < 1e-9);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(42), ..ProptestConfig::default() })]

    #[test]
    fn csv_reader_never_panics_on_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = read_csv(&bytes, "fuzz", &ReadOptions::default());
    }

    #[test]
    fn csv_reader_never_panics_on_csv_like_text(
        body in "[t_s,;yzum#\\n\\r0-9.eE+\\- naifNI\t\"µ]{0,300}",
        header in prop_oneof![Just(""), Just("t_s,y_um\n"), Just("t_s;y_um;z_mm\n"), Just("\u{feff}t_s,y_um,tacho\n")],
    ) {
        let text = format!("{header}{body}");
        if let Err(e) = read_csv(text.as_bytes(), "fuzz", &ReadOptions::default()) {
            let _ = e.to_string();
        }
    }

    #[test]
    fn csv_reader_reports_line_and_column_within_the_input(
        rows in proptest::collection::vec((0u32..5, "[0-9a.]{0,4}"), 0..20),
    ) {
        let mut text = String::from("t_s,y_um\n");
        for (i, (_, cell)) in rows.iter().enumerate() {
            text.push_str(&format!("{},{}\n", i as f64 * 1e-3, cell));
        }
        if let Err(e) = read_csv(text.as_bytes(), "fuzz", &ReadOptions::default()) {
            if let Some(at) = e.location() {
                prop_assert!(at.line >= 1 && at.line as usize <= rows.len() + 2);
                prop_assert!(at.column >= 1 && at.column <= 3);
            }
        }
    }
}

#[test]
fn order_spectrum_power_sums_to_the_mean_square() {
    let (fs, f) = (6_000.0, 50.0); // 120 samples/rev → M = 96 (resampled)
    let mut y = synth(
        fs,
        f,
        6_000 * 3,
        &[line(1.0, 1.0, 1.0, 0.2), line(1.0, 3.0, 0.4, 0.0)],
    );
    add_noise(&mut y, 10.0, 9);
    let s = sig_y(fs, y);
    let ad = AngleDomain::resample(&s, &[0], &RotorSpeed::given_hz(f), 0.0).unwrap();
    let o = ad.order_spectrum(&mut SpectrumPlanner::new(), 0).unwrap();
    let x = &ad.channels[0];
    let ms = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
    let total: f64 = (0..o.phasors.len()).map(|j| o.power(j)).sum();
    assert!((total / ms - 1.0).abs() < 1e-12, "{total} vs {ms}");
}

/// Counting, not physics: N = R·M samples at M samples per revolution hold exactly R
/// revolutions of the angle grid (the last sample is the grid's last point, one step
/// before revolution R closes), whether the samples are picked (fs = M·f) or interpolated
/// (fs = 150·f → M = 128). One sample fewer holds R − 1, of which the analysis takes the
/// largest multiple of 60, else of 12, else of 6 (59 → 48, 11 → 6; module docs). The picked
/// samples are the input's.
#[test]
fn a_record_of_exactly_r_revolutions_holds_r() {
    let f = 50.0;
    for (spr, r, short) in [(128.0, 60usize, 48usize), (128.0, 12, 6), (150.0, 60, 48)] {
        let fs = spr * f;
        let n = (r as f64 * spr).round() as usize;
        let y = synth(fs, f, n, &[line(1.0, 1.0, 1.0, 0.3)]);
        for (len, want) in [(n, r), (n - 1, short)] {
            let ad = AngleDomain::resample(
                &sig_y(fs, y[..len].to_vec()),
                &[0],
                &RotorSpeed::given_hz(f),
                0.0,
            )
            .unwrap();
            assert_eq!(
                ad.revolutions, want,
                "{len} samples at {spr} per revolution"
            );
        }
        // The last grid point now lies in the record's last sample interval, where the
        // stencil's missing neighbour is extrapolated: the error stays at the interior's
        // order (Catmull–Rom at 150 samples per revolution: ~1e−6), not the 7e−4 of a
        // repeated end sample.
        let ad = AngleDomain::resample(&sig_y(fs, y.clone()), &[0], &RotorSpeed::given_hz(f), 0.0)
            .unwrap();
        let m = ad.samples_per_rev as f64;
        let err = ad.channels[0]
            .iter()
            .enumerate()
            .map(|(j, v)| (v - (TAU * (j as f64 / m + f * ad.start_s) + 0.3).cos()).abs())
            .fold(0.0, f64::max);
        assert!(
            err < 5e-6,
            "{spr} samples per revolution: max error {err:e}"
        );
        if spr == 128.0 {
            let ad =
                AngleDomain::resample(&sig_y(fs, y.clone()), &[0], &RotorSpeed::given_hz(f), 0.0)
                    .unwrap();
            assert_eq!(ad.channels[0], y, "picked samples are the input's");
        }
    }
}

#[test]
fn denoising_keeps_lines_and_removes_white_noise() {
    let (fs, f) = (6_400.0, 50.0);
    let lines = [
        line(1.0, 1.0, 1.0, 0.2),
        line(1.0, 2.0, 0.3, 1.0),
        line(3.0, 1.0, 0.05, 0.0),
    ];
    let clean = synth(fs, f, 6_400 * 6, &lines);
    let mut planner = SpectrumPlanner::new();
    let resampled = |y: Vec<f64>| {
        let ad = AngleDomain::resample(&sig_y(fs, y), &[0], &RotorSpeed::given_hz(f), 0.0).unwrap();
        ad.channels[0].clone()
    };
    let reference = resampled(clean.clone());
    let (r, m) = (reference.len() / 128, 128);
    // Noise-free: the reconstruction is the input.
    let o = OrderSpectrum::compute(&mut planner, &reference, r, m);
    let d = o.denoised(&mut planner, 20.0);
    let err = reference
        .iter()
        .zip(&d.samples)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-12, "{err}");
    // 20 dB noise: what is left is ≪ the noise, and the estimate is of the right size.
    let mut noisy = clean;
    add_noise(&mut noisy, 20.0, 4);
    let noisy = resampled(noisy);
    let o = OrderSpectrum::compute(&mut planner, &noisy, r, m);
    let d = o.denoised(&mut planner, 20.0);
    let rms = |a: &[f64], b: &[f64]| {
        (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
    };
    let before = rms(&noisy, &reference);
    let after = rms(&d.samples, &reference);
    assert!(after < 0.1 * before, "noise {before} → {after}");
    assert!(
        d.noise_rms < 3.0 * after && d.noise_rms > after / 3.0,
        "estimate {} vs actual {after}",
        d.noise_rms
    );
    assert!(d.kept >= 3 && d.kept < 20, "kept {}", d.kept);
}

/// The denoised record equals the direct synthesis of its kept lines,
/// `x_m = Re c_0 + Σ_kept Re(c_j e^{j2πjm/N})`, whichever path it takes: every kept bin a
/// multiple of d (a periodic record: one period of p = N/d samples is transformed and
/// repeated), with p even (lines at X/2, X, 3X: d = 30, p = 256) and p odd (bins 512 and
/// 1536: p = 15, no Nyquist bin), and a line one bin above DC (d = 1: the full length).
#[test]
fn denoised_record_is_the_synthesis_of_its_kept_lines() {
    let (r, m) = (60usize, 128usize);
    let n = r * m;
    let mut planner = SpectrumPlanner::new();
    // (bin, amplitude, phase) of each line; bin j is order j/R.
    let cases: [&[(usize, f64, f64)]; 3] = [
        &[(60, 1e-5, 0.0), (30, 5e-6, 0.4), (180, 2e-6, -1.57)],
        &[
            (60, 1e-5, 0.0),
            (30, 5e-6, 0.4),
            (180, 2e-6, -1.57),
            (1, 3e-6, 0.0),
        ],
        &[(512, 1e-5, 0.2), (1536, 4e-6, 1.0)],
    ];
    for lines in cases {
        let mut x: Vec<f64> = (0..n)
            .map(|i| {
                3e-6 + lines
                    .iter()
                    .map(|&(j, a, ph)| a * (TAU * ((j * i) % n) as f64 / n as f64 + ph).cos())
                    .sum::<f64>()
            })
            .collect();
        add_noise(&mut x, 30.0, 11);
        let o = OrderSpectrum::compute(&mut planner, &x, r, m);
        let d = o.denoised(&mut planner, 20.0);
        let thr = 20.0 * {
            let mut p: Vec<f64> = o.phasors[1..].iter().map(|c| c.norm_sqr()).collect();
            let mid = p.len() / 2;
            *p.select_nth_unstable_by(mid, f64::total_cmp).1
        };
        let kept: Vec<usize> = (1..o.phasors.len())
            .filter(|&j| o.phasors[j].norm_sqr() > thr)
            .collect();
        let mut want_bins: Vec<usize> = lines.iter().map(|l| l.0).collect();
        want_bins.sort_unstable();
        assert_eq!(kept, want_bins);
        assert_eq!(kept.len(), d.kept);
        let err = (0..n)
            .map(|i| {
                let want = o.phasors[0].re
                    + kept
                        .iter()
                        .map(|&j| {
                            let ph = TAU * ((j * i) % n) as f64 / n as f64;
                            (o.phasors[j] * Complex64::from_polar(1.0, ph)).re
                        })
                        .sum::<f64>();
                (d.samples[i] - want).abs()
            })
            .fold(0.0, f64::max);
        assert_eq!(d.samples.len(), n);
        assert!(err < 1e-18, "lines {lines:?}: max error {err:e} m");
    }
}

/// A noise-free record: the median is round-off, so the dynamic-range floor
/// (`DENOISE_FLOOR`, −140 dB in power of the strongest bin) decides. A line at −130 dB of
/// 1X is kept, one at −150 dB is dropped, and the reconstruction is the synthesis of the
/// lines above the floor.
#[test]
fn noise_free_denoising_stops_at_the_dynamic_range_floor() {
    use rotordx::signal::order::DENOISE_FLOOR;
    assert_eq!(DENOISE_FLOOR, 1e-14);
    let (r, m) = (60usize, 128usize);
    let n = r * m;
    let db = |d: f64| 1e-5 * 10f64.powf(d / 20.0);
    let lines = [
        (60usize, 1e-5, 0.3),
        (30, db(-130.0), 1.0),
        (90, db(-150.0), -0.5),
    ];
    let at = |i: usize, ls: &[(usize, f64, f64)]| {
        ls.iter()
            .map(|&(j, a, ph)| a * (TAU * ((j * i) % n) as f64 / n as f64 + ph).cos())
            .sum::<f64>()
    };
    let x: Vec<f64> = (0..n).map(|i| at(i, &lines)).collect();
    let mut planner = SpectrumPlanner::new();
    let o = OrderSpectrum::compute(&mut planner, &x, r, m);
    let d = o.denoised(&mut planner, 20.0);
    assert_eq!(d.kept, 2, "the 1X line and the −130 dB line");
    let err = (0..n)
        .map(|i| (d.samples[i] - at(i, &lines[..2])).abs())
        .fold(0.0, f64::max);
    assert!(
        err < 1e-19,
        "max error {err:e} m against the lines above the floor"
    );
}

// ---------------------------------------------------------------- line spectrum

/// `report::line_spectrum` as it was before it moved into `SpectrumPlanner` (own planner
/// per call), kept verbatim as the reference the planner method must reproduce bit for bit.
fn line_spectrum_before(x: &[f64], fs: f64, f_ref: f64) -> Vec<(f64, f64)> {
    if x.len() < 8 || fs.is_nan() || fs <= 0.0 {
        return Vec::new();
    }
    let mut n = x.len();
    if f_ref > 0.0 {
        let revs = (x.len() as f64 * f_ref / fs).floor() as usize;
        let revs = if revs >= 60 {
            revs / 60 * 60
        } else {
            revs.max(1)
        };
        n = ((revs as f64 * fs / f_ref).round() as usize).clamp(8, x.len());
    }
    let seg = &x[x.len() - n..];
    let mean = seg.iter().sum::<f64>() / n as f64;
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let mut input: Vec<f64> = seg.iter().map(|v| v - mean).collect();
    let mut out = fft.make_output_vec();
    if fft.process(&mut input, &mut out).is_err() {
        return Vec::new();
    }
    out.iter()
        .enumerate()
        .map(|(k, c)| {
            let scale = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                1.0
            } else {
                2.0
            };
            (k as f64 * fs / n as f64, scale * c.norm() / n as f64)
        })
        .collect()
}

/// Bit-identical to the previous implementation for ≥ 60 revolutions, fewer, unknown speed,
/// odd and even lengths, with one planner reused across all of them and with the wrapper;
/// and a 1X/3 line of amplitude A reads A on its bin (rectangular window, whole periods).
#[test]
fn line_spectrum_is_unchanged_by_the_move_and_reads_k_over_n_lines_true() {
    let mut rng = Rng::from_seed(5);
    let mut planner = SpectrumPlanner::new();
    for (len, fs, f_ref) in [
        (20_000, 4266.67, 66.6667),
        (9_000, 10_000.0, 66.6667),
        (1_001, 2_000.0, 50.0),
        (4_608, 8_533.3, 0.0),
        (777, 1_000.0, 3.3),
        (64, 1_000.0, 100.0),
        (8, 100.0, 1.0),
        (7, 100.0, 1.0),
    ] {
        let x: Vec<f64> = (0..len).map(|_| 1e-5 * rng.normal()).collect();
        let want = line_spectrum_before(&x, fs, f_ref);
        let got = planner.line_spectrum(&x, fs, f_ref);
        let bits = |v: &[(f64, f64)]| -> Vec<(u64, u64)> {
            v.iter().map(|(f, a)| (f.to_bits(), a.to_bits())).collect()
        };
        assert_eq!(bits(&got), bits(&want), "len {len}, fs {fs}, f_ref {f_ref}");
        assert_eq!(
            bits(&rotordx::signal::spectrum::line_spectrum(&x, fs, f_ref)),
            bits(&want)
        );
    }
    assert!(planner.line_spectrum(&[0.0; 100], f64::NAN, 1.0).is_empty());
    assert!(planner.line_spectrum(&[0.0; 100], -1.0, 1.0).is_empty());

    // 1X/3 of 7 µm and 1X of 3 µm at 50 Hz, 64 samples per revolution, 130 revolutions:
    // R = 120 periods are used, the 1X/3 line sits on bin 40.
    let (fs, speed) = (3200.0, 50.0);
    let y = synth(
        fs,
        speed,
        64 * 130,
        &[line(1.0, 3.0, 7e-6, 0.3), line(1.0, 1.0, 3e-6, 1.0)],
    );
    let s = planner.line_spectrum(&y, fs, speed);
    assert_eq!(s.len(), 64 * 120 / 2 + 1);
    assert!(
        (s[40].0 - speed / 3.0).abs() < 1e-9 && (s[40].1 - 7e-6).abs() < 1e-12,
        "{:?}",
        s[40]
    );
    assert!(
        (s[120].0 - speed).abs() < 1e-9 && (s[120].1 - 3e-6).abs() < 1e-12,
        "{:?}",
        s[120]
    );
}

/// One source of spellings: `FromStr` accepts exactly the clap names and aliases, and its
/// error lists the names.
#[test]
fn from_str_spellings_are_the_cli_spellings() {
    use clap::ValueEnum;
    use rotordx::dataset::SignalFormat;
    use rotordx::model::LooseLaw;
    use rotordx::reproduce::BifParam;
    use rotordx::signal::LengthUnit;
    fn check<T>(bad_message: &str)
    where
        T: ValueEnum + std::str::FromStr + PartialEq + std::fmt::Debug,
        <T as std::str::FromStr>::Err: std::fmt::Display,
    {
        for v in T::value_variants() {
            let pv = v.to_possible_value().unwrap();
            for name in pv.get_name_and_aliases() {
                assert_eq!(name.parse::<T>().ok().as_ref(), Some(v), "{name}");
            }
        }
        let e = "nope".parse::<T>().err().unwrap().to_string();
        assert_eq!(e, bad_message);
    }
    check::<LooseLaw>("must be `continuous` or `secant`, got `nope`");
    check::<BifParam>("must be kb1-ratio, rpm, kb or delta1, got `nope`");
    check::<SignalFormat>("must be npy, csv or none, got `nope`");
    check::<LengthUnit>("unknown length unit `nope` (use m, mm, um or mil)");
    assert_eq!(LengthUnit::from_suffix("µm"), Some(LengthUnit::Um));
    assert_eq!(LengthUnit::from_suffix("UM"), None);
}

/// Reference: the speed the synthetic signal was built at. A P-1 record with a 2X at 0.3
/// of its 1X vertically and 0.15 horizontally, and weak 3X: on the vertical channel alone
/// the 2X stands 4× above its octave and passes as a 1X with an X/2 tooth, but the
/// horizontal channel's 1X is its strongest line, so the estimate is the 1X, and the 2X
/// reading is reported as the alternative (ratio 2).
#[test]
fn speed_estimate_does_not_take_a_strong_2x_for_the_speed_on_two_channels() {
    let (fs, speed) = (10_240.0, 5000.0 / 60.0);
    let n = 1 << 15;
    let mut y = synth(
        fs,
        speed,
        n,
        &[
            line(1.0, 1.0, 1.0, 0.0),
            line(2.0, 1.0, 0.3, 1.0),
            line(3.0, 1.0, 0.03, 2.0),
        ],
    );
    let mut z = synth(
        fs,
        speed,
        n,
        &[line(1.0, 1.0, 0.04, 0.3), line(2.0, 1.0, 0.006, 0.1)],
    );
    add_noise(&mut y, 30.0, 3);
    add_noise(&mut z, 30.0, 4);
    let mut planner = SpectrumPlanner::new();
    let e = estimate_speed(&mut planner, &[&y, &z], fs, &SpeedSearch::default()).unwrap();
    assert!((e.speed_hz / speed - 1.0).abs() < 1e-4, "{e:?}");
    let (alt, _) = e.alternative.expect("the 2X reading is the alternative");
    assert!((alt / speed - 2.0).abs() < 2e-3, "{e:?}");
}

/// Reference: the speed the synthetic signal was built at (5600 rev/min, 93.3 Hz). A
/// healthy record whose 60 Hz mains pickup and its 2nd and 3rd harmonics are stronger than
/// its 1X: the pickup comb explains itself, but it is no rotor line, and the speed is the
/// 1X family's (before: read at 3600 rev/min, the 1X then looked like a 14/9 line).
#[test]
fn speed_estimate_is_not_taken_by_mains_pickup() {
    let (fs, speed) = (5120.0, 5600.0 / 60.0);
    let n = 10_240;
    let mains = |f: f64, a: f64, ph: f64| line(f / speed, 1.0, a, ph);
    let lines_y = [
        line(1.0, 1.0, 0.65, 0.0),
        line(2.0, 1.0, 0.45, 1.0),
        line(3.0, 1.0, 0.17, 2.0),
        mains(60.0, 1.0, 0.3),
        mains(120.0, 0.5, 0.9),
        mains(180.0, 0.33, 1.7),
    ];
    let lines_z = [
        line(1.0, 1.0, 0.7, 1.2),
        line(2.0, 1.0, 0.5, 0.4),
        mains(60.0, 1.0, 0.3),
        mains(120.0, 0.5, 0.9),
        mains(180.0, 0.33, 1.7),
    ];
    let mut y = synth(fs, speed, n, &lines_y);
    let mut z = synth(fs, speed, n, &lines_z);
    add_noise(&mut y, 30.0, 21);
    add_noise(&mut z, 30.0, 22);
    let mut planner = SpectrumPlanner::new();
    let e = estimate_speed(&mut planner, &[&y, &z], fs, &SpeedSearch::default()).unwrap();
    assert!((e.speed_hz / speed - 1.0).abs() < 1e-3, "{e:?}");
}

/// Reference: the naming conventions themselves (y/v vertical, z/h horizontal, x the shaft
/// axis). Without `--y`/`--z` the vertical and horizontal channels are found by name, in
/// any column order, and a third channel does not hide the horizontal one.
#[test]
fn channels_are_found_by_their_names_in_any_order() {
    use rotordx::signal::default_channels;
    assert_eq!(default_channels(&["y", "z"]), (0, Some(1)));
    assert_eq!(default_channels(&["z", "y"]), (1, Some(0)));
    assert_eq!(default_channels(&["h", "v"]), (1, Some(0)));
    assert_eq!(default_channels(&["horizontal", "vertical"]), (1, Some(0)));
    assert_eq!(default_channels(&["x", "y"]), (1, Some(0)));
    assert_eq!(
        default_channels(&["n6y", "n6z", "ped_left_y"]),
        (0, Some(1))
    );
    assert_eq!(
        default_channels(&["ped_z", "brg_l_y", "brg_l_z"]),
        (1, Some(2))
    );
    // The axis as a word of the name, anywhere in it.
    assert_eq!(default_channels(&["z_left", "y_left"]), (1, Some(0)));
    assert_eq!(default_channels(&["Z1", "Y1"]), (1, Some(0)));
    assert_eq!(
        default_channels(&["speed", "probe z", "probe y"]),
        (2, Some(1))
    );
    assert!(!is_vertical_name("yaw") && !is_horizontal_name("zone") && !is_horizontal_name("xyz"));
    assert_eq!(default_channels(&["a", "b"]), (0, Some(1)));
    assert_eq!(default_channels(&["a", "b", "c"]), (0, None));
    // A horizontal channel alone is still the only pick (the CLI refuses it without --y).
    assert_eq!(default_channels(&["z"]), (0, None));
}

#[test]
fn time_and_unit_headers_in_common_spellings_read_as_the_canonical_ones() {
    let body = "0,1.5,-2\n0.001,2.5,-1\n0.002,0.5,3\n";
    let canonical = read(&format!("t_s,y_um,z_um\n{body}")).unwrap();
    for header in [
        "t,y_um,z_um",
        "time,y_um,z_um",
        "Time_s,y_um,z_um",
        "time [s],y [um],z [um]",
        "t (s),y (µm),z (um)",
        "seconds,y_um,z_um",
    ] {
        let s = read(&format!("{header}\n{body}")).unwrap_or_else(|e| panic!("{header}: {e}"));
        assert_eq!(s.fs_hz(), canonical.fs_hz(), "{header}");
        let names: Vec<&str> = s.channels().iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["y", "z"], "{header}");
        for (a, b) in s.channels().iter().zip(canonical.channels()) {
            assert_eq!(a.samples_m, b.samples_m, "{header}");
        }
    }
    // Mils (a thousandth of an inch, 25.4 µm by definition), as US probe readouts give them.
    for header in [
        "t_s,y_mil,z_mil",
        "t_s,y_mils,z_mils",
        "t_s,y [mil],z [mil]",
    ] {
        let s = read(&format!("{header}\n{body}")).unwrap_or_else(|e| panic!("{header}: {e}"));
        assert_eq!(s.channels()[0].samples_m[0], 1.5 * 25.4e-6, "{header}");
        assert_eq!(s.channels()[0].unit, LengthUnit::Mil, "{header}");
    }
    // 1.5 µm read in millimetres is 1.5e-3 m: the bracketed unit is honoured, not ignored.
    let mm = read(&format!("t_s,y [mm],z [mm]\n{body}")).unwrap();
    assert_eq!(mm.channels()[0].samples_m[0], 1.5e-3);
}

#[test]
fn a_time_column_in_milliseconds_is_refused_with_its_unit_named() {
    for header in ["t_ms,y_um", "time [ms],y_um", "time (us),y_um"] {
        match err_at(&format!("{header}\n0,1\n1,2\n2,3\n"), 1, 1) {
            CsvProblem::Header(m) => assert!(m.contains("in ms") || m.contains("in us"), "{m}"),
            other => panic!("{header}: {other:?}"),
        }
    }
    // A name that is no time at all keeps the rename / sampling-rate advice (the CLI
    // names its option, `--fs`, for it).
    match err_at("angle,y_um\n0,1\n1,2\n", 1, 1) {
        CsvProblem::Header(m) => {
            assert!(m.contains("give the sampling rate for a file"), "{m}");
            assert!(!m.contains("--"), "{m}");
        }
        other => panic!("{other:?}"),
    }
}

/// Reference: the rule's own bounds, 1 mm and 100 µm of motion. Numbers whose p-p is below
/// 10⁻³ are metres, below 0.1 millimetres, else µm; no motion at all (or NaN) stays µm.
#[test]
fn an_unlabelled_unit_follows_the_magnitude_of_the_motion() {
    use rotordx::signal::{unit_of_unlabelled, LengthUnit};
    assert_eq!(unit_of_unlabelled(13.6e-6), LengthUnit::M);
    assert_eq!(unit_of_unlabelled(0.99e-3), LengthUnit::M);
    assert_eq!(unit_of_unlabelled(1e-3), LengthUnit::Mm);
    assert_eq!(unit_of_unlabelled(0.0136), LengthUnit::Mm);
    assert_eq!(unit_of_unlabelled(0.1), LengthUnit::Um);
    assert_eq!(unit_of_unlabelled(13.6), LengthUnit::Um);
    assert_eq!(unit_of_unlabelled(0.0), LengthUnit::Um);
    assert_eq!(unit_of_unlabelled(f64::NAN), LengthUnit::Um);
}

/// Reference: the naming of node 6 (the left bearing journal). Among several nodes' columns
/// the vertical one of node 6 is taken, and its horizontal partner beside it.
#[test]
fn node6_is_preferred_among_several_vertical_columns() {
    for n in ["n6y", "N6_Y", "node6y", "node_6_y", "n6-y"] {
        assert!(is_node6_vertical_name(n), "{n}");
    }
    for n in ["n16y", "n6z", "n60y", "y", "node6", "n1y"] {
        assert!(!is_node6_vertical_name(n), "{n}");
    }
    let names = ["n1y", "n1z", "n6y", "n6z", "n15y", "n15z"];
    assert_eq!(default_channels(&names), (2, Some(3)));
    // Without node 6 the first vertical column is still the choice.
    assert_eq!(
        default_channels(&["n1y", "n1z", "n15y", "n15z"]),
        (0, Some(1))
    );
}

/// One and two channels are resampled by their own kernel (two grid points per SSE2 step
/// on x86-64), three or more by the scalar loop: each channel must come out the same, bit
/// for bit, whichever way it is taken (alone, in the y/z pair, or as one of three), at
/// non-integer steps and a non-zero start (the interpolated path), with an even and an odd
/// number of interior points, and with a transient cut.
#[test]
fn every_resampling_kernel_gives_the_same_bits() {
    let mut rng = Rng::from_seed(77);
    for (fs, f, len, cut) in [
        (10_000.0, 4000.0 / 60.0, 9_001usize, 0.0),
        (7_777.0, 37.3, 12_345, 0.013),
        (25_600.0, 101.0, 20_000, 0.0),
    ] {
        let mut y = synth(
            fs,
            f,
            len,
            &[line(1.0, 1.0, 1.0, 0.2), line(1.0, 2.0, 0.3, 1.0)],
        );
        let mut z = synth(
            fs,
            f,
            len,
            &[line(1.0, 1.0, 0.8, -1.1), line(1.0, 2.0, 0.2, 0.4)],
        );
        add_noise(&mut y, 30.0, rng.next_u64());
        add_noise(&mut z, 30.0, rng.next_u64());
        let speed = RotorSpeed::given_hz(f * (1.0 + 1e-4 * rng.uniform()));
        let three = Signal::new(
            fs,
            0.0,
            vec![
                Channel::from_metres("y", LengthUnit::Um, y.clone()),
                Channel::from_metres("z", LengthUnit::Um, z.clone()),
                Channel::from_metres("w", LengthUnit::Um, y.clone()),
            ],
        )
        .unwrap();
        // The scalar loop (three channels) is the reference.
        let scalar = AngleDomain::resample(&three, &[0, 1, 2], &speed, cut).unwrap();
        let pair = AngleDomain::resample(&three, &[0, 1], &speed, cut).unwrap();
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        for c in 0..2 {
            let alone = AngleDomain::resample(&three, &[c], &speed, cut).unwrap();
            assert_eq!(scalar.len(), alone.len());
            let reference = bits(&scalar.channels[c]);
            assert!(
                bits(&pair.channels[c]) == reference,
                "fs {fs}: channel {c} in the pair"
            );
            assert!(
                bits(&alone.channels[0]) == reference,
                "fs {fs}: channel {c} alone"
            );
        }
    }
}

/// The speed estimator's single-precision power spectrum against the double-precision one
/// (itself checked against a direct DFT above): every bin within 1e-5 of the strongest
/// bin's power (f32 round-off, ≈ 1e-7 in amplitude, squared against the line), lines
/// read at the same amplitude to 1e-5, for records in metres and in micrometres, and at
/// scales that would underflow (1e-44: f32 subnormals) or overflow (1e36: the transform's
/// sums exceed 3.4e38) single precision without the power-of-two scaling.
#[test]
fn the_single_precision_power_spectrum_matches_the_double_precision_one() {
    let (fs, f) = (10_000.0, 4000.0 / 60.0);
    for (scale, n) in [
        (1e-5, 1usize << 16),
        (1.0, 10_007),
        (1e-44, 4096),
        (1e36, 4096),
    ] {
        let mut y = synth(
            fs,
            f,
            n,
            &[
                line(1.0, 1.0, 1.0, 0.2),
                line(1.0, 2.0, 0.3, 1.0),
                line(1.0, 2.0, 0.05, 0.0),
            ],
        );
        add_noise(&mut y, 60.0, 5);
        let y: Vec<f64> = y.iter().map(|v| (v + 0.7) * scale).collect();
        let mut planner = SpectrumPlanner::new();
        let (mut p64, mut p32) = (Vec::new(), Vec::new());
        let df = planner
            .centred_power_spectrum_into(&y, fs, Window::Hann, &mut p64)
            .unwrap();
        let df32 = planner
            .centred_power_spectrum_f32_into(&y, fs, Window::Hann, &mut p32)
            .unwrap();
        assert_eq!(df, df32);
        assert_eq!(p64.len(), p32.len());
        let top = p64.iter().cloned().fold(0.0, f64::max);
        let worst = p64
            .iter()
            .zip(&p32)
            .map(|(a, b)| (a - b).abs() / top)
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-5,
            "scale {scale}: worst bin off by {worst:e} of the top"
        );
        let k1 = (f / df).round() as usize;
        let a1 = |p: &[f64]| {
            p[k1 - 1..=k1 + 1]
                .iter()
                .cloned()
                .fold(0.0, f64::max)
                .sqrt()
        };
        assert!((a1(&p32) / a1(&p64) - 1.0).abs() < 1e-5, "scale {scale}");
    }
}

/// Order names (analytic): the fractions with denominators up to 12 by their lowest terms,
/// anything else to three decimals (an order too small for any fraction is not `0X`).
#[test]
fn orders_are_named_as_their_fractions() {
    use rotordx::signal::order::order_name;
    for (order, name) in [
        (1.0, "1X"),
        (2.0, "2X"),
        (0.5, "1X/2"),
        (1.0 / 3.0, "1X/3"),
        (0.3333, "1X/3"),
        (1.5, "3X/2"),
        (4.0 / 3.0, "4X/3"),
        (2.0 / 3.0, "2X/3"),
        (1.0 / 12.0, "1X/12"),
        (1.01, "1X"),
        (0.437, "0.437X"),
        (0.01, "0.010X"),
    ] {
        assert_eq!(order_name(order), name, "{order}");
    }
}

/// A window is the samples it names, bit for bit, at the time of its first sample, with
/// the record's speed and angle origin; one outside the record is refused.
#[test]
fn a_window_is_the_part_of_the_record_it_names() {
    let (fs, n) = (1000.0, 500);
    let y: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let z: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
    let speed = RotorSpeed::given_hz(25.0);
    let s = Signal::new(
        fs,
        0.25,
        vec![
            Channel::from_metres("y", LengthUnit::Um, y.clone()),
            Channel::from_metres("z", LengthUnit::Mm, z.clone()),
        ],
    )
    .unwrap()
    .with_speed(speed)
    .unwrap();
    let w = s.window(120, 200).unwrap();
    assert_eq!(w.len(), 200);
    assert_eq!(w.fs_hz(), fs);
    assert_eq!(w.t0_s(), 0.25 + 120.0 / fs);
    assert_eq!(w.speed(), Some(&speed));
    assert_eq!(w.channels()[0].samples_m, y[120..320]);
    assert_eq!(w.channels()[1].samples_m, z[120..320]);
    assert_eq!(w.channels()[1].unit, LengthUnit::Mm);
    assert_eq!(w.channels()[1].name, "z");
    // The whole record is a window of itself; without a speed, the window has none.
    assert_eq!(s.window(0, n).unwrap(), s);
    let bare = Signal::new(fs, 0.0, vec![Channel::from_metres("y", LengthUnit::Um, y)]).unwrap();
    assert_eq!(bare.window(10, 20).unwrap().speed(), None);
    for (start, len) in [(400, 101), (n, 2), (usize::MAX, 2), (0, 1)] {
        assert!(s.window(start, len).is_err(), "{start}+{len}");
    }
}
