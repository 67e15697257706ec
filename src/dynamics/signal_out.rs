//! The hand-off from simulation to analysis: a [`Response`] (or channels derived from one)
//! as the [`Signal`] that feature extraction reads.

use super::Response;
use crate::signal::{Channel, LengthUnit, RotorSpeed, Signal, SignalError};

/// Channels as a [`Signal`] starting at t = 0: the first is `y` (vertical), every further
/// one `z`, with `rpm` as the given speed. A dataset record's measured channels (noise,
/// gains, confounders added) become the signal its features are extracted from this way.
pub fn yz_signal(channels: &[Vec<f64>], fs_hz: f64, rpm: f64) -> Result<Signal, SignalError> {
    let names = ["y", "z"];
    let ch = channels
        .iter()
        .enumerate()
        .map(|(i, c)| Channel::new(names[i.min(1)], LengthUnit::Um, c.clone()))
        .collect();
    Signal::new(fs_hz, 0.0, ch).and_then(|s| s.with_speed(RotorSpeed::given_rpm(rpm)))
}

impl Response {
    /// The probe channels as a [`Signal`] ([`yz_signal`]: the first probe is `y`, the
    /// second `z`), with the simulated speed as the given speed.
    pub fn to_signal(&self) -> Result<Signal, SignalError> {
        yz_signal(&self.channels, self.fs_hz, self.rpm)
    }
}
