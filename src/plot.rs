//! Figures (SVG or PNG by file extension), drawn with plotters and the bundled DejaVu Sans
//! font (registered once; PNG text would panic without a font and the default plotters
//! build needs fontconfig). Every figure is written to a temporary file and renamed.

use crate::modal::{rpm_to_rad_s, ModalReport, Whirl};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Plot failure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Extension is not `.svg` or `.png`.
    #[error("plot file {0} must end in .svg or .png")]
    Extension(String),
    /// Drawing or writing failed.
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// Output path.
        path: String,
        /// Backend message.
        message: String,
    },
}

fn register_font() {
    REGISTER.call_once(|| {
        // The font is embedded and valid; a failure would only lose text, not panic.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Output format of a figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics.
    Svg,
    /// Portable network graphics.
    Png,
}

/// Format from a path's extension.
pub fn format_of(path: &Path) -> Result<Format, PlotError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => Err(PlotError::Extension(path.display().to_string())),
    }
}

fn temp_path(path: &Path, format: Format) -> PathBuf {
    let ext = match format {
        Format::Svg => "svg",
        Format::Png => "png",
    };
    path.with_extension(format!("tmp-{}.{ext}", std::process::id()))
}

/// A figure that can be drawn on any plotters backend.
pub trait Figure {
    /// Draw onto the root area.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Convert any displayable drawing error into a message.
pub fn msg<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Draw a figure to `path` (SVG or PNG by extension) via a temporary file and a rename.
pub fn render<F: Figure>(figure: &F, path: &Path, size: (u32, u32)) -> Result<(), PlotError> {
    register_font();
    let format = format_of(path)?;
    let tmp = temp_path(path, format);
    let err = |m: String| PlotError::Draw {
        path: path.display().to_string(),
        message: m,
    };
    let result = match format {
        Format::Svg => {
            let root = SVGBackend::new(&tmp, size).into_drawing_area();
            figure.draw(&root).and_then(|_| root.present().map_err(msg))
        }
        Format::Png => {
            let root = BitMapBackend::new(&tmp, size).into_drawing_area();
            figure.draw(&root).and_then(|_| root.present().map_err(msg))
        }
    };
    if let Err(m) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(err(m));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(e.to_string())
    })
}

/// Draw a figure to an in-memory SVG string (for HTML reports).
pub fn to_svg_string<F: Figure>(figure: &F, size: (u32, u32)) -> Result<String, PlotError> {
    register_font();
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        figure
            .draw(&root)
            .and_then(|_| root.present().map_err(msg))
            .map_err(|m| PlotError::Draw {
                path: "<svg string>".into(),
                message: m,
            })?;
    }
    Ok(out)
}

struct CampbellFigure<'a>(&'a ModalReport);

impl Figure for CampbellFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let r = self.0;
        root.fill(&WHITE).map_err(msg)?;
        let rpm_max = r.campbell.rpm.last().copied().unwrap_or(1.0).max(1.0);
        let f_max = r
            .campbell
            .modes
            .iter()
            .flatten()
            .filter(|m| m.damping_ratio < crate::modal::CRITICAL_DAMPING_CUTOFF)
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
                            m.whirl == whirl
                                && m.damping_ratio < crate::modal::CRITICAL_DAMPING_CUTOFF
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

/// Campbell diagram: damped natural frequencies (ζ < 0.5) against speed, forward (blue) and
/// backward (red) branches, the 1X line, and the undamped critical speeds marked with crosses.
pub fn campbell(report: &ModalReport, path: &Path) -> Result<(), PlotError> {
    render(&CampbellFigure(report), path, (900, 600))
}
