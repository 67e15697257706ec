//! `rotordx twin`: parse, call [`rotordx::twin::build`], print.

use super::{progress_bar, CliError};
use clap::Args;
use rotordx::twin::{self, CalibrationParams, TwinParams, TwinStage};
use std::path::PathBuf;

/// Arguments of `rotordx twin`.
#[derive(Debug, Args)]
pub struct TwinArgs {
    /// Rotor file of the machine (TOML, see models/rotors/README.md).
    #[arg(long)]
    rotor: PathBuf,
    /// Speed range `LO,HI` (rev/min) of a design-only twin.
    #[arg(long, value_parser = parse_pair, required_unless_present = "baseline")]
    rpm_range: Option<(f64, f64)>,
    /// A tight record of the machine (CSV, as `diagnose` reads it): calibrate the twin on
    /// its 1X vectors and generate at its speed, rate, length and SNR.
    #[arg(long, conflicts_with = "rpm_range")]
    baseline: Option<PathBuf>,
    /// Speed of the baseline record (rev/min), when it has no tacho column.
    #[arg(long, requires = "baseline")]
    rpm: Option<f64>,
    /// Output artifact (`.rdxm`), written atomically.
    #[arg(long)]
    out: PathBuf,
    /// Signals to generate.
    #[arg(long, default_value_t = 2000)]
    signals: usize,
    /// Master seed (generation, splits, learner).
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

fn parse_pair(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("`{s}` must be LO,HI (rev/min)"))?;
    let num = |p: &str| {
        p.trim()
            .parse::<f64>()
            .map_err(|_| format!("`{p}` in `{s}` is not a number (expected LO,HI rev/min)"))
    };
    Ok((num(a)?, num(b)?))
}

pub fn run(a: TwinArgs) -> Result<(), CliError> {
    let params = TwinParams {
        rotor: a.rotor.clone(),
        rpm_range: a.rpm_range,
        signals: a.signals,
        seed: a.seed,
        threads: a.threads,
        baseline: a.baseline.as_ref().map(|b| CalibrationParams {
            baseline: b.clone(),
            rpm: a.rpm,
        }),
        ..TwinParams::default()
    }
    .validate()?;
    let pb = progress_bar(0, "signals");
    let report = twin::build(&params, &|stage, done, total| match stage {
        TwinStage::Calibrate if done == 0 => {
            pb.println("calibrating on the baseline record…");
        }
        TwinStage::Generate => {
            pb.set_length(total as u64);
            pb.set_position(done as u64);
        }
        TwinStage::Train if done == 0 => {
            pb.finish_and_clear();
            eprintln!("training (grouped CV, calibration, hold-out)…");
        }
        _ => {}
    })?;
    pb.finish_and_clear();
    report.artifact.save(&a.out)?;
    super::print(&report.to_string());
    super::print(&format!("wrote {}", a.out.display()));
    Ok(())
}
