//! Synthetic test signals shared by the `signal` and `features` test modules.

use super::Rng;
use rotordx::signal::{Channel, LengthUnit, Signal};
use std::f64::consts::TAU;

/// A line `amp·cos(2π·(k/n)·speed·t + phase)`.
#[derive(Clone, Copy)]
pub struct Line {
    pub k: f64,
    pub n: f64,
    pub amp: f64,
    pub phase: f64,
}

pub fn line(k: f64, n: f64, amp: f64, phase: f64) -> Line {
    Line { k, n, amp, phase }
}

/// Sum of lines sampled at fs for `len` samples from t = 0.
pub fn synth(fs: f64, speed_hz: f64, len: usize, lines: &[Line]) -> Vec<f64> {
    (0..len)
        .map(|i| {
            let t = i as f64 / fs;
            lines
                .iter()
                .map(|l| l.amp * (TAU * l.k / l.n * speed_hz * t + l.phase).cos())
                .sum()
        })
        .collect()
}

/// Add white Gaussian noise at the given SNR (dB, relative to the signal's AC power).
pub fn add_noise(x: &mut [f64], snr_db: f64, seed: u64) {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let p = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64;
    let sigma = (p / 10f64.powf(snr_db / 10.0)).sqrt();
    let mut rng = Rng::from_seed(seed);
    for v in x.iter_mut() {
        *v += sigma * rng.normal();
    }
}

/// A y-only signal (unit um for writing).
pub fn sig_y(fs: f64, y: Vec<f64>) -> Signal {
    Signal::new(fs, 0.0, vec![Channel::from_metres("y", LengthUnit::Um, y)]).unwrap()
}

/// A (y, z) signal.
pub fn sig_yz(fs: f64, y: Vec<f64>, z: Vec<f64>) -> Signal {
    Signal::new(
        fs,
        0.0,
        vec![
            Channel::from_metres("y", LengthUnit::Um, y),
            Channel::from_metres("z", LengthUnit::Um, z),
        ],
    )
    .unwrap()
}
