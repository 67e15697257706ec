//! The columnar files of a dataset, for ML pipelines (pandas, polars, pyarrow, Hugging Face
//! `datasets`), written by [`super::finalize`] beside the CSV/NPY layout:
//!
//! ```text
//! dataset.parquet  one row per signal, in id order: the labels.csv columns, then params.csv's,
//!                  then features.csv's (id once); Snappy-compressed
//! signals.arrow    (npy signals) Arrow IPC file, one row per signal in id order: id, fs_hz,
//!                  y_m, z_m, keyphasor_v (list<float64>; z_m null for a y-only signal,
//!                  keyphasor_v null without a keyphasor trace); read it memory-mapped
//! ```
//!
//! `dataset.parquet` holds exactly the values of the CSVs: each cell is parsed back from the
//! CSV text, whose numbers are Rust's shortest round-trip form, so every float is
//! bit-identical. Types: `id`, `group`, `samples`, `unbalance_node` int64; `contact`,
//! `y_only`, `keyphasor` bool; `severity`, `motion_form`, `family` string; every other
//! column float64. An empty or `NaN` cell (an absent feature, a machine item a family
//! lacks) is null. A params or features column whose name an earlier table already has
//! takes the prefix `params_` or `features_` (the confounder summaries `misalignment_2x`,
//! `bow_um`, `speed_wander` are in both labels.csv and params.csv; labels.csv writes 0 where
//! params.csv writes NaN for a signal without confounders). The schema's metadata lists the
//! columns of each table (`rotordx.labels`, `rotordx.params`, `rotordx.features`, JSON).
//!
//! Why Arrow IPC for the signals and not a Parquet list column (measured on a 2,000-signal
//! dataset, python/README.md "Measured"): the same size (147 MB: noisy float64 samples do
//! not compress), but pyarrow reads the IPC file memory-mapped, without a copy, in 6 ms
//! against 1.4 s for the Parquet file, and pandas in 0.8 s against 1.5 s.

use super::{DatasetError, SignalRecord};
use arrow_array::builder::{
    BooleanBuilder, Float64Builder, Int64Builder, ListBuilder, StringBuilder,
};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use sha2::{Digest, Sha256};
use std::collections::{HashMap, HashSet};
use std::io::Write;
use std::path::Path;
use std::sync::Arc;

/// File name of the table of labels, parameters and features.
pub const DATASET_PARQUET: &str = "dataset.parquet";
/// File name of the signals (Arrow IPC file).
pub const SIGNALS_ARROW: &str = "signals.arrow";

/// Columns stored as int64.
const INT_COLUMNS: [&str; 4] = ["id", "group", "samples", "unbalance_node"];
/// Columns stored as bool.
const BOOL_COLUMNS: [&str; 3] = ["contact", "y_only", "keyphasor"];
/// Columns stored as strings.
const STRING_COLUMNS: [&str; 3] = ["severity", "motion_form", "family"];

fn corrupt(what: String) -> DatasetError {
    DatasetError::Corrupt(what)
}

/// A file written through a temporary sibling and renamed when complete, hashing what it
/// writes (the manifest's SHA-256).
struct AtomicFile {
    path: std::path::PathBuf,
    tmp: std::path::PathBuf,
    file: std::io::BufWriter<std::fs::File>,
    hash: Sha256,
}

impl AtomicFile {
    fn create(path: &Path) -> Result<Self, DatasetError> {
        let tmp = crate::io::temp_sibling(path);
        let file = std::fs::File::create(&tmp).map_err(|e| io_err(&tmp, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            tmp,
            file: std::io::BufWriter::new(file),
            hash: Sha256::new(),
        })
    }

    /// Flush, sync, rename into place; the hex SHA-256 of the bytes.
    fn commit(self) -> Result<String, DatasetError> {
        let file = self
            .file
            .into_inner()
            .map_err(|e| io_err(&self.tmp, e.into_error()))?;
        file.sync_all().map_err(|e| io_err(&self.tmp, e))?;
        std::fs::rename(&self.tmp, &self.path).map_err(|e| io_err(&self.path, e))?;
        Ok(self
            .hash
            .finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.file.write(buf)?;
        self.hash.update(buf.get(..n).unwrap_or_default());
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

fn io_err(path: &Path, e: std::io::Error) -> DatasetError {
    DatasetError::io(path, e)
}

/// A CSV text as written by [`super::finalize`] (no quoting): header and rows of cells.
fn cells(text: &str) -> (Vec<&str>, Vec<Vec<&str>>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default().split(',').collect();
    let rows = lines.map(|l| l.split(',').collect()).collect();
    (header, rows)
}

/// One typed column built from CSV cells.
fn column(name: &str, values: &[&str]) -> Result<(DataType, ArrayRef), DatasetError> {
    let bad = |v: &str| {
        corrupt(format!(
            "{DATASET_PARQUET}: column `{name}`: cannot read `{v}`"
        ))
    };
    let absent = |v: &str| v.is_empty() || v == "NaN";
    if INT_COLUMNS.contains(&name) {
        let mut b = Int64Builder::with_capacity(values.len());
        for v in values {
            if absent(v) {
                b.append_null();
            } else {
                b.append_value(v.parse().map_err(|_| bad(v))?);
            }
        }
        return Ok((DataType::Int64, Arc::new(b.finish())));
    }
    if BOOL_COLUMNS.contains(&name) {
        let mut b = BooleanBuilder::with_capacity(values.len());
        for v in values {
            match *v {
                "true" => b.append_value(true),
                "false" => b.append_value(false),
                v if absent(v) => b.append_null(),
                v => return Err(bad(v)),
            }
        }
        return Ok((DataType::Boolean, Arc::new(b.finish())));
    }
    if STRING_COLUMNS.contains(&name) {
        let mut b = StringBuilder::new();
        for v in values {
            b.append_value(v);
        }
        return Ok((DataType::Utf8, Arc::new(b.finish())));
    }
    let mut b = Float64Builder::with_capacity(values.len());
    for v in values {
        if absent(v) {
            b.append_null();
        } else {
            b.append_value(v.parse().map_err(|_| bad(v))?);
        }
    }
    Ok((DataType::Float64, Arc::new(b.finish())))
}

/// `dataset.parquet` from the labels, params and features CSV texts (rows in id order,
/// as [`super::finalize`] writes them): written atomically, its SHA-256 returned.
pub fn write_table(
    dir: &Path,
    labels: &str,
    params: &str,
    features: &str,
) -> Result<String, DatasetError> {
    let tables = [
        ("labels", cells(labels)),
        ("params", cells(params)),
        ("features", cells(features)),
    ];
    let n = tables[0].1 .1.len();
    let mut fields = Vec::new();
    let mut arrays = Vec::new();
    let mut taken: HashSet<String> = HashSet::new();
    let mut metadata = HashMap::new();
    for (k, (table, (header, rows))) in tables.iter().enumerate() {
        if rows.len() != n {
            return Err(corrupt(format!(
                "{DATASET_PARQUET}: {table}.csv has {} rows, labels.csv {n}",
                rows.len()
            )));
        }
        let mut names = Vec::new();
        for (j, col) in header.iter().enumerate() {
            // The id is the first column of every table; the rows are in id order in all
            // three, which is checked here rather than assumed.
            let values: Vec<&str> = rows
                .iter()
                .map(|r| r.get(j).copied().unwrap_or(""))
                .collect();
            if j == 0 && k > 0 {
                let ids = &tables[0].1 .1;
                if let Some(i) = (0..n).find(|&i| ids[i].first() != rows[i].first()) {
                    return Err(corrupt(format!(
                        "{DATASET_PARQUET}: row {i} of {table}.csv is not the same signal as in labels.csv"
                    )));
                }
                continue;
            }
            let name = if taken.contains(*col) {
                format!("{table}_{col}")
            } else {
                col.to_string()
            };
            let (ty, array) = column(col, &values)?;
            fields.push(Field::new(&name, ty, true));
            arrays.push(array);
            names.push(name.clone());
            taken.insert(name);
        }
        metadata.insert(
            format!("rotordx.{table}"),
            serde_json::to_string(&names).map_err(|e| DatasetError::Encode(Box::new(e)))?,
        );
    }
    let schema = Arc::new(Schema::new_with_metadata(fields, metadata));
    let batch = RecordBatch::try_new(schema.clone(), arrays)
        .map_err(|e| DatasetError::Encode(Box::new(e)))?;
    let path = dir.join(DATASET_PARQUET);
    let mut file = AtomicFile::create(&path)?;
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .build();
    let mut w = parquet::arrow::ArrowWriter::try_new(&mut file, schema, Some(props))
        .map_err(|e| DatasetError::format(&path, e))?;
    w.write(&batch)
        .map_err(|e| DatasetError::format(&path, e))?;
    w.close().map_err(|e| DatasetError::format(&path, e))?;
    file.commit()
}

/// The Arrow schema of `signals.arrow`.
pub fn signals_schema() -> Arc<Schema> {
    let list = || DataType::List(Arc::new(Field::new("item", DataType::Float64, false)));
    Arc::new(Schema::new(vec![
        Field::new("id", DataType::Int64, false),
        Field::new("fs_hz", DataType::Float64, false),
        Field::new("y_m", list(), false),
        Field::new("z_m", list(), true),
        Field::new("keyphasor_v", list(), true),
    ]))
}

/// The signals of `records` (ids in order) as one batch of [`signals_schema`], read from
/// their `.npy` files in `dir`.
pub fn signals_batch(dir: &Path, records: &[&SignalRecord]) -> Result<RecordBatch, DatasetError> {
    let item = || Field::new("item", DataType::Float64, false);
    let list = || ListBuilder::new(Float64Builder::new()).with_field(item());
    let (mut id, mut fs) = (Int64Builder::new(), Float64Builder::new());
    let (mut y, mut z, mut kp) = (list(), list(), list());
    for rec in records {
        let p = &rec.plan;
        let path = dir.join(format!("signals/{:06}.npy", p.id));
        let bytes = std::fs::read(&path).map_err(|e| io_err(&path, e))?;
        let channels = super::parse_npy(&bytes).map_err(|e| DatasetError::format(&path, e))?;
        let journal = p.journal_channels();
        let keyphasor = p.confounders.as_ref().is_some_and(|c| c.keyphasor);
        if channels.len() != journal + keyphasor as usize {
            return Err(corrupt(format!(
                "{}: {} columns, the record needs {}",
                path.display(),
                channels.len(),
                journal + keyphasor as usize
            )));
        }
        id.append_value(p.id as i64);
        fs.append_value(rec.fs_hz);
        let mut it = channels.into_iter();
        let push = |b: &mut ListBuilder<Float64Builder>, c: Option<Vec<f64>>| match c {
            Some(c) => {
                b.values().append_slice(&c);
                b.append(true);
            }
            None => b.append(false),
        };
        push(&mut y, it.next());
        push(&mut z, if journal > 1 { it.next() } else { None });
        push(&mut kp, if keyphasor { it.next() } else { None });
    }
    RecordBatch::try_new(
        signals_schema(),
        vec![
            Arc::new(id.finish()),
            Arc::new(fs.finish()),
            Arc::new(y.finish()),
            Arc::new(z.finish()),
            Arc::new(kp.finish()),
        ],
    )
    .map_err(|e| DatasetError::Encode(Box::new(e)))
}

/// Signals per record batch of `signals.arrow` (bounded memory while writing).
pub const SIGNALS_BATCH: usize = 64;

/// `signals.arrow` from the `.npy` signals of `records` (in id order), written atomically
/// batch by batch; its SHA-256 returned.
pub fn write_signals(dir: &Path, records: &[SignalRecord]) -> Result<String, DatasetError> {
    let path = dir.join(SIGNALS_ARROW);
    let mut file = AtomicFile::create(&path)?;
    let schema = signals_schema();
    let mut w = arrow_ipc::writer::FileWriter::try_new(&mut file, &schema)
        .map_err(|e| DatasetError::format(&path, e))?;
    let refs: Vec<&SignalRecord> = records.iter().collect();
    for chunk in refs.chunks(SIGNALS_BATCH) {
        let batch = signals_batch(dir, chunk)?;
        w.write(&batch)
            .map_err(|e| DatasetError::format(&path, e))?;
    }
    w.finish().map_err(|e| DatasetError::format(&path, e))?;
    drop(w);
    file.commit()
}
