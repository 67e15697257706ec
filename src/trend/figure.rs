//! The figure of a windowed diagnosis ([`TrendFigure`]), drawn with the [`crate::plot`] toolkit.

use super::{Trend, WindowDiagnosis};
use crate::dataset::Severity;
use crate::plot::{msg, panel, render, Figure, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Colour of a severity class in the trend figure's bands.
fn class_colour(s: Severity) -> RGBColor {
    match s {
        Severity::Tight => RGBColor(200, 235, 200),
        Severity::Slight => RGBColor(255, 240, 180),
        Severity::Moderate => RGBColor(255, 205, 150),
        Severity::Severe => RGBColor(245, 165, 165),
    }
}

/// The trend of a windowed diagnosis: P(loose) before and after the evidence gate (top)
/// and the 1X amplitude in µm (bottom) against the window start time, each window's
/// class as a coloured band behind both.
pub struct TrendFigure<'a>(pub &'a Trend);

impl Figure for TrendFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), crate::plot::DrawError> {
        let tr = self.0;
        root.fill(&WHITE).map_err(msg)?;
        let title = format!(
            "{}: {} windows of {} s (bands: tight / slight / moderate / severe)",
            tr.source,
            tr.windows.len(),
            tr.window_s
        );
        let root = root.titled(&title, ("sans-serif", 16)).map_err(msg)?;
        let panels = root.split_evenly((2, 1));
        let width = tr.window_samples as f64 / tr.fs_hz;
        let t0 = tr.windows.first().map_or(0.0, |w| w.t0_s);
        let t1 = tr
            .windows
            .last()
            .map_or(1.0, |w| w.t0_s + width)
            .max(t0 + 1e-9);
        let amps: Vec<f64> = tr.windows.iter().filter_map(|w| w.amp_1x_um).collect();
        let a_hi = amps.iter().copied().fold(0.0, f64::max).max(1e-9) * 1.1;
        let specs: [(&str, f64); 2] = [("P(loose) (%)", 100.0), ("1X amplitude (µm)", a_hi)];
        for (k, (area, (y_desc, y_hi))) in panels.iter().zip(specs).enumerate() {
            let mut ch = panel(area, t0..t1, 0.0..y_hi, "window start t (s)", y_desc)?;
            ch.draw_series(tr.windows.iter().map(|w| {
                Rectangle::new(
                    [(w.t0_s, 0.0), (w.t0_s + width, y_hi)],
                    class_colour(w.severity).filled(),
                )
            }))
            .map_err(msg)?;
            let mid = |w: &WindowDiagnosis| w.t0_s + 0.5 * width;
            if k == 0 {
                ch.draw_series(LineSeries::new(
                    tr.windows
                        .iter()
                        .map(|w| (mid(w), w.model_loose_probability * 100.0)),
                    BLACK.mix(0.5).stroke_width(1),
                ))
                .map_err(msg)?
                .label("model alone")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.mix(0.5)));
                ch.draw_series(LineSeries::new(
                    tr.windows
                        .iter()
                        .map(|w| (mid(w), w.loose_probability * 100.0)),
                    BLUE.stroke_width(2),
                ))
                .map_err(msg)?
                .label("behind the evidence gate")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLUE.stroke_width(2)));
                ch.configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 12))
                    .draw()
                    .map_err(msg)?;
            } else {
                ch.draw_series(LineSeries::new(
                    tr.windows
                        .iter()
                        .filter_map(|w| w.amp_1x_um.map(|a| (mid(w), a))),
                    RED.stroke_width(2),
                ))
                .map_err(msg)?;
            }
        }
        Ok(())
    }
}

/// Draw the trend figure of a windowed diagnosis to a file (SVG or PNG), atomically.
pub fn trend_figure(trend: &Trend, path: &Path) -> Result<(), PlotError> {
    render(&TrendFigure(trend), path, (1000, 700))
}
