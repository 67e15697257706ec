//! The hand-off from simulation to analysis: a [`Response`] (or channels derived from one)
//! as the [`Signal`] that feature extraction reads.

use super::Response;
use crate::signal::{Channel, LengthUnit, RotorSpeed, Signal, SignalError};

/// Channels as a [`Signal`] starting at t = 0: the first is `y` (vertical), the second `z`
/// (horizontal), any further one `ch3`, `ch4`, … (by its 1-based position: a name that
/// reads as neither direction, so the y/z choice stays the first two), with `rpm` as the
/// given speed. A dataset record's measured channels (noise, gains, confounders added)
/// become the signal its features are extracted from this way.
pub fn yz_signal(channels: &[Vec<f64>], fs_hz: f64, rpm: f64) -> Result<Signal, SignalError> {
    let name = |i: usize| match i {
        0 => "y".to_string(),
        1 => "z".to_string(),
        _ => format!("ch{}", i + 1),
    };
    let ch = channels
        .iter()
        .enumerate()
        .map(|(i, c)| Channel::from_metres(name(i), LengthUnit::Um, c.clone()))
        .collect();
    Signal::new(fs_hz, 0.0, ch).and_then(|s| s.with_speed(RotorSpeed::given_rpm(rpm)))
}

impl Response {
    /// The probe channels as a [`Signal`] ([`yz_signal`]: the first probe is `y`, the
    /// second `z`, further ones `ch3`, …), with the simulated speed as the given speed.
    pub fn to_signal(&self) -> Result<Signal, SignalError> {
        yz_signal(&self.channels, self.fs_hz, self.rpm)
    }
}
