//! `rotordx modal`.

use super::{parse_range, CliError, ModelArgs};
use clap::Args;
use rotordx::fe::LinkStiffness;
use rotordx::modal::{analyse, ModalMethod, ModalParams, REDUCED_MODAL_FACTOR};
use std::path::PathBuf;

/// Arguments of `rotordx modal`.
#[derive(Debug, Args)]
pub struct ModalArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Campbell range in rev/min, `LO:HI:STEP`.
    #[arg(long, default_value = "0:8000:100")]
    speeds: String,
    /// Linearise the loose link with its soft stiffness k_b1 instead of k_b.
    #[arg(long)]
    soft: bool,
    /// Every mode from the full state-space eigen-decomposition at each speed (the
    /// reference; slower) instead of the reduced basis valid to 4× the top speed.
    #[arg(long)]
    full: bool,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Draw the Campbell diagram (SVG or PNG by extension).
    #[arg(long)]
    plot: Option<PathBuf>,
}

pub fn run(a: ModalArgs) -> Result<(), CliError> {
    let model = a.model.load()?;
    let (lo, hi, step) = parse_range(&a.speeds, 100.0)
        .map_err(|e| CliError::input(anyhow::anyhow!("--speeds: {e}")))?;
    let params = ModalParams {
        rpm_lo: lo,
        rpm_hi: hi,
        rpm_step: step,
        link: if a.soft {
            LinkStiffness::Soft
        } else {
            LinkStiffness::Tight
        },
        method: if a.full {
            ModalMethod::Full
        } else {
            ModalMethod::Reduced {
                factor: REDUCED_MODAL_FACTOR,
            }
        },
    }
    .validate()?;
    let report = analyse(&model, &params)?;
    if let Some(path) = &a.plot {
        rotordx::modal::campbell_figure(&report, path)?;
    }
    if a.json {
        super::print(&super::to_json(&report)?);
    } else {
        super::print(&report.to_table());
    }
    Ok(())
}
