//! Figures (SVG or PNG by file extension), drawn with plotters and the bundled DejaVu Sans
//! font (registered once; PNG text would panic without a font and the default plotters
//! build needs fontconfig). Every figure is written to a temporary file and renamed.

use crate::modal::{rpm_to_rad_s, ModalReport, Whirl};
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
    /// Drawing or writing failed.
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// Output path.
        path: String,
        /// Backend message.
        message: String,
    },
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

/// A chart with the layout every panel here uses: margins, label areas, axis titles and
/// 12-pt labels, drawn on `area` over `x` × `y`.
pub fn panel<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: &str,
    y_desc: &str,
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, String> {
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
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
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
    let name = crate::report::order_name(order);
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

/// Bode plot of an unbalance response: p-p amplitude (µm) and phase (deg) against speed.
pub struct BodeFigure<'a>(pub &'a crate::dynamics::UnbalanceResponse);

impl Figure for BodeFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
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

/// Draw a Bode plot to a file.
pub fn bode(r: &crate::dynamics::UnbalanceResponse, path: &Path) -> Result<(), PlotError> {
    render(&BodeFigure(r), path, (900, 700))
}

/// Colour of a severity class in the trend figure's bands.
fn class_colour(s: crate::dataset::Severity) -> RGBColor {
    use crate::dataset::Severity;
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
pub struct TrendFigure<'a>(pub &'a crate::trend::Trend);

impl Figure for TrendFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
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
            let mid = |w: &crate::trend::WindowDiagnosis| w.t0_s + 0.5 * width;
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
pub fn trend_figure(trend: &crate::trend::Trend, path: &Path) -> Result<(), PlotError> {
    render(&TrendFigure(trend), path, (1000, 700))
}
