//! Feature-extraction benchmark: a 2^16-sample two-channel signal, plans reused.
//!
//! Called from `benches/main.rs` (`mod features; … features::benches(c)`). Target: ≤ 2 ms
//! per extraction on the reference machine.

use criterion::Criterion;
use rotordx::features::{FeatureConfig, FeatureExtractor};
use rotordx::signal::{Channel, LengthUnit, RotorSpeed, Signal};
use std::f64::consts::TAU;
use std::hint::black_box;

/// 2^16 samples at `fs` and 4000 rev/min, a P-2 looseness-like response in y and z.
/// fs = 10 kHz gives 150 samples per revolution (cubic resampling to 128, the worst case);
/// fs = 128·speed gives an exact pick of samples.
fn signal(fs: f64, with_speed: bool) -> Signal {
    let (f, n) = (4000.0 / 60.0, 1usize << 16);
    let wave = |i: usize, ph: f64| {
        let th = TAU * f * i as f64 / fs + ph;
        1e-5 * (th.cos()
            + 0.6 * (0.5 * th + 0.3).cos()
            + 0.3 * (2.0 * th).cos()
            + 0.1 * (1.5 * th).cos())
    };
    let y = (0..n).map(|i| wave(i, 0.0)).collect();
    let z = (0..n).map(|i| wave(i, -1.3)).collect();
    let s = Signal::new(
        fs,
        0.0,
        vec![
            Channel::new("y", LengthUnit::Um, y),
            Channel::new("z", LengthUnit::Um, z),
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
}
