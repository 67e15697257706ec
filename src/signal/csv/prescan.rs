//! The line pre-scan shared by the readers: delimiter detection, `# speed_hz` comments,
//! and for the streaming reader the data rows.

use super::*;

/// The line pre-scan shared by the readers: the delimiter (from the first content line)
/// and the last `# speed_hz =` comment; for the streaming reader also the data rows (count,
/// first and last row, the line of the row past the limit).
pub(super) struct PreScan {
    pub(super) delimiter: u8,
    pub(super) speed_hz: Option<f64>,
    pub(super) found_content: bool,
    pub(super) count_rows: bool,
    pub(super) max_rows: usize,
    pub(super) header_line: Option<u64>,
    pub(super) rows: usize,
    pub(super) first_row: Option<(u64, Vec<u8>)>,
    pub(super) last_row: (u64, Vec<u8>),
    pub(super) over_limit_line: Option<u64>,
}

impl PreScan {
    pub(super) fn new(count_rows: bool, max_rows: usize) -> Self {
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
    pub(super) fn line(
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
    pub(super) fn record(&mut self, line_no: u64, raw: &[u8]) {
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
pub(super) const STREAM_BLOCK: usize = 1 << 20;
