//! Human- and machine-readable summaries of simulations, and the figure data they plot.

use crate::dynamics::{Response, Stats};
use crate::plot::ResponseFigure;
use crate::signal::order::order_name;
use crate::signal::spectrum::line_spectrum;
use crate::signal::SpectrumPlanner;
use serde::Serialize;

/// A dominant spectral line.
#[derive(Debug, Clone, Serialize)]
pub struct Line {
    /// Frequency (Hz).
    pub freq_hz: f64,
    /// Order (f / f_rot).
    pub order: f64,
    /// Name such as `1X/3`.
    pub name: String,
    /// Amplitude, 0-peak (µm).
    pub amplitude_um: f64,
}

/// The strongest local maxima of a spectrum (up to `count`, above 2 % of the largest).
pub fn dominant_lines(spec: &[(f64, f64)], f_rot: f64, count: usize) -> Vec<Line> {
    let amax = spec.iter().skip(1).map(|p| p.1).fold(0.0, f64::max);
    let mut peaks: Vec<(f64, f64)> = (1..spec.len().saturating_sub(1))
        .filter(|&k| {
            spec[k].1 >= spec[k - 1].1 && spec[k].1 >= spec[k + 1].1 && spec[k].1 > 0.02 * amax
        })
        .map(|k| spec[k])
        .collect();
    peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
    peaks
        .into_iter()
        .take(count)
        .map(|(f, a)| {
            let order = if f_rot > 0.0 { f / f_rot } else { f64::NAN };
            Line {
                freq_hz: f,
                order,
                name: order_name(order),
                amplitude_um: a * 1e6,
            }
        })
        .collect()
}

/// Per-probe summary.
#[derive(Debug, Clone, Serialize)]
pub struct ProbeSummary {
    /// Probe name.
    pub name: String,
    /// Peak-to-peak (µm).
    pub pp_um: f64,
    /// Mean (µm).
    pub mean_um: f64,
    /// Strongest spectral lines.
    pub lines: Vec<Line>,
}

/// What `rotordx simulate` prints.
#[derive(Debug, Clone, Serialize)]
pub struct SimulationSummary {
    /// Speed (rev/min).
    pub rpm: f64,
    /// Per probe.
    pub probes: Vec<ProbeSummary>,
    /// Largest loose-pedestal displacement (µm).
    pub max_loose_y_um: Option<f64>,
    /// Whether the pedestal reached the bolt head (y_b > δ1).
    pub contact: Option<bool>,
    /// Solver counters.
    pub stats: Stats,
    /// Solver used (serialised by its CLI name: `auto`, `reference`, `modal`).
    #[serde(serialize_with = "serialize_solver")]
    pub solver: crate::dynamics::Solver,
    /// Wall time (s).
    pub wall_s: f64,
    /// Integration steps per second of wall time.
    pub steps_per_s: f64,
}

/// The CLI spelling of a solver (its clap value name: one source of spellings).
pub fn solver_name(solver: crate::dynamics::Solver) -> String {
    use clap::ValueEnum;
    solver.to_possible_value().map_or_else(
        || format!("{solver:?}").to_lowercase(),
        |v| v.get_name().to_string(),
    )
}

fn serialize_solver<S: serde::Serializer>(
    solver: &crate::dynamics::Solver,
    s: S,
) -> Result<S::Ok, S::Error> {
    s.serialize_str(&solver_name(*solver))
}

impl SimulationSummary {
    /// Summarise a response.
    pub fn new(r: &Response, wall_s: f64) -> Self {
        let f_rot = r.rpm / 60.0;
        let mut planner = SpectrumPlanner::new();
        Self {
            rpm: r.rpm,
            probes: r
                .names
                .iter()
                .enumerate()
                .map(|(i, n)| {
                    let c = &r.channels[i];
                    ProbeSummary {
                        name: n.clone(),
                        pp_um: r.peak_to_peak(i) * 1e6,
                        mean_um: c.iter().sum::<f64>() / c.len().max(1) as f64 * 1e6,
                        lines: dominant_lines(&planner.line_spectrum(c, r.fs_hz, f_rot), f_rot, 5),
                    }
                })
                .collect(),
            max_loose_y_um: r.max_loose_y.map(|v| v * 1e6),
            contact: r.contact,
            stats: r.stats,
            solver: r.solver,
            wall_s,
            steps_per_s: r.stats.steps as f64 / wall_s.max(1e-12),
        }
    }

    /// Plain text (µm, rev/min).
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "speed: {:.1} rev/min", self.rpm);
        for p in &self.probes {
            let lines: Vec<String> = p
                .lines
                .iter()
                .map(|l| format!("{} {:.3} µm", l.name, l.amplitude_um))
                .collect();
            let _ = writeln!(
                s,
                "{:<12} p-p {:>9.3} µm  mean {:>8.3} µm  lines: {}",
                p.name,
                p.pp_um,
                p.mean_um,
                lines.join(", ")
            );
        }
        if let (Some(y), Some(c)) = (self.max_loose_y_um, self.contact) {
            let _ = writeln!(
                s,
                "loose pedestal: max y_b {y:.3} µm, {}",
                if c {
                    "reached the bolt head (y_b > δ1)"
                } else {
                    "within the clearance (y_b ≤ δ1)"
                }
            );
        }
        let st = &self.stats;
        let _ = writeln!(
            s,
            "solver {}: {} steps, {} regime switches, {} iterations, {} factorisations; {:.3} s wall, {:.0} steps/s",
            solver_name(self.solver), st.steps, st.regime_switches, st.iterations, st.factorizations, self.wall_s, self.steps_per_s
        );
        s
    }
}

/// Figure data for the paper layout from a response's y and (optional) z channels.
pub fn response_figure(
    r: &Response,
    y: &str,
    z: &str,
    title: &str,
) -> Result<ResponseFigure, crate::plot::DrawError> {
    let yi = r
        .channel(y)
        .or_else(|| (!r.names.is_empty()).then_some(0))
        .ok_or_else(|| crate::plot::DrawError::from("no channel to plot"))?;
    let zi = r.channel(z);
    let f_rot = r.rpm / 60.0;
    Ok(ResponseFigure {
        title: title.to_string(),
        t: (0..r.len()).map(|j| r.time(j)).collect(),
        y_um: r.channels[yi].iter().map(|v| v * 1e6).collect(),
        z_um: zi.map(|i| r.channels[i].iter().map(|v| v * 1e6).collect()),
        spectrum: line_spectrum(&r.channels[yi], r.fs_hz, f_rot)
            .into_iter()
            .map(|(f, a)| (f, a * 1e6))
            .collect(),
        rpm: r.rpm,
        marks: vec![],
    })
}
