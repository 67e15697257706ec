//! `rotordx reproduce`, `rotordx study damping`, `rotordx bifurcation`.

use super::{parse_range, progress_bar, CliError};
use clap::{Args, Subcommand};
use rotordx::model::LooseLaw;
use rotordx::reproduce::{self as rp, DampingScope, ReproduceParams, ReproduceReport};
use std::path::PathBuf;

/// Arguments of `rotordx reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory (REPORT.md, tables.json, figures).
    #[arg(long, default_value = "reports/ma2011")]
    out: PathBuf,
    /// Loose-link damping c_bl (N·s/m); default: the study's choice, 2000.
    #[arg(long)]
    cbl: Option<f64>,
    /// Force law.
    #[arg(long, value_enum, default_value_t = LooseLaw::Continuous)]
    law: LooseLaw,
    /// Also run the damping study and the alternative readings (a few minutes on 2 cores).
    #[arg(long)]
    study: bool,
    /// Revolutions discarded before the record.
    #[arg(long, default_value_t = 1000)]
    settle_revs: usize,
}

pub fn run(a: ReproduceArgs) -> Result<(), CliError> {
    let params = ReproduceParams {
        cbl: a.cbl.unwrap_or(rp::CHOSEN_CBL),
        law: a.law,
        settle_revs: a.settle_revs,
        ..ReproduceParams::default()
    }
    // The library's message names the key; the option is that key with `--`.
    .validate()
    .map_err(|e| CliError::input(anyhow::anyhow!("--{e}")))?;
    let pb = progress_bar(14, "cases");
    let results = rp::reproduce(&params, &|d, _| pb.set_position(d as u64))?;
    pb.finish_and_clear();
    let (cases, responses): (Vec<_>, Vec<_>) = results.into_iter().unzip();
    let matched = cases.iter().filter(|c| c.matched).count();
    let mut report = ReproduceReport {
        params: params.clone(),
        matched,
        cases,
        study: vec![],
        readings: vec![],
        fig4: rp::fig4(&[2000.0, 4000.0, 6000.0])?,
    };
    if a.study {
        let pb = progress_bar(0, "damping study");
        let study = rp::full_study(&params, matched, &|d, t| {
            pb.set_length(t as u64);
            pb.set_position(d as u64);
        })?;
        pb.finish_and_clear();
        report.study = study.rows;
        report.readings = study.readings;
    }
    rp::write_outputs(&a.out, &report, &responses)?;
    let mut s = format!(
        "motion forms matched: {matched} of {}\n",
        report.cases.len()
    );
    for c in &report.cases {
        s.push_str(&format!(
            "  Table {} {:<18} paper {:<12} rotordx {:<6} {}  p-p {:>6.1} µm (paper {:>5.1})\n",
            c.table,
            c.case,
            c.paper_form,
            c.form,
            if c.matched { "✓" } else { "✗" },
            c.pp_um,
            c.paper_pp_um
        ));
    }
    s.push_str(&format!("wrote {}\n", a.out.join("REPORT.md").display()));
    super::print(&s);
    Ok(())
}

/// `rotordx study …`.
#[derive(Debug, Args)]
pub struct StudyArgs {
    #[command(subcommand)]
    what: StudyKind,
}

#[derive(Debug, Subcommand)]
enum StudyKind {
    /// Scan c_bl and count the paper's motion forms matched.
    Damping {
        /// c_bl values (N·s/m), comma-separated.
        #[arg(long, value_delimiter = ',')]
        values: Vec<f64>,
        /// Also damp all pedestal links with the same value.
        #[arg(long)]
        all_links: bool,
        /// Force laws, comma-separated.
        #[arg(
            long,
            value_enum,
            value_delimiter = ',',
            default_value = "continuous,secant"
        )]
        laws: Vec<LooseLaw>,
        /// JSON output.
        #[arg(long)]
        json: bool,
    },
}

pub fn run_study(a: StudyArgs) -> Result<(), CliError> {
    let StudyKind::Damping {
        values,
        all_links,
        laws,
        json,
    } = a.what;
    let values = if values.is_empty() {
        rp::STUDY_VALUES.to_vec()
    } else {
        values
    };
    let scope = if all_links {
        DampingScope::AllPedestalLinks
    } else {
        DampingScope::LooseLink
    };
    let pb = progress_bar((values.len() * laws.len() * 14) as u64, "damping study");
    let rows = rp::damping_study(
        &values,
        &[scope],
        &laws,
        &ReproduceParams::default().validate()?,
        &|d, _| pb.set_position(d as u64),
    )?;
    pb.finish_and_clear();
    if json {
        super::print(&super::to_json(&rows)?);
    } else {
        let mut s = String::from("c_bl (N·s/m)  law         matched  forms\n");
        for r in rows {
            s.push_str(&format!(
                "{:>12.0}  {:<10}  {:>3}/14   {}\n",
                r.cbl,
                format!("{:?}", r.law),
                r.matched,
                r.forms.join(" ")
            ));
        }
        super::print(&s);
    }
    Ok(())
}

/// Arguments of `rotordx bifurcation`.
#[derive(Debug, Args)]
pub struct BifurcationArgs {
    /// Swept parameter (delta1 in m).
    #[arg(long, value_enum)]
    param: rp::BifParam,
    /// Range `LO:HI`.
    #[arg(long)]
    range: String,
    /// Logarithmic spacing.
    #[arg(long)]
    log: bool,
    /// Number of parameter values.
    #[arg(long, default_value_t = 200)]
    points: usize,
    /// Speed for non-speed sweeps (rev/min).
    #[arg(long, default_value_t = 4000.0)]
    rpm: f64,
    /// Loose-link damping (N·s/m).
    #[arg(long)]
    cbl: Option<f64>,
    /// Revolutions discarded per point.
    #[arg(long, default_value_t = 1000)]
    settle_revs: usize,
    /// Revolutions strobed per point.
    #[arg(long, default_value_t = 60)]
    record_revs: usize,
    /// Figure (SVG or PNG).
    #[arg(long)]
    out: PathBuf,
    /// CSV of the points (`value,strobe_y_um,form`).
    #[arg(long)]
    csv: Option<PathBuf>,
}

pub fn run_bifurcation(a: BifurcationArgs) -> Result<(), CliError> {
    let param = a.param;
    let (lo, hi, _) =
        parse_range(&a.range, 0.0).map_err(|e| CliError::input(anyhow::anyhow!("--range: {e}")))?;
    let grid = rp::SweepGrid {
        lo,
        hi,
        points: a.points,
        log: a.log,
    };
    let values = grid.values().map_err(|_| {
        CliError::input(anyhow::anyhow!(
            "--range must be LO:HI with 0 < LO < HI and --points in 2..={}, got {}:{} and {}",
            rp::SweepGrid::MAX_POINTS,
            lo,
            hi,
            a.points
        ))
    })?;
    let p = ReproduceParams {
        cbl: a.cbl.unwrap_or(rp::CHOSEN_CBL),
        settle_revs: a.settle_revs,
        record_revs: a.record_revs,
        ..ReproduceParams::default()
    };
    let pb = progress_bar(values.len() as u64, "bifurcation");
    let cols = rp::bifurcation(param, &values, a.rpm, &p, &|d, _| pb.set_position(d as u64))?;
    pb.finish_and_clear();
    let fig = rp::BifurcationFigure {
        columns: &cols,
        param,
        log: a.log,
        marks: rp::paper_marks(param, a.rpm, p.reading),
    };
    rotordx::plot::render(&fig, &a.out, (1000, 650))?;
    if let Some(csv) = &a.csv {
        let mut s = String::from("value,strobe_y_um,form\n");
        for c in &cols {
            for y in &c.strobes_um {
                s.push_str(&format!("{},{:.6},{}\n", c.value, y, c.form));
            }
        }
        rotordx::io::write_atomic(csv, s.as_bytes())?;
    }
    super::print(&format!(
        "wrote {} ({} parameter values)",
        a.out.display(),
        cols.len()
    ));
    Ok(())
}
