//! The comparison figure of a measured and a simulated response (waveform, line spectrum,
//! orbit), drawn with the [`crate::plot`] toolkit.

use super::IdentifyError;
use crate::features::FeatureVector;

/// Spectral lines `(order, amplitude µm)`.
pub type LineList = Vec<(f64, f64)>;

/// A waveform of the comparison figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Waveform {
    /// Times (s).
    pub t_s: Vec<f64>,
    /// Vertical displacement (µm).
    pub y_um: Vec<f64>,
    /// Horizontal displacement (µm), when there is a second channel.
    pub z_um: Option<Vec<f64>>,
}

/// Measured against fitted: waveform, spectrum (orders), orbit.
pub struct ComparisonFigure {
    /// Title.
    pub title: String,
    /// Measured.
    pub measured: Waveform,
    /// Fitted simulation.
    pub fitted: Waveform,
    /// Line spectrum (order, amplitude µm) of the measured y.
    pub measured_lines: LineList,
    /// Line spectrum of the fitted y.
    pub fitted_lines: LineList,
}

impl ComparisonFigure {
    /// The measured record against the fitted simulation: the last 10 revolutions of the
    /// measured y (and z) and of the fit's first (and second) probe, and the line spectra
    /// of both y in orders of the measured speed.
    pub fn new(
        signal: &crate::signal::Signal,
        fv: &FeatureVector,
        fit: &crate::dynamics::Response,
    ) -> Result<Self, IdentifyError> {
        let f_rot = fv.speed.rpm() / 60.0;
        let find = |n: &str| signal.channels().iter().find(|c| c.name == n);
        let y = find(&fv.y_channel)
            .ok_or_else(|| IdentifyError::Input("vertical channel missing".into()))?;
        let z = fv.z_channel.as_deref().and_then(find);
        let fs = signal.fs_hz();
        let keep = |n: usize, fs: f64| n.saturating_sub(((10.0 / f_rot) * fs) as usize);
        let sm = keep(y.samples_m.len(), fs);
        let um = |v: &[f64]| v.iter().map(|x| x * 1e6).collect::<Vec<f64>>();
        let mut planner = crate::signal::SpectrumPlanner::new();
        let mut spec = |x: &[f64], fs: f64| {
            planner
                .line_spectrum(x, fs, f_rot)
                .into_iter()
                .map(|(f, a)| (f / f_rot, a * 1e6))
                .collect::<Vec<_>>()
        };
        let sf = keep(fit.len(), fit.fs_hz);
        Ok(ComparisonFigure {
            title: "measured (blue) against the fitted simulation (red)".into(),
            measured: Waveform {
                t_s: (sm..y.samples_m.len()).map(|j| j as f64 / fs).collect(),
                y_um: um(y.samples_m.get(sm..).unwrap_or(&[])),
                z_um: z.map(|z| um(z.samples_m.get(sm..).unwrap_or(&[]))),
            },
            fitted: Waveform {
                t_s: (sf..fit.len()).map(|j| fit.time(j)).collect(),
                y_um: um(fit
                    .channels
                    .first()
                    .and_then(|c| c.get(sf..))
                    .unwrap_or(&[])),
                z_um: fit.channels.get(1).map(|c| um(c.get(sf..).unwrap_or(&[]))),
            },
            measured_lines: spec(&y.samples_m, fs),
            fitted_lines: spec(
                fit.channels.first().map(|c| &c[..]).unwrap_or(&[]),
                fit.fs_hz,
            ),
        })
    }
}

impl crate::plot::Figure for ComparisonFigure {
    fn draw<DB: plotters::prelude::DrawingBackend>(
        &self,
        root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), crate::plot::DrawError> {
        use crate::plot::msg;
        use plotters::prelude::*;
        root.fill(&WHITE).map_err(msg)?;
        let root = root.titled(&self.title, ("sans-serif", 18)).map_err(msg)?;
        let panels = root.split_evenly((3, 1));
        // Waveforms on a common time axis starting at 0.
        let shift = |t: &[f64]| {
            t.iter()
                .map(|x| x - t.first().copied().unwrap_or(0.0))
                .collect::<Vec<f64>>()
        };
        let (tm, tf) = (shift(&self.measured.t_s), shift(&self.fitted.t_s));
        let t_hi = tm
            .last()
            .copied()
            .unwrap_or(1.0)
            .min(tf.last().copied().unwrap_or(1.0))
            .max(1e-6);
        let all_y: Vec<f64> = self
            .measured
            .y_um
            .iter()
            .chain(&self.fitted.y_um)
            .copied()
            .collect();
        let (y0, y1) = crate::plot::bounds(&all_y);
        let mut ch = crate::plot::panel(&panels[0], 0.0..t_hi, y0..y1, "t (s)", "y (µm)")?;
        ch.draw_series(LineSeries::new(
            tm.iter()
                .copied()
                .zip(self.measured.y_um.iter().copied())
                .filter(|p| p.0 <= t_hi),
            BLUE,
        ))
        .map_err(msg)?
        .label("measured")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 14, y)], BLUE));
        ch.draw_series(LineSeries::new(
            tf.iter()
                .copied()
                .zip(self.fitted.y_um.iter().copied())
                .filter(|p| p.0 <= t_hi),
            RED,
        ))
        .map_err(msg)?
        .label("fitted simulation")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 14, y)], RED));
        ch.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(msg)?;
        let a_hi = self
            .measured_lines
            .iter()
            .chain(&self.fitted_lines)
            .filter(|p| p.0 <= 5.0)
            .map(|p| p.1)
            .fold(1e-9, f64::max)
            * 1.1;
        let mut ch =
            crate::plot::panel(&panels[1], 0.0..5.0, 0.0..a_hi, "order", "amplitude (µm)")?;
        for (spec, color, dx) in [
            (&self.measured_lines, BLUE, -0.01),
            (&self.fitted_lines, RED, 0.01),
        ] {
            ch.draw_series(
                spec.iter()
                    .filter(|p| p.0 <= 5.0)
                    .map(|&(o, a)| PathElement::new([(o + dx, 0.0), (o + dx, a)], color)),
            )
            .map_err(msg)?;
        }
        if let (Some(zm), Some(zf)) = (&self.measured.z_um, &self.fitted.z_um) {
            let all_z: Vec<f64> = zm.iter().chain(zf).copied().collect();
            let (z0, z1) = crate::plot::bounds(&all_z);
            let mut ch = crate::plot::panel(&panels[2], z0..z1, y0..y1, "z (µm)", "y (µm)")?;
            ch.draw_series(LineSeries::new(
                zm.iter().copied().zip(self.measured.y_um.iter().copied()),
                BLUE,
            ))
            .map_err(msg)?;
            ch.draw_series(LineSeries::new(
                zf.iter().copied().zip(self.fitted.y_um.iter().copied()),
                RED,
            ))
            .map_err(msg)?;
        }
        Ok(())
    }
}
