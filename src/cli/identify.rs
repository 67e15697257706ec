//! `rotordx identify` and `rotordx train-identify`.

use super::{CliError, ModelArgs};
use crate::cli::diagnose::SignalArgs;
use clap::Args;
use rotordx::identify;
use std::path::PathBuf;

/// Arguments of `rotordx train-identify`.
#[derive(Debug, Args)]
pub struct TrainIdentifyArgs {
    /// Dataset directory (from `rotordx generate`).
    #[arg(long)]
    dataset: PathBuf,
    /// Output model (`.json` or `.json.gz`).
    #[arg(long)]
    out: PathBuf,
    /// Seed of the splits and boosters.
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Also validate on these datasets (e.g. the paper's ranges).
    #[arg(long)]
    validate: Vec<PathBuf>,
}

pub fn run_train(a: TrainIdentifyArgs) -> Result<(), CliError> {
    let t = std::time::Instant::now();
    let (m, v) = identify::train(&a.dataset, a.seed)?;
    m.save(&a.out)?;
    let mut s = format!("stage-1 regressors trained in {:.1} s; held-out test on {} signals (machines never seen):\n", t.elapsed().as_secs_f64(), v.n_test);
    for (name, med, cov) in &v.targets {
        s.push_str(&format!(
            "  log10 {name:<10} median |error| {med:.3}   90 % interval coverage {:.1} %\n",
            cov * 100.0
        ));
    }
    for d in &a.validate {
        let v = identify::validate(&m, d)?;
        s.push_str(&format!(
            "validation on {} ({} signals):\n",
            d.display(),
            v.n_test
        ));
        for (name, med, cov) in &v.targets {
            s.push_str(&format!(
                "  log10 {name:<10} median |error| {med:.3}   90 % interval coverage {:.1} %\n",
                cov * 100.0
            ));
        }
    }
    s.push_str(&format!("wrote {}", a.out.display()));
    super::print(&s);
    Ok(())
}

/// Arguments of `rotordx identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    #[command(flatten)]
    input: SignalArgs,
    /// Stage-1 model (default: the embedded one): an `identify train` model or a twin
    /// (`rotordx twin`), whose own identification model is then used. (`--model` is the
    /// rotor file of `--refine`, as in `simulate`.)
    #[arg(long = "identify-model")]
    identify_model: Option<PathBuf>,
    /// Also refine by simulation (stage 2) on the rotor model.
    #[arg(long)]
    refine: bool,
    /// A record of the same machine with its bolts tight (same columns and options): stage 2
    /// then fits the change from it (the size of the vibration against the model's own
    /// tight response) instead of the size itself. Needs --refine.
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// Time budget of stage 2 (s).
    #[arg(long, default_value_t = 30.0)]
    budget: f64,
    #[command(flatten)]
    rotor: ModelArgs,
    /// Comparison figure, measured against the fitted simulation (needs --refine).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// JSON output.
    #[arg(long)]
    json: bool,
    /// The rotor's spin sense: z-to-y negates z first (the training machines turn from +y
    /// towards +z); y-to-z and auto read the record as it stands
    #[arg(long, value_enum, default_value = "auto")]
    spin: rotordx::diagnose::SpinSense,
}

pub fn run(a: IdentifyArgs) -> Result<(), CliError> {
    // The library's message names the key; the option is that key with `--`.
    identify::check_budget(a.budget).map_err(|e| CliError::input(anyhow::anyhow!("--{e}")))?;
    let model = match &a.identify_model {
        Some(p) => rotordx::twin::load_identify_model(p)?,
        None => identify::default_model()?,
    };
    let cfg = rotordx::features::FeatureConfig::for_channels(
        a.input.y.clone(),
        a.input.z.clone(),
        a.input.rpm,
    );
    let (signal, fv, est) = identify::identify_record(
        &model,
        a.input.load()?,
        &cfg,
        a.input.probe_frame()?,
        a.spin,
    )?;
    let refined = if a.refine {
        let spec = a.rotor.spec()?;
        let tight = a
            .baseline
            .as_ref()
            .map(|path| a.input.load_from(path))
            .transpose()?;
        let pb = super::progress_bar(0, "simulations");
        let r = identify::refine_record(
            &spec,
            &fv,
            &est,
            tight,
            &cfg,
            a.input.probe_frame()?,
            a.spin,
            a.budget,
            &|n, _| {
                pb.set_length(n as u64);
                pb.set_position(n as u64);
            },
        )?;
        pb.finish_and_clear();
        if let Some(path) = &a.plot {
            let fit = identify::simulate_fit(
                &spec,
                &identify::FitParams {
                    rpm: fv.speed.rpm(),
                    kb1_ratio: r.kb1_ratio,
                    delta1_m: r.delta1_m,
                    cbl_ns_m: r.cbl_ns_m,
                },
            )?;
            let fig = identify::ComparisonFigure::new(&signal, &fv, &fit)?;
            rotordx::plot::render(&fig, path, (900, 1000))?;
        }
        Some(r)
    } else {
        if a.plot.is_some() {
            return Err(CliError::input(anyhow::anyhow!(
                "--plot needs --refine (it compares with the fitted simulation)"
            )));
        }
        if a.baseline.is_some() {
            return Err(CliError::input(anyhow::anyhow!(
                "--baseline needs --refine (stage 2 fits the change from the tight record)"
            )));
        }
        None
    };
    if a.json {
        let report = identify::IdentifyReport {
            rpm: fv.speed.rpm(),
            stage1: est,
            stage2: refined,
        };
        super::print(&super::to_json(&report)?);
    } else {
        let mut s = format!(
            "speed {:.0} rev/min ({})\nstage 1 (gradient-boosted median regressors, 90 % conformal intervals):\n",
            fv.speed.rpm(),
            fv.speed.source
        );
        for e in &est {
            s.push_str(&format!(
                "  {:<10} {:>11.4e}   [{:.3e} … {:.3e}]\n",
                e.name, e.value, e.interval90.0, e.interval90.1
            ));
        }
        if let Some(r) = &refined {
            s.push_str(&format!(
                "stage 2 (Nelder–Mead on simulations, {} evaluations, {:.1} s): k_b1/k_b {:.4e}, δ1 {:.1} µm, feature residual {:.3} → {:.3}\n",
                r.evaluations,
                r.wall_s,
                r.kb1_ratio,
                r.delta1_m * 1e6,
                r.residual_start,
                r.residual
            ));
        }
        super::print(&s);
    }
    Ok(())
}
