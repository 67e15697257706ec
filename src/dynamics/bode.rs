//! The Bode plot of an unbalance response ([`BodeFigure`]), drawn with the [`crate::plot`]
//! toolkit.

use super::UnbalanceResponse;
use crate::plot::{msg, panel, render, Figure, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Bode plot of an unbalance response: p-p amplitude (µm) and phase (deg) against speed.
pub struct BodeFigure<'a>(pub &'a UnbalanceResponse);

impl Figure for BodeFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), crate::plot::DrawError> {
        let r = self.0;
        root.fill(&WHITE).map_err(msg)?;
        let root = root
            .titled("Unbalance response (tight pedestal)", ("sans-serif", 20))
            .map_err(msg)?;
        let panels = root.split_evenly((2, 1));
        let (x0, x1) = (
            r.rpm.first().copied().unwrap_or(0.0),
            r.rpm.last().copied().unwrap_or(1.0).max(1.0),
        );
        let a_hi = r
            .probes
            .iter()
            .flat_map(|p| p.pp_m.iter())
            .fold(1e-12f64, |a, v| a.max(*v))
            * 1e6
            * 1.1;
        let colors = [BLUE, RED, GREEN, BLACK, MAGENTA, CYAN];
        let mut ch = panel(&panels[0], x0..x1, 0.0..a_hi, "speed (rev/min)", "p-p (µm)")?;
        for (i, p) in r.probes.iter().enumerate() {
            let c = colors[i % colors.len()];
            ch.draw_series(LineSeries::new(
                r.rpm.iter().copied().zip(p.pp_m.iter().map(|v| v * 1e6)),
                c.stroke_width(2),
            ))
            .map_err(msg)?
            .label(p.name.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], c));
        }
        ch.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(msg)?;
        let mut ch = panel(
            &panels[1],
            x0..x1,
            -180.0..180.0,
            "speed (rev/min)",
            "phase (deg)",
        )?;
        for (i, p) in r.probes.iter().enumerate() {
            let c = colors[i % colors.len()];
            ch.draw_series(LineSeries::new(
                r.rpm.iter().copied().zip(p.phase_deg.iter().copied()),
                c.stroke_width(1),
            ))
            .map_err(msg)?;
        }
        Ok(())
    }
}

/// Draw the Bode plot ([`BodeFigure`]) to a file (SVG or PNG), atomically.
pub fn bode_figure(r: &UnbalanceResponse, path: &Path) -> Result<(), PlotError> {
    render(&BodeFigure(r), path, (900, 700))
}
