//! `rotordx train` and `rotordx evaluate`.

use super::CliError;
use clap::Args;
use rotordx::classify::{self, AlgoChoice, BaselineParams, EvaluateParams, TrainParams};
use std::path::PathBuf;

/// Arguments of `rotordx train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Dataset directory (features.csv, labels.csv, manifest.json).
    #[arg(long)]
    dataset: PathBuf,
    /// Algorithm, or `all` (compare, keep the best).
    #[arg(long, value_enum, default_value_t = AlgoChoice::One(classify::Algorithm::Rf))]
    algo: AlgoChoice,
    /// Output model artifact: FILE.json, or FILE.json.gz for a gzip-compressed one.
    #[arg(long)]
    out: PathBuf,
    /// Grouped cross-validation folds.
    #[arg(long, default_value_t = 5)]
    folds: usize,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Model inputs: `shape` (every feature but the amplitude-, DC- and phase-origin-
    /// dependent ones, see `rotordx features --help`), `all`, or a comma-separated list.
    #[arg(long, default_value = "shape")]
    features: String,
    /// Feature holding A_2X/RMS, for the baseline rule.
    #[arg(long, default_value = "h2x_over_rms")]
    baseline_2x: String,
    /// Feature holding A_3X/RMS, for the baseline rule.
    #[arg(long, default_value = "h3x_over_rms")]
    baseline_3x: String,
    /// The dataset holds baseline pairs (`variation.baseline_pairs`): learn the baseline
    /// model of `diagnose --baseline` (each later run against its machine's first run; the
    /// inputs are the pair features, `--features` does not apply).
    #[arg(long)]
    pairs: bool,
    /// With --pairs: the share of machines taken mirrored (the other spin sense).
    #[arg(long, default_value_t = 0.5, requires = "pairs")]
    mirror_fraction: f64,
}

/// Arguments of `rotordx evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Model artifact (FILE.json or FILE.json.gz).
    #[arg(long)]
    model: PathBuf,
    /// Dataset directory.
    #[arg(long)]
    dataset: PathBuf,
    /// Directory for confusion.svg, reliability.svg, metrics.json and metrics.txt.
    #[arg(long)]
    report: Option<PathBuf>,
    /// The dataset holds baseline pairs (`variation.baseline_pairs`): also score the
    /// diagnosis against each machine's healthy first run (`diagnose --baseline`).
    #[arg(long)]
    pairs: bool,
    /// Score only records with SNR ≥ this (dB), e.g. 20 for the detection target.
    #[arg(long)]
    min_snr_db: Option<f64>,
}

pub fn run_train(a: TrainArgs) -> Result<(), CliError> {
    let params = TrainParams {
        algo: a.algo,
        folds: a.folds,
        seed: a.seed,
        baseline: BaselineParams {
            h2x_feature: a.baseline_2x,
            h3x_feature: a.baseline_3x,
            ..BaselineParams::default()
        },
        features: match a.features.as_str() {
            "all" => None,
            "shape" => Some(rotordx::features::Feature::model_inputs()),
            list => Some(list.split(',').map(|s| s.trim().to_string()).collect()),
        },
        ..TrainParams::default()
    }
    .validate()?;
    if a.pairs {
        if !(0.0..=1.0).contains(&a.mirror_fraction) {
            return Err(CliError::input(anyhow::anyhow!(
                "--mirror-fraction must be in [0, 1], got {}",
                a.mirror_fraction
            )));
        }
        let data = classify::Dataset::load(&a.dataset)?;
        let pairs = rotordx::monitor::pair_dataset(&data, a.mirror_fraction, a.seed)?;
        let params = TrainParams {
            features: None,
            ..params.get().clone()
        }
        .validate()?;
        let mut report = classify::train(&pairs, &params)?;
        report.artifact.save(&a.out)?;
        report.out = Some(a.out.clone());
        super::print(&report.to_string());
        return Ok(());
    }
    let report = classify::train_dir(&a.dataset, &a.out, &params)?;
    super::print(&report.to_string());
    Ok(())
}

pub fn run_evaluate(a: EvaluateArgs) -> Result<(), CliError> {
    if rotordx::twin::is_twin_file(&a.model) {
        // A twin's model, scored as `evaluate_dir` scores a plain artifact.
        let report = rotordx::twin::evaluate_dir(&a.model, &a.dataset, a.min_snr_db)?;
        super::print(&report.to_string());
        return Ok(());
    }
    let artifact = classify::ModelArtifact::load(&a.model)?;
    if artifact.feature_names == rotordx::monitor::pair_feature_names() {
        // A baseline model: every later run of a machine against its first run, as it
        // stands and with every machine mirrored (the other spin sense).
        let data = classify::Dataset::load(&a.dataset)?;
        let mut out = String::new();
        for (what, mirror) in [("as recorded", 0.0), ("mirrored (other spin sense)", 1.0)] {
            let (m, d) = rotordx::monitor::evaluate_pairs(&artifact, &data, mirror, 0)?;
            out.push_str(&format!(
                "baseline model, pairs {what}: {} pairs, 4-class balanced accuracy {:.3}, ECE {:.3}\n{}\n{}\n{}\n\n",
                m.n,
                m.balanced_accuracy,
                m.ece,
                classify::DetectionScore::header(),
                d.row(),
                m.confusion.to_text()
            ));
        }
        super::print(&out);
        return Ok(());
    }
    let report = classify::evaluate_dir(&EvaluateParams {
        model: a.model.clone(),
        dataset: a.dataset.clone(),
        report: a.report,
        min_snr_db: a.min_snr_db,
    })?;
    super::print(&report.to_string());
    if a.pairs {
        let artifact = classify::ModelArtifact::load(&a.model)?;
        let data = classify::Dataset::load(&a.dataset)?;
        let scores = rotordx::monitor::pair_study(&artifact, &data)?;
        let mut out = String::from(
            "\nbaseline pairs (each machine's first run is its healthy baseline; the others scored):\n",
        );
        out.push_str(&classify::DetectionScore::header());
        out.push('\n');
        for s in &scores {
            out.push_str(&s.row());
            out.push('\n');
        }
        super::print(&out);
    }
    Ok(())
}
