//! The Campbell diagram of a modal report ([`CampbellFigure`]), drawn with the [`crate::plot`]
//! toolkit.

use super::{rpm_to_rad_s, ModalReport, Whirl, CRITICAL_DAMPING_CUTOFF};
use crate::plot::{msg, render, Figure, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Campbell diagram of a modal report: damped natural frequencies (ζ below
/// [`CRITICAL_DAMPING_CUTOFF`]) against speed, forward (blue) and backward (red) branches,
/// the 1X line, and the undamped critical speeds marked with crosses.
pub struct CampbellFigure<'a>(pub &'a ModalReport);

impl Figure for CampbellFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), crate::plot::DrawError> {
        let r = self.0;
        root.fill(&WHITE).map_err(msg)?;
        let rpm_max = r.campbell.rpm.last().copied().unwrap_or(1.0).max(1.0);
        let f_max = r
            .campbell
            .modes
            .iter()
            .flatten()
            .filter(|m| m.damping_ratio < CRITICAL_DAMPING_CUTOFF)
            .map(|m| m.freq_hz())
            .fold(rpm_max / 60.0 * 1.5, f64::max)
            .min(rpm_max / 60.0 * 4.0);
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("Campbell diagram — {}", r.model),
                ("sans-serif", 22),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..rpm_max, 0.0..f_max)
            .map_err(msg)?;
        chart
            .configure_mesh()
            .x_desc("speed (rev/min)")
            .y_desc("damped natural frequency (Hz)")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(msg)?;
        for (whirl, color, name) in [
            (Whirl::Forward, BLUE, "forward"),
            (Whirl::Backward, RED, "backward"),
        ] {
            let pts: Vec<(f64, f64)> = r
                .campbell
                .rpm
                .iter()
                .zip(&r.campbell.modes)
                .flat_map(|(&rpm, ms)| {
                    ms.iter()
                        .filter(move |m| {
                            m.whirl == whirl && m.damping_ratio < CRITICAL_DAMPING_CUTOFF
                        })
                        .map(move |m| (rpm, m.freq_hz()))
                })
                .filter(|p| p.1 <= f_max)
                .collect();
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 2, color.filled())))
                .map_err(msg)?
                .label(name)
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
        }
        chart
            .draw_series(LineSeries::new(
                [(0.0, 0.0), (rpm_max, rpm_max / 60.0)],
                BLACK.stroke_width(1),
            ))
            .map_err(msg)?
            .label("1X")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK));
        for c in &r.critical_speeds {
            let f = rpm_to_rad_s(c.rpm) / (2.0 * std::f64::consts::PI);
            let color = if c.whirl == Whirl::Forward { BLUE } else { RED };
            chart
                .draw_series([Cross::new((c.rpm, f), 7, color.stroke_width(2))])
                .map_err(msg)?;
            chart
                .draw_series([Text::new(
                    format!("{:.0}", c.rpm),
                    (c.rpm, f + f_max * 0.03),
                    ("sans-serif", 13),
                )])
                .map_err(msg)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(msg)?;
        Ok(())
    }
}

/// Draw the Campbell diagram ([`CampbellFigure`]) to a file (SVG or PNG), atomically.
pub fn campbell_figure(report: &ModalReport, path: &Path) -> Result<(), PlotError> {
    render(&CampbellFigure(report), path, (900, 600))
}
