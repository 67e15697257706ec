//! The files of one signal: how signals are stored (`.npy`, `.csv`, none), the SHA-256 they
//! are checked by, the per-signal record paths and the trusted read of a record a resumed
//! run can keep.

use super::*;

/// How signals are stored (CLI names: `npy`, `csv`, `none`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum SignalFormat {
    /// NumPy `.npy`, float64, shape [samples, channels], metres.
    Npy,
    /// CSV `t_s,y_um[,z_um]`.
    Csv,
    /// Not stored (features and labels only).
    None,
}

impl std::str::FromStr for SignalFormat {
    type Err = crate::error::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::spelling::parse(s)
            .ok_or_else(|| format!("must be {}, got `{s}`", crate::spelling::one_of::<Self>("")))
            .map_err(Into::into)
    }
}

/// SHA-256 of `bytes` as 64 lowercase hex digits, untagged: the format of the dataset
/// manifest's `checksums` and of the records' `signal_sha256` (model artifacts add a
/// `sha256:` tag, [`crate::classify::sha256_tagged`]).
pub fn sha256_hex(bytes: &[u8]) -> String {
    let mut h = Sha256::new();
    h.update(bytes);
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// `.npy` (format 1.0) bytes of a C-order float64 array [rows, cols] stored column-wise in
/// `channels` (header padded so the data starts at a multiple of 64 bytes).
pub fn npy_bytes(channels: &[Vec<f64>]) -> Vec<u8> {
    let rows = channels.first().map(Vec::len).unwrap_or(0);
    let cols = channels.len();
    let mut header =
        format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + rows * cols * 8);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for j in 0..rows {
        for c in channels {
            let v = c.get(j).copied().unwrap_or(f64::NAN);
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

/// Parse `.npy` bytes written by [`npy_bytes`] (little-endian f64, C order,
/// shape `[rows, cols]`) into column vectors.
pub fn parse_npy(bytes: &[u8]) -> Result<Vec<Vec<f64>>, crate::dataset::NpyError> {
    let (magic, hl) = match (bytes.get(..6), bytes.get(8..10)) {
        (Some(m), Some(&[lo, hi])) => (m, u16::from_le_bytes([lo, hi]) as usize),
        _ => return Err("not an .npy file".into()),
    };
    if magic != b"\x93NUMPY" {
        return Err("not an .npy file".into());
    }
    let header = bytes
        .get(10..10 + hl)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or("truncated .npy header")?;
    if !header.contains("'<f8'") || header.contains("'fortran_order': True") {
        return Err(format!("unsupported .npy header {header}").into());
    }
    let shape = header
        .split("'shape': (")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .ok_or("no shape in .npy header")?;
    let dims: Vec<usize> = shape
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|e| crate::dataset::NpyError {
            message: format!("bad .npy shape `{shape}`"),
            cause: Some(e),
        })?;
    let (rows, cols) = match dims[..] {
        [r, c] if c > 0 => (r, c),
        [r] => (r, 1),
        _ => return Err(format!("bad .npy shape `{shape}`").into()),
    };
    let data = bytes.get(10 + hl..).unwrap_or_default();
    let need = rows.checked_mul(cols).and_then(|n| n.checked_mul(8));
    if need != Some(data.len()) {
        return Err(format!(
            ".npy holds {} bytes of data, shape ({rows}, {cols}) needs {}",
            data.len(),
            need.map_or("more".to_string(), |n| n.to_string())
        )
        .into());
    }
    let mut out = vec![Vec::with_capacity(rows); cols];
    for (chunk, col) in data.chunks_exact(8).zip((0..cols).cycle()) {
        let mut b = [0u8; 8];
        b.copy_from_slice(chunk);
        if let Some(c) = out.get_mut(col) {
            c.push(f64::from_le_bytes(b));
        }
    }
    Ok(out)
}

/// CSV `t_s,y_um[,z_um][,keyphasor_V]`: with `keyphasor`, the last channel is the
/// once-per-rev trace in volts (the signal reader's tacho convention).
pub(super) fn csv_bytes(channels: &[Vec<f64>], fs: f64, keyphasor: bool) -> Vec<u8> {
    use std::fmt::Write;
    let n_disp = channels.len().saturating_sub(keyphasor as usize);
    let mut s = String::from(if n_disp > 1 {
        "t_s,y_um,z_um"
    } else {
        "t_s,y_um"
    });
    s.push_str(if keyphasor { ",keyphasor_V\n" } else { "\n" });
    let rows = channels.first().map(Vec::len).unwrap_or(0);
    for j in 0..rows {
        let _ = write!(s, "{:.9}", j as f64 / fs);
        for (k, c) in channels.iter().enumerate() {
            let v = c.get(j).copied().unwrap_or(f64::NAN);
            if k < n_disp {
                let _ = write!(s, ",{:.6}", v * 1e6);
            } else {
                let _ = write!(s, ",{v:.1}");
            }
        }
        s.push('\n');
    }
    s.into_bytes()
}

pub(super) fn io_err(path: &Path, e: std::io::Error) -> DatasetError {
    DatasetError::io(path, e)
}

pub(super) fn signal_name(id: usize, f: SignalFormat) -> Option<String> {
    match f {
        SignalFormat::Npy => Some(format!("signals/{id:06}.npy")),
        SignalFormat::Csv => Some(format!("signals/{id:06}.csv")),
        SignalFormat::None => None,
    }
}

pub(super) fn record_path(dir: &Path, id: usize) -> PathBuf {
    dir.join(format!("records/{id:06}.json"))
}

/// Every record of the dataset directory `dir` (`records/*.json`), in id order: what a
/// study of a generated dataset reads beside its stored signals. Errors name the file.
pub fn read_records(dir: &Path) -> Result<Vec<SignalRecord>, DatasetError> {
    let rdir = dir.join("records");
    let mut records = Vec::new();
    for entry in std::fs::read_dir(&rdir).map_err(|e| io_err(&rdir, e))? {
        let path = entry.map_err(|e| io_err(&rdir, e))?.path();
        if path.extension().is_some_and(|x| x == "json") {
            let text = std::fs::read_to_string(&path).map_err(|e| io_err(&path, e))?;
            records.push(
                serde_json::from_str::<SignalRecord>(&text)
                    .map_err(|e| DatasetError::json(&path, e))?,
            );
        }
    }
    records.sort_by_key(|r| r.plan.id);
    Ok(records)
}

/// The stored journal channels (m) of `rec` in `dir`, from its `signals/<id>.npy`: vertical,
/// then horizontal unless the record is y-only (a keyphasor trace stored after them is left
/// out).
pub fn read_journal_channels(
    dir: &Path,
    rec: &SignalRecord,
) -> Result<Vec<Vec<f64>>, DatasetError> {
    let path = dir.join(format!("signals/{:06}.npy", rec.plan.id));
    let bytes = std::fs::read(&path).map_err(|e| io_err(&path, e))?;
    let mut channels = parse_npy(&bytes).map_err(|e| DatasetError::format(&path, e))?;
    channels.truncate(rec.plan.journal_channels());
    Ok(channels)
}

/// A trusted record: it parses and its signal file (if any) matches its checksum.
pub(super) fn read_trusted(dir: &Path, id: usize, f: SignalFormat) -> Option<SignalRecord> {
    let text = std::fs::read_to_string(record_path(dir, id)).ok()?;
    let rec: SignalRecord = serde_json::from_str(&text).ok()?;
    if rec.plan.id != id {
        return None;
    }
    match signal_name(id, f) {
        None => Some(rec),
        Some(name) => {
            let bytes = std::fs::read(dir.join(name)).ok()?;
            (sha256_hex(&bytes) == rec.signal_sha256).then_some(rec)
        }
    }
}
