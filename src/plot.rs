//! Figures (SVG or PNG by file extension), drawn with plotters and the bundled DejaVu Sans
//! font (registered once; PNG text would panic without a font and the default plotters
//! build needs fontconfig). Every figure is written to a temporary file and renamed.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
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
    /// Drawing failed.
    #[error("cannot draw {path}: {source}")]
    Draw {
        /// Output path.
        path: String,
        /// The drawing error.
        source: DrawError,
    },
    /// The drawn file could not be moved into place.
    #[error("cannot draw {path}: {source}")]
    Io {
        /// Output path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
}

/// A drawing failure of a figure: the plotting backend's error (whose type depends on
/// the backend, so it is kept as its description) or the figure's own reason.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct DrawError(pub String);

impl From<&str> for DrawError {
    fn from(m: &str) -> Self {
        DrawError(m.to_string())
    }
}

impl From<String> for DrawError {
    fn from(m: String) -> Self {
        DrawError(m)
    }
}

impl PlotError {
    /// A figure that cannot be written is a problem of the output path given.
    pub fn is_input(&self) -> bool {
        true
    }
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
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError>;
}

/// A plotting backend's error as a [`DrawError`] (its description: the error type is
/// generic over the backend and need not be `'static`).
pub fn msg<E: std::fmt::Debug>(e: E) -> DrawError {
    DrawError(format!("{e:?}"))
}

/// Draw a figure to `path` (SVG or PNG by extension) via a temporary file and a rename.
pub fn render<F: Figure>(figure: &F, path: &Path, size: (u32, u32)) -> Result<(), PlotError> {
    register_font();
    let format = format_of(path)?;
    let tmp = temp_path(path, format);
    let err = |source: DrawError| PlotError::Draw {
        path: path.display().to_string(),
        source,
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
    std::fs::rename(&tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        PlotError::Io {
            path: path.display().to_string(),
            source,
        }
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
            .map_err(|source| PlotError::Draw {
                path: "<svg string>".into(),
                source,
            })?;
    }
    Ok(out)
}

/// A chart with the layout every panel here uses: margins, label areas, axis titles and
/// 12-pt labels, drawn on `area` over `x` × `y`.
pub fn panel<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: &str,
    y_desc: &str,
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, DrawError> {
    let mut ch = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(56)
        .build_cartesian_2d(x, y)
        .map_err(msg)?;
    ch.configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(msg)?;
    Ok(ch)
}

/// Data of the paper's figure layout (Ma et al. 2011, Figs 5–10): waveform, amplitude
/// spectrum, orbit, top to bottom.
#[derive(Debug, Clone)]
pub struct ResponseFigure {
    /// Title (case description).
    pub title: String,
    /// Time (s).
    pub t: Vec<f64>,
    /// Vertical displacement (µm).
    pub y_um: Vec<f64>,
    /// Horizontal displacement (µm), if measured.
    pub z_um: Option<Vec<f64>>,
    /// Spectrum: frequency (Hz) and amplitude (µm, 0-peak).
    pub spectrum: Vec<(f64, f64)>,
    /// Rotor speed (rev/min), for the order axis labels; 0 = unknown.
    pub rpm: f64,
    /// Orders to mark on the spectrum (e.g. 1/3, 2/3, 1, 4/3).
    pub marks: Vec<f64>,
}

impl Figure for ResponseFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), crate::plot::DrawError> {
        root.fill(&WHITE).map_err(msg)?;
        let root = root.titled(&self.title, ("sans-serif", 20)).map_err(msg)?;
        let panels = root.split_evenly((3, 1));
        // Waveform.
        let (t0, t1) = (
            self.t.first().copied().unwrap_or(0.0),
            self.t.last().copied().unwrap_or(1.0).max(1e-9),
        );
        let (ymin, ymax) = bounds(&self.y_um);
        let mut ch = panel(&panels[0], t0..t1, ymin..ymax, "t (s)", "y (µm)")?;
        ch.draw_series(LineSeries::new(
            self.t.iter().copied().zip(self.y_um.iter().copied()),
            BLUE.stroke_width(1),
        ))
        .map_err(msg)?;
        // Spectrum: x in orders of the rotor speed when it is known, the present lines named.
        let fx = if self.rpm > 0.0 { self.rpm / 60.0 } else { 1.0 };
        let x_of = |f: f64| f / fx;
        let x_hi = self
            .spectrum
            .last()
            .map(|p| x_of(p.0))
            .unwrap_or(1.0)
            .min(if self.rpm > 0.0 { 5.0 } else { f64::INFINITY })
            .max(1e-9);
        let shown: Vec<(f64, f64)> = self
            .spectrum
            .iter()
            .map(|&(f, a)| (x_of(f), a))
            .filter(|p| p.0 <= x_hi)
            .collect();
        let a_max = shown.iter().map(|p| p.1).fold(1e-12, f64::max);
        let a_hi = a_max * 1.2;
        let rpm = self.rpm;
        let x_desc = if rpm > 0.0 {
            format!("order (× rotor speed, 1X = {fx:.2} Hz)")
        } else {
            "frequency (Hz)".to_string()
        };
        let mut ch = panel(&panels[1], 0.0..x_hi, 0.0..a_hi, &x_desc, "amplitude (µm)")?;
        if rpm > 0.0 {
            for &o in self.marks.iter().filter(|&&o| o <= x_hi) {
                ch.draw_series(LineSeries::new(
                    [(o, 0.0), (o, a_hi)],
                    RGBColor(200, 200, 200).stroke_width(1),
                ))
                .map_err(msg)?;
            }
        }
        ch.draw_series(
            shown
                .iter()
                .map(|&(x, a)| PathElement::new([(x, 0.0), (x, a)], BLUE.stroke_width(1))),
        )
        .map_err(msg)?;
        if rpm > 0.0 {
            let label = TextStyle::from(("sans-serif", 12).into_font())
                .pos(Pos::new(HPos::Center, VPos::Bottom));
            ch.draw_series(
                present_lines(&shown, a_max)
                    .into_iter()
                    .map(|(o, a)| Text::new(line_label(o), (o, a + 0.02 * a_hi), label.clone())),
            )
            .map_err(msg)?;
        }
        // Orbit (or y against itself delayed when z is absent): the same µm per pixel on
        // both axes, centred on the orbit.
        match &self.z_um {
            Some(z) => {
                let (w, h) = panels[2].dim_in_pixel();
                let (zr, yr) = equal_scale_ranges(bounds(z), (ymin, ymax), plot_pixels(w, h));
                let mut ch = panel(&panels[2], zr, yr, "z (µm)", "y (µm)")?;
                ch.draw_series(LineSeries::new(
                    z.iter().copied().zip(self.y_um.iter().copied()),
                    RED.stroke_width(1),
                ))
                .map_err(msg)?;
            }
            None => {
                panels[2]
                    .draw(&Text::new(
                        "no horizontal channel: orbit unavailable",
                        (20, 20),
                        ("sans-serif", 14),
                    ))
                    .map_err(msg)?;
            }
        }
        Ok(())
    }
}

/// Spectral lines worth naming: local maxima (DC excluded) of at least 5 % of the largest
/// shown amplitude, the 8 strongest, none within 0.08 order of a stronger one.
fn present_lines(shown: &[(f64, f64)], a_max: f64) -> Vec<(f64, f64)> {
    let mut peaks: Vec<(f64, f64)> = shown
        .windows(3)
        .filter(|w| w[1].0 > 0.0 && w[1].1 >= w[0].1 && w[1].1 >= w[2].1 && w[1].1 >= 0.05 * a_max)
        .map(|w| w[1])
        .collect();
    peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut kept: Vec<(f64, f64)> = Vec::new();
    for p in peaks {
        if kept.len() == 8 {
            break;
        }
        if kept.iter().all(|k| (k.0 - p.0).abs() >= 0.08) {
            kept.push(p);
        }
    }
    kept
}

/// The name of a line at `order`: `1X`, `2X`, `X/2`, `X/3`, `3X/2`, … (`0.437X` off the
/// fractions with denominators up to 12).
fn line_label(order: f64) -> String {
    let name = crate::signal::order::order_name(order);
    match name.strip_prefix("1X/") {
        Some(den) => format!("X/{den}"),
        None => name,
    }
}

/// The plotting area (pixels) of a [`panel`] drawn on a `w × h` area: less the 8-px margins
/// and the 56-px y and 32-px x label areas.
fn plot_pixels(w: u32, h: u32) -> (f64, f64) {
    (
        (w as f64 - 2.0 * 8.0 - 56.0).max(1.0),
        (h as f64 - 2.0 * 8.0 - 32.0).max(1.0),
    )
}

/// Axis ranges with the same data units per pixel on both axes for a plotting area of
/// `px = (width, height)` pixels, each centred on its data range and wide enough for both.
pub fn equal_scale_ranges(
    x: (f64, f64),
    y: (f64, f64),
    px: (f64, f64),
) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let per_px = ((x.1 - x.0) / px.0).max((y.1 - y.0) / px.1);
    let (xc, yc) = ((x.0 + x.1) / 2.0, (y.0 + y.1) / 2.0);
    let (hx, hy) = (per_px * px.0 / 2.0, per_px * px.1 / 2.0);
    (xc - hx..xc + hx, yc - hy..yc + hy)
}

/// A padded (5 %) range of finite values, (−1, 1) when there are none.
pub fn bounds(v: &[f64]) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Draw the paper-layout figure to a file (SVG or PNG).
pub fn response_figure(fig: &ResponseFigure, path: &Path) -> Result<(), PlotError> {
    render(fig, path, (900, 1000))
}
