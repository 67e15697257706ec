//! The labelled feature table the classifiers learn from, and its on-disk reader.
//!
//! ## On-disk format (a directory, written by `rotordx generate`)
//! ```text
//! features.csv   id,<feature names…>          one row per signal, f64 (NaN = absent feature)
//! labels.csv     id,group,severity,contact,motion_form,kb1_ratio,kb_n_m,delta1_m,
//!                cbl_ns_m,rpm,snr_db,y_only   severity ∈ {tight, slight, moderate, severe}
//! manifest.json  {"feature_set_version": u32, "feature_names": [...], "checksums": {...}}
//! ```
//! Rows of the two CSV files are joined by `id` (any order). The header of `features.csv`
//! must repeat `manifest.feature_names` in order. A `checksums` entry whose key is one of
//! the two CSV file names and whose value is `sha256:<hex>` (or 64 bare hex digits) is
//! verified; other entries are kept but not interpreted. The dataset's
//! `manifest_checksum` is the SHA-256 of the `manifest.json` bytes.

// File and option data reach this module: no panicking shortcuts (RELIABILITY.md).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use super::{sha256_hex, sha256_tagged, ClassifyError};
use crate::dataset::{parse_f64, LabelsError, LabelsTable, Manifest, Severity};
use ndarray::Array2;
use std::collections::BTreeMap;
use std::path::Path;

/// The class names, in label-index order: [`Severity::NAMES`].
pub const SEVERITIES: [&str; 4] = Severity::NAMES;

/// A labelled feature table: one row per signal.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// Signal ids (row order).
    pub ids: Vec<String>,
    /// Features, `n_signals × n_features`; `NaN` marks an absent feature.
    pub features: Array2<f64>,
    /// Ordered feature names (columns of `features`).
    pub feature_names: Vec<String>,
    /// Severity class per row.
    pub labels: Vec<Severity>,
    /// Simulated machine per row; splits never share a group.
    pub groups: Vec<u64>,
    /// Signal-to-noise ratio per row (dB; `inf` = noise-free, `NaN` = unknown).
    pub snr_db: Vec<f64>,
    /// Shaft speed per row (rev/min; `NaN` = unknown).
    pub rpm: Vec<f64>,
    /// Rotor family per row (`labels.csv` column `family`; empty when absent), for
    /// leave-one-family-out evaluation.
    pub families: Vec<String>,
    /// Effective stiffness loss 1 − k_eq/k_b of the loose link per row (`labels.csv`
    /// column `stiffness_loss`; NaN when absent).
    pub stiffness_loss: Vec<f64>,
    /// k_b1/k_b per row (`labels.csv` column `kb1_ratio`; NaN when absent): 1 marks a
    /// healthy machine, on which any looseness call is a false alarm.
    pub kb1_ratio: Vec<f64>,
    /// Whether the row carries a drawn confounder (2X force, bow, probe runout or speed
    /// wander: `labels.csv` columns of those names > 0; false when absent).
    pub confounded: Vec<bool>,
    /// Feature-set version from the manifest.
    pub feature_set_version: u32,
    /// SHA-256 of `manifest.json` (`sha256:<hex>`), or a caller-chosen tag in memory.
    pub manifest_checksum: String,
}

fn ds_err(path: &str, message: impl Into<String>) -> ClassifyError {
    ClassifyError::Dataset {
        path: path.to_string(),
        message: message.into(),
        cause: None,
    }
}

impl Dataset {
    /// A dataset from arrays (for tests and the generator pipeline). Ids default to
    /// `s0, s1, …`, SNR to `inf`, speed to `NaN`, the feature-set version to 0 and the
    /// manifest checksum to `memory`; override them with the `with_*` methods.
    ///
    /// Fails when the sizes disagree.
    pub fn new(
        features: Array2<f64>,
        feature_names: Vec<String>,
        labels: Vec<Severity>,
        groups: Vec<u64>,
    ) -> Result<Self, ClassifyError> {
        let n = features.nrows();
        let m = "<memory>";
        if features.ncols() != feature_names.len() {
            return Err(ds_err(
                m,
                format!(
                    "{} feature columns but {} feature names",
                    features.ncols(),
                    feature_names.len()
                ),
            ));
        }
        if let Some(d) = first_duplicate(&feature_names) {
            return Err(ds_err(m, format!("feature name `{d}` appears twice")));
        }
        if labels.len() != n || groups.len() != n {
            return Err(ds_err(
                m,
                format!(
                    "{n} rows but {} labels and {} groups",
                    labels.len(),
                    groups.len()
                ),
            ));
        }
        if let Some(i) = features.iter().position(|v| v.is_infinite()) {
            return Err(ds_err(
                m,
                format!(
                    "feature `{}` of row {} is infinite",
                    feature_names
                        .get(i % feature_names.len().max(1))
                        .map_or("?", String::as_str),
                    i / feature_names.len().max(1)
                ),
            ));
        }
        Ok(Dataset {
            ids: (0..n).map(|i| format!("s{i}")).collect(),
            features,
            feature_names,
            labels,
            groups,
            snr_db: vec![f64::INFINITY; n],
            rpm: vec![f64::NAN; n],
            families: vec![String::new(); n],
            stiffness_loss: vec![f64::NAN; n],
            kb1_ratio: vec![f64::NAN; n],
            confounded: vec![false; n],
            feature_set_version: 0,
            manifest_checksum: "memory".into(),
        })
    }

    /// Set the per-row rotor family. Fails on a length mismatch.
    pub fn with_families(mut self, families: Vec<String>) -> Result<Self, ClassifyError> {
        self.check_len("families", families.len())?;
        self.families = families;
        Ok(self)
    }

    /// The distinct families, sorted (empty names skipped).
    pub fn family_names(&self) -> Vec<String> {
        self.families
            .iter()
            .filter(|f| !f.is_empty())
            .cloned()
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect()
    }

    /// Set the per-row SNR (dB). Fails on a length mismatch.
    pub fn with_snr_db(mut self, snr_db: Vec<f64>) -> Result<Self, ClassifyError> {
        self.check_len("snr_db", snr_db.len())?;
        self.snr_db = snr_db;
        Ok(self)
    }

    /// Set the per-row speed (rev/min). Fails on a length mismatch.
    pub fn with_rpm(mut self, rpm: Vec<f64>) -> Result<Self, ClassifyError> {
        self.check_len("rpm", rpm.len())?;
        self.rpm = rpm;
        Ok(self)
    }

    /// Set the signal ids. Fails on a length mismatch.
    pub fn with_ids(mut self, ids: Vec<String>) -> Result<Self, ClassifyError> {
        self.check_len("ids", ids.len())?;
        self.ids = ids;
        Ok(self)
    }

    /// Set the feature-set version and the manifest checksum.
    pub fn with_provenance(mut self, feature_set_version: u32, manifest_checksum: String) -> Self {
        self.feature_set_version = feature_set_version;
        self.manifest_checksum = manifest_checksum;
        self
    }

    fn check_len(&self, what: &str, len: usize) -> Result<(), ClassifyError> {
        if len != self.len() {
            return Err(ds_err(
                "<memory>",
                format!("{what} has {len} entries for {} rows", self.len()),
            ));
        }
        Ok(())
    }

    /// Number of signals.
    pub fn len(&self) -> usize {
        self.features.nrows()
    }

    /// Whether there are no signals.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of classes (the four severities).
    pub fn n_classes(&self) -> usize {
        Severity::ALL.len()
    }

    /// The class names in label-index order ([`SEVERITIES`]), as a classifier stores them.
    pub fn label_names(&self) -> Vec<String> {
        SEVERITIES.iter().map(|s| s.to_string()).collect()
    }

    /// The column of feature `f`, `None` when the table does not hold it.
    pub fn feature_column(&self, f: crate::features::Feature) -> Option<usize> {
        self.feature_names.iter().position(|n| n == f.name())
    }

    /// The label index ([`Severity::index`]) per row, as the learners take them.
    pub fn label_indices(&self) -> Vec<usize> {
        self.labels.iter().map(|s| s.index()).collect()
    }

    /// The rows `idx` as a new dataset (same names and provenance).
    ///
    /// # Panics
    /// If an index is out of range: a programmer error, since the indices come from the
    /// splitters over this dataset, never from a file.
    #[allow(clippy::indexing_slicing)]
    pub fn subset(&self, idx: &[usize]) -> Dataset {
        let features = self.features.select(ndarray::Axis(0), idx);
        let pick = |v: &Vec<f64>| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        Dataset {
            ids: idx.iter().map(|&i| self.ids[i].clone()).collect(),
            features,
            feature_names: self.feature_names.clone(),
            labels: idx.iter().map(|&i| self.labels[i]).collect(),
            groups: idx.iter().map(|&i| self.groups[i]).collect(),
            snr_db: pick(&self.snr_db),
            rpm: pick(&self.rpm),
            families: idx.iter().map(|&i| self.families[i].clone()).collect(),
            stiffness_loss: pick(&self.stiffness_loss),
            kb1_ratio: pick(&self.kb1_ratio),
            confounded: idx.iter().map(|&i| self.confounded[i]).collect(),
            feature_set_version: self.feature_set_version,
            manifest_checksum: self.manifest_checksum.clone(),
        }
    }

    /// The records with SNR ≥ `min_db` (dB); records without an SNR (noise-free) are kept.
    /// Errors when no record is left.
    pub fn with_min_snr_db(&self, min_db: f64) -> Result<Dataset, ClassifyError> {
        if !min_db.is_finite() {
            return Err(ClassifyError::Params(format!(
                "the minimum SNR must be a finite number of dB, got {min_db}"
            )));
        }
        // A noise-free record has SNR = ∞ and passes; an unknown SNR (NaN) is kept too.
        let idx: Vec<usize> = (0..self.len())
            .filter(|&i| {
                self.snr_db
                    .get(i)
                    .is_none_or(|s| s.is_nan() || *s >= min_db)
            })
            .collect();
        if idx.is_empty() {
            return Err(ClassifyError::Params(format!(
                "no record has SNR ≥ {min_db} dB"
            )));
        }
        Ok(self.subset(&idx))
    }

    /// The same rows with only the named feature columns, in the given order (how a
    /// model trained on a subset is evaluated on a dataset holding every feature).
    pub fn select_features(&self, names: &[String]) -> Result<Dataset, ClassifyError> {
        let mut cols = Vec::with_capacity(names.len());
        for n in names {
            let c = self
                .feature_names
                .iter()
                .position(|f| f == n)
                .ok_or_else(|| {
                    ds_err(
                        "<memory>",
                        format!(
                            "no feature `{n}` in the dataset (feature set {})",
                            self.feature_set_version
                        ),
                    )
                })?;
            cols.push(c);
        }
        let mut d = self.clone();
        d.features = self.features.select(ndarray::Axis(1), &cols);
        d.feature_names = names.to_vec();
        Ok(d)
    }

    /// Read a dataset directory (format in the module docs). Errors name the file and, for
    /// CSV content, the line and column.
    pub fn load(dir: &Path) -> Result<Dataset, ClassifyError> {
        let dir_s = dir.display().to_string();
        let read = |name: &str| {
            let p = dir.join(name);
            std::fs::read(&p).map_err(|source| ClassifyError::Read {
                path: p.display().to_string(),
                source,
            })
        };
        let manifest_path = dir.join("manifest.json").display().to_string();
        let manifest_bytes = read("manifest.json")?;
        let manifest: Manifest =
            serde_json::from_slice(&manifest_bytes).map_err(|e| ClassifyError::Parse {
                path: manifest_path.clone(),
                line: e.line() as u64,
                column: e.column() as u64,
                message: String::new(),
                cause: Some(Box::new(e)),
            })?;
        if let Some(d) = first_duplicate(&manifest.feature_names) {
            return Err(ds_err(
                &manifest_path,
                format!("feature name `{d}` appears twice in feature_names"),
            ));
        }
        let features_bytes = read("features.csv")?;
        let labels_bytes = read("labels.csv")?;
        for (name, bytes) in [
            ("features.csv", &features_bytes),
            ("labels.csv", &labels_bytes),
        ] {
            verify_checksum(&manifest, name, bytes, &manifest_path)?;
        }
        let fpath = dir.join("features.csv").display().to_string();
        let lpath = dir.join("labels.csv").display().to_string();
        let (ids, rows) = parse_features(&features_bytes, &fpath, &manifest.feature_names)?;
        let labels = LabelsTable::parse(&labels_bytes, &lpath)?.rows;

        let n = ids.len();
        let m = manifest.feature_names.len();
        let mut out_labels = Vec::with_capacity(n);
        let mut groups = Vec::with_capacity(n);
        let mut snr = Vec::with_capacity(n);
        let mut rpm = Vec::with_capacity(n);
        let mut families = Vec::with_capacity(n);
        let mut stiffness_loss = Vec::with_capacity(n);
        let mut kb1_ratio = Vec::with_capacity(n);
        let mut confounded = Vec::with_capacity(n);
        for (id, line) in &ids {
            let Some(l) = labels.get(id) else {
                return Err(ClassifyError::Parse {
                    path: fpath.clone(),
                    line: *line,
                    column: 1,
                    message: format!("signal `{id}` has no row in labels.csv"),
                    cause: None,
                });
            };
            out_labels.push(l.severity);
            groups.push(l.group);
            snr.push(l.snr_db);
            rpm.push(l.rpm);
            families.push(l.family.clone());
            stiffness_loss.push(l.stiffness_loss);
            kb1_ratio.push(l.kb1_ratio);
            confounded.push(l.confounded);
        }
        if labels.len() != n {
            let known: std::collections::BTreeSet<&str> =
                ids.iter().map(|(s, _)| s.as_str()).collect();
            if let Some((id, l)) = labels.iter().find(|(id, _)| !known.contains(id.as_str())) {
                return Err(ClassifyError::Parse {
                    path: lpath,
                    line: l.line,
                    column: 1,
                    message: format!("signal `{id}` has no row in features.csv"),
                    cause: None,
                });
            }
        }
        if n == 0 {
            return Err(ds_err(&dir_s, "features.csv has no rows"));
        }
        let features =
            Array2::from_shape_vec((n, m), rows).map_err(|e| ClassifyError::Dataset {
                path: dir_s.clone(),
                message: "feature table shape".into(),
                cause: Some(Box::new(e)),
            })?;
        Ok(Dataset {
            ids: ids.into_iter().map(|(s, _)| s).collect(),
            features,
            feature_names: manifest.feature_names,
            labels: out_labels,
            groups,
            snr_db: snr,
            rpm,
            families,
            stiffness_loss,
            kb1_ratio,
            confounded,
            feature_set_version: manifest.feature_set_version,
            manifest_checksum: sha256_tagged(&manifest_bytes),
        })
    }
}

fn first_duplicate(names: &[String]) -> Option<&str> {
    let mut seen = std::collections::BTreeSet::new();
    names
        .iter()
        .find(|n| !seen.insert(n.as_str()))
        .map(|s| s.as_str())
}

fn verify_checksum(
    manifest: &Manifest,
    name: &str,
    bytes: &[u8],
    manifest_path: &str,
) -> Result<(), ClassifyError> {
    let Some(expected) = manifest.checksums.get(name) else {
        return Ok(());
    };
    let hex = expected.strip_prefix("sha256:").unwrap_or(expected);
    if hex.len() != 64 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Ok(()); // not a SHA-256 we know how to check
    }
    let actual = sha256_hex(bytes);
    if actual != hex.to_ascii_lowercase() {
        return Err(ds_err(
            manifest_path,
            format!("checksum of {name} is {actual}, manifest says {expected}"),
        ));
    }
    Ok(())
}

fn csv_reader(bytes: &[u8]) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(bytes)
}

fn csv_error(path: &str, e: csv::Error) -> ClassifyError {
    let line = e.position().map(|p| p.line()).unwrap_or(0);
    let column = match e.kind() {
        csv::ErrorKind::UnequalLengths { len, .. } => *len + 1,
        _ => 1,
    };
    ClassifyError::Parse {
        path: path.to_string(),
        line,
        column,
        message: String::new(),
        cause: Some(Box::new(e)),
    }
}

type FeatureRows = (Vec<(String, u64)>, Vec<f64>);

fn parse_features(
    bytes: &[u8],
    path: &str,
    names: &[String],
) -> Result<FeatureRows, ClassifyError> {
    let mut rdr = csv_reader(bytes);
    let header = rdr.headers().map_err(|e| csv_error(path, e))?.clone();
    let perr = |line: u64, column: u64, message: String| ClassifyError::Parse {
        path: path.to_string(),
        line,
        column,
        message,
        cause: None,
    };
    if header.get(0) != Some("id") {
        return Err(perr(1, 1, "first column must be `id`".into()));
    }
    let found: Vec<&str> = header.iter().skip(1).collect();
    if found.len() != names.len() || found.iter().zip(names).any(|(a, b)| *a != b) {
        let col = found
            .iter()
            .zip(names)
            .position(|(a, b)| *a != b)
            .unwrap_or(found.len().min(names.len()));
        return Err(perr(
            1,
            col as u64 + 2,
            format!(
                "header does not match manifest.json feature_names ({} names in the header, {} in the manifest; first difference at column {})",
                found.len(),
                names.len(),
                col + 2
            ),
        ));
    }
    let mut ids = Vec::new();
    let mut seen = BTreeMap::new();
    let mut values = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| csv_error(path, e))?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        let id = rec.get(0).unwrap_or("").to_string();
        if id.is_empty() {
            return Err(perr(line, 1, "empty id".into()));
        }
        if let Some(prev) = seen.insert(id.clone(), line) {
            return Err(perr(
                line,
                1,
                format!("duplicate id `{id}` (first on line {prev})"),
            ));
        }
        for (j, field) in rec.iter().enumerate().skip(1) {
            match parse_f64(field) {
                Some(v) if !v.is_infinite() => values.push(v),
                _ => {
                    return Err(perr(
                        line,
                        j as u64 + 1,
                        format!(
                            "feature `{}` = `{field}` is not a finite number or NaN",
                            names.get(j - 1).map_or("?", String::as_str)
                        ),
                    ))
                }
            }
        }
        ids.push((id, line));
    }
    Ok((ids, values))
}

impl From<LabelsError> for ClassifyError {
    fn from(e: LabelsError) -> Self {
        match e {
            LabelsError::Read { path, source } => ClassifyError::Read { path, source },
            LabelsError::Parse {
                path,
                line,
                column,
                message,
                cause,
            } => ClassifyError::Parse {
                path,
                line,
                column,
                message,
                cause,
            },
            LabelsError::Missing { path, id } => ClassifyError::Dataset {
                path,
                message: format!("signal `{id}` has no row"),
                cause: None,
            },
        }
    }
}
