//! Profiling harness: repeated feature extraction of a 2^16 × 2 synthetic record (the
//! `benches/features.rs` signal), speed given or estimated. For `perf record`.
//!
//! `cargo run --release --example features_profile -- [given|estimated] [iterations]`
use rotordx::features::{FeatureConfig, FeatureExtractor};
use rotordx::signal::{Channel, LengthUnit, RotorSpeed, Signal};
use std::f64::consts::TAU;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let given = args.first().is_none_or(|a| a == "given");
    let iters: usize = args.get(1).map_or(Ok(500), |a| a.parse())?;
    let (fs, f, n) = (10_000.0, 4000.0 / 60.0, 1usize << 16);
    let wave = |i: usize, ph: f64| {
        let th = TAU * f * i as f64 / fs + ph;
        1e-5 * (th.cos()
            + 0.6 * (0.5 * th + 0.3).cos()
            + 0.3 * (2.0 * th).cos()
            + 0.1 * (1.5 * th).cos())
    };
    let y = (0..n).map(|i| wave(i, 0.0)).collect();
    let z = (0..n).map(|i| wave(i, -1.3)).collect();
    let mut s = Signal::new(
        fs,
        0.0,
        vec![
            Channel::new("y", LengthUnit::Um, y),
            Channel::new("z", LengthUnit::Um, z),
        ],
    )?;
    if given {
        s = s.with_speed(RotorSpeed::given_hz(f))?;
    }
    let mut ex = FeatureExtractor::new(FeatureConfig::default())?;
    let t = std::time::Instant::now();
    for _ in 0..iters {
        std::hint::black_box(ex.extract(&s)?);
    }
    println!(
        "{:.3} ms per extraction",
        t.elapsed().as_secs_f64() * 1e3 / iters as f64
    );
    Ok(())
}
