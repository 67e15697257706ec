//! Windowed diagnosis of a long record: a trend of consecutive windows.
//!
//! ```text
//! signal.csv ─CsvStream::next_window(n)→ Signal (n rows) ─diagnose→ WindowDiagnosis ─┐
//!            (bounded memory: one window at a time)                                 ├→ Trend
//! Signal ─(in memory: cut into windows of n rows)──────────diagnose→ WindowDiagnosis ─┘   + TrendSummary
//! ```
//!
//! Windows are `n = round(window_s · fs)` rows long, back to back from the first row; a
//! trailing part shorter than `n` is not diagnosed (it is read and checked). Each window is
//! diagnosed by [`crate::diagnose::diagnose`] with the same parameters. The streamed trend
//! ([`trend_stream`]) equals the in-memory one ([`trend_of_signal`]) window for window and
//! bit for bit when the record has no tacho column (with one, each streamed window takes
//! the speed of its own pulses: see [`CsvStream`]).
//!
//! Memory of [`trend_stream`]: one window of samples plus one [`WindowDiagnosis`] (a few
//! hundred bytes) per window, independent of the file length otherwise.

mod figure;

pub use figure::{trend_figure, TrendFigure};

use crate::dataset::Severity;
use crate::diagnose::{
    Context, DiagnoseError, DiagnoseParams, Diagnoser, DiagnosisReport, ValidDiagnoseParams,
};
use crate::features::Feature;
use crate::signal::{CsvStream, MotionForm, Signal, SignalError, SpeedSource};
use serde::Serialize;
use std::collections::BTreeMap;

/// Fewest samples in a window.
pub const MIN_WINDOW_SAMPLES: usize = 64;

/// Errors of a trend.
#[derive(Debug, thiserror::Error)]
pub enum TrendError {
    /// A bad parameter (window length): user input.
    #[error("{0}")]
    Params(#[source] crate::error::ParamError),
    /// A bad diagnosis parameter (speed, revolutions): user input.
    #[error(transparent)]
    Diagnose(Box<DiagnoseError>),
    /// Reading the record failed (file, line and column in the message): user input.
    #[error(transparent)]
    Signal(#[from] SignalError),
    /// The diagnosis of one window failed.
    #[error("window {index} (t0 = {t0_s} s): {error}")]
    Window {
        /// 0-based window index.
        index: usize,
        /// Window start (s).
        t0_s: f64,
        /// Why (in the message, not a `source()`, so a chain prints it once; boxed, the
        /// diagnosis error is large).
        error: Box<DiagnoseError>,
    },
}

impl TrendError {
    /// Whether the error comes from the input (file, parameters) rather than the program.
    pub fn is_input(&self) -> bool {
        match self {
            TrendError::Params(_) | TrendError::Signal(_) | TrendError::Diagnose(_) => true,
            TrendError::Window { error, .. } => error.is_input(),
        }
    }
}

/// Parameters of a trend.
#[derive(Debug, Clone, PartialEq)]
pub struct TrendParams {
    /// Window length (s), > 0; the window has `round(window_s · fs)` samples.
    pub window_s: f64,
    /// Parameters of each window's diagnosis.
    pub diagnose: DiagnoseParams,
}

impl TrendParams {
    /// Check the parameters for a record of `rows` samples at `fs_hz`: the samples per
    /// window n = round(`window_s` · fs), an error unless `window_s` is finite > 0 and
    /// 64 ≤ n ≤ rows, and the checked diagnosis parameters of every window.
    pub fn check(
        &self,
        fs_hz: f64,
        rows: usize,
    ) -> Result<(usize, ValidDiagnoseParams), TrendError> {
        let w = self.window_s;
        if !(w.is_finite() && w > 0.0) {
            return Err(TrendError::Params(crate::error::ParamError::new(
                "window_s",
                "the window length",
                format!("must be > 0 s, got {w}"),
            )));
        }
        let diagnose = self
            .diagnose
            .clone()
            .validate()
            .map_err(|e| TrendError::Diagnose(Box::new(e)))?;
        let n = (w * fs_hz).round();
        if !(n >= MIN_WINDOW_SAMPLES as f64 && n <= rows as f64) {
            return Err(TrendError::Params(crate::error::ParamError::new(
                "window_s",
                "the window length",
                format!("{w} s gives {n} samples per window; the record has {rows} (need {MIN_WINDOW_SAMPLES} ≤ window ≤ record)"
            ))));
        }
        Ok((n as usize, diagnose))
    }

    /// [`TrendParams::check`], with the diagnosis context of every window (one-record
    /// readings: no baselines).
    fn context(&self, fs_hz: f64, rows: usize) -> Result<(usize, Context), TrendError> {
        let (n, params) = self.check(fs_hz, rows)?;
        Ok((
            n,
            Context {
                params,
                baselines: Vec::new(),
            },
        ))
    }
}

/// The diagnosis of one window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WindowDiagnosis {
    /// 0-based index.
    pub index: usize,
    /// Time of the window's first sample (s).
    pub t0_s: f64,
    /// Speed (rev/min).
    pub rpm: f64,
    /// Where the speed came from.
    pub rpm_source: SpeedSource,
    /// Most probable severity class (behind the evidence gate).
    pub severity: Severity,
    /// Class probabilities behind the evidence gate, tight → severe.
    pub probabilities: BTreeMap<Severity, f64>,
    /// P(loose) of the model alone, before the evidence gate.
    pub model_loose_probability: f64,
    /// P(loose) behind the evidence gate.
    pub loose_probability: f64,
    /// 1X amplitude of the vertical channel (µm); `None` when not measured.
    pub amp_1x_um: Option<f64>,
    /// Peak-to-peak of the vertical channel (µm).
    pub pp_um: f64,
    /// Motion form (P-1, P-2, …).
    pub motion_form: MotionForm,
    /// Whether confounder-proof line evidence (fractional or 3X–6X lines) is present.
    pub robust_evidence: bool,
    /// The diagnosis's warnings.
    pub warnings: Vec<String>,
}

impl WindowDiagnosis {
    /// The trend row of a window's report.
    pub fn from_report(index: usize, t0_s: f64, r: &DiagnosisReport) -> Result<Self, TrendError> {
        let (severity, rpm_source) = (r.severity, r.rpm_source);
        Ok(WindowDiagnosis {
            index,
            t0_s,
            rpm: r.rpm,
            rpm_source,
            severity,
            probabilities: r.probabilities.clone(),
            model_loose_probability: r.model_loose_probability,
            loose_probability: r.loose_probability,
            amp_1x_um: r.feature(Feature::Amp1x).map(|a| a * 1e6),
            pp_um: r.pp_um,
            motion_form: r.motion_form,
            robust_evidence: r.nonlinearity.robust.present,
            warnings: r.warnings.clone(),
        })
    }
}

/// What the windows say together.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrendSummary {
    /// Windows diagnosed.
    pub windows: usize,
    /// The first window classed loose (any class but tight).
    pub first_flagged: Option<usize>,
    /// Its start (s).
    pub first_flagged_t0_s: Option<f64>,
    /// The worst window: highest class, then highest P(loose); the earliest on a tie.
    pub worst: Option<usize>,
    /// Share of windows in each class (0–1), every class listed.
    pub class_share: BTreeMap<Severity, f64>,
}

impl TrendSummary {
    /// Summarise the windows.
    pub fn of(windows: &[WindowDiagnosis]) -> Self {
        let first = windows.iter().find(|w| w.severity != Severity::Tight);
        let mut worst: Option<&WindowDiagnosis> = None;
        for w in windows {
            let better = worst.is_none_or(|b| {
                (w.severity, w.loose_probability)
                    .partial_cmp(&(b.severity, b.loose_probability))
                    .is_some_and(|o| o == std::cmp::Ordering::Greater)
            });
            if better {
                worst = Some(w);
            }
        }
        let n = windows.len().max(1) as f64;
        let class_share = Severity::ALL
            .into_iter()
            .map(|s| {
                let k = windows.iter().filter(|w| w.severity == s).count();
                (s, k as f64 / n)
            })
            .collect();
        TrendSummary {
            windows: windows.len(),
            first_flagged: first.map(|w| w.index),
            first_flagged_t0_s: first.map(|w| w.t0_s),
            worst: worst.map(|w| w.index),
            class_share,
        }
    }
}

/// A windowed diagnosis of a record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trend {
    /// The record (file name or origin).
    pub source: String,
    /// Sampling rate (Hz).
    pub fs_hz: f64,
    /// Requested window length (s).
    pub window_s: f64,
    /// Samples per window.
    pub window_samples: usize,
    /// Rows in the record.
    pub rows: usize,
    /// Trailing rows not diagnosed (fewer than a window).
    pub rows_unused: usize,
    /// One entry per window, in time order.
    pub windows: Vec<WindowDiagnosis>,
    /// The summary.
    pub summary: TrendSummary,
}

/// Progress of [`trend_stream`], reported after each window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Windows diagnosed so far.
    pub windows_done: usize,
    /// Windows in the record.
    pub windows_total: usize,
    /// Rows parsed so far.
    pub rows_read: usize,
    /// Rows in the record.
    pub rows_total: usize,
}

fn diagnose_window(
    index: usize,
    w: &Signal,
    diagnoser: &Diagnoser,
    context: &Context,
) -> Result<WindowDiagnosis, TrendError> {
    let r = diagnoser
        .diagnose(w, context)
        .map_err(|error| TrendError::Window {
            index,
            t0_s: w.t0_s(),
            error: Box::new(error),
        })?;
    WindowDiagnosis::from_report(index, w.t0_s(), &r)
}

/// The trend of a record in memory: windows of `n` samples cut from `signal` (its speed,
/// if any, given to every window). The reference for [`trend_stream`].
pub fn trend_of_signal(
    signal: &Signal,
    source: &str,
    diagnoser: &Diagnoser,
    params: &TrendParams,
) -> Result<Trend, TrendError> {
    let (n, context) = params.context(signal.fs_hz(), signal.len())?;
    let mut windows = Vec::new();
    for (i, start) in (0..=signal.len() - n).step_by(n).enumerate() {
        let s = signal.window(start, n)?;
        windows.push(diagnose_window(i, &s, diagnoser, &context)?);
    }
    let summary = TrendSummary::of(&windows);
    Ok(Trend {
        source: source.to_string(),
        fs_hz: signal.fs_hz(),
        window_s: params.window_s,
        window_samples: n,
        rows: signal.len(),
        rows_unused: signal.len() - windows.len() * n,
        windows,
        summary,
    })
}

/// The trend of a record read window by window from `stream` (bounded memory: see the
/// [module docs](self)); `progress` is called after each window.
pub fn trend_stream(
    mut stream: CsvStream,
    diagnoser: &Diagnoser,
    params: &TrendParams,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Trend, TrendError> {
    let rows = stream.rows();
    let (n, context) = params.context(stream.fs_hz(), rows)?;
    let total = rows / n;
    let mut windows = Vec::with_capacity(total);
    while let Some(w) = stream.next_window(n)? {
        let i = windows.len();
        windows.push(diagnose_window(i, &w, diagnoser, &context)?);
        progress(&Progress {
            windows_done: windows.len(),
            windows_total: total,
            rows_read: stream.rows_read(),
            rows_total: rows,
        });
    }
    let summary = TrendSummary::of(&windows);
    Ok(Trend {
        source: stream.origin().to_string(),
        fs_hz: stream.fs_hz(),
        window_s: params.window_s,
        window_samples: n,
        rows,
        rows_unused: rows - windows.len() * n,
        windows,
        summary,
    })
}

impl Trend {
    /// Plain-text table and summary (rev/min, µm, probabilities in %).
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{}: {} windows of {} s ({} samples at {:.3} Hz); {} trailing rows not diagnosed",
            self.source,
            self.windows.len(),
            self.window_s,
            self.window_samples,
            self.fs_hz,
            self.rows_unused
        );
        let _ = writeln!(
            s,
            "window   t0 (s)  speed (rev/min)  source     severity  p(class)  P(loose) model → gated  1X (µm)  p-p (µm)  motion  evidence  warnings"
        );
        for w in &self.windows {
            let src = match w.rpm_source {
                SpeedSource::Given => "given".to_string(),
                SpeedSource::Tacho => "tacho".to_string(),
                SpeedSource::Estimated { confidence } => format!("est {confidence:.2}"),
            };
            let p = w.probabilities.get(&w.severity).copied().unwrap_or(0.0);
            let _ = writeln!(
                s,
                "{:>6} {:>8.2} {:>16.1}  {:<9}  {:<8}  {:>7.0} %  {:>8.0} % → {:>5.0} %     {:>7}  {:>8.1}  {:<6}  {:<8}  {}",
                w.index,
                w.t0_s,
                w.rpm,
                src,
                w.severity.name(),
                p * 100.0,
                w.model_loose_probability * 100.0,
                w.loose_probability * 100.0,
                w.amp_1x_um.map_or("–".to_string(), |a| format!("{a:.2}")),
                w.pp_um,
                w.motion_form,
                if w.robust_evidence { "yes" } else { "no" },
                w.warnings.len()
            );
        }
        let sm = &self.summary;
        match (sm.first_flagged, sm.first_flagged_t0_s) {
            (Some(i), Some(t)) => {
                let _ = writeln!(s, "first window classed loose: {i} (t0 = {t:.2} s)");
            }
            _ => {
                let _ = writeln!(s, "first window classed loose: none");
            }
        }
        if let Some(w) = sm.worst.and_then(|i| self.windows.get(i)) {
            let _ = writeln!(
                s,
                "worst window: {} (t0 = {:.2} s): {}, P(loose) {:.0} %",
                w.index,
                w.t0_s,
                w.severity.name(),
                w.loose_probability * 100.0
            );
        }
        let shares: Vec<String> = sm
            .class_share
            .iter()
            .map(|(c, v)| format!("{} {:.0} %", c.name(), v * 100.0))
            .collect();
        let _ = writeln!(s, "windows per class: {}", shares.join(", "));
        let warned = self
            .windows
            .iter()
            .filter(|w| !w.warnings.is_empty())
            .count();
        if warned > 0 {
            let _ = writeln!(
                s,
                "{warned} window(s) with warnings (see --json for the text)"
            );
        }
        s
    }
}
