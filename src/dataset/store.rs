//! Files of a dataset: signals (.npy / .csv), per-signal records, the assembled CSVs, the
//! manifest; the parallel resumable driver, shard merge, verify and info.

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

/// Options of a generation run.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerateOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Signal storage.
    pub signals: SignalFormat,
    /// Shard `(i, n)`: produce the indices j with j mod n = i; `(0, 1)` = everything.
    pub shard: (usize, usize),
    /// Worker threads (None = rayon's default).
    pub threads: Option<usize>,
    /// Directory of the spec file (relative rotor paths).
    pub spec_dir: PathBuf,
    /// The spec text as read (kept for provenance in `spec.source.toml`).
    pub spec_text: String,
}

/// What a run did.
#[derive(Debug, Clone, Default, Serialize)]
pub struct GenerateSummary {
    /// Signals in the shard.
    pub planned: usize,
    /// Already present and verified.
    pub reused: usize,
    /// Generated now.
    pub generated: usize,
    /// Whether the dataset was finalised (CSVs + manifest).
    pub finalized: bool,
    /// Wall time (s).
    pub wall_s: f64,
    /// Time split (s, summed over threads): simulation+measurement+features per signal.
    pub signal_s: f64,
    /// Of `signal_s`: model build, modal map, settle and record.
    pub simulate_s: f64,
    /// Of `simulate_s`: model build, assembly and the solver's setup (decomposition).
    pub setup_s: f64,
    /// Of `simulate_s`: the time loop.
    pub integrate_s: f64,
    /// Of `signal_s`: measurement chain and feature extraction.
    pub measure_features_s: f64,
    /// Of `signal_s`: encoding, checksums and the atomic writes.
    pub write_s: f64,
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
pub fn parse_npy(bytes: &[u8]) -> Result<Vec<Vec<f64>>, super::NpyError> {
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
        .map_err(|e| super::NpyError {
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
fn csv_bytes(channels: &[Vec<f64>], fs: f64, keyphasor: bool) -> Vec<u8> {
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

fn io_err(path: &Path, e: std::io::Error) -> DatasetError {
    DatasetError::io(path, e)
}

fn signal_name(id: usize, f: SignalFormat) -> Option<String> {
    match f {
        SignalFormat::Npy => Some(format!("signals/{id:06}.npy")),
        SignalFormat::Csv => Some(format!("signals/{id:06}.csv")),
        SignalFormat::None => None,
    }
}

fn record_path(dir: &Path, id: usize) -> PathBuf {
    dir.join(format!("records/{id:06}.json"))
}

/// A trusted record: it parses and its signal file (if any) matches its checksum.
fn read_trusted(dir: &Path, id: usize, f: SignalFormat) -> Option<SignalRecord> {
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

/// Check a thread count: `None` (all cores) or 1..=1024.
pub(crate) fn check_threads(threads: Option<usize>) -> Result<(), DatasetError> {
    match threads {
        Some(t) if t == 0 || t > 1024 => Err(DatasetError::Param(crate::error::ParamError::new(
            "threads",
            "the thread count",
            format!("must be in 1..=1024, got {t}"),
        ))),
        _ => Ok(()),
    }
}

/// Run `work` on a pool of `threads` workers (`None`: rayon's global pool, all cores).
pub(crate) fn on_threads<T: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> Result<T, DatasetError> + Send,
) -> Result<T, DatasetError> {
    match threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(DatasetError::Threads)?
            .install(work),
        None => work(),
    }
}

/// Generate (or resume) a dataset or one shard of it; `progress(done, total)`.
pub fn generate(
    spec: &ValidGenerationSpec,
    opts: &GenerateOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<GenerateSummary, DatasetError> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let (si, sn) = opts.shard;
    if sn == 0 || si >= sn {
        return Err(DatasetError::Param(crate::error::ParamError::new(
            "shard",
            "the shard",
            format!("must be i/N with 0 ≤ i < N, got {si}/{sn}"),
        )));
    }
    check_threads(opts.threads)?;
    let start = std::time::Instant::now();
    let dir = &opts.out;
    for sub in ["records", "signals"] {
        std::fs::create_dir_all(dir.join(sub)).map_err(|e| io_err(&dir.join(sub), e))?;
    }
    // The effective spec (after CLI overrides) must agree with an existing dataset's.
    let spec_path = dir.join("spec.toml");
    let effective = toml::to_string(spec).map_err(|e| DatasetError::format(&spec_path, e))?;
    match std::fs::read_to_string(&spec_path) {
        Ok(existing) if existing != effective => {
            return Err(DatasetError::Invalid(format!(
                "{} holds a different spec; use a new output directory",
                spec_path.display()
            )))
        }
        Ok(_) => {}
        Err(_) => write_atomic(&spec_path, effective.as_bytes())?,
    }
    write_atomic(
        &dir.join("signals_format.txt"),
        format!("{:?}\n", opts.signals).to_lowercase().as_bytes(),
    )?;
    let fams = families(spec, &opts.spec_dir)?;
    let ids: Vec<usize> = (0..spec.signals).filter(|i| i % sn == si).collect();
    let todo: Vec<usize> = ids
        .iter()
        .copied()
        .filter(|&i| read_trusted(dir, i, opts.signals).is_none())
        .collect();
    let done = AtomicUsize::new(ids.len() - todo.len());
    progress(done.load(Ordering::Relaxed), ids.len());
    let work = || -> Result<[f64; 6], DatasetError> {
        todo.par_iter()
            .map(|&id| {
                let t = std::time::Instant::now();
                // A fresh extractor per signal: features must not depend on which signals a
                // thread processed before (byte-identical output for any thread count).
                let mut ex = dataset_extractor()?;
                let (mut rec, channels, times) = generate_one_timed(spec, &fams, id, &mut ex)?;
                let t_write = std::time::Instant::now();
                if let Some(name) = signal_name(id, opts.signals) {
                    let bytes = match opts.signals {
                        SignalFormat::Npy => npy_bytes(&channels),
                        _ => csv_bytes(
                            &channels,
                            rec.fs_hz,
                            rec.plan.confounders.as_ref().is_some_and(|c| c.keyphasor),
                        ),
                    };
                    rec.signal_sha256 = sha256_hex(&bytes);
                    write_atomic(&dir.join(name), &bytes)?;
                }
                let json = serde_json::to_vec(&rec)
                    .map_err(|e| DatasetError::json(&record_path(dir, id), e))?;
                write_atomic(&record_path(dir, id), &json)?;
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, ids.len());
                Ok([
                    t.elapsed().as_secs_f64(),
                    times.simulate_s,
                    times.measure_features_s,
                    t_write.elapsed().as_secs_f64(),
                    times.setup_s,
                    times.integrate_s,
                ])
            })
            .try_reduce(
                || [0.0; 6],
                |mut a, b| {
                    for (x, y) in a.iter_mut().zip(b) {
                        *x += y;
                    }
                    Ok(a)
                },
            )
    };
    let [signal_s, simulate_s, measure_features_s, write_s, setup_s, integrate_s] =
        on_threads(opts.threads, work)?;
    let finalized = if sn == 1 {
        finalize(dir, spec, opts.signals)?;
        true
    } else {
        false
    };
    Ok(GenerateSummary {
        planned: ids.len(),
        reused: ids.len() - todo.len(),
        generated: todo.len(),
        finalized,
        wall_s: start.elapsed().as_secs_f64(),
        signal_s,
        simulate_s,
        setup_s,
        integrate_s,
        measure_features_s,
        write_s,
    })
}

fn fmt_f(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else {
        format!("{v}")
    }
}

/// Write labels.csv, params.csv, features.csv, their columnar forms ([`super::columnar`]:
/// dataset.parquet, and signals.arrow for npy signals) and (last) manifest.json from the
/// records.
pub fn finalize(
    dir: &Path,
    spec: &GenerationSpec,
    signals: SignalFormat,
) -> Result<Manifest, DatasetError> {
    use std::fmt::Write;
    let names: Vec<String> = crate::features::definitions()
        .iter()
        .map(|d| d.name.to_string())
        .collect();
    let mut records = Vec::with_capacity(spec.signals);
    for id in 0..spec.signals {
        let rec = read_trusted(dir, id, signals).ok_or_else(|| {
            DatasetError::Corrupt(format!(
                "signal {id} is missing or fails its checksum in {} (run generate again to complete it)",
                dir.display()
            ))
        })?;
        records.push(rec);
    }
    let machine_cols = MachineColumns::of(spec, &records);
    let confounded = !spec.confounders.is_off();
    let mut labels = super::LABEL_COLUMNS.join(",");
    labels.push('\n');
    let mut params = String::from(
        "id,fs_hz,samples,unbalance_scale,unbalance_phase_rad,gain_y,gain_z,dc_bias_y_um,dc_bias_z_um,runout_um,runout_hz,disc_mass_factor,bearing_k_factor,bearing_c_factor,pedestal_mass_factor,pp_um,max_yb_um",
    );
    if let Some(mc) = &machine_cols {
        params.push_str(&mc.header());
    }
    if confounded {
        params.push(',');
        params.push_str(super::confound::PARAMS_COLUMNS);
    }
    params.push('\n');
    let mut features = String::from("id");
    for n in &names {
        features.push(',');
        features.push_str(n);
    }
    features.push('\n');
    let mut counts: BTreeMap<String, usize> = Severity::ALL
        .iter()
        .map(|s| (s.name().to_string(), 0))
        .collect();
    let mut checksums = BTreeMap::new();
    for (id, rec) in records.iter().enumerate() {
        let p = &rec.plan;
        *counts.entry(p.severity.name().to_string()).or_default() += 1;
        let _ = writeln!(
            labels,
            "{id},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            p.group,
            p.severity.name(),
            rec.contact,
            rec.motion_form,
            fmt_f(p.kb1_ratio),
            fmt_f(p.kb_n_m),
            fmt_f(p.delta1_m),
            fmt_f(p.cbl_ns_m),
            fmt_f(p.rpm),
            fmt_f(p.snr_db),
            p.y_only,
            family_label(spec, p),
            super::confound::labels_row(&rec.physics, p.confounders.as_ref(), fmt_f)
        );
        let _ = write!(
            params,
            "{id},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            fmt_f(rec.fs_hz),
            rec.samples,
            fmt_f(p.unbalance_scale),
            fmt_f(p.unbalance_phase_rad),
            fmt_f(p.gain[0]),
            fmt_f(p.gain[1]),
            fmt_f(p.dc_bias_m[0] * 1e6),
            fmt_f(p.dc_bias_m[1] * 1e6),
            fmt_f(p.runout[0] * 1e6),
            fmt_f(p.runout[1]),
            fmt_f(p.variation[0]),
            fmt_f(p.variation[1]),
            fmt_f(p.variation[2]),
            fmt_f(p.variation[3]),
            fmt_f(rec.pp_um),
            fmt_f(rec.max_yb_um)
        );
        if let Some(mc) = &machine_cols {
            params.push_str(&mc.row(p));
        }
        if confounded {
            params.push(',');
            match &p.confounders {
                Some(c) => params.push_str(&super::confound::params_row(c, fmt_f)),
                None => params.push_str(
                    &vec!["NaN"; super::confound::PARAMS_COLUMNS.split(',').count()].join(","),
                ),
            }
        }
        params.push('\n');
        let _ = write!(features, "{id}");
        for v in &rec.features {
            features.push(',');
            features.push_str(&fmt_f(*v));
        }
        features.push('\n');
        if let Some(name) = signal_name(id, signals) {
            checksums.insert(name, rec.signal_sha256.clone());
        }
        let rp = format!("records/{id:06}.json");
        let bytes = std::fs::read(dir.join(&rp)).map_err(|e| io_err(&dir.join(&rp), e))?;
        checksums.insert(rp, sha256_hex(&bytes));
    }
    for (name, text) in [
        ("labels.csv", &labels),
        ("params.csv", &params),
        ("features.csv", &features),
    ] {
        write_atomic(&dir.join(name), text.as_bytes())?;
        checksums.insert(name.to_string(), sha256_hex(text.as_bytes()));
    }
    // The same table for ML pipelines, and the signals in one columnar file.
    let table = super::columnar::write_table(dir, &labels, &params, &features)?;
    checksums.insert(super::DATASET_PARQUET.to_string(), table);
    if signals == SignalFormat::Npy {
        let sum = super::columnar::write_signals(dir, &records)?;
        checksums.insert(super::SIGNALS_ARROW.to_string(), sum);
    }
    let spec_bytes =
        std::fs::read(dir.join("spec.toml")).map_err(|e| io_err(&dir.join("spec.toml"), e))?;
    checksums.insert("spec.toml".into(), sha256_hex(&spec_bytes));
    let manifest = Manifest {
        name: spec.name.clone(),
        spec: Some(spec.clone()),
        seed: spec.seed,
        rotordx_version: env!("CARGO_PKG_VERSION").to_string(),
        feature_set_version: crate::features::FEATURE_SET_VERSION,
        feature_names: names,
        signals_format: Some(signals),
        counts,
        checksums,
    };
    let json = serde_json::to_string_pretty(&manifest)
        .map_err(|e| DatasetError::json(&dir.join("manifest.json"), e))?;
    write_atomic(&dir.join("manifest.json"), json.as_bytes())?;
    Ok(manifest)
}

/// The machine columns of `params.csv`, present when the spec draws machines per item or
/// from several families (or moves the unbalance): one column per item up to the largest
/// count over the dataset's families; a family with fewer items leaves the cell empty.
struct MachineColumns {
    discs: usize,
    segments: usize,
    bearings: usize,
    pedestals: usize,
    unbalance_node: bool,
}

impl MachineColumns {
    fn of(spec: &GenerationSpec, records: &[SignalRecord]) -> Option<Self> {
        let unbalance_node = spec.operation.unbalance_location == UnbalanceLocation::Disc;
        let machines: Vec<_> = records
            .iter()
            .filter_map(|r| r.plan.machine.as_ref())
            .collect();
        if machines.is_empty() && !unbalance_node {
            return None;
        }
        let max = |f: &dyn Fn(&super::MachineDraw) -> usize| {
            machines.iter().map(|m| f(m)).max().unwrap_or(0)
        };
        Some(Self {
            discs: max(&|m| m.disc_mass_kg.len()),
            segments: max(&|m| m.shaft_diameter_factor.len()),
            bearings: max(&|m| m.bearing_k_n_m.len()),
            pedestals: max(&|m| m.pedestal_mass_kg.len()),
            unbalance_node,
        })
    }

    fn header(&self) -> String {
        let mut h = String::new();
        if self.unbalance_node {
            h.push_str(",unbalance_node");
        }
        h.push_str(",gravity_m_s2");
        for i in 1..=self.discs {
            h.push_str(&format!(
                ",disc{i}_mass_kg,disc{i}_ip_kg_m2,disc{i}_id_kg_m2"
            ));
        }
        for i in 1..=self.segments {
            h.push_str(&format!(",shaft{i}_diameter_factor"));
        }
        for i in 1..=self.bearings {
            h.push_str(&format!(
                ",bearing{i}_kyy_n_m,bearing{i}_kzz_n_m,bearing{i}_cyy_ns_m,bearing{i}_czz_ns_m"
            ));
        }
        for i in 1..=self.pedestals {
            h.push_str(&format!(
                ",pedestal{i}_mass_kg,pedestal{i}_ky_n_m,pedestal{i}_kz_n_m"
            ));
        }
        h
    }

    fn row(&self, p: &super::SignalPlan) -> String {
        fn cells(out: &mut String, n: usize, v: &[f64], width: usize) {
            for i in 0..n * width {
                out.push(',');
                if let Some(x) = v.get(i) {
                    out.push_str(&fmt_f(*x));
                }
            }
        }
        let mut s = String::new();
        if self.unbalance_node {
            s.push(',');
            if let Some(n) = p.unbalance_node {
                s.push_str(&n.to_string());
            }
        }
        let Some(m) = &p.machine else {
            // Unbalance moved but no machine draw: the machine columns stay empty.
            let width = 1 + 3 * self.discs + self.segments + 4 * self.bearings + 3 * self.pedestals;
            s.push_str(&",".repeat(width));
            return s;
        };
        s.push(',');
        s.push_str(&fmt_f(m.gravity_m_s2));
        let discs: Vec<f64> = (0..m.disc_mass_kg.len())
            .flat_map(|i| {
                [&m.disc_mass_kg, &m.disc_ip_kg_m2, &m.disc_id_kg_m2]
                    .map(|v| v.get(i).copied().unwrap_or(f64::NAN))
            })
            .collect();
        cells(&mut s, self.discs, &discs, 3);
        cells(&mut s, self.segments, &m.shaft_diameter_factor, 1);
        let bearings: Vec<f64> = m
            .bearing_k_n_m
            .iter()
            .zip(&m.bearing_c_ns_m)
            .flat_map(|(k, c)| [k[0], k[1], c[0], c[1]])
            .collect();
        cells(&mut s, self.bearings, &bearings, 4);
        let pedestals: Vec<f64> = m
            .pedestal_mass_kg
            .iter()
            .zip(&m.foundation_k_n_m)
            .flat_map(|(mass, k)| [*mass, k[0], k[1]])
            .collect();
        cells(&mut s, self.pedestals, &pedestals, 3);
        s
    }
}

/// Verify every checksum of the manifest; returns the number of files checked.
pub fn verify(dir: &Path) -> Result<usize, DatasetError> {
    let m = read_manifest(dir)?;
    for (name, sum) in &m.checksums {
        let p = dir.join(name);
        let bytes = std::fs::read(&p).map_err(|e| io_err(&p, e))?;
        if &sha256_hex(&bytes) != sum {
            return Err(DatasetError::Corrupt(format!(
                "{}: checksum mismatch",
                p.display()
            )));
        }
    }
    Ok(m.checksums.len())
}

/// Merge shard directories into `out` (copying records and signals), then finalise.
/// The result is byte-identical to a single unsharded run.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<Manifest, DatasetError> {
    let first = shards
        .first()
        .ok_or_else(|| DatasetError::Invalid("merge needs at least one shard directory".into()))?;
    let spec_text = std::fs::read_to_string(first.join("spec.toml"))
        .map_err(|e| io_err(&first.join("spec.toml"), e))?;
    let spec =
        GenerationSpec::from_toml_str(&spec_text, &first.join("spec.toml").display().to_string())?;
    let fmt_text = std::fs::read_to_string(first.join("signals_format.txt"))
        .map_err(|e| io_err(&first.join("signals_format.txt"), e))?;
    let signals: SignalFormat =
        fmt_text
            .trim()
            .parse()
            .map_err(|e: crate::error::UnknownName| {
                DatasetError::format(&first.join("signals_format.txt"), e)
            })?;
    for sub in ["records", "signals"] {
        std::fs::create_dir_all(out.join(sub)).map_err(|e| io_err(&out.join(sub), e))?;
    }
    for s in shards {
        let t = std::fs::read_to_string(s.join("spec.toml"))
            .map_err(|e| io_err(&s.join("spec.toml"), e))?;
        if t != spec_text {
            return Err(DatasetError::Invalid(format!(
                "{} was generated from a different spec",
                s.display()
            )));
        }
    }
    write_atomic(&out.join("spec.toml"), spec_text.as_bytes())?;
    write_atomic(&out.join("signals_format.txt"), fmt_text.as_bytes())?;
    for id in 0..spec.signals {
        if read_trusted(out, id, signals).is_some() {
            continue;
        }
        let src = shards
            .iter()
            .find(|s| read_trusted(s, id, signals).is_some())
            .ok_or_else(|| {
                DatasetError::Corrupt(format!(
                    "signal {id} is in none of the shards (or fails its checksum)"
                ))
            })?;
        let mut files = vec![format!("records/{id:06}.json")];
        files.extend(signal_name(id, signals));
        // Signal first, record last: a record is only trusted once its signal is in place.
        for f in files.iter().rev() {
            let bytes = std::fs::read(src.join(f)).map_err(|e| io_err(&src.join(f), e))?;
            write_atomic(&out.join(f), &bytes)?;
        }
    }
    finalize(out, &spec, signals)
}

/// Summary of a dataset for `rotordx dataset info`.
#[derive(Debug, Clone, Serialize)]
pub struct DatasetInfo {
    /// Name.
    pub name: String,
    /// Signals.
    pub signals: usize,
    /// Per severity.
    pub counts: BTreeMap<String, usize>,
    /// Per motion form.
    pub motion_forms: BTreeMap<String, usize>,
    /// Signals with contact.
    pub contact: usize,
    /// Signals per rotor family.
    pub families: BTreeMap<String, usize>,
    /// Ranges of the parameters: name → (min, max).
    pub ranges: BTreeMap<String, (f64, f64)>,
}

/// Counts and ranges from the records.
pub fn info(dir: &Path) -> Result<DatasetInfo, DatasetError> {
    let m = read_manifest(dir)?;
    let (spec, signals_format) = m.generation(dir)?;
    let mut motion_forms = BTreeMap::new();
    let mut families = BTreeMap::new();
    let mut ranges: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    let mut contact = 0;
    for id in 0..spec.signals {
        let rec = read_trusted(dir, id, signals_format)
            .ok_or_else(|| DatasetError::Corrupt(format!("signal {id} missing or corrupt")))?;
        *motion_forms.entry(rec.motion_form.clone()).or_insert(0) += 1;
        *families.entry(family_label(spec, &rec.plan)).or_insert(0) += 1;
        contact += rec.contact as usize;
        let p = &rec.plan;
        for (k, v) in [
            ("kb1_ratio", p.kb1_ratio),
            ("kb_n_m", p.kb_n_m),
            ("delta1_m", p.delta1_m),
            ("cbl_ns_m", p.cbl_ns_m),
            ("rpm", p.rpm),
            ("snr_db", p.snr_db),
            ("pp_um", rec.pp_um),
            ("soft_fraction", rec.physics.soft_fraction),
            ("kb_eq_ratio", rec.physics.kb_eq_ratio),
        ] {
            let e = ranges
                .entry(k.to_string())
                .or_insert((f64::INFINITY, f64::NEG_INFINITY));
            e.0 = e.0.min(v);
            e.1 = e.1.max(v);
        }
    }
    Ok(DatasetInfo {
        signals: spec.signals,
        name: m.name,
        counts: m.counts,
        motion_forms,
        contact,
        families,
        ranges,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A signal count outside 1..=10⁷ (what `--count` sets) is refused by the spec's
    /// `validate`, the only way to the [`ValidGenerationSpec`] that `generate` takes.
    #[test]
    fn validate_refuses_a_bad_signal_count() {
        let text = include_str!("../../datasets/specs/tiny.toml");
        let spec = GenerationSpec::from_toml_str(text, "tiny.toml")
            .unwrap()
            .into_inner();
        for bad in [0, 10_000_001] {
            let e = GenerationSpec {
                signals: bad,
                ..spec.clone()
            }
            .validate()
            .unwrap_err();
            assert!(e.0.starts_with("signals must be in 1..=10000000"), "{e}");
            assert!(e.0.contains(&format!("got {bad}")), "{e}");
        }
        for good in [1, 10_000_000] {
            let s = GenerationSpec {
                signals: good,
                ..spec.clone()
            };
            assert!(s.validate().is_ok(), "{good}");
        }
    }
}
