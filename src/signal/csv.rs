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

// File and option data reach this module: no panicking shortcuts (RELIABILITY.md).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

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

/// Write a signal as CSV to `path` (see [`write_csv`]).
pub fn save_csv(signal: &Signal, path: &Path, unit: Option<LengthUnit>) -> Result<(), SignalError> {
    let file = path.display().to_string();
    let f = std::fs::File::create(path).map_err(|source| SignalError::Write {
        file: file.clone(),
        source,
    })?;
    let mut w = std::io::BufWriter::new(f);
    write_csv(signal, &mut w, unit)?;
    w.flush()
        .map_err(|source| SignalError::Write { file, source })
}

/// Write a signal as CSV: a comment line with fs, a `# speed_hz =` line when the speed is
/// known, the header `t_s,<name>_<unit>,...` and one row per sample. `unit` overrides each
/// channel's own unit. Numbers are written in shortest round-trip form.
pub fn write_csv<W: Write>(
    signal: &Signal,
    w: &mut W,
    unit: Option<LengthUnit>,
) -> Result<(), SignalError> {
    let err = |source| SignalError::Write {
        file: "<writer>".into(),
        source,
    };
    writeln!(
        w,
        "# rotordx signal: fs_hz = {}, samples = {}",
        signal.fs_hz(),
        signal.len()
    )
    .map_err(err)?;
    if let Some(s) = signal.speed() {
        writeln!(w, "# speed_hz = {} ({})", s.speed_hz, s.source).map_err(err)?;
    }
    let units: Vec<LengthUnit> = signal
        .channels()
        .iter()
        .map(|c| unit.unwrap_or(c.unit))
        .collect();
    let mut line = String::from("t_s");
    for (c, u) in signal.channels().iter().zip(&units) {
        line.push(',');
        line.push_str(&c.name);
        line.push('_');
        line.push_str(u.suffix());
    }
    writeln!(w, "{line}").map_err(err)?;
    let dt = signal.dt_s();
    for k in 0..signal.len() {
        line.clear();
        line.push_str(&format!("{}", signal.t0_s() + k as f64 * dt));
        for (c, u) in signal.channels().iter().zip(&units) {
            let v = c.samples_m.get(k).copied().unwrap_or(f64::NAN);
            line.push_str(&format!(",{}", v / u.to_metres()));
        }
        writeln!(w, "{line}").map_err(err)?;
    }
    Ok(())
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
            return Err(SignalError::Invalid(format!(
                "{origin}: --fs must be > 0 Hz, got {fs}"
            )));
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

/// Resolve the header record once: what each column holds, with the duplicate-channel,
/// no-displacement and one-tacho checks. With [`ReadOptions::fs_hz`] there is no time
/// column and a `t_s`/`time_s` cell is an error.
fn resolve_header(
    rec: &::csv::ByteRecord,
    header_line: u64,
    opts: &ReadOptions,
    at: &impl Fn(u64, usize, CsvProblem) -> SignalError,
) -> Result<Vec<Column>, SignalError> {
    let mut columns = Vec::new();
    for (j, cell) in rec.iter().enumerate() {
        let cell = String::from_utf8_lossy(cell.trim_ascii()).to_string();
        let col = if opts.fs_hz.is_some() {
            let lower = bracketed_unit_as_suffix(&cell).to_lowercase();
            if is_time_header(&lower) || time_in_other_unit(&lower).is_some() {
                return Err(at(
                    header_line,
                    j + 1,
                    CsvProblem::Header("--fs given but the file already has a time column".into()),
                ));
            }
            if j == 0 && cell.parse::<f64>().is_ok() {
                return Err(at(
                    header_line,
                    1,
                    CsvProblem::Header(format!(
                        "missing header: the first record `{cell},...` is numeric; expected `<name>_<unit>,...`"
                    )),
                ));
            }
            // Index ≥ 1: no column is taken for the time.
            classify_header(&cell, j + 1, opts.unit)
        } else {
            classify_header(&cell, j, opts.unit)
        };
        columns.push(col.map_err(|p| at(header_line, j + 1, p))?);
    }
    let mut names: Vec<&str> = Vec::new();
    for (j, c) in columns.iter().enumerate() {
        if let Column::Displacement { name, .. } = c {
            if names.contains(&name.as_str()) {
                return Err(at(
                    header_line,
                    j + 1,
                    CsvProblem::Header(format!("duplicate channel `{name}`")),
                ));
            }
            names.push(name);
        }
    }
    if names.is_empty() {
        let expected = if opts.fs_hz.is_some() {
            "no displacement column (expected `<name>_<unit>,...`)"
        } else {
            "no displacement column (expected `t_s,<name>_<unit>,...`)"
        };
        return Err(at(
            header_line,
            columns.len() + 1,
            CsvProblem::Header(expected.into()),
        ));
    }
    if columns
        .iter()
        .filter(|c| matches!(c, Column::Tacho))
        .count()
        > 1
    {
        return Err(at(
            header_line,
            1,
            CsvProblem::Header("more than one tacho column".into()),
        ));
    }
    Ok(columns)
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

/// The line pre-scan shared by the readers: the delimiter (from the first content line)
/// and the last `# speed_hz =` comment; for the streaming reader also the data rows (count,
/// first and last row, the line of the row past the limit).
struct PreScan {
    delimiter: u8,
    speed_hz: Option<f64>,
    found_content: bool,
    count_rows: bool,
    max_rows: usize,
    header_line: Option<u64>,
    rows: usize,
    first_row: Option<(u64, Vec<u8>)>,
    last_row: (u64, Vec<u8>),
    over_limit_line: Option<u64>,
}

impl PreScan {
    fn new(count_rows: bool, max_rows: usize) -> Self {
        PreScan {
            delimiter: b',',
            speed_hz: None,
            found_content: false,
            count_rows,
            max_rows,
            header_line: None,
            rows: 0,
            first_row: None,
            last_row: (0, Vec::new()),
            over_limit_line: None,
        }
    }

    /// One line (without its `\n`), 1-based `line_no`.
    fn line(
        &mut self,
        line_no: u64,
        raw: &[u8],
        at: &impl Fn(u64, usize, CsvProblem) -> SignalError,
    ) -> Result<(), SignalError> {
        // Past the header, a line whose first non-blank byte is ASCII and not `#` is data:
        // skip it without the UTF-8 conversion (the same answer as `str::trim` gives, as
        // Unicode blanks start with a byte ≥ 0x80).
        if self.found_content
            && raw
                .trim_ascii_start()
                .first()
                .is_some_and(|&b| b < 0x80 && b != b'#')
        {
            self.record(line_no, raw);
            return Ok(());
        }
        let text = String::from_utf8_lossy(raw);
        let t = text.trim();
        if let Some(comment) = t.strip_prefix('#') {
            if let Some(v) = parse_speed_comment(comment) {
                match v {
                    Ok(hz) => self.speed_hz = Some(hz),
                    Err(msg) => return Err(at(line_no, 1, CsvProblem::SpeedComment(msg))),
                }
            }
            // The parser skips a comment only when `#` is the line's first byte.
            if self.found_content && raw.first() != Some(&b'#') {
                self.record(line_no, raw);
            }
            return Ok(());
        }
        if t.is_empty() {
            return Ok(());
        }
        if !self.found_content {
            self.found_content = true;
            if !t.contains(',') {
                if t.contains(';') {
                    self.delimiter = b';';
                } else if t.contains('\t') {
                    self.delimiter = b'\t';
                }
            }
        }
        self.record(line_no, raw);
        Ok(())
    }

    /// A record line for the parser: the header (the first one with a non-empty cell)
    /// or a data row.
    fn record(&mut self, line_no: u64, raw: &[u8]) {
        if !self.count_rows {
            return;
        }
        if self.header_line.is_none() {
            let d = self.delimiter;
            if raw
                .iter()
                .all(|&b| b.is_ascii_whitespace() || b == d || b == b'"')
            {
                return;
            }
            self.header_line = Some(line_no);
            return;
        }
        self.rows += 1;
        if self.first_row.is_none() {
            self.first_row = Some((line_no, raw.to_vec()));
        }
        if self.rows == self.max_rows.saturating_add(1) {
            self.over_limit_line = Some(line_no);
        }
        self.last_row.0 = line_no;
        self.last_row.1.clear();
        self.last_row.1.extend_from_slice(raw);
    }
}

/// Bytes of the pre-scan's read blocks and of the parser's buffer in [`CsvStream`].
const STREAM_BLOCK: usize = 1 << 20;

/// A signal CSV read **window by window** from a file, in memory bounded by the window
/// (not the file): the same parser, header resolution and cell rules as [`read_csv`].
///
/// [`CsvStream::open`] makes one pre-scan of the file's lines (delimiter, `# speed_hz`
/// comments anywhere in the file, the number of data rows and the first and last time
/// stamps, so the sampling rate is the in-memory reader's `(t_last − t0)/(N − 1)`), then
/// resolves the header once; [`CsvStream::next_window`] parses the next `n` rows.
///
/// Differences from [`read_csv`], both so that nothing needs the whole record:
/// - each interval is checked against the grid interval (in memory: the median
///   interval); the grid check of every stamp is the same;
/// - a tacho column gives each window its **own** speed and angle origin from the
///   pulses inside it (in memory: one speed for the whole record), as a long record's
///   speed drifts; a window with fewer than 2 pulses is an error naming its start.
pub struct CsvStream {
    origin: String,
    path: std::path::PathBuf,
    rdr: ::csv::Reader<std::fs::File>,
    rec: ::csv::ByteRecord,
    columns: Vec<Column>,
    has_time: bool,
    decimal_comma: bool,
    header_line: u64,
    bom: u64,
    fs: f64,
    dt: f64,
    t0: f64,
    rows: usize,
    read: usize,
    prev_t: f64,
    tolerance: f64,
    max_rows: usize,
    speed: Option<RotorSpeed>,
    finished: bool,
}

impl std::fmt::Debug for CsvStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvStream")
            .field("origin", &self.origin)
            .field("fs_hz", &self.fs)
            .field("rows", &self.rows)
            .field("read", &self.read)
            .finish()
    }
}

impl CsvStream {
    /// Open `path` with the options of [`load_csv`] (including [`ReadOptions::fs_hz`] and
    /// [`ReadOptions::max_rows`]): pre-scan, header, sampling rate. Errors name the file,
    /// line and column as [`read_csv`]'s do.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, SignalError> {
        use std::io::{Read, Seek};
        let origin = path.display().to_string();
        let at = locator(&origin);
        check_options(opts, &origin)?;
        let io = |source| SignalError::Io {
            file: origin.clone(),
            source,
        };
        let mut file = std::fs::File::open(path).map_err(io)?;
        let mut head = [0u8; 3];
        let mut got = 0;
        while got < 3 {
            let k = file
                .read(head.get_mut(got..).unwrap_or_default())
                .map_err(io)?;
            if k == 0 {
                break;
            }
            got += k;
        }
        let bom: u64 = if got == 3 && head == *b"\xEF\xBB\xBF" {
            3
        } else {
            0
        };
        file.seek(std::io::SeekFrom::Start(bom)).map_err(io)?;

        // Pre-scan, block by block.
        let mut scan = PreScan::new(true, opts.max_rows);
        let mut buf: Vec<u8> = Vec::with_capacity(STREAM_BLOCK);
        let mut line_no = 1u64;
        loop {
            let keep = buf.len();
            buf.resize(keep + STREAM_BLOCK, 0);
            let k = file
                .read(buf.get_mut(keep..).unwrap_or_default())
                .map_err(io)?;
            buf.truncate(keep + k);
            let mut start = 0usize;
            while let Some(p) = buf
                .get(start..)
                .and_then(|b| b.iter().position(|&c| c == b'\n'))
            {
                let end = start + p;
                scan.line(line_no, buf.get(start..end).unwrap_or_default(), &at)?;
                line_no += 1;
                start = end + 1;
            }
            buf.drain(..start);
            if k == 0 {
                if !buf.is_empty() {
                    scan.line(line_no, &buf, &at)?;
                }
                break;
            }
        }
        if !scan.found_content {
            return Err(at(1, 1, CsvProblem::Empty));
        }
        let delimiter = scan.delimiter;
        let decimal_comma = delimiter == b';';

        // Header, through the parser.
        file.seek(std::io::SeekFrom::Start(bom)).map_err(io)?;
        let mut rdr = ::csv::ReaderBuilder::new()
            .has_headers(false)
            .delimiter(delimiter)
            .comment(Some(b'#'))
            .flexible(true)
            .buffer_capacity(STREAM_BLOCK)
            .from_reader(file);
        let mut rec = ::csv::ByteRecord::new();
        loop {
            let more = rdr.read_byte_record(&mut rec).map_err(|e| {
                let line = e
                    .position()
                    .map_or(1, |p| file_line_at(path, bom + p.byte()));
                at(line, 1, CsvProblem::Reader(e.into()))
            })?;
            if !more {
                return Err(at(1, 1, CsvProblem::Empty));
            }
            if !is_blank_header(&rec) {
                break;
            }
        }
        let header_line = match rec.position() {
            Some(p) => file_line_at(path, bom + p.byte()),
            None => scan.header_line.unwrap_or(1),
        };
        let columns = resolve_header(&rec, header_line, opts, &at)?;
        let has_time = matches!(columns.first(), Some(Column::Time));

        let rows = scan.rows;
        if let Some(line) = scan.over_limit_line {
            return Err(at(line, 1, CsvProblem::TooManyRows { max: opts.max_rows }));
        }
        let first = scan.first_row.take();
        let (t0, dt, fs) = match (opts.fs_hz, &first) {
            (_, None) => return Err(at(header_line + 1, 1, CsvProblem::NoData)),
            (_, Some((line, _))) if rows == 1 => return Err(at(*line, 1, CsvProblem::TooFewRows)),
            (Some(fs), Some(_)) => (0.0, 1.0 / fs, fs),
            (None, Some((first_line, first_raw))) => {
                let t0 =
                    first_cell(first_raw, delimiter).map_err(|(c, p)| at(*first_line, c, p))?;
                let (last_line, last_raw) = &scan.last_row;
                let t_last =
                    first_cell(last_raw, delimiter).map_err(|(c, p)| at(*last_line, c, p))?;
                let dt = grid_dt(t0, t_last, rows).map_err(|p| at(*last_line, 1, p))?;
                (t0, dt, 1.0 / dt)
            }
        };
        Ok(CsvStream {
            origin: origin.clone(),
            path: path.to_path_buf(),
            rdr,
            rec,
            columns,
            has_time,
            decimal_comma,
            header_line,
            bom,
            fs,
            dt,
            t0,
            rows,
            read: 0,
            prev_t: f64::NAN,
            tolerance: opts.time_tolerance,
            max_rows: opts.max_rows,
            speed: scan.speed_hz.map(RotorSpeed::given_hz),
            finished: false,
        })
    }

    /// The file name used in errors.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// Sampling rate (Hz): [`ReadOptions::fs_hz`], else `(N − 1)/(t_last − t0)`.
    pub fn fs_hz(&self) -> f64 {
        self.fs
    }

    /// Time of the first sample (s).
    pub fn t0_s(&self) -> f64 {
        self.t0
    }

    /// Data rows in the file (from the pre-scan).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Data rows parsed so far.
    pub fn rows_read(&self) -> usize {
        self.read
    }

    /// The displacement channels (name, unit) in file order.
    pub fn channels(&self) -> Vec<(String, LengthUnit)> {
        self.columns
            .iter()
            .filter_map(|c| match c {
                Column::Displacement { name, unit, .. } => Some((name.clone(), *unit)),
                _ => None,
            })
            .collect()
    }

    /// Line of a parser byte offset (a second pass over the file, for errors only).
    fn line_of(&self, pos: Option<&::csv::Position>) -> u64 {
        pos.map_or(self.header_line, |p| {
            file_line_at(&self.path, self.bom + p.byte())
        })
    }

    /// The next `n ≥ 2` rows as a [`Signal`] starting at `t0 + k0/fs` (`k0` = rows before
    /// it), or `None` when fewer than `n` rows are left: those are still parsed and
    /// checked, then dropped. Every row is checked as it is read (cells, field count, time
    /// order, the grid); a file that changed since [`CsvStream::open`] is an error.
    pub fn next_window(&mut self, n: usize) -> Result<Option<Signal>, SignalError> {
        if self.finished {
            return Ok(None);
        }
        let origin = self.origin.clone();
        let at = locator(&origin);
        let width = self.columns.len();
        let mut data: Vec<Vec<f64>> = (0..width).map(|_| Vec::with_capacity(n)).collect();
        let start = self.read;
        let mut got = 0usize;
        while got < n {
            let more = match self.rdr.read_byte_record(&mut self.rec) {
                Ok(m) => m,
                Err(e) => {
                    let line = self.line_of(e.position());
                    return Err(at(line, 1, CsvProblem::Reader(e.into())));
                }
            };
            if !more {
                self.finished = true;
                break;
            }
            if is_blank_row(&self.rec) {
                continue;
            }
            if self.read == self.max_rows && self.rec.len() == width {
                let line = self.line_of(self.rec.position());
                return Err(at(line, 1, CsvProblem::TooManyRows { max: self.max_rows }));
            }
            if let Err((c, p)) = parse_row(&self.rec, &mut data, self.decimal_comma) {
                let line = self.line_of(self.rec.position());
                return Err(at(line, c, p));
            }
            if self.has_time {
                let t = data
                    .first()
                    .and_then(|c| c.last())
                    .copied()
                    .unwrap_or(f64::NAN);
                self.check_time(t, &at)?;
            }
            self.read += 1;
            got += 1;
        }
        if self.finished {
            if self.read != self.rows {
                return Err(at(
                    self.header_line,
                    1,
                    CsvProblem::Parser(format!(
                        "{} data lines were counted but the parser read {} records (the file \
                         changed while it was read, or has line breaks inside quotes or bare \
                         CR line ends)",
                        self.rows, self.read
                    )),
                ));
            }
            return Ok(None);
        }
        let t0 = self.t0 + start as f64 / self.fs;
        let window = assemble(
            &self.columns,
            data,
            self.fs,
            t0,
            self.dt,
            self.speed,
            |_, count| {
                at(
                    self.header_line,
                    1,
                    CsvProblem::WindowTachoPulses { count, t0_s: t0 },
                )
            },
        )?;
        Ok(Some(window))
    }

    /// Time order and the grid for the stamp of row `self.read`.
    fn check_time(
        &mut self,
        t: f64,
        at: &impl Fn(u64, usize, CsvProblem) -> SignalError,
    ) -> Result<(), SignalError> {
        let k = self.read;
        let (dt, tol) = (self.dt, self.tolerance);
        if k > 0 {
            let prev = self.prev_t;
            let problem = if t < prev {
                Some(CsvProblem::TimeBackwards {
                    t_s: t,
                    prev_s: prev,
                })
            } else if t == prev {
                Some(CsvProblem::DuplicateTime(t))
            } else {
                let dev = ((t - prev) - dt).abs() / dt;
                (dev > 2.0 * tol).then_some(CsvProblem::NonUniform {
                    t_s: t,
                    dev,
                    dt_s: dt,
                    tol: 2.0 * tol,
                })
            };
            if let Some(p) = problem {
                return Err(at(self.line_of(self.rec.position()), 1, p));
            }
        }
        let dev = (t - (self.t0 + k as f64 * dt)).abs() / dt;
        if dev > tol {
            return Err(at(
                self.line_of(self.rec.position()),
                1,
                CsvProblem::NonUniform {
                    t_s: t,
                    dev,
                    dt_s: dt,
                    tol,
                },
            ));
        }
        self.prev_t = t;
        Ok(())
    }
}

/// The first cell of one data line, through the parser, as a number.
fn first_cell(raw: &[u8], delimiter: u8) -> Result<f64, (usize, CsvProblem)> {
    let mut rdr = csv_reader(raw, delimiter);
    let mut rec = ::csv::ByteRecord::new();
    match rdr.read_byte_record(&mut rec) {
        Ok(true) => {
            parse_number(rec.get(0).unwrap_or_default(), delimiter == b';').map_err(|p| (1, p))
        }
        Ok(false) => Err((1, CsvProblem::NoData)),
        Err(e) => Err((1, CsvProblem::Reader(e.into()))),
    }
}

/// 1-based line of byte offset `byte` of a file (line ends at the offset are skipped, as
/// [`line_at`] does); a pass over the file up to there, for error messages only.
fn file_line_at(path: &Path, byte: u64) -> u64 {
    use std::io::Read;
    let Ok(mut f) = std::fs::File::open(path) else {
        return 1;
    };
    let mut buf = vec![0u8; STREAM_BLOCK];
    let (mut pos, mut line) = (0u64, 1u64);
    // Past `byte`: skipping line ends and comment lines (as `line_at`).
    let (mut prev, mut in_comment) = (b'\n', false);
    loop {
        let Ok(k) = f.read(&mut buf) else {
            return line;
        };
        if k == 0 {
            return line;
        }
        for &b in buf.get(..k).unwrap_or_default() {
            if pos >= byte && !in_comment {
                if b == b'#' && prev == b'\n' {
                    in_comment = true;
                } else if !matches!(b, b'\r' | b'\n') {
                    return line;
                }
            }
            if b == b'\n' {
                line += 1;
                in_comment = false;
            }
            prev = b;
            pos += 1;
        }
    }
}

/// The reader every pass uses: `#` comments, flexible width, trimmed cells.
fn csv_reader(bytes: &[u8], delimiter: u8) -> ::csv::Reader<&[u8]> {
    ::csv::ReaderBuilder::new()
        .has_headers(false)
        .delimiter(delimiter)
        .comment(Some(b'#'))
        .flexible(true)
        // No `Trim::All`: it rebuilds (allocates) every record; cells are trimmed where
        // they are read (header names, `parse_number`, the blank-line checks).
        .from_reader(bytes)
}

/// A record before the header that holds only empty cells.
fn is_blank_header(rec: &::csv::ByteRecord) -> bool {
    rec.iter().all(|c| c.trim_ascii().is_empty())
}

/// A blank line among the data rows.
fn is_blank_row(rec: &::csv::ByteRecord) -> bool {
    rec.len() == 1 && rec.get(0).is_some_and(|c| c.trim_ascii().is_empty())
}

/// 1-based line of a parser position. `cursor` holds `(byte, line)` of the previous call,
/// so a forward scan costs the bytes in between (a backward one rescans from the start).
fn line_at(
    bytes: &[u8],
    cursor: &std::cell::Cell<(usize, u64)>,
    pos: Option<&::csv::Position>,
) -> u64 {
    let Some(p) = pos else {
        return 1;
    };
    let mut byte = usize::try_from(p.byte())
        .unwrap_or(usize::MAX)
        .min(bytes.len());
    // A record's start may point at the line end left over from the previous one, or at
    // comment lines the parser skipped before the record.
    loop {
        match bytes.get(byte) {
            Some(b'\r' | b'\n') => byte += 1,
            Some(b'#') if byte == 0 || bytes.get(byte - 1) == Some(&b'\n') => {
                byte += bytes
                    .get(byte..)
                    .and_then(|r| r.iter().position(|&b| b == b'\n'))
                    .unwrap_or(bytes.len() - byte);
            }
            _ => break,
        }
    }
    let (mut from, mut line) = cursor.get();
    if byte < from {
        (from, line) = (0, 1);
    }
    let between = bytes.get(from..byte).unwrap_or(&[]);
    line += between.iter().filter(|&&b| b == b'\n').count() as u64;
    cursor.set((byte, line));
    line
}

/// Line of data row `k` (0-based, blank lines skipped): a second pass over the file, run
/// only to locate an error, so the reader keeps no per-row line table.
fn data_row_line(bytes: &[u8], delimiter: u8, k: usize) -> Option<u64> {
    let mut rdr = csv_reader(bytes, delimiter);
    let mut rec = ::csv::ByteRecord::new();
    let cursor = std::cell::Cell::new((0usize, 1u64));
    loop {
        if !rdr.read_byte_record(&mut rec).ok()? {
            return None;
        }
        if !is_blank_header(&rec) {
            break;
        }
    }
    let mut row = 0usize;
    while rdr.read_byte_record(&mut rec).ok()? {
        if is_blank_row(&rec) {
            continue;
        }
        if row == k {
            return Some(line_at(bytes, &cursor, rec.position()));
        }
        row += 1;
    }
    None
}

/// `w[1] − w[0]` of a two-sample window.
fn interval(w: &[f64]) -> f64 {
    match w {
        [a, b] => b - a,
        _ => f64::NAN,
    }
}

/// `speed_hz = <v> ...` in a comment → `Some(Ok(v))`; other comments → `None`.
fn parse_speed_comment(comment: &str) -> Option<Result<f64, String>> {
    let rest = comment.trim().strip_prefix("speed_hz")?;
    let rest = rest.trim_start().strip_prefix('=')?;
    let token = rest.split_whitespace().next().unwrap_or("");
    Some(match token.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{token}` is not a positive speed in Hz")),
    })
}

/// Exact powers of ten 10⁰ … 10²² (the largest exactly representable in f64).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Fast path of [`parse_number`] for plain decimals `[+-]d*[.d*][(e|E)[+-]d+]` (`,` as the
/// point when `decimal_comma`), ASCII blanks around. Clinger's exact case: with the
/// significant digits as an integer `w ≤ 2⁵³` and `|e| ≤ 22`, `w·10^e` (or `w/10^−e`) is one
/// correctly rounded IEEE operation on exact operands, i.e. the same bits as `str::parse`.
/// Anything else (more digits, large exponents, `inf`, junk) returns `None` for the
/// general parser.
fn fast_decimal(cell: &[u8], decimal_comma: bool) -> Option<f64> {
    let s = cell.trim_ascii();
    let (neg, body) = match s.split_first() {
        Some((b'-', r)) => (true, r),
        Some((b'+', r)) => (false, r),
        _ => (false, s),
    };
    let (mut w, mut sig, mut exp, mut any, mut point) = (0u64, 0u32, 0i32, false, false);
    let mut rest = body;
    while let Some((&c, r)) = rest.split_first() {
        match c {
            b'0'..=b'9' => {
                if w != 0 || c != b'0' {
                    sig += 1;
                    if sig > 19 {
                        return None;
                    }
                }
                w = w * 10 + u64::from(c - b'0');
                if point {
                    exp -= 1;
                }
                any = true;
            }
            b'.' if !point => point = true,
            b',' if decimal_comma && !point => point = true,
            b'e' | b'E' => break,
            _ => return None,
        }
        rest = r;
    }
    if !any {
        return None;
    }
    if let Some((_, r)) = rest.split_first() {
        let (eneg, digits) = match r.split_first() {
            Some((b'-', d)) => (true, d),
            Some((b'+', d)) => (false, d),
            _ => (false, r),
        };
        if digits.is_empty() || digits.len() > 4 || !digits.iter().all(u8::is_ascii_digit) {
            return None;
        }
        let e = digits
            .iter()
            .fold(0i32, |acc, &d| acc * 10 + i32::from(d - b'0'));
        exp += if eneg { -e } else { e };
    }
    let v = if w == 0 {
        0.0
    } else if w <= 1 << 53 {
        let p = POW10.get(exp.unsigned_abs() as usize)?;
        if exp >= 0 {
            w as f64 * p
        } else {
            w as f64 / p
        }
    } else {
        return None;
    };
    Some(if neg { -v } else { v })
}

fn parse_number(cell: &[u8], decimal_comma: bool) -> Result<f64, CsvProblem> {
    if let Some(v) = fast_decimal(cell, decimal_comma) {
        return Ok(v);
    }
    let text = String::from_utf8_lossy(cell);
    let text = text.trim();
    let owned;
    let s = if decimal_comma && text.contains(',') {
        owned = text.replace(',', ".");
        owned.as_str()
    } else {
        text
    };
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(CsvProblem::NonFinite(text.to_string())),
        Err(_) => Err(CsvProblem::NotANumber(text.to_string())),
    }
}

/// A header cell with its unit in brackets, `y [um]` or `time (s)`, as `y_um` / `time_s`;
/// any other cell unchanged.
fn bracketed_unit_as_suffix(cell: &str) -> std::borrow::Cow<'_, str> {
    let cell = cell.trim();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let Some(inner) = cell.strip_suffix(close) {
            if let Some(p) = inner.rfind(open) {
                let (name, unit) = (inner[..p].trim(), inner[p + 1..].trim());
                if !name.is_empty() && !unit.is_empty() {
                    return format!("{name}_{unit}").into();
                }
            }
        }
    }
    cell.into()
}

/// Header names taken for a time column in seconds (lower case, brackets as suffix).
const TIME_HEADERS: [&str; 7] = ["t_s", "time_s", "t", "time", "t_sec", "time_sec", "seconds"];

/// Whether a (lower-case) header names a time column in seconds.
fn is_time_header(lower: &str) -> bool {
    TIME_HEADERS.contains(&lower)
}

/// A time column in another unit (`t_ms`, `time [us]`): its unit, so the error can say so.
fn time_in_other_unit(lower: &str) -> Option<&str> {
    let (name, unit) = lower.rsplit_once('_')?;
    (matches!(name, "t" | "time") && matches!(unit, "ms" | "us" | "µs" | "μs" | "ns" | "min"))
        .then_some(unit)
}

fn classify_header(
    cell: &str,
    index: usize,
    unit_override: Option<LengthUnit>,
) -> Result<Column, CsvProblem> {
    let cell = &*bracketed_unit_as_suffix(cell);
    let lower = cell.to_lowercase();
    if index == 0 {
        return if is_time_header(&lower) {
            Ok(Column::Time)
        } else if let Some(unit) = time_in_other_unit(&lower) {
            Err(CsvProblem::Header(format!(
                "the time column `{cell}` is in {unit}; give the time in seconds (`t_s`), or drop the column and give the sampling rate (`--fs <Hz>`)"
            )))
        } else if cell.parse::<f64>().is_ok() {
            Err(CsvProblem::Header(format!(
                "missing header: the first record `{cell},...` is numeric; expected `t_s,<name>_<unit>,...`"
            )))
        } else {
            Err(CsvProblem::Header(format!(
                "first column must be `t_s` (time in seconds), got `{cell}`; rename it `t_s` if it is a time in seconds, or give the sampling rate (`--fs <Hz>`) for a file without a time column"
            )))
        };
    }
    if cell.is_empty() {
        return Err(CsvProblem::Header("empty column name".into()));
    }
    let first = lower.split('_').next().unwrap_or("");
    if matches!(first, "tacho" | "key" | "keyphasor") {
        return Ok(Column::Tacho);
    }
    if let Some((quantity, unit)) = motion_quantity(&lower) {
        return Err(CsvProblem::NotDisplacement {
            column: cell.to_string(),
            quantity,
            unit,
        });
    }
    let split = cell.rfind('_').map(|p| (&cell[..p], &cell[p + 1..]));
    match (split, unit_override) {
        (Some((name, suffix)), ov)
            if !name.is_empty() && LengthUnit::from_suffix(suffix).is_some() =>
        {
            let file_unit = LengthUnit::from_suffix(suffix).unwrap_or(LengthUnit::M);
            let unit = ov.unwrap_or(file_unit);
            Ok(Column::Displacement {
                name: name.to_string(),
                factor: unit.to_metres(),
                unit,
            })
        }
        (_, Some(unit)) => Ok(Column::Displacement {
            name: cell.to_string(),
            factor: unit.to_metres(),
            unit,
        }),
        // `disp_y`: the last word is the axis, not a unit, so the name carries no unit.
        (Some((name, suffix)), None) if !name.is_empty() && !is_axis_word(suffix) => {
            Err(CsvProblem::UnknownUnit {
                column: cell.to_string(),
                unit: suffix.to_string(),
            })
        }
        _ => Err(CsvProblem::UnknownUnit {
            column: cell.to_string(),
            unit: String::new(),
        }),
    }
}

/// Whether a header word names an axis rather than a unit: `x`, `y` or `z`, alone or with
/// digits (`y1`, `z6`), case-insensitive. (`v` and `h` are not taken: `_V` is volts.)
fn is_axis_word(word: &str) -> bool {
    let lower = word.to_ascii_lowercase();
    ['x', 'y', 'z']
        .iter()
        .any(|&a| super::is_axis_token(&lower, a))
}

/// Detect velocity / acceleration headers: `Some((quantity, unit))`.
fn motion_quantity(lower: &str) -> Option<(&'static str, String)> {
    let tokens: Vec<&str> = lower.split('_').collect();
    let last = *tokens.last()?;
    if tokens.len() < 2 {
        return None;
    }
    let prev = *tokens.get(tokens.len() - 2)?;
    let is_len = |s: &str| matches!(s, "m" | "mm" | "um" | "µm" | "μm" | "in" | "mil" | "mils");
    let unit = |n: usize| {
        tokens
            .get(tokens.len().saturating_sub(n)..)
            .unwrap_or_default()
            .join("_")
    };
    if last == "g" || last == "gs" {
        return Some(("acceleration", unit(1)));
    }
    if matches!(last, "s2" | "s^2" | "ss") && tokens.len() >= 3 && is_len(prev) {
        return Some(("acceleration", unit(2)));
    }
    if last == "s" && tokens.len() >= 3 && is_len(prev) {
        return Some(("velocity", unit(2)));
    }
    if last == "ips" {
        return Some(("velocity", unit(1)));
    }
    if let Some((l, r)) = last.split_once('/') {
        if is_len(l) {
            let q = if r.starts_with("s2") || r.starts_with("s^2") || r == "s²" {
                "acceleration"
            } else {
                "velocity"
            };
            return Some((q, last.to_string()));
        }
    }
    None
}

/// Rising edges through the mid level of a tacho trace; `Err(count)` when < 2 pulses.
fn tacho_speed(values: &[f64], t0: f64, dt: f64) -> Result<(f64, f64), usize> {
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
