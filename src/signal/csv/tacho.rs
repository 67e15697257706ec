//! The speed and angle origin of a once-per-revolution tacho column.

use super::*;

/// Rising edges through the mid level of a tacho trace; `Err(count)` when < 2 pulses.
pub(super) fn tacho_speed(values: &[f64], t0: f64, dt: f64) -> Result<(f64, f64), usize> {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !(hi.is_finite() && hi > lo) {
        return Err(0);
    }
    let mid = 0.5 * (lo + hi);
    let mut pulses = Vec::new();
    for (k, w) in values.windows(2).enumerate() {
        let &[a, b] = w else { continue };
        let k = k + 1;
        if a < mid && b >= mid {
            let frac = (mid - a) / (b - a);
            pulses.push(t0 + (k as f64 - 1.0 + frac) * dt);
        }
    }
    speed_from_pulses(&pulses).ok_or(pulses.len())
}
