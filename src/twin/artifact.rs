//! The twin artifact: a severity model with its reference ranges and what it was fitted on.
//!
//! ```text
//! file    = "RDXTWIN\x01" ‖ payload ‖ SHA-256(payload)        (32 raw bytes at the end)
//! payload = postcard(TwinFile { format_version, fitted_on, holdout, ranges, model, baseline })
//! model   = the severity model's own binary form (`ModelArtifact::to_binary`, "RDXMODL\x01"
//!           ‖ postcard ‖ SHA-256), verified again by `ModelArtifact::from_binary` on load
//! baseline = the tight record a calibrated twin was calibrated on (`None` design-only)
//! identify = the twin's identification model (stage 1 of `identify`), gzipped JSON as
//!            `IdentifyModel::to_bytes` writes it, verified by `IdentifyModel::from_bytes`
//! ```
//! Format 1 (no `baseline` field) is still read, as a twin without a stored baseline.
//! [`load_model`] reads a twin or any plain model artifact (`.rdxm`, `.json`, `.json.gz`),
//! so `diagnose --model` and `evaluate --model` take either.

#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use super::TwinError;
use crate::classify::ModelArtifact;
use crate::diagnose::ReferenceRanges;
use crate::identify::IdentifyModel;
use crate::signal::{Channel, LengthUnit, Signal};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Magic bytes of a twin artifact.
pub const TWIN_MAGIC: &[u8; 8] = b"RDXTWIN\x01";

/// Current twin format; `load` also reads format 1 (before the stored baseline) and refuses
/// any other.
pub const TWIN_FORMAT_VERSION: u32 = 2;

/// What a twin was fitted on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedOn {
    /// Rotor file name (no directory).
    pub rotor_file: String,
    /// `sha256:<hex>` of the rotor file's bytes.
    pub rotor_sha256: String,
    /// The rotor's `name`.
    pub rotor_name: String,
    /// Speeds generated (rev/min).
    pub rpm_range: (f64, f64),
    /// k_b of the loose pedestal generated (N/m).
    pub kb_range_n_m: (f64, f64),
    /// Signals generated.
    pub signals: u64,
    /// Master seed.
    pub seed: u64,
    /// `sha256:<hex>` of the effective generation spec (TOML).
    pub spec_sha256: String,
    /// The calibration, for a twin calibrated on a tight record (one line per value).
    pub calibrated: Option<Vec<String>>,
    /// rotordx version that built it.
    pub rotordx_version: String,
}

/// The grouped hold-out of the twin's own machines (20 % of the simulated machines).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HoldoutSummary {
    /// Signals held out.
    pub signals: u64,
    /// 4-class balanced accuracy.
    pub balanced_accuracy: f64,
    /// Loose-vs-tight balanced accuracy (model alone).
    pub loose_balanced_accuracy: f64,
    /// Tight signals called loose (model alone).
    pub false_alarm_rate: f64,
    /// Expected calibration error.
    pub ece: f64,
}

/// One channel of a [`StoredBaseline`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredChannel {
    /// Name (as read: `y`, `z`, `brg_l_y`).
    pub name: String,
    /// Unit it was read in.
    pub unit: LengthUnit,
    /// Samples (m).
    pub samples_m: Vec<f64>,
}

/// The tight record a calibrated twin was calibrated on, kept so that a later record of the
/// machine is read against it with the baseline model (`diagnose --model twin.rdxm` with no
/// `--baseline`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredBaseline {
    /// File it was read from (no directory).
    pub file: String,
    /// Its speed (rev/min), as the calibration used it.
    pub rpm: f64,
    /// Sampling rate (Hz).
    pub fs_hz: f64,
    /// Time of the first sample (s).
    pub t0_s: f64,
    /// The channels the calibration analysed: the vertical one, then the horizontal one
    /// when the record had it. A later record is compared with them by this role, whatever
    /// its own channels are called.
    pub channels: Vec<StoredChannel>,
}

impl StoredBaseline {
    /// The record `signal` (read from `file`) at `rpm`; its channels in the order of
    /// [`StoredBaseline::channels`] (vertical, then horizontal).
    pub fn new(signal: &Signal, file: &Path, rpm: f64) -> Self {
        Self {
            file: file.file_name().map_or_else(
                || file.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            ),
            rpm,
            fs_hz: signal.fs_hz(),
            t0_s: signal.t0_s(),
            channels: signal
                .channels()
                .iter()
                .map(|c| StoredChannel {
                    name: c.name.clone(),
                    unit: c.unit,
                    samples_m: c.samples_m.clone(),
                })
                .collect(),
        }
    }

    /// The stored record as a [`Signal`] (checked again: a damaged artifact is refused).
    pub fn signal(&self) -> Result<Signal, crate::signal::SignalError> {
        Signal::new(
            self.fs_hz,
            self.t0_s,
            self.channels
                .iter()
                .map(|c| Channel::from_metres(c.name.clone(), c.unit, c.samples_m.clone()))
                .collect(),
        )
    }

    /// What it is, in words: `the twin's tight record tight.csv (4000 rev/min)`.
    pub fn describe(&self) -> String {
        format!(
            "the twin's tight record {} ({:.0} rev/min)",
            self.file, self.rpm
        )
    }

    /// The record as a baseline of `diagnose` (its stored speed given).
    pub fn baseline(&self) -> Result<crate::diagnose::Baseline, crate::signal::SignalError> {
        Ok(crate::diagnose::Baseline {
            signal: self.signal()?,
            rpm: Some(self.rpm),
        })
    }
}

/// The on-disk payload (format 2).
#[derive(Serialize, Deserialize)]
struct TwinFile {
    format_version: u32,
    fitted_on: FittedOn,
    holdout: HoldoutSummary,
    ranges: ReferenceRanges,
    model: Vec<u8>,
    baseline: Option<StoredBaseline>,
    identify: Option<Vec<u8>>,
}

/// The on-disk payload of format 1 (no stored baseline).
#[derive(Deserialize)]
struct TwinFileV1 {
    format_version: u32,
    fitted_on: FittedOn,
    holdout: HoldoutSummary,
    ranges: ReferenceRanges,
    model: Vec<u8>,
}

/// A twin: the severity model, its identification model and what it carries ([`TwinInfo`]).
#[derive(Debug)]
pub struct TwinArtifact {
    /// The severity model.
    pub model: ModelArtifact,
    /// The identification model of the machine (`None`: format 1).
    pub identify: Option<IdentifyModel>,
    /// Ranges, provenance, hold-out.
    pub info: TwinInfo,
}

/// What a twin carries beside its model.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinInfo {
    /// Reference ranges of the twin's generated signals (what `diagnose` checks against).
    pub ranges: ReferenceRanges,
    /// What it was fitted on.
    pub fitted_on: FittedOn,
    /// Its grouped hold-out.
    pub holdout: HoldoutSummary,
    /// The tight record of a calibrated twin (`None`: design-only, or format 1).
    pub baseline: Option<StoredBaseline>,
}

fn art_err(path: &str, message: impl Into<String>) -> TwinError {
    TwinError::Artifact {
        path: path.to_string(),
        message: message.into(),
        cause: None,
    }
}

/// [`art_err`] keeping the decoder's error as the source.
fn art_cause(path: &str, message: &str, cause: postcard::Error) -> TwinError {
    TwinError::Artifact {
        path: path.to_string(),
        message: message.to_string(),
        cause: Some(Box::new(cause)),
    }
}

impl TwinArtifact {
    /// Assemble a twin artifact.
    pub fn new(
        model: ModelArtifact,
        ranges: ReferenceRanges,
        fitted_on: FittedOn,
        holdout: HoldoutSummary,
    ) -> Result<Self, TwinError> {
        Ok(Self {
            model,
            identify: None,
            info: TwinInfo {
                ranges,
                fitted_on,
                holdout,
                baseline: None,
            },
        })
    }

    /// The twin with its identification model.
    pub fn with_identify_model(mut self, identify: IdentifyModel) -> Self {
        self.identify = Some(identify);
        self
    }

    /// The twin with the tight record it was calibrated on.
    pub fn with_baseline(mut self, baseline: StoredBaseline) -> Self {
        self.info.baseline = Some(baseline);
        self
    }

    /// The file bytes (module docs).
    pub fn to_bytes(&self) -> Result<Vec<u8>, TwinError> {
        use sha2::{Digest, Sha256};
        let file = TwinFile {
            format_version: TWIN_FORMAT_VERSION,
            fitted_on: self.info.fitted_on.clone(),
            holdout: self.info.holdout,
            ranges: self.info.ranges.clone(),
            model: self.model.to_binary()?,
            baseline: self.info.baseline.clone(),
            identify: self
                .identify
                .as_ref()
                .map(|m| m.to_bytes(true))
                .transpose()?,
        };
        let payload =
            postcard::to_stdvec(&file).map_err(|e| art_cause("<memory>", "cannot encode", e))?;
        let mut out = Vec::with_capacity(TWIN_MAGIC.len() + payload.len() + 32);
        out.extend_from_slice(TWIN_MAGIC);
        out.extend_from_slice(&payload);
        out.extend_from_slice(&Sha256::digest(&payload));
        Ok(out)
    }

    /// Decode and verify (magic, digest, format version, the embedded model's own checks).
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Self, TwinError> {
        use sha2::{Digest, Sha256};
        let body = bytes
            .strip_prefix(TWIN_MAGIC.as_slice())
            .ok_or_else(|| art_err(origin, "not a rotordx twin"))?;
        if body.len() < 32 {
            return Err(art_err(origin, "truncated twin"));
        }
        let (payload, digest) = body.split_at(body.len() - 32);
        if Sha256::digest(payload).as_slice() != digest {
            return Err(art_err(
                origin,
                "digest mismatch: the file was modified or damaged",
            ));
        }
        // The version is the payload's first field: read it, then the payload of that format.
        let (version, _) = postcard::take_from_bytes::<u32>(payload)
            .map_err(|e| art_cause(origin, "unexpected content", e))?;
        let decode = |e| art_cause(origin, "unexpected content", e);
        let f: TwinFile = match version {
            TWIN_FORMAT_VERSION => postcard::from_bytes(payload).map_err(decode)?,
            1 => {
                let v1: TwinFileV1 = postcard::from_bytes(payload).map_err(decode)?;
                TwinFile {
                    format_version: v1.format_version,
                    fitted_on: v1.fitted_on,
                    holdout: v1.holdout,
                    ranges: v1.ranges,
                    model: v1.model,
                    baseline: None,
                    identify: None,
                }
            }
            v => {
                return Err(art_err(
                    origin,
                    format!(
                        "format_version {v} is not supported (this rotordx reads 1 and {TWIN_FORMAT_VERSION})"
                    ),
                ))
            }
        };
        if let Some(b) = &f.baseline {
            b.signal().map_err(|e| {
                art_err(
                    origin,
                    format!("its stored baseline record is damaged: {e}"),
                )
            })?;
        }
        let model = ModelArtifact::from_binary(&f.model, origin)?;
        let identify = f
            .identify
            .as_deref()
            .map(|b| IdentifyModel::from_bytes(b, origin))
            .transpose()?;
        if f.ranges.feature_set_version != model.feature_set_version {
            return Err(art_err(
                origin,
                format!(
                    "ranges of feature set {} beside a model of feature set {}",
                    f.ranges.feature_set_version, model.feature_set_version
                ),
            ));
        }
        Ok(Self {
            model,
            identify,
            info: TwinInfo {
                ranges: f.ranges,
                fitted_on: f.fitted_on,
                holdout: f.holdout,
                baseline: f.baseline,
            },
        })
    }

    /// Write atomically ([`crate::io::write_atomic`]): a reader sees the old file or the
    /// whole new one.
    pub fn save(&self, path: &Path) -> Result<(), TwinError> {
        Ok(crate::io::write_atomic(path, &self.to_bytes()?)?)
    }

    /// Read and verify a twin file.
    pub fn load(path: &Path) -> Result<Self, TwinError> {
        let bytes = std::fs::read(path).map_err(|source| TwinError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }

    /// One line: what the twin was fitted on ([`TwinInfo::describe`]).
    pub fn describe(&self) -> String {
        self.info.describe()
    }
}

impl TwinInfo {
    /// One line: what the twin was fitted on.
    pub fn describe(&self) -> String {
        let f = &self.fitted_on;
        format!(
            "twin of {} ({}, {}), {:.0}–{:.0} rev/min, k_b {:.3e}–{:.3e} N/m, {} signals, seed {}{}",
            f.rotor_file,
            f.rotor_name,
            f.rotor_sha256.get(..19).unwrap_or(&f.rotor_sha256),
            f.rpm_range.0,
            f.rpm_range.1,
            f.kb_range_n_m.0,
            f.kb_range_n_m.1,
            f.signals,
            f.seed,
            match (&f.calibrated, &self.baseline) {
                (Some(_), Some(_)) => ", calibrated on a tight record, which it keeps as its baseline",
                (Some(_), None) => ", calibrated on a tight record",
                _ => ", design-only",
            }
        )
    }
}

/// Read a model for `diagnose`/`evaluate`: a twin's model and the twin's reference ranges
/// and provenance, or a plain model artifact (`None` beside it).
pub fn load_model(path: &Path) -> Result<(ModelArtifact, Option<TwinInfo>), TwinError> {
    let bytes = std::fs::read(path).map_err(|source| TwinError::Read {
        path: path.display().to_string(),
        source,
    })?;
    let origin = path.display().to_string();
    if bytes.starts_with(TWIN_MAGIC) {
        let twin = TwinArtifact::from_bytes(&bytes, &origin)?;
        return Ok((twin.model, Some(twin.info)));
    }
    Ok((ModelArtifact::from_bytes(&bytes, &origin)?, None))
}

/// The identification model of `identify --identify-model path`: a twin's own (trained on its
/// records), or a plain stage-1 model file (`identify train`, JSON or gzipped JSON).
pub fn load_identify_model(path: &Path) -> Result<IdentifyModel, TwinError> {
    let origin = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| TwinError::Read {
        path: origin.clone(),
        source,
    })?;
    if !bytes.starts_with(TWIN_MAGIC) {
        return Ok(IdentifyModel::from_bytes(&bytes, &origin)?);
    }
    TwinArtifact::from_bytes(&bytes, &origin)?
        .identify
        .ok_or_else(|| {
            art_err(
                &origin,
                "a twin of format 1 carries no identification model: rebuild it with `rotordx twin`",
            )
        })
}

/// The [`crate::diagnose::Diagnoser`] of `diagnose --model path`: a twin's model with its
/// reference ranges and, for a calibrated twin, its stored tight record (later records are
/// read against it); or a plain model artifact with the shipped ranges. `ranges` replaces
/// the model's own. The twin's provenance is returned beside it (`None`: a plain model).
pub fn load_diagnoser(
    path: &Path,
    ranges: Option<ReferenceRanges>,
) -> Result<(crate::diagnose::Diagnoser, Option<TwinInfo>), crate::Error> {
    use crate::diagnose::{default_ranges, DiagnoseError, Diagnoser};
    let (model, twin) = load_model(path)?;
    let ranges = match (ranges, &twin) {
        (Some(r), _) => r,
        (None, Some(t)) => t.ranges.clone(),
        (None, None) => default_ranges()?,
    };
    let d = Diagnoser::new(model, ranges)
        .map_err(|e| DiagnoseError::Input(format!("{}: {e}", path.display())))?;
    // Measured for calibrated twins only (reports/twin/README.md): a design-only twin's
    // baseline readings are the baseline model's alone.
    let d = if twin.as_ref().is_some_and(|t| t.baseline.is_some()) {
        d.pooling_with_baseline_model()
    } else {
        d
    };
    let d = match twin.as_ref().and_then(|t| t.baseline.as_ref()) {
        Some(b) => {
            let base = b.baseline().map_err(|e| {
                art_err(
                    &path.display().to_string(),
                    format!("its stored baseline record is damaged: {e}"),
                )
            })?;
            d.with_stored_baseline(base, b.describe())
        }
        None => d,
    };
    Ok((d, twin))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    fn fitted_on() -> FittedOn {
        FittedOn {
            rotor_file: "r.toml".into(),
            rotor_sha256: "sha256:00".into(),
            rotor_name: "r".into(),
            rpm_range: (3960.0, 4040.0),
            kb_range_n_m: (1e7, 1e8),
            signals: 10,
            seed: 1,
            spec_sha256: "sha256:11".into(),
            calibrated: Some(vec!["k_b 4e7".into()]),
            rotordx_version: "0".into(),
        }
    }

    fn holdout() -> HoldoutSummary {
        HoldoutSummary {
            signals: 2,
            balanced_accuracy: 0.5,
            loose_balanced_accuracy: 0.5,
            false_alarm_rate: 0.0,
            ece: 0.1,
        }
    }

    fn twin() -> TwinArtifact {
        TwinArtifact::new(
            crate::diagnose::default_model().unwrap(),
            crate::diagnose::default_ranges().unwrap(),
            fitted_on(),
            holdout(),
        )
        .unwrap()
    }

    fn framed(payload: &[u8]) -> Vec<u8> {
        use sha2::{Digest, Sha256};
        let mut out = TWIN_MAGIC.to_vec();
        out.extend_from_slice(payload);
        out.extend_from_slice(&Sha256::digest(payload));
        out
    }

    #[test]
    fn the_stored_record_round_trips_and_format_1_reads_without_one() {
        let y: Vec<f64> = (0..64).map(|k| (k as f64 * 0.3).sin() * 1e-5).collect();
        let z: Vec<f64> = y.iter().map(|v| -0.5 * v).collect();
        let signal = Signal::new(
            5120.0,
            0.25,
            vec![
                Channel::from_metres("y", LengthUnit::Um, y),
                Channel::from_metres("z", LengthUnit::Um, z),
            ],
        )
        .unwrap();
        let stored = StoredBaseline::new(&signal, Path::new("/data/tight.csv"), 4000.0);
        let t = twin().with_baseline(stored.clone());
        let back = TwinArtifact::from_bytes(&t.to_bytes().unwrap(), "t").unwrap();
        assert_eq!(back.info.baseline.as_ref(), Some(&stored));
        assert_eq!(stored.file, "tight.csv");
        assert_eq!(stored.signal().unwrap(), signal);

        // Format 1, as the twin of the earlier rotordx wrote it (no baseline field).
        #[derive(Serialize)]
        struct V1 {
            format_version: u32,
            fitted_on: FittedOn,
            holdout: HoldoutSummary,
            ranges: ReferenceRanges,
            model: Vec<u8>,
        }
        let v1 = |version| V1 {
            format_version: version,
            fitted_on: fitted_on(),
            holdout: holdout(),
            ranges: crate::diagnose::default_ranges().unwrap(),
            model: t.model.to_binary().unwrap(),
        };
        let old =
            TwinArtifact::from_bytes(&framed(&postcard::to_stdvec(&v1(1)).unwrap()), "v1").unwrap();
        assert_eq!(old.info.baseline, None);
        assert!(old.identify.is_none());
        assert_eq!(old.info.fitted_on, fitted_on());
        let err = TwinArtifact::from_bytes(&framed(&postcard::to_stdvec(&v1(3)).unwrap()), "v3")
            .unwrap_err();
        assert!(err.to_string().contains("format_version 3"), "{err}");
    }
}
