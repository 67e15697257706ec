//! [`CsvStream`]: the record read window by window in bounded memory.

use super::*;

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
pub(super) fn first_cell(raw: &[u8], delimiter: u8) -> Result<f64, (usize, CsvProblem)> {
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
