//! Bifurcation diagrams beyond the paper: a parameter sweep, its figure and the paper's
//! cases on the slice.

use super::{
    case_sim_params, case_spec, cases, motion_of, Reading, ReproduceError, ReproduceParams,
};
use crate::dynamics::simulate;
use serde::Serialize;

/// The swept parameter of a bifurcation diagram (CLI names: `kb1-ratio`, `rpm` or
/// `speed`, `kb`, `delta1` or `delta1-um`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
pub enum BifParam {
    /// k_b1 / k_b.
    Kb1Ratio,
    /// Speed (rev/min).
    #[value(alias = "speed")]
    Rpm,
    /// k_b (N/m), k_b1 fixed.
    Kb,
    /// δ1 (m).
    #[value(alias = "delta1-um")]
    Delta1,
}

impl std::str::FromStr for BifParam {
    type Err = crate::error::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::spelling::parse(s)
            .ok_or_else(|| format!("must be {}, got `{s}`", crate::spelling::one_of::<Self>("")))
            .map_err(Into::into)
    }
}

/// One column of a bifurcation diagram: strobed node-6 y values (µm) at a parameter value.
#[derive(Debug, Clone, Serialize)]
pub struct BifColumn {
    /// Parameter value (SI; rev/min for speed).
    pub value: f64,
    /// Strobed y (µm), one per recorded revolution.
    pub strobes_um: Vec<f64>,
    /// Motion form.
    pub form: String,
}

/// The parameter values of a sweep: `points` values from `lo` to `hi`, evenly or
/// logarithmically spaced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepGrid {
    /// First value (> 0).
    pub lo: f64,
    /// Last value (> `lo`).
    pub hi: f64,
    /// Number of values, 2..=[`SweepGrid::MAX_POINTS`].
    pub points: usize,
    /// Logarithmic spacing.
    pub log: bool,
}

impl SweepGrid {
    /// The most values a sweep takes.
    pub const MAX_POINTS: usize = 5000;

    /// The values, `lo` and `hi` included; an error names the constraint and the values.
    pub fn values(&self) -> Result<Vec<f64>, ReproduceError> {
        let (lo, hi, n) = (self.lo, self.hi, self.points);
        let ok = lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo;
        if !(ok && (2..=Self::MAX_POINTS).contains(&n)) {
            return Err(ReproduceError::Invalid(format!(
                "range must be LO:HI with 0 < LO < HI and points in 2..={}, got {lo}:{hi} and {n}",
                Self::MAX_POINTS
            )));
        }
        Ok((0..n)
            .map(|i| {
                let s = i as f64 / (n - 1) as f64;
                if self.log {
                    (lo.ln() + s * (hi.ln() - lo.ln())).exp()
                } else {
                    lo + s * (hi - lo)
                }
            })
            .collect())
    }
}

/// Strobed node-6 y against a parameter (the preset's other values, `p`'s damping and law;
/// `rpm` for non-speed sweeps), in parallel; `progress(done, total)` as columns finish.
pub fn bifurcation(
    param: BifParam,
    values: &[f64],
    rpm: f64,
    p: &ReproduceParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<BifColumn>, ReproduceError> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let done = AtomicUsize::new(0);
    let case_at = |v: f64| {
        let mut case = cases(p.reading)[5].clone(); // Table 3 / 4000 rev/min baseline
        case.rpm = rpm;
        match param {
            BifParam::Kb1Ratio => case.kb1 = v * case.kb,
            BifParam::Rpm => case.rpm = v,
            BifParam::Kb => case.kb = v.max(case.kb1),
            BifParam::Delta1 => case.delta1 = v,
        }
        case
    };
    // k_b1 and δ1 change only the loose link's law: one eigen-decomposition serves the
    // whole sweep (LawSweep falls back per value if a linear part ever differs).
    let shared = match (param, values.first()) {
        (BifParam::Kb1Ratio | BifParam::Delta1, Some(&v0)) => {
            let case = case_at(v0);
            let model = case_spec(&case, p)?.validate()?;
            crate::dynamics::LawSweep::new(&model, &case_sim_params(case.rpm, p).validate()?)
        }
        _ => None,
    };
    values
        .par_iter()
        .map(|&v| {
            let case = case_at(v);
            let model = case_spec(&case, p)?.validate()?;
            let sim = case_sim_params(case.rpm, p).validate()?;
            let r = match &shared {
                Some(sweep) => sweep.simulate(&model, &sim)?,
                None => simulate(&model, &sim)?,
            };
            let (form, _) = motion_of(&r, p.samples_per_rev)?;
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, values.len());
            Ok(BifColumn {
                value: v,
                strobes_um: r.channels[0]
                    .iter()
                    .step_by(p.samples_per_rev)
                    .map(|y| y * 1e6)
                    .collect(),
                form: form.to_string(),
            })
        })
        .collect()
}

/// Bifurcation figure: strobed points against the parameter, paper cases marked.
pub struct BifurcationFigure<'a> {
    /// Columns.
    pub columns: &'a [BifColumn],
    /// Parameter.
    pub param: BifParam,
    /// Logarithmic x axis.
    pub log: bool,
    /// Paper cases on this slice: (value, label).
    pub marks: Vec<(f64, String)>,
}

impl crate::plot::Figure for BifurcationFigure<'_> {
    fn draw<DB: plotters::prelude::DrawingBackend>(
        &self,
        root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), crate::plot::DrawError> {
        use crate::plot::msg;
        use plotters::prelude::*;
        root.fill(&WHITE).map_err(msg)?;
        let xs: Vec<f64> = self
            .columns
            .iter()
            .map(|c| if self.log { c.value.log10() } else { c.value })
            .collect();
        let (x0, x1) = (
            xs.iter().copied().fold(f64::INFINITY, f64::min),
            xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        let (x0, x1) = if x1 > x0 {
            (x0, x1)
        } else {
            (x0 - 1.0, x0 + 1.0)
        };
        let ys = self
            .columns
            .iter()
            .flat_map(|c| c.strobes_um.iter().copied());
        let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let (y0, y1) = if y1 > y0 {
            (y0 - 0.05 * (y1 - y0), y1 + 0.05 * (y1 - y0))
        } else {
            (y0 - 1.0, y0 + 1.0)
        };
        let name = match self.param {
            BifParam::Kb1Ratio => "k_b1/k_b",
            BifParam::Rpm => "speed (rev/min)",
            BifParam::Kb => "k_b (N/m)",
            BifParam::Delta1 => "δ1 (m)",
        };
        let mut ch = ChartBuilder::on(root)
            .caption(
                format!("Bifurcation diagram: strobed node-6 y against {name}"),
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(msg)?;
        let log = self.log;
        ch.configure_mesh()
            .x_desc(if log {
                format!("log10 {name}")
            } else {
                name.to_string()
            })
            .y_desc("strobed y (µm)")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(msg)?;
        for (c, &x) in self.columns.iter().zip(&xs) {
            ch.draw_series(
                c.strobes_um
                    .iter()
                    .map(|&y| Circle::new((x, y), 1, BLUE.filled())),
            )
            .map_err(msg)?;
        }
        for (v, label) in &self.marks {
            let x = if log { v.log10() } else { *v };
            if x >= x0 && x <= x1 {
                ch.draw_series(LineSeries::new([(x, y0), (x, y1)], RED.stroke_width(1)))
                    .map_err(msg)?;
                ch.draw_series([Text::new(
                    label.clone(),
                    (x, y1 - 0.04 * (y1 - y0)),
                    ("sans-serif", 12).into_font().color(&RED),
                )])
                .map_err(msg)?;
            }
        }
        Ok(())
    }
}

/// The paper's cases that lie on a slice (for marking on the diagram).
pub fn paper_marks(param: BifParam, rpm: f64, reading: Reading) -> Vec<(f64, String)> {
    cases(reading)
        .into_iter()
        .filter(|c| (c.delta1 - 1e-3).abs() < 1e-12)
        .filter_map(|c| match param {
            BifParam::Kb1Ratio if c.kb == 4e7 && c.rpm == rpm => {
                Some((c.kb1 / c.kb, c.paper_form.to_string()))
            }
            BifParam::Rpm if c.kb == 4e7 && (c.kb1 - 2.2e5).abs() < 1.0 => {
                Some((c.rpm, c.paper_form.to_string()))
            }
            BifParam::Kb if c.table == 4 && c.rpm == rpm => Some((c.kb, c.paper_form.to_string())),
            _ => None,
        })
        .collect()
}
