//! Files of a dataset: signals (.npy / .csv), per-signal records, the assembled CSVs, the
//! manifest; the parallel resumable driver, shard merge, verify and info.
//!
//! This file is the front page; the concepts are `files` (one signal's files and
//! checksums), `driver` (generate, shards, merge), `finalize` (the assembled tables and
//! manifest) and `inspect` (verify, info).

// File and option data reach this module: no panicking shortcuts (RELIABILITY.md).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use super::{
    dataset_extractor, families, family_label, generate_one_timed, read_manifest, DatasetError,
    GenerationSpec, Manifest, Severity, SignalRecord, UnbalanceLocation, ValidGenerationSpec,
};
use crate::io::write_atomic;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod driver;
mod files;
mod finalize;
mod inspect;

pub(crate) use driver::{check_threads, on_threads};
pub use driver::{generate, merge, GenerateOptions, GenerateSummary};
use files::{csv_bytes, io_err, read_trusted, record_path, signal_name};
pub use files::{
    npy_bytes, parse_npy, read_journal_channels, read_records, sha256_hex, SignalFormat,
};
pub use finalize::finalize;
pub use inspect::{info, verify, DatasetInfo};
