//! Recompute the features of a dataset from its stored signals (`rotordx dataset
//! refeature`): a new feature set needs no new simulations.
//!
//! Each record's signal is read back (`.npy`, checked against the record's SHA-256), its
//! features are extracted again with the current feature set, and the record is rewritten
//! (temporary file, then rename); the assembled CSVs and the manifest are rebuilt last.

use super::{finalize, read_manifest, sha256_hex, to_signal, DatasetError, SignalRecord};
use crate::features::{FeatureConfig, FeatureExtractor};
use crate::io::write_atomic;
use std::path::Path;

/// Options of [`refeature`].
#[derive(Debug, Clone, Default)]
pub struct RefeatureOptions {
    /// Estimate the speed from the signal instead of using the simulated one (what
    /// `diagnose` does without `--rpm`).
    pub estimate_speed: bool,
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
}

/// Parse `.npy` bytes written by [`super::npy_bytes`] (little-endian f64, C order,
/// shape `[rows, cols]`) into column vectors.
pub fn parse_npy(bytes: &[u8]) -> Result<Vec<Vec<f64>>, String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("not an .npy file".into());
    }
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = bytes
        .get(10..10 + hlen)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or("truncated .npy header")?;
    if !header.contains("'<f8'") || header.contains("'fortran_order': True") {
        return Err(format!("unsupported .npy header {header}"));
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
        .map_err(|e| format!("bad .npy shape `{shape}`: {e}"))?;
    let (rows, cols) = match dims[..] {
        [r, c] => (r, c),
        [r] => (r, 1),
        _ => return Err(format!("bad .npy shape `{shape}`")),
    };
    let data = &bytes[10 + hlen..];
    if data.len() != rows * cols * 8 {
        return Err(format!(
            ".npy holds {} bytes of data, shape ({rows}, {cols}) needs {}",
            data.len(),
            rows * cols * 8
        ));
    }
    let mut out = vec![Vec::with_capacity(rows); cols];
    for (i, chunk) in data.chunks_exact(8).enumerate() {
        let mut b = [0u8; 8];
        b.copy_from_slice(chunk);
        out[i % cols].push(f64::from_le_bytes(b));
    }
    Ok(out)
}

/// Recompute every record's features in `dir` and rebuild the CSVs and the manifest.
/// Returns the number of records.
pub fn refeature(dir: &Path, opts: &RefeatureOptions) -> Result<usize, DatasetError> {
    use rayon::prelude::*;
    let manifest = read_manifest(dir)?;
    if manifest.signals_format != super::SignalFormat::Npy {
        return Err(DatasetError::Invalid(format!(
            "{}: refeature needs stored .npy signals (this dataset has {:?})",
            dir.display(),
            manifest.signals_format
        )));
    }
    let io = |p: &Path, e: &dyn std::fmt::Display| DatasetError::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    };
    let n = manifest.spec.signals;
    let work = || {
        (0..n).into_par_iter().try_for_each(|id| {
            let rp = dir.join(format!("records/{id:06}.json"));
            let text = std::fs::read_to_string(&rp).map_err(|e| io(&rp, &e))?;
            let mut rec: SignalRecord = serde_json::from_str(&text).map_err(|e| io(&rp, &e))?;
            let sp = dir.join(format!("signals/{id:06}.npy"));
            let bytes = std::fs::read(&sp).map_err(|e| io(&sp, &e))?;
            if sha256_hex(&bytes) != rec.signal_sha256 {
                return Err(DatasetError::Corrupt(format!(
                    "{}: checksum does not match its record",
                    sp.display()
                )));
            }
            let channels = parse_npy(&bytes).map_err(|e| io(&sp, &e))?;
            let feat = |e: String| DatasetError::Features { id, message: e };
            let mut sig = to_signal(&channels, rec.fs_hz, rec.plan.rpm).map_err(feat)?;
            if opts.estimate_speed {
                sig = sig.without_speed();
            }
            let mut ex =
                FeatureExtractor::new(FeatureConfig::default()).map_err(|e| feat(e.to_string()))?;
            rec.features = match ex.extract(&sig) {
                Ok(fv) => fv.values().to_vec(),
                // A signal whose speed cannot be estimated keeps no features (NaN row):
                // the trainer sees what diagnose would refuse.
                Err(_) if opts.estimate_speed => {
                    vec![f64::NAN; crate::features::definitions().len()]
                }
                Err(e) => return Err(feat(e.to_string())),
            };
            let json = serde_json::to_vec(&rec).map_err(|e| io(&rp, &e))?;
            write_atomic(&rp, &json)?;
            Ok(())
        })
    };
    match opts.threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(|e| DatasetError::Invalid(e.to_string()))?
            .install(work)?,
        None => work()?,
    }
    finalize(dir, &manifest.spec, manifest.signals_format)?;
    Ok(n)
}
