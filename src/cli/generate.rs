//! `rotordx generate` and `rotordx dataset info|verify|merge`.

use super::{progress_bar, CliError};
use clap::{Args, Subcommand};
use rotordx::dataset::{self, GenerateOptions, SignalFormat};
use std::path::PathBuf;

/// Arguments of `rotordx generate`.
#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// Generation spec (TOML), e.g. datasets/specs/tiny.toml.
    spec: PathBuf,
    /// Output directory (default datasets/<name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Signal storage.
    #[arg(long, value_enum, default_value_t = SignalFormat::Npy)]
    signals: SignalFormat,
    /// Produce shard i of N (`i/N`, 0-based), for cluster job arrays.
    #[arg(long)]
    shard: Option<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Override the number of signals of the spec.
    #[arg(long)]
    count: Option<usize>,
    /// JSON summary.
    #[arg(long)]
    json: bool,
}

fn parse_shard(s: &str) -> Result<(usize, usize), CliError> {
    let bad = || {
        CliError::input(anyhow::anyhow!(
            "--shard must be i/N with 0 ≤ i < N, got `{s}`"
        ))
    };
    let (a, b) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

pub fn run(a: GenerateArgs) -> Result<(), CliError> {
    let (spec, text_used) = dataset::read_spec(&a.spec, a.count).map_err(|e| match e {
        dataset::DatasetError::Count { .. } => {
            CliError::input(anyhow::Error::new(e).context("--count"))
        }
        e => e.into(),
    })?;
    let signals = a.signals;
    let shard = match &a.shard {
        Some(s) => parse_shard(s)?,
        None => (0, 1),
    };
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("datasets").join(&spec.name));
    let opts = GenerateOptions {
        out: out.clone(),
        signals,
        shard,
        threads: a.threads,
        spec_dir: a.spec.parent().map(PathBuf::from).unwrap_or_default(),
        spec_text: text_used,
    };
    let pb = progress_bar(0, "signals");
    let summary = dataset::generate(&spec, &opts, &|d, t| {
        pb.set_length(t as u64);
        pb.set_position(d as u64);
    })?;
    pb.finish_and_clear();
    if a.json {
        super::print(&super::to_json(&summary)?);
    } else {
        super::print(&format!(
            "{}: {} signals in shard {}/{} ({} generated, {} reused) in {:.1} s ({:.1} signals/s); {}",
            out.display(),
            summary.planned,
            shard.0,
            shard.1,
            summary.generated,
            summary.reused,
            summary.wall_s,
            summary.generated as f64 / summary.wall_s.max(1e-9),
            if summary.finalized { "manifest written" } else { "merge shards with `rotordx dataset merge`" }
        ));
        if summary.generated > 0 {
            let per = |s: f64| 1e3 * s / summary.generated as f64;
            super::print(&format!(
                "per signal (CPU ms, summed over threads): simulate {:.1} (setup {:.1}, integration {:.1}), measure + features {:.1}, write {:.1}, total {:.1}",
                per(summary.simulate_s),
                per(summary.setup_s),
                per(summary.integrate_s),
                per(summary.measure_features_s),
                per(summary.write_s),
                per(summary.signal_s)
            ));
        }
    }
    Ok(())
}

/// `rotordx dataset …`.
#[derive(Debug, Args)]
pub struct DatasetArgs {
    #[command(subcommand)]
    what: DatasetCmd,
}

#[derive(Debug, Subcommand)]
enum DatasetCmd {
    /// Counts per label and parameter ranges.
    Info {
        /// Dataset directory.
        dir: PathBuf,
        /// JSON output.
        #[arg(long)]
        json: bool,
    },
    /// Check every file against the manifest's checksums.
    Verify {
        /// Dataset directory.
        dir: PathBuf,
    },
    /// Reference ranges (healthy 5–95 %, overall min/max per feature) for diagnose.
    Ranges {
        /// Dataset directory.
        dir: PathBuf,
        /// Output JSON.
        #[arg(long)]
        out: PathBuf,
    },
    /// Write the shipped example signals (datasets/examples).
    Examples {
        /// Output directory.
        #[arg(long, default_value = "datasets/examples")]
        out: PathBuf,
    },
    /// Recompute every record's features from the stored `.npy` signals (current feature set).
    Refeature {
        /// Dataset directory.
        dir: PathBuf,
        /// Estimate the speed from each signal, as `diagnose` does without `--rpm`.
        #[arg(long)]
        estimate_speed: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Combine shard directories into one dataset (byte-identical to a single run).
    Merge {
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Shard directories.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
}

pub fn run_dataset(a: DatasetArgs) -> Result<(), CliError> {
    match a.what {
        DatasetCmd::Info { dir, json } => {
            let i = dataset::info(&dir)?;
            if json {
                super::print(&super::to_json(&i)?);
            } else {
                let mut s = format!(
                    "{}: {} signals, {} with contact (y_b > δ1)\nseverity:",
                    i.name, i.signals, i.contact
                );
                for (k, v) in &i.counts {
                    s.push_str(&format!(" {k} {v}"));
                }
                s.push_str("\nmotion forms:");
                for (k, v) in &i.motion_forms {
                    s.push_str(&format!(" {k} {v}"));
                }
                s.push('\n');
                for (k, (lo, hi)) in &i.ranges {
                    s.push_str(&format!("  {k:<10} {lo:>12.4e} … {hi:>12.4e}\n"));
                }
                super::print(&s);
            }
        }
        DatasetCmd::Ranges { dir, out } => {
            let r = rotordx::diagnose::ReferenceRanges::from_dataset(&dir)?;
            let json = super::to_json(&r)?;
            rotordx::io::write_atomic(&out, json.as_bytes())?;
            super::print(&format!(
                "{}: ranges of {} features",
                out.display(),
                r.features.len()
            ));
        }
        DatasetCmd::Examples { out } => {
            let files = dataset::write_examples(&out)?;
            super::print(&format!("{}: wrote {}", out.display(), files.join(", ")));
        }
        DatasetCmd::Verify { dir } => {
            let n = dataset::verify(&dir)?;
            super::print(&format!("{}: {n} files verified", dir.display()));
        }
        DatasetCmd::Refeature {
            dir,
            estimate_speed,
            threads,
        } => {
            let n = dataset::refeature(
                &dir,
                &dataset::RefeatureOptions {
                    estimate_speed,
                    threads,
                },
            )?;
            super::print(&format!(
                "{}: features of {n} signals recomputed",
                dir.display()
            ));
        }
        DatasetCmd::Merge { out, shards } => {
            let m = dataset::merge(&out, &shards)?;
            let signals = m.spec.as_ref().map_or(0, |s| s.signals);
            super::print(&format!(
                "{}: merged {} signals from {} shards",
                out.display(),
                signals,
                shards.len()
            ));
        }
    }
    Ok(())
}
