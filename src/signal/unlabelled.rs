//! Reading a record whose displacement columns carry no unit suffix, and the check that the
//! vertical channel a record is diagnosed on when none is named is not a horizontal one.
//! Both were rules of the CLI; here every caller gets them.

use super::{
    default_vertical, is_horizontal_name, read_csv, unit_of_unlabelled, CsvProblem, CsvStream,
    LengthUnit, ReadOptions, Signal, SignalError,
};
use std::path::Path;

/// Rows a streamed record without unit suffixes is probed on for its unit (a few
/// revolutions tell the bands apart: they are a factor 100 apart).
pub const UNIT_PROBE_ROWS: usize = 4096;

/// Whether a read failed only because a displacement column has no unit suffix at all
/// (`y` rather than `y_um`); a suffix that is no known unit (`y_mils`) stays an error.
pub fn lacks_unit_suffix(e: &SignalError) -> bool {
    matches!(
        e.csv_problem(),
        Some(CsvProblem::UnknownUnit { unit, .. }) if unit.is_empty()
    )
}

/// Largest peak-to-peak over the channels of `signal`, in `unit`.
fn largest_pp_in(signal: &Signal, unit: LengthUnit) -> f64 {
    signal
        .channels()
        .iter()
        .map(|c| c.peak_to_peak_m() / unit.to_metres())
        .filter(|pp| pp.is_finite())
        .fold(0.0, f64::max)
}

/// [`read_csv`], and for a file whose displacement columns carry no unit suffix (when
/// `opts.unit` is not set) a second read in the unit their magnitude gives
/// ([`unit_of_unlabelled`]: m, mm or µm). Returns the unit so chosen, `None` when the
/// columns were labelled or the unit was given; a front end should tell the user (the
/// class does not depend on the unit, the p-p and the vibration zone do).
pub fn read_csv_any_unit(
    bytes: &[u8],
    origin: &str,
    opts: &ReadOptions,
) -> Result<(Signal, Option<LengthUnit>), SignalError> {
    match read_csv(bytes, origin, opts) {
        Err(e) if opts.unit.is_none() && lacks_unit_suffix(&e) => {
            let in_unit = |unit| ReadOptions {
                unit: Some(unit),
                ..opts.clone()
            };
            let s = read_csv(bytes, origin, &in_unit(LengthUnit::Um))?;
            let unit = unit_of_unlabelled(largest_pp_in(&s, LengthUnit::Um));
            let s = if unit == LengthUnit::Um {
                s
            } else {
                read_csv(bytes, origin, &in_unit(unit))?
            };
            Ok((s, Some(unit)))
        }
        r => r.map(|s| (s, None)),
    }
}

impl CsvStream {
    /// [`CsvStream::open`] with the unit rule of [`read_csv_any_unit`]: a file whose
    /// displacement columns carry no unit suffix is probed on its first
    /// [`UNIT_PROBE_ROWS`] rows and streamed from the start in the unit they give.
    pub fn open_any_unit(
        path: &Path,
        opts: &ReadOptions,
    ) -> Result<(CsvStream, Option<LengthUnit>), SignalError> {
        match CsvStream::open(path, opts) {
            Err(e) if opts.unit.is_none() && lacks_unit_suffix(&e) => {
                let in_unit = |unit| ReadOptions {
                    unit: Some(unit),
                    ..opts.clone()
                };
                let mut probe = CsvStream::open(path, &in_unit(LengthUnit::Um))?;
                let unit = match probe.next_window(UNIT_PROBE_ROWS)? {
                    Some(first) => unit_of_unlabelled(largest_pp_in(&first, LengthUnit::Um)),
                    None => LengthUnit::Um,
                };
                Ok((CsvStream::open(path, &in_unit(unit))?, Some(unit)))
            }
            r => r.map(|s| (s, None)),
        }
    }
}

/// The channel a record is diagnosed on as vertical when none is named
/// ([`default_vertical`]), refused when it is a horizontal-looking one (a record with no
/// vertical column would otherwise be diagnosed on its horizontal probe with no error).
/// `channels` are the (name, unit) of the record's displacement columns.
pub fn checked_default_vertical(channels: &[(String, LengthUnit)]) -> Result<usize, SignalError> {
    let names: Vec<&str> = channels.iter().map(|c| c.0.as_str()).collect();
    let pick = default_vertical(&names);
    match channels.get(pick) {
        Some((name, _)) if is_horizontal_name(name) => Err(SignalError::NoVertical {
            found: channels.iter().map(|(n, u)| format!("{n}_{u}")).collect(),
            horizontal: name.clone(),
        }),
        _ => Ok(pick),
    }
}

/// [`checked_default_vertical`] of a signal's channels.
pub fn check_default_vertical(signal: &Signal) -> Result<usize, SignalError> {
    let chans: Vec<(String, LengthUnit)> = signal
        .channels()
        .iter()
        .map(|c| (c.name.clone(), c.unit))
        .collect();
    checked_default_vertical(&chans)
}
