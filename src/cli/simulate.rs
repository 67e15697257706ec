//! `rotordx simulate` and `rotordx response`.

use super::{parse_range, CliError, LooseArgs, ModelArgs};
use clap::Args;
use rotordx::dynamics::{self, InitialState, SimParams, Solver, SpeedProfile};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `rotordx simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    loose: LooseArgs,
    /// Constant speed (rev/min).
    #[arg(long, default_value_t = 4000.0, conflicts_with = "ramp")]
    rpm: f64,
    /// Linear speed ramp `FROM:TO` (rev/min) over settle + duration.
    #[arg(long)]
    ramp: Option<String>,
    /// Integration steps per revolution.
    #[arg(long, default_value_t = 512)]
    steps_per_rev: usize,
    /// Settle time discarded before recording (s).
    #[arg(long, default_value_t = 2.0)]
    settle: f64,
    /// Recorded duration (s).
    #[arg(long, default_value_t = 2.0)]
    duration: f64,
    /// Output sampling rate (Hz).
    #[arg(long, default_value_t = 10240.0)]
    fs: f64,
    /// Start from the tight linear steady state instead of rest.
    #[arg(long)]
    from_steady_state: bool,
    /// Solver.
    #[arg(long, value_enum, default_value_t = Solver::Auto)]
    solver: Solver,
    /// Probes to record (comma-separated names); default all.
    #[arg(long, value_delimiter = ',')]
    probes: Vec<String>,
    /// Output CSV (`t_s,<probe>_um,...`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Figure in the paper's layout for node 6 (SVG or PNG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Machine-readable summary.
    #[arg(long)]
    json: bool,
}

pub fn run(a: SimulateArgs) -> Result<(), CliError> {
    let mut spec = a.model.spec()?;
    a.loose.overrides()?.apply(&mut spec)?;
    let model = spec.validate()?;
    let speed = match &a.ramp {
        Some(r) => {
            let (from, to, _) =
                parse_range(r, 0.0).map_err(|e| CliError::input(anyhow::anyhow!("--ramp: {e}")))?;
            SpeedProfile::Ramp { from, to }
        }
        None => SpeedProfile::Constant(a.rpm),
    };
    let params = SimParams {
        speed,
        steps_per_rev: a.steps_per_rev,
        settle_s: a.settle,
        duration_s: a.duration,
        fs_hz: a.fs,
        initial: if a.from_steady_state {
            InitialState::LinearSteadyState
        } else {
            InitialState::Rest
        },
        solver: a.solver,
        probes: a.probes.clone(),
        ..SimParams::default()
    }
    .validate()?;
    let t = Instant::now();
    let resp = dynamics::simulate(&model, &params)?;
    let wall = t.elapsed().as_secs_f64();
    if let Some(out) = &a.out {
        resp.write_csv(out)?;
    }
    let summary = rotordx::report::SimulationSummary::new(&resp, wall);
    if let Some(path) = &a.plot {
        let fig = rotordx::report::response_figure(
            &resp,
            "n6y",
            "n6z",
            &format!("{} at {:.0} rev/min", model.name, resp.rpm),
        )
        .map_err(|e| CliError::input(anyhow::anyhow!("--plot: {e}")))?;
        rotordx::plot::response_figure(&fig, path)?;
    }
    if a.json {
        super::print(&super::to_json(&summary)?);
    } else {
        super::print(&summary.to_text());
    }
    Ok(())
}

/// Arguments of `rotordx response`.
#[derive(Debug, Args)]
pub struct ResponseArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Speeds `LO:HI:STEP` (rev/min).
    #[arg(long, default_value = "500:8000:50")]
    rpm: String,
    /// Bode plot (SVG or PNG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// JSON output.
    #[arg(long)]
    json: bool,
}

pub fn run_response(a: ResponseArgs) -> Result<(), CliError> {
    let model = a.model.load()?;
    let (lo, hi, step) =
        parse_range(&a.rpm, 50.0).map_err(|e| CliError::input(anyhow::anyhow!("--rpm: {e}")))?;
    let params = rotordx::modal::ModalParams {
        rpm_lo: lo.max(1e-6),
        rpm_hi: hi,
        rpm_step: step,
        ..Default::default()
    }
    .validate()?;
    let r = dynamics::unbalance_response(&model, &params.grid())?;
    if let Some(p) = &a.plot {
        dynamics::bode_figure(&r, p)?;
    }
    if a.json {
        super::print(&super::to_json(&r)?);
    } else {
        let mut s = String::from("rpm");
        for p in &r.probes {
            s.push_str(&format!("  {:>12}", format!("{}_pp_um", p.name)));
        }
        s.push('\n');
        for (i, rpm) in r.rpm.iter().enumerate() {
            s.push_str(&format!("{rpm:>7.0}"));
            for p in &r.probes {
                let pp = p.pp_m.get(i).copied().unwrap_or(f64::NAN);
                s.push_str(&format!("  {:>12.4}", pp * 1e6));
            }
            s.push('\n');
        }
        super::print(&s);
    }
    Ok(())
}
