//! The csv parser as the readers configure it, blank rows, and the file line of a record
//! (for the located errors).

use super::*;

/// 1-based line of byte offset `byte` of a file (line ends at the offset are skipped, as
/// [`line_at`] does); a pass over the file up to there, for error messages only.
pub(super) fn file_line_at(path: &Path, byte: u64) -> u64 {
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
pub(super) fn csv_reader(bytes: &[u8], delimiter: u8) -> ::csv::Reader<&[u8]> {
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
pub(super) fn is_blank_header(rec: &::csv::ByteRecord) -> bool {
    rec.iter().all(|c| c.trim_ascii().is_empty())
}

/// A blank line among the data rows.
pub(super) fn is_blank_row(rec: &::csv::ByteRecord) -> bool {
    rec.len() == 1 && rec.get(0).is_some_and(|c| c.trim_ascii().is_empty())
}

/// 1-based line of a parser position. `cursor` holds `(byte, line)` of the previous call,
/// so a forward scan costs the bytes in between (a backward one rescans from the start).
pub(super) fn line_at(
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
pub(super) fn data_row_line(bytes: &[u8], delimiter: u8, k: usize) -> Option<u64> {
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
