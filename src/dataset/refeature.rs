//! Recompute the features of a dataset from its stored signals (`rotordx dataset
//! refeature`): a new feature set needs no new simulations.
//!
//! Each record's signal is read back (`.npy`, checked against the record's SHA-256), its
//! features are extracted again with the current feature set, and the record is rewritten
//! (temporary file, then rename); the assembled CSVs and the manifest are rebuilt last.

use super::store::{check_threads, on_threads};
use super::{finalize, parse_npy, read_manifest, sha256_hex, DatasetError, SignalRecord};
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

/// Recompute every record's features in `dir` and rebuild the CSVs and the manifest.
/// Returns the number of records.
pub fn refeature(dir: &Path, opts: &RefeatureOptions) -> Result<usize, DatasetError> {
    use rayon::prelude::*;
    check_threads(opts.threads)?;
    let manifest = read_manifest(dir)?;
    let (spec, signals_format) = manifest.generation(dir)?;
    if signals_format != super::SignalFormat::Npy {
        return Err(DatasetError::Invalid(format!(
            "{}: refeature needs stored .npy signals (this dataset has {:?})",
            dir.display(),
            signals_format
        )));
    }
    let n = spec.signals;
    let work = || {
        (0..n).into_par_iter().try_for_each(|id| {
            let rp = dir.join(format!("records/{id:06}.json"));
            let text = std::fs::read_to_string(&rp).map_err(|e| DatasetError::io(&rp, e))?;
            let mut rec: SignalRecord =
                serde_json::from_str(&text).map_err(|e| DatasetError::json(&rp, e))?;
            let sp = dir.join(format!("signals/{id:06}.npy"));
            let bytes = std::fs::read(&sp).map_err(|e| DatasetError::io(&sp, e))?;
            if sha256_hex(&bytes) != rec.signal_sha256 {
                return Err(DatasetError::Corrupt(format!(
                    "{}: checksum does not match its record",
                    sp.display()
                )));
            }
            let channels = parse_npy(&bytes).map_err(|e| DatasetError::format(&sp, e))?;
            let feat = |e| DatasetError::Features { id, source: e };
            let mut sig =
                crate::dynamics::signal_out::yz_signal(&channels, rec.fs_hz, rec.plan.rpm)
                    .map_err(|e| feat(e.into()))?;
            if opts.estimate_speed {
                sig = sig.without_speed();
            }
            let mut ex = FeatureExtractor::new(FeatureConfig::default()).map_err(feat)?;
            rec.features = match ex.extract(&sig) {
                Ok(fv) => fv.values().to_vec(),
                // A signal whose speed cannot be estimated keeps no features (NaN row):
                // the trainer sees what diagnose would refuse.
                Err(_) if opts.estimate_speed => {
                    vec![f64::NAN; crate::features::definitions().len()]
                }
                Err(e) => return Err(feat(e)),
            };
            let json = serde_json::to_vec(&rec).map_err(|e| DatasetError::json(&rp, e))?;
            write_atomic(&rp, &json)?;
            Ok(())
        })
    };
    on_threads(opts.threads, work)?;
    finalize(dir, spec, signals_format)?;
    Ok(n)
}
