//! The signal CSV format: reader and writer.
//!
//! ```text
//! # optional comment lines start with '#'; `# speed_hz = 66.6667` gives the rotor speed
//! t_s,y_um,z_um[,tacho]
//! 0.0000,12.5,-3.1[,0]
//! 0.0001,12.7,-2.9[,5]
//! ```
//!
//! - The header is required. The first column is the time in seconds: `t_s` (aliases
//!   `time_s`, `t`, `time`, `t_sec`, `time_sec`, `seconds`). A unit in brackets is read as a
//!   suffix (`time [s]`, `y (um)`); a time in ms or µs is refused with a message.
//! - Every other column is `<name>_<unit>` with unit `m`, `mm`, `um` (`µm` accepted) or `mil`;
//!   samples are converted to metres. [`ReadOptions::unit`] (the CLI's `--unit`) overrides
//!   the suffix: the numbers are then taken to be in that unit and an unknown or missing
//!   suffix becomes part of the name.
//! - A column named `tacho`, `key` or `keyphasor` (any suffix, e.g. `tacho_V`) is a
//!   once-per-revolution pulse train; its rising edges through the mid level give the speed
//!   (source [`SpeedSource::Tacho`]) and the angle origin (first pulse).
//! - Velocity (`_mm_s`, `_m_s`, `_um_s`, `_in_s`, `_ips`, `…/s`) and acceleration (`_m_s2`,
//!   `_g`, …) columns are refused with a message that says how to convert.
//! - Delimiter `,` (or `;` — then a decimal comma is accepted — or a tab), detected from the
//!   header line; CRLF line ends and a UTF-8 byte-order mark are accepted.
//! - Sampling must be uniform: time must strictly increase, every interval must lie within
//!   `2·time_tolerance·dt_median` of the median interval (the error points at the sample
//!   after a gap), and every time within `time_tolerance·dt` of the grid `t0 + k·dt`,
//!   `dt = (t_last − t0)/(N − 1)` (catches slow drift).
//! - Every error names the file, the 1-based line and the 1-based column (field index).
//!   The reader never panics, whatever the bytes (fuzzed: `fuzz/`, RELIABILITY.md).
//! - A file without a time column is read with [`ReadOptions::fs_hz`] (the CLI's `--fs`):
//!   every column is then a channel and `t_k = k/fs`; a `t_s` column is refused.
//! - [`CsvStream`] reads the same format window by window in memory bounded by the window
//!   (`rotordx diagnose --windows`); its windows equal the in-memory record cut into pieces.
//! - At most [`ReadOptions::max_rows`] data rows (default [`DEFAULT_MAX_ROWS`]); memory
//!   stays below 7× the file size (see [`DEFAULT_MAX_ROWS`]).
//!
//! By concept: `prescan` (delimiter and `# speed_hz` detection, the streaming reader's row
//! scan), `header` (time and displacement columns, units, tacho, refused quantities),
//! `number` (cells as numbers), `tacho` (speed from the pulse column), `lines` (the parser
//! and the file line of a record), `stream` ([`CsvStream`]), `write` ([`write_csv`]); this
//! file holds the options, the in-memory reader and the checks both readers share.

// File and option data reach this module: no panicking shortcuts (RELIABILITY.md).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

mod header;
mod lines;
mod number;
mod prescan;
mod stream;
mod tacho;
mod write;

use header::*;
use lines::*;
use number::*;
use prescan::*;
pub use stream::CsvStream;
use tacho::*;
pub use write::{save_csv, write_csv};

use super::{
    speed_from_pulses, Channel, CsvProblem, LengthUnit, Location, RotorSpeed, Signal, SignalError,
    SpeedSource,
};
use std::io::Write;
use std::path::Path;

/// Options of [`read_csv`] / [`load_csv`].
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    /// Unit override (`--unit`): the numbers of every displacement column are in this unit.
    pub unit: Option<LengthUnit>,
    /// Allowed deviation of each time stamp from the uniform grid, in units of dt
    /// (default 0.2: tolerates time stamps rounded to a few significant digits, catches a
    /// single dropped sample).
    pub time_tolerance: f64,
    /// Most data rows accepted (default [`DEFAULT_MAX_ROWS`]); one more is a
    /// [`CsvProblem::TooManyRows`] error at that row's line.
    pub max_rows: usize,
    /// Sampling rate (Hz) of a file **without** a time column (the CLI's `--fs`): every
    /// column is a channel and the time is synthesised as `t_k = k/fs` (t0 = 0). Must be
    /// finite and > 0; a `t_s`/`time_s` column is then an error.
    pub fs_hz: Option<f64>,
}

/// Default [`ReadOptions::max_rows`]: 10⁸ rows (5.4 h at 5120 Hz; with three channels
/// about 3.2 GB of samples).
///
/// Memory: besides the file bytes, the reader holds `8·width` bytes per row for the samples
/// and, during the interval check, 8 more per row; a valid row is at least `2·width` bytes,
/// so the peak is below 7× the file size in the worst case (one-digit cells) and about
/// 1–2× for files as loggers and `rotordx simulate` write them.
pub const DEFAULT_MAX_ROWS: usize = 100_000_000;

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            unit: None,
            time_tolerance: 0.2,
            max_rows: DEFAULT_MAX_ROWS,
            fs_hz: None,
        }
    }
}

/// Read a signal CSV file (see the [module docs](self) for the format).
pub fn load_csv(path: &Path, opts: &ReadOptions) -> Result<Signal, SignalError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| SignalError::Io {
        file: file.clone(),
        source,
    })?;
    read_csv(&bytes, &file, opts)
}

/// What a header column holds.
#[derive(Clone, Debug)]
enum Column {
    Time,
    Displacement {
        name: String,
        factor: f64,
        unit: LengthUnit,
    },
    Tacho,
}

/// Read a signal from CSV bytes; `origin` names the source in errors.
pub fn read_csv(bytes: &[u8], origin: &str, opts: &ReadOptions) -> Result<Signal, SignalError> {
    let at = locator(origin);
    check_options(opts, origin)?;
    let bytes = bytes
        .strip_prefix(b"\xEF\xBB\xBF".as_slice())
        .unwrap_or(bytes);

    // Comment lines (speed metadata) and delimiter detection from the first content line.
    let mut scan = PreScan::new(false, opts.max_rows);
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        scan.line(i as u64 + 1, raw, &at)?;
    }
    if !scan.found_content {
        return Err(at(1, 1, CsvProblem::Empty));
    }
    let delimiter = scan.delimiter;

    let mut rdr = csv_reader(bytes, delimiter);
    let mut rec = ::csv::ByteRecord::new();
    // Lines are counted from byte offsets (the parser's own line count differs for CRLF),
    // incrementally: records arrive in file order, so no per-line table is kept.
    let cursor = std::cell::Cell::new((0usize, 1u64));
    let line_of = |pos: Option<&::csv::Position>| line_at(bytes, &cursor, pos);
    let parser_err = |e: ::csv::Error| at(line_of(e.position()), 1, CsvProblem::Reader(e.into()));

    // Header.
    let header_line;
    loop {
        if !rdr.read_byte_record(&mut rec).map_err(parser_err)? {
            return Err(at(1, 1, CsvProblem::Empty));
        }
        if is_blank_header(&rec) {
            continue;
        }
        header_line = line_of(rec.position());
        break;
    }
    let columns = resolve_header(&rec, header_line, opts, &at)?;

    // Data: one column vector per header cell, time first. Memory: a valid row has at least
    // `2·width` bytes (a digit and a separator per cell), so sizing each column for
    // `len/(2·width) + 1` rows (and never more than the lines in the file) bounds the
    // samples at 4 bytes per file byte, without reallocation (RELIABILITY.md).
    let width = columns.len();
    let decimal_comma = delimiter == b';';
    let line_ends = bytes.iter().filter(|&&b| b == b'\n').count();
    let capacity = (bytes.len() / (2 * width).max(1) + 1)
        .min(line_ends + 1)
        .min(opts.max_rows.saturating_add(1));
    let mut data: Vec<Vec<f64>> = (0..width).map(|_| Vec::with_capacity(capacity)).collect();
    let mut n = 0usize;
    let mut first_line = header_line + 1;
    while rdr.read_byte_record(&mut rec).map_err(parser_err)? {
        if is_blank_row(&rec) {
            continue;
        }
        // Lines are counted only when needed (an error, the first row): the count is a
        // scan of the bytes in between.
        let line = || line_of(rec.position());
        if n == opts.max_rows && rec.len() == width {
            return Err(at(
                line(),
                1,
                CsvProblem::TooManyRows { max: opts.max_rows },
            ));
        }
        parse_row(&rec, &mut data, decimal_comma).map_err(|(c, p)| at(line(), c, p))?;
        if n == 0 {
            first_line = line();
        }
        n += 1;
    }
    match n {
        0 => return Err(at(header_line + 1, 1, CsvProblem::NoData)),
        1 => return Err(at(first_line, 1, CsvProblem::TooFewRows)),
        _ => {}
    }
    let (t0, dt, fs) = match opts.fs_hz {
        // No time column: t_k = 0 + k/fs.
        Some(fs) => (0.0, 1.0 / fs, fs),
        None => {
            // The line of data row `k`, found by a second pass only when an error needs it.
            let row_line = |k: usize| data_row_line(bytes, delimiter, k).unwrap_or(header_line + 1);
            let times: &[f64] = data.first().map_or(&[], |c| c.as_slice());
            let (t0, dt) = check_times(times, opts.time_tolerance, row_line, &at)?;
            (t0, dt, 1.0 / dt)
        }
    };
    let speed = scan.speed_hz.map(RotorSpeed::given_hz);
    assemble(&columns, data, fs, t0, dt, speed, |j, count| {
        at(header_line, j + 1, CsvProblem::TachoPulses(count))
    })
}

/// `(line, column, problem) → SignalError` for a named origin.
fn locator(origin: &str) -> impl Fn(u64, usize, CsvProblem) -> SignalError + '_ {
    move |line: u64, column: usize, problem: CsvProblem| SignalError::Csv {
        at: Location {
            file: origin.to_string(),
            line,
            column,
        },
        problem,
    }
}

/// The checks of [`ReadOptions`] every reader makes first.
fn check_options(opts: &ReadOptions, origin: &str) -> Result<(), SignalError> {
    if !(opts.time_tolerance.is_finite() && opts.time_tolerance > 0.0) {
        return Err(SignalError::Invalid(format!(
            "time tolerance must be finite and > 0, got {}",
            opts.time_tolerance
        )));
    }
    if let Some(fs) = opts.fs_hz {
        if !(fs.is_finite() && fs > 0.0) {
            return Err(SignalError::Param {
                origin: origin.to_string(),
                source: crate::error::ParamError::new(
                    "fs_hz",
                    "the sampling rate",
                    format!("must be > 0 Hz, got {fs}"),
                ),
            });
        }
    }
    Ok(())
}

/// The in-memory time checks: strictly increasing, every interval within
/// `2·tol·dt_median` of the median interval, every stamp within `tol·dt` of the grid
/// `t0 + k·dt`, `dt = (t_last − t0)/(N − 1)`. Returns `(t0, dt)`.
fn check_times(
    times: &[f64],
    tol: f64,
    row_line: impl Fn(usize) -> u64,
    at: &impl Fn(u64, usize, CsvProblem) -> SignalError,
) -> Result<(f64, f64), SignalError> {
    let n = times.len();
    for (k, w) in times.windows(2).enumerate() {
        let (prev, t) = (w.first().copied(), w.get(1).copied());
        let (Some(prev), Some(t)) = (prev, t) else {
            continue;
        };
        if t < prev {
            return Err(at(
                row_line(k + 1),
                1,
                CsvProblem::TimeBackwards {
                    t_s: t,
                    prev_s: prev,
                },
            ));
        }
        if t == prev {
            return Err(at(row_line(k + 1), 1, CsvProblem::DuplicateTime(t)));
        }
    }
    // Each interval against the median interval (locates a gap where it is) ...
    let dt_med = {
        let mut intervals: Vec<f64> = times.windows(2).map(interval).collect();
        let mid = intervals.len() / 2;
        *intervals.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    for (k, w) in times.windows(2).enumerate() {
        let dev = (interval(w) - dt_med).abs() / dt_med;
        if dev > 2.0 * tol {
            return Err(at(
                row_line(k + 1),
                1,
                CsvProblem::NonUniform {
                    t_s: w.get(1).copied().unwrap_or(f64::NAN),
                    dev,
                    dt_s: dt_med,
                    tol: 2.0 * tol,
                },
            ));
        }
    }
    // ... then every stamp against the uniform grid (catches slow drift).
    let (Some(&t0), Some(&t_last)) = (times.first(), times.last()) else {
        return Err(at(row_line(0), 1, CsvProblem::NoData));
    };
    let dt = grid_dt(t0, t_last, n).map_err(|p| at(row_line(n - 1), 1, p))?;
    for (k, &t) in times.iter().enumerate().skip(1) {
        let dev = (t - (t0 + k as f64 * dt)).abs() / dt;
        if dev > tol {
            return Err(at(
                row_line(k),
                1,
                CsvProblem::NonUniform {
                    t_s: t,
                    dev,
                    dt_s: dt,
                    tol,
                },
            ));
        }
    }
    Ok((t0, dt))
}

/// The grid interval `(t_last − t0)/(n − 1)` of `n ≥ 2` stamps; an error if not finite > 0.
fn grid_dt(t0: f64, t_last: f64, n: usize) -> Result<f64, CsvProblem> {
    let dt = (t_last - t0) / (n.max(2) - 1) as f64;
    if dt.is_finite() && dt > 0.0 {
        Ok(dt)
    } else {
        Err(CsvProblem::Parser(format!("time span gives dt = {dt}")))
    }
}

/// Parse one data record into the column vectors (one per header cell); `Err((column,
/// problem))` with the 1-based column.
fn parse_row(
    rec: &::csv::ByteRecord,
    data: &mut [Vec<f64>],
    decimal_comma: bool,
) -> Result<(), (usize, CsvProblem)> {
    let width = data.len();
    if rec.len() != width {
        return Err((
            rec.len().min(width) + 1,
            CsvProblem::FieldCount {
                expected: width,
                found: rec.len(),
            },
        ));
    }
    for (j, (cell, column)) in rec.iter().zip(data.iter_mut()).enumerate() {
        column.push(parse_number(cell, decimal_comma).map_err(|p| (j + 1, p))?);
    }
    Ok(())
}

/// Build the signal from the parsed columns: displacement columns scaled to metres, the
/// tacho column turned into the speed (`tacho_err(column index, pulses)` when it has < 2
/// pulses), else `speed`.
fn assemble(
    columns: &[Column],
    data: Vec<Vec<f64>>,
    fs: f64,
    t0: f64,
    dt: f64,
    mut speed: Option<RotorSpeed>,
    tacho_err: impl Fn(usize, usize) -> SignalError,
) -> Result<Signal, SignalError> {
    let mut channels = Vec::new();
    for (j, (col, values)) in columns.iter().zip(data).enumerate() {
        match col {
            Column::Time => {}
            Column::Displacement { name, factor, unit } => {
                channels.push(Channel::from_metres(
                    name.clone(),
                    *unit,
                    values.into_iter().map(|v| v * factor).collect(),
                ));
            }
            Column::Tacho => {
                let (speed_hz, origin) =
                    tacho_speed(&values, t0, dt).map_err(|count| tacho_err(j, count))?;
                speed = Some(RotorSpeed {
                    speed_hz,
                    angle_origin_s: origin,
                    source: SpeedSource::Tacho,
                });
            }
        }
    }
    let signal = Signal::new(fs, t0, channels)?;
    match speed {
        Some(s) => signal.with_speed(s),
        None => Ok(signal),
    }
}

/// `w[1] − w[0]` of a two-sample window.
fn interval(w: &[f64]) -> f64 {
    match w {
        [a, b] => b - a,
        _ => f64::NAN,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    //! Reference: `str::parse::<f64>` (an independent, correctly rounded parser), on the
    //! same text with the decimal comma replaced by a point.
    use super::{fast_decimal, parse_number};
    use proptest::prelude::*;

    fn std_parse(s: &str) -> Option<f64> {
        s.trim().replace(',', ".").parse::<f64>().ok()
    }

    fn check(s: &str, comma: bool) {
        let got = parse_number(s.as_bytes(), comma).ok();
        let want = std_parse(s).filter(|v| v.is_finite());
        let want = if !comma && s.contains(',') {
            None
        } else {
            want
        };
        assert_eq!(
            got.map(f64::to_bits),
            want.map(f64::to_bits),
            "`{s}` comma={comma}"
        );
    }

    proptest! {
        #[test]
        fn fast_parser_equals_std_on_formatted_numbers(
            v in prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO,
            digits in 0usize..18,
            form in 0u8..4,
            comma in any::<bool>(),
            pad in any::<bool>(),
        ) {
            let mut s = match form {
                0 => format!("{v:.digits$}"),
                1 => format!("{v:.digits$e}"),
                2 => format!("{v}"),
                _ => format!("{:.digits$}", v / 1e300 * 1e-5),
            };
            if comma {
                s = s.replace('.', ",");
            }
            if pad {
                s = format!("  {s}\t");
            }
            check(&s, comma);
        }

        #[test]
        fn fast_parser_equals_std_on_short_decimals(
            int in 0u64..10_000_000, frac in 0u64..100_000_000, fd in 0usize..9,
            neg in any::<bool>(), exp in -30i32..30, with_exp in any::<bool>(), comma in any::<bool>(),
        ) {
            let sep = if comma { ',' } else { '.' };
            let f = format!("{frac:0>9}");
            let mut s = format!("{}{int}{sep}{}", if neg { "-" } else { "" }, &f[..fd]);
            if with_exp {
                s.push_str(&format!("e{exp}"));
            }
            check(&s, comma);
        }

        #[test]
        fn parse_number_never_disagrees_with_std_on_junk(s in "[-+0-9.,eE ]{0,12}", comma in any::<bool>()) {
            check(&s, comma);
        }
    }

    #[test]
    fn fast_path_declines_what_it_cannot_do_exactly() {
        assert_eq!(fast_decimal(b"12345678901234567890", false), None);
        assert_eq!(fast_decimal(b"1e23", false), None);
        assert_eq!(fast_decimal(b"inf", false), None);
        assert_eq!(fast_decimal(b"1,5", false), None);
        assert_eq!(fast_decimal(b"1,5", true), Some(1.5));
        assert_eq!(fast_decimal(b" -0.0012978 ", false), Some(-0.0012978));
        assert!(parse_number(b"1e400", false).is_err());
    }
}
