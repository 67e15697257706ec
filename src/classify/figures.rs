//! Confusion-matrix and reliability figures (draw with [`crate::plot::render`]).

use super::{ConfusionMatrix, ReliabilityBin};
use crate::plot::{msg, Figure};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Confusion matrix as a row-normalised heat map with the counts written in each cell.
pub struct ConfusionFigure<'a> {
    /// The matrix.
    pub matrix: &'a ConfusionMatrix,
    /// Title line.
    pub title: String,
}

impl Figure for ConfusionFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), crate::plot::DrawError> {
        root.fill(&WHITE).map_err(msg)?;
        let k = self.matrix.labels.len().max(1);
        // Tick at the middle of cell i; rows are drawn top-down, so the y axis is reversed.
        let name_at = |labels: Vec<String>, reversed: bool| {
            move |v: &f64| -> String {
                let i = v.floor();
                if (v - i - 0.5).abs() > 1e-9 || i < 0.0 || i as usize >= labels.len() {
                    return String::new();
                }
                let i = i as usize;
                let i = if reversed { labels.len() - 1 - i } else { i };
                labels[i].clone()
            }
        };
        let fmt_x = name_at(self.matrix.labels.clone(), false);
        let fmt_y = name_at(self.matrix.labels.clone(), true);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(14)
            .x_label_area_size(50)
            .y_label_area_size(90)
            .build_cartesian_2d(0.0..k as f64, 0.0..k as f64)
            .map_err(msg)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(2 * k + 1)
            .y_labels(2 * k + 1)
            .x_label_formatter(&fmt_x)
            .y_label_formatter(&fmt_y)
            .x_desc("predicted")
            .y_desc("true")
            .draw()
            .map_err(msg)?;
        for (t, row) in self.matrix.counts.iter().enumerate() {
            let total: u64 = row.iter().sum();
            for (p, &c) in row.iter().enumerate() {
                let frac = if total > 0 {
                    c as f64 / total as f64
                } else {
                    0.0
                };
                // Row t is drawn top-down: y from k − t − 1 to k − t.
                let y0 = (k - t - 1) as f64;
                let shade = (255.0 * (1.0 - 0.85 * frac)) as u8;
                let color = RGBColor(shade, shade, 255);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(p as f64, y0), (p as f64 + 1.0, y0 + 1.0)],
                        color.filled(),
                    )))
                    .map_err(msg)?;
                let text_color = if frac > 0.55 { WHITE } else { BLACK };
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{c}"),
                        (p as f64 + 0.42, y0 + 0.55),
                        ("sans-serif", 18).into_font().color(&text_color),
                    )))
                    .map_err(msg)?;
            }
        }
        Ok(())
    }
}

/// Reliability diagram: accuracy against mean confidence per bin, with the diagonal of
/// perfect calibration and the ECE in the title.
pub struct ReliabilityFigure<'a> {
    /// The bins.
    pub bins: &'a [ReliabilityBin],
    /// Expected calibration error.
    pub ece: f64,
    /// Title line.
    pub title: String,
}

impl Figure for ReliabilityFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), crate::plot::DrawError> {
        root.fill(&WHITE).map_err(msg)?;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("{} — ECE {:.3}", self.title, self.ece),
                ("sans-serif", 20),
            )
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .map_err(msg)?;
        chart
            .configure_mesh()
            .x_desc("confidence (top probability)")
            .y_desc("accuracy")
            .draw()
            .map_err(msg)?;
        chart
            .draw_series(self.bins.iter().filter(|b| b.count > 0).map(|b| {
                Rectangle::new(
                    [(b.lo + 0.005, 0.0), (b.hi - 0.005, b.accuracy)],
                    RGBColor(70, 110, 200).mix(0.7).filled(),
                )
            }))
            .map_err(msg)?
            .label("accuracy per bin")
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x, y - 5), (x + 12, y + 5)],
                    RGBColor(70, 110, 200).filled(),
                )
            });
        chart
            .draw_series(LineSeries::new(
                [(0.0, 0.0), (1.0, 1.0)],
                BLACK.stroke_width(1),
            ))
            .map_err(msg)?
            .label("perfect calibration")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 12, y)], BLACK));
        chart
            .draw_series(
                self.bins
                    .iter()
                    .filter(|b| b.count > 0)
                    .map(|b| Circle::new((b.confidence, b.accuracy), 4, RED.filled())),
            )
            .map_err(msg)?
            .label("(mean confidence, accuracy)")
            .legend(|(x, y)| Circle::new((x + 6, y), 4, RED.filled()));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(msg)?;
        Ok(())
    }
}
