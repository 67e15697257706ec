//! `rotordx identify` and `rotordx train-identify`.

use super::{CliError, ModelArgs};
use crate::cli::diagnose::SignalArgs;
use clap::Args;
use rotordx::identify::{self, IdentifyError, IdentifyModel};
use std::path::PathBuf;

fn ierr(e: IdentifyError) -> CliError {
    match e {
        IdentifyError::Input(_) => CliError::input(e),
        other => CliError::Internal(other.into()),
    }
}

/// Arguments of `rotordx train-identify`.
#[derive(Debug, Args)]
pub struct TrainIdentifyArgs {
    /// Dataset directory (from `rotordx generate`).
    #[arg(long)]
    dataset: PathBuf,
    /// Output model (`.json` or `.json.gz`).
    #[arg(long)]
    out: PathBuf,
    /// Seed of the splits and forests.
    #[arg(long, default_value_t = 42)]
    seed: u64,
}

pub fn run_train(a: TrainIdentifyArgs) -> Result<(), CliError> {
    let t = std::time::Instant::now();
    let (m, v) = identify::train(&a.dataset, a.seed).map_err(ierr)?;
    m.save(&a.out).map_err(ierr)?;
    let mut s = format!("stage-1 regressors trained in {:.1} s; held-out test on {} signals (machines never seen):\n", t.elapsed().as_secs_f64(), v.n_test);
    for (name, med, cov) in &v.targets {
        s.push_str(&format!(
            "  log10 {name:<10} median |error| {med:.3}   90 % interval coverage {:.1} %\n",
            cov * 100.0
        ));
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
    /// Stage-1 model (default: the embedded one).
    #[arg(long = "identify-model")]
    identify_model: Option<PathBuf>,
    /// Also refine by simulation (stage 2) on the rotor model.
    #[arg(long)]
    refine: bool,
    /// Time budget of stage 2 (s).
    #[arg(long, default_value_t = 30.0)]
    budget: f64,
    #[command(flatten)]
    rotor: ModelArgs,
    /// JSON output.
    #[arg(long)]
    json: bool,
}

const EMBEDDED: &[u8] = include_bytes!("../../models/classifiers/identify.json.gz");

pub fn run(a: IdentifyArgs) -> Result<(), CliError> {
    if !(a.budget.is_finite() && a.budget > 0.0 && a.budget <= 3600.0) {
        return Err(CliError::input(anyhow::anyhow!(
            "--budget must be in (0, 3600] s, got {}",
            a.budget
        )));
    }
    let model = match &a.identify_model {
        Some(p) => {
            let b = std::fs::read(p).map_err(|e| {
                CliError::input(anyhow::anyhow!("cannot read {}: {e}", p.display()))
            })?;
            IdentifyModel::from_bytes(&b, &p.display().to_string()).map_err(ierr)?
        }
        None => IdentifyModel::from_bytes(EMBEDDED, "embedded identification model")
            .map_err(|e| CliError::Internal(e.into()))?,
    };
    let signal = a.input.load()?;
    let cfg = rotordx::features::FeatureConfig {
        y_channel: a.input.y.clone(),
        z_channel: a.input.z.clone(),
        speed_hz: a.input.rpm.map(|r| r / 60.0),
        ..Default::default()
    };
    let fv = rotordx::features::extract(&signal, &cfg).map_err(CliError::input)?;
    let est = model.predict(&fv).map_err(ierr)?;
    let refined = if a.refine {
        let spec = a.rotor.spec()?;
        let get = |n: &str| {
            est.iter()
                .find(|e| e.name == n)
                .map(|e| e.value)
                .unwrap_or(f64::NAN)
        };
        Some(
            identify::refine(
                &spec,
                &fv,
                (get("kb1_ratio"), get("delta1_m")),
                get("cbl_ns_m"),
                a.budget,
            )
            .map_err(ierr)?,
        )
    } else {
        None
    };
    if a.json {
        let v = serde_json::json!({ "rpm": fv.speed.speed_hz * 60.0, "stage1": est, "stage2": refined });
        super::print(&serde_json::to_string_pretty(&v).map_err(|e| CliError::Internal(e.into()))?);
    } else {
        let mut s = format!(
            "speed {:.0} rev/min ({})\nstage 1 (random forests, 90 % conformal intervals):\n",
            fv.speed.speed_hz * 60.0,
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
