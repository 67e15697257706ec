//! The input checks of a diagnosis: the record must hold shaft displacement in a plausible
//! range, and the cut to its last revolutions.

use super::*;

/// Refuse a constant (e.g. all-zero) or absurd (> 10 cm) displacement record.
pub(super) fn check_signal(signal: &Signal, y: Option<&str>) -> Result<(), DiagnoseError> {
    for c in signal.channels() {
        if y.is_some_and(|n| n != c.name) {
            continue;
        }
        let (lo, hi) = c
            .samples_m
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if hi - lo <= 0.0 {
            return Err(DiagnoseError::Input(format!(
                "channel `{}` is constant ({} m): no vibration to diagnose (sensor disconnected?)",
                c.name, lo
            )));
        }
        if hi.abs().max(lo.abs()) > 0.1 {
            return Err(DiagnoseError::NotDisplacement {
                channel: c.name.clone(),
                max_m: hi.abs().max(lo.abs()),
            });
        }
    }
    Ok(())
}

pub(super) fn last_revolutions(
    signal: &Signal,
    n: usize,
    rpm: Option<f64>,
) -> Result<Signal, DiagnoseError> {
    let speed = rpm
        .map(|r| r / 60.0)
        .or_else(|| signal.speed().map(|s| s.speed_hz))
        .ok_or_else(|| {
            DiagnoseError::Param(crate::error::ParamError::new(
                "last_revs",
                "a cut to the last revolutions",
                "needs a known speed (a given speed or a tacho column)",
            ))
        })?;
    // One revolution more than asked: the angle grid starts at a strobe (θ ≡ 0 relative
    // to the angle origin), which can fall up to a revolution into the cut, and the
    // analysis then takes the last N whole revolutions.
    let keep = (((n + 1) as f64 / speed) * signal.fs_hz()).ceil() as usize + 1;
    if keep >= signal.len() {
        return Ok(signal.clone());
    }
    let start = signal.len() - keep;
    let chans = signal
        .channels()
        .iter()
        .map(|c| {
            crate::signal::Channel::from_metres(
                c.name.clone(),
                c.unit,
                c.samples_m[start..].to_vec(),
            )
        })
        .collect();
    let s = Signal::new(
        signal.fs_hz(),
        signal.t0_s() + start as f64 / signal.fs_hz(),
        chans,
    )?;
    match signal.speed() {
        Some(sp) => Ok(s.with_speed(*sp)?),
        None => Ok(s),
    }
}
