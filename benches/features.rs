//! Feature-extraction benchmark: a 2^16-sample two-channel signal, plans reused.
//!
//! Called from `benches/main.rs` (`mod features; … features::benches(c)`). Target: ≤ 2 ms
//! per extraction on the reference machine.

use criterion::Criterion;
use rotordx::features::{FeatureConfig, FeatureExtractor};
use rotordx::signal::{AngleDomain, Channel, LengthUnit, RotorSpeed, Signal};
use std::f64::consts::TAU;
use std::hint::black_box;

/// 2^16 samples at `fs` and 4000 rev/min, a P-2 looseness-like response in y and z.
/// fs = 10 kHz gives 150 samples per revolution (cubic resampling to 128, the worst case);
/// fs = 128·speed gives an exact pick of samples.
fn signal(fs: f64, with_speed: bool) -> Signal {
    signal_with_noise(fs, with_speed, 0.0)
}

/// [`signal`] plus white noise of RMS `noise_rms` µm (uniform, a fixed xorshift sequence).
/// 0.3 µm against the response's 8.5 µm RMS is ≈ 30 dB, the SNR of the training records;
/// noise-free, the denoiser keeps thousands of resampling-error bins, which no measured
/// record has.
fn signal_with_noise(fs: f64, with_speed: bool, noise_rms: f64) -> Signal {
    let (f, n) = (4000.0 / 60.0, 1usize << 16);
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut noise = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        // Uniform on [−√3, √3)·rms: unit variance.
        let u = (state >> 11) as f64 / (1u64 << 53) as f64;
        noise_rms * 1e-6 * 3f64.sqrt() * (2.0 * u - 1.0)
    };
    let wave = |i: usize, ph: f64| {
        let th = TAU * f * i as f64 / fs + ph;
        1e-5 * (th.cos()
            + 0.6 * (0.5 * th + 0.3).cos()
            + 0.3 * (2.0 * th).cos()
            + 0.1 * (1.5 * th).cos())
    };
    let y = (0..n).map(|i| wave(i, 0.0) + noise()).collect();
    let z = (0..n).map(|i| wave(i, -1.3) + noise()).collect();
    let s = Signal::new(
        fs,
        0.0,
        vec![
            Channel::from_metres("y", LengthUnit::Um, y),
            Channel::from_metres("z", LengthUnit::Um, z),
        ],
    )
    .expect("valid synthetic signal");
    if with_speed {
        s.with_speed(RotorSpeed::given_hz(f)).expect("valid speed")
    } else {
        s
    }
}

/// Registers the feature benchmarks.
pub fn benches(c: &mut Criterion) {
    let mut ex = FeatureExtractor::new(FeatureConfig::default()).expect("default config is valid");
    let given = signal(10_000.0, true);
    c.bench_function("features/extract 2^16 x 2ch, speed given", |b| {
        b.iter(|| ex.extract(black_box(&given)).expect("extraction succeeds"))
    });
    let exact = signal(128.0 * 4000.0 / 60.0, true);
    c.bench_function(
        "features/extract 2^16 x 2ch, speed given, 128 samples/rev",
        |b| b.iter(|| ex.extract(black_box(&exact)).expect("extraction succeeds")),
    );
    let unknown = signal(10_000.0, false);
    c.bench_function("features/extract 2^16 x 2ch, speed estimated", |b| {
        b.iter(|| {
            ex.extract(black_box(&unknown))
                .expect("extraction succeeds")
        })
    });
    // The resampling to constant angle alone (420 revolutions × 128 points per channel, the
    // interpolated path, buffers reused): the y/z pair and one channel, each through the
    // SSE2 kernel.
    let speed = RotorSpeed::given_hz(4000.0 / 60.0);
    for (name, channels) in [("y/z pair", &[0usize, 1][..]), ("one channel", &[0][..])] {
        let mut out = AngleDomain::resample(&given, channels, &speed, 0.0).expect("resamples");
        c.bench_function(&format!("signal/resample 2^16, {name}"), |b| {
            b.iter(|| {
                out.resample_from(black_box(&given), channels, &speed, 0.0)
                    .expect("resampling succeeds")
            })
        });
    }
    for (name, with_speed) in [("given", true), ("estimated", false)] {
        let noisy = signal_with_noise(10_000.0, with_speed, 0.3);
        c.bench_function(
            &format!("features/extract 2^16 x 2ch, 30 dB noise, speed {name}"),
            |b| b.iter(|| ex.extract(black_box(&noisy)).expect("extraction succeeds")),
        );
    }
}
