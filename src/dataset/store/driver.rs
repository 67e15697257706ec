//! The parallel, resumable generation driver: its options and summary, the thread pool,
//! [`generate`] (or one shard of it) and the merge of shards into one dataset.

use super::*;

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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A signal count outside 1..=10⁷ (what `--count` sets) is refused by the spec's
    /// `validate`, the only way to the [`ValidGenerationSpec`] that `generate` takes.
    #[test]
    fn validate_refuses_a_bad_signal_count() {
        let text = include_str!("../../../datasets/specs/tiny.toml");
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
