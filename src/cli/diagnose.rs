//! `rotordx diagnose` and `rotordx features`.

use super::CliError;
use clap::Args;
use rotordx::diagnose::{self, DiagnoseParams};
use rotordx::signal::{LengthUnit, ReadOptions, Signal};
use std::path::PathBuf;

/// A file without unit suffixes is read in `unit`, and the user is told so and why (stderr).
/// Every model input is scale-free, so the class does not depend on the unit; the p-p and the
/// zone do.
fn note_read_as(origin: &str, unit: LengthUnit) {
    let why = match unit {
        LengthUnit::M => format!(
            "as m, since its largest p-p is below {} (under 1 nm if it were µm)",
            rotordx::signal::UNLABELLED_METRES_MAX_PP
        ),
        LengthUnit::Mm => format!(
            "as mm, since its largest p-p is below {} (under 100 nm if it were µm)",
            rotordx::signal::UNLABELLED_MM_MAX_PP
        ),
        _ => "as µm".to_string(),
    };
    eprintln!(
        "note: {origin}: a displacement column has no unit suffix, so every displacement column is read {why}; the class does not depend on the unit, the p-p and the vibration zone do: give --unit m|mm|um or name the columns <name>_<unit>"
    );
}

/// Signal input options shared by `diagnose` and `features`.
#[derive(Debug, Clone, Args)]
pub struct SignalArgs {
    /// Signal CSV: `t_s,<name>_<unit>,…` (units m, mm, um, mil); `,` or `;`, `#` comments.
    pub signal: PathBuf,
    /// Vertical displacement column (name without unit suffix).
    #[arg(long)]
    pub y: Option<String>,
    /// Horizontal displacement column (optional; enables orbit features).
    #[arg(long)]
    pub z: Option<String>,
    /// Unit of the displacement columns, overriding the suffixes.
    #[arg(long, value_enum)]
    pub unit: Option<LengthUnit>,
    /// Sampling rate (Hz) when the file has no `t_s` column.
    #[arg(long)]
    pub fs: Option<f64>,
    /// Most data rows read from the signal file (a larger file is refused).
    #[arg(long, default_value_t = rotordx::signal::DEFAULT_MAX_ROWS)]
    pub max_rows: usize,
    /// Rotor speed (rev/min); else from a tacho/keyphasor column, else estimated.
    #[arg(long)]
    pub rpm: Option<f64>,
    /// Measuring axes of the first (--y) and second (--z) channel, in degrees from vertical
    /// (+y), positive towards +z: the record is rotated into vertical/horizontal first.
    /// API 670 X/Y probes are `45,-45`; default `0,90`.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_name = "A,B"
    )]
    pub probe_angles: Option<Vec<f64>>,
}

impl SignalArgs {
    /// Read the signal (`--fs`: a file without a time column).
    pub fn load(&self) -> Result<Signal, CliError> {
        self.load_from(&self.signal)
    }

    /// Read another file with the same options (a baseline record).
    pub fn load_from(&self, path: &std::path::Path) -> Result<Signal, CliError> {
        self.check_rpm()?;
        if path.is_dir() {
            return Err(CliError::input(anyhow::anyhow!(
                "{} is a directory, not a signal file",
                path.display()
            )));
        }
        let bytes = std::fs::read(path)
            .map_err(|e| CliError::input(anyhow::anyhow!("cannot read {}: {e}", path.display())))?;
        let origin = path.display().to_string();
        let (signal, guessed) =
            rotordx::signal::read_csv_any_unit(&bytes, &origin, &self.read_options())
                .map_err(CliError::input)?;
        if let Some(unit) = guessed {
            note_read_as(&origin, unit);
        }
        let chans: Vec<(String, LengthUnit)> = signal
            .channels()
            .iter()
            .map(|c| (c.name.clone(), c.unit))
            .collect();
        self.check_vertical(path, &chans)?;
        Ok(signal)
    }

    /// The reader options of `--unit`, `--max-rows` and `--fs`.
    pub fn read_options(&self) -> ReadOptions {
        ReadOptions {
            unit: self.unit,
            max_rows: self.max_rows,
            fs_hz: self.fs,
            ..ReadOptions::default()
        }
    }

    /// `--rpm` within [`diagnose::RPM_RANGE`].
    pub fn check_rpm(&self) -> Result<(), CliError> {
        if let Some(r) = self.rpm {
            if !(r.is_finite() && diagnose::RPM_RANGE.contains(&r)) {
                return Err(CliError::input(anyhow::anyhow!(
                    "--rpm must be in 100–30000 rev/min, got {r}"
                )));
            }
        }
        Ok(())
    }

    /// Without --y the vertical channel is picked by name ([`rotordx::signal::default_vertical`]);
    /// a horizontal one there would be diagnosed as vertical with no error, so refuse it.
    pub fn check_vertical(
        &self,
        path: &std::path::Path,
        chans: &[(String, LengthUnit)],
    ) -> Result<(), CliError> {
        if self.y.is_some() {
            return Ok(());
        }
        let names: Vec<&str> = chans.iter().map(|c| c.0.as_str()).collect();
        let pick = rotordx::signal::default_vertical(&names);
        let verticals: Vec<&str> = names
            .iter()
            .copied()
            .filter(|n| rotordx::signal::is_vertical_name(n))
            .collect();
        if verticals.len() > 1 {
            eprintln!(
                "note: {}: several vertical columns ({}); `{}` is analysed (node 6, the left bearing, is preferred: the model's training probe); name another with --y <name>",
                path.display(),
                verticals.join(", "),
                names.get(pick).copied().unwrap_or("?")
            );
        }
        rotordx::signal::checked_default_vertical(chans).map_err(|e| {
            CliError::input(anyhow::anyhow!(
                "{}: {e}: name the vertical column with --y <name>",
                path.display()
            ))
        })?;
        Ok(())
    }

    /// The probe frame of `--probe-angles` (checked: the axes must span the plane).
    pub fn probe_frame(&self) -> Result<Option<rotordx::signal::ProbeFrame>, CliError> {
        match self.probe_angles.as_deref() {
            None => Ok(None),
            Some([a, b]) => rotordx::signal::ProbeFrame::from_degrees(*a, *b)
                .map(Some)
                .map_err(|e| CliError::input(anyhow::anyhow!("--probe-angles: {e}"))),
            Some(v) => Err(CliError::input(anyhow::anyhow!(
                "--probe-angles takes two angles A,B (degrees), got {}",
                v.len()
            ))),
        }
    }

    /// Diagnosis parameters.
    pub fn params(
        &self,
        last_revs: Option<usize>,
        spin: diagnose::SpinSense,
    ) -> Result<DiagnoseParams, CliError> {
        Ok(DiagnoseParams {
            y: self.y.clone(),
            z: self.z.clone(),
            rpm: self.rpm,
            last_revs,
            spin,
            probe_frame: self.probe_frame()?,
        })
    }

    /// A loaded record in the vertical/horizontal frame (`--probe-angles`), for the commands
    /// that extract features themselves (`features`, `identify`).
    pub fn load_vertical_horizontal(
        &self,
        cfg: &rotordx::features::FeatureConfig,
    ) -> Result<Signal, CliError> {
        let signal = self.load()?;
        Ok(diagnose::with_frame(signal, cfg, self.probe_frame()?)?)
    }
}

/// Arguments of `rotordx diagnose`.
#[derive(Debug, Args)]
pub struct DiagnoseArgs {
    #[command(flatten)]
    input: SignalArgs,
    /// Model artifact (default: the embedded model).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Reference ranges JSON (`rotordx dataset ranges`) for a custom model.
    #[arg(long)]
    ranges: Option<PathBuf>,
    /// Analyse only the last N revolutions.
    #[arg(long)]
    last_revs: Option<usize>,
    /// The rotor's spin sense: y-to-z (from +y towards +z, as the training machines),
    /// z-to-y (z is negated first), or auto (a backward-whirling loose reading is also read
    /// mirrored)
    #[arg(long, value_enum, default_value = "auto")]
    spin: diagnose::SpinSense,
    /// Analyse consecutive windows of this length (s), streaming the file (memory bounded
    /// by one window): a trend table (or JSON), progress on stderr, `--plot` the trend
    /// figure.
    #[arg(long)]
    windows: Option<f64>,
    /// Baseline record of the same machine when it was tight, at the same operating point
    /// (same columns and options); give it more than once for a healthy history. The
    /// baseline model reads the record against each (`models/classifiers/pairs.rdxm`).
    #[arg(long, conflicts_with = "windows")]
    baseline: Vec<PathBuf>,
    /// Each baseline's own speed (rev/min), in the order of --baseline (else its tacho
    /// column, else estimated within 2 % of the record's speed).
    #[arg(long, value_delimiter = ',', requires = "baseline")]
    baseline_rpm: Vec<f64>,
    /// Baseline model artifact (default: the embedded `pairs.rdxm`; `rotordx train --pairs`).
    #[arg(long, requires = "baseline")]
    baseline_model: Option<PathBuf>,
    /// JSON output.
    #[arg(long)]
    json: bool,
    /// Self-contained HTML report.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Figure (SVG or PNG).
    #[arg(long)]
    plot: Option<PathBuf>,
}

/// Load the model (`--model` or the embedded default) and its reference ranges, then run.
pub fn run_with_model(a: DiagnoseArgs) -> Result<(), CliError> {
    let ranges: Option<diagnose::ReferenceRanges> = match &a.ranges {
        Some(p) => {
            let t = std::fs::read_to_string(p).map_err(|e| {
                CliError::input(anyhow::anyhow!("cannot read {}: {e}", p.display()))
            })?;
            Some(
                serde_json::from_str(&t)
                    .map_err(|e| CliError::input(anyhow::anyhow!("{}: {e}", p.display())))?,
            )
        }
        None => None,
    };
    // A twin (`rotordx twin`) carries its own reference ranges, used when --ranges is absent,
    // and a calibrated one its tight record, used when --baseline is absent.
    let diagnoser = match &a.model {
        Some(p) => {
            let (d, twin) = rotordx::twin::load_diagnoser(p, ranges)?;
            if let Some(t) = twin {
                eprintln!("model: {}", t.describe());
            }
            d
        }
        None => diagnose::Diagnoser::new(
            diagnose::default_model()?,
            match ranges {
                Some(r) => r,
                None => diagnose::default_ranges()?,
            },
        )?,
    };
    let diagnoser = match &a.baseline_model {
        Some(p) => {
            let m = rotordx::classify::ModelArtifact::load(p)?;
            diagnoser
                .with_pair_model(m)
                .map_err(|e| CliError::input(anyhow::anyhow!("{}: {e}", p.display())))?
        }
        None => diagnoser,
    };
    run(a, &diagnoser)
}

pub fn run(a: DiagnoseArgs, diagnoser: &diagnose::Diagnoser) -> Result<(), CliError> {
    if let Some(w) = a.windows {
        return run_windows(&a, w, diagnoser);
    }
    let signal = a.input.load()?;
    let mut context = diagnose::Context::new(a.input.params(a.last_revs, a.spin)?)?;
    if !a.baseline_rpm.is_empty() && a.baseline_rpm.len() != a.baseline.len() {
        return Err(CliError::input(anyhow::anyhow!(
            "--baseline-rpm gives {} speeds for {} --baseline records: give one per baseline, in order",
            a.baseline_rpm.len(),
            a.baseline.len()
        )));
    }
    for (k, b) in a.baseline.iter().enumerate() {
        let base = a.input.load_from(b)?;
        context = context
            .with_baseline(base, a.baseline_rpm.get(k).copied())
            .map_err(|e| CliError::input(anyhow::anyhow!("--baseline-rpm: {e}")))?;
    }
    let report = diagnoser.diagnose(&signal, &context).map_err(|e| {
        match (&e, a.baseline.as_slice()) {
            // Name the file of the baseline that failed.
            (diagnose::DiagnoseError::Baseline(_), [one]) => {
                let input = e.is_input();
                let e = anyhow::Error::new(e).context(format!("--baseline {}", one.display()));
                if input {
                    CliError::Input(e)
                } else {
                    CliError::Internal(e)
                }
            }
            _ => e.into(),
        }
    })?;
    if let Some(p) = &a.plot {
        let fig = diagnose::figure(&signal, &report)?;
        rotordx::plot::response_figure(&fig, p)?;
    }
    if let Some(p) = &a.report {
        let html = diagnose::html_report(&signal, &report, &a.input.signal.display().to_string())?;
        rotordx::io::write_atomic(p, html.as_bytes())?;
    }
    if a.json {
        super::print(&super::to_json(&report)?);
    } else {
        super::print(&report.to_text());
    }
    Ok(())
}

/// `--windows`: the record is streamed window by window ([`rotordx::trend::trend_stream`],
/// bounded memory), progress on stderr, the trend on stdout, the trend figure at `--plot`.
fn run_windows(a: &DiagnoseArgs, w: f64, diagnoser: &diagnose::Diagnoser) -> Result<(), CliError> {
    if a.report.is_some() {
        return Err(CliError::input(anyhow::anyhow!(
            "--report is not available with --windows (use --plot for the trend figure and --json for the numbers)"
        )));
    }
    let input = &a.input;
    input.check_rpm()?;
    let path = &input.signal;
    if path.is_dir() {
        return Err(CliError::input(anyhow::anyhow!(
            "{} is a directory, not a signal file",
            path.display()
        )));
    }
    // Rows/s from the start: the pre-scan of the file is part of the cost.
    let started = std::time::Instant::now();
    let origin = path.display().to_string();
    let (stream, guessed) = rotordx::signal::CsvStream::open_any_unit(path, &input.read_options())
        .map_err(CliError::input)?;
    if let Some(unit) = guessed {
        note_read_as(&origin, unit);
    }
    input.check_vertical(path, &stream.channels())?;
    let params = rotordx::trend::TrendParams {
        window_s: w,
        diagnose: input.params(a.last_revs, a.spin)?,
    };
    let mut last = started;
    let mut progress = |p: &rotordx::trend::Progress| {
        let now = std::time::Instant::now();
        let done = p.windows_done == p.windows_total;
        if done || now.duration_since(last).as_secs_f64() >= 1.0 {
            last = now;
            let secs = now.duration_since(started).as_secs_f64().max(1e-9);
            eprintln!(
                "diagnose: {}/{} windows, {} of {} rows, {:.0} rows/s",
                p.windows_done,
                p.windows_total,
                p.rows_read,
                p.rows_total,
                p.rows_read as f64 / secs
            );
        }
    };
    let trend = rotordx::trend::trend_stream(stream, diagnoser, &params, &mut progress)?;
    if let Some(p) = &a.plot {
        rotordx::trend::trend_figure(&trend, p).map_err(CliError::input)?;
    }
    if a.json {
        super::print(
            &serde_json::to_string_pretty(&trend).map_err(|e| CliError::Internal(e.into()))?,
        );
    } else {
        super::print(&trend.to_text());
    }
    Ok(())
}

/// Arguments of `rotordx features`.
#[derive(Debug, Args)]
#[command(after_long_help = feature_help())]
pub struct FeaturesArgs {
    #[command(flatten)]
    input: SignalArgs,
    /// JSON output.
    #[arg(long)]
    json: bool,
}

fn feature_help() -> String {
    let mut s = String::from("Features (in vector order):\n");
    for d in rotordx::features::definitions() {
        s.push_str(&format!("  {:<26} {}\n", d.name, d.definition));
    }
    s
}

pub fn run_features(a: FeaturesArgs) -> Result<(), CliError> {
    let cfg = rotordx::features::FeatureConfig {
        y_channel: a.input.y.clone(),
        z_channel: a.input.z.clone(),
        speed_hz: a.input.rpm.map(|r| r / 60.0),
        ..Default::default()
    };
    let signal = a.input.load_vertical_horizontal(&cfg)?;
    let fv = rotordx::features::extract(&signal, &cfg)?;
    if a.json {
        let m: std::collections::BTreeMap<&str, Option<f64>> = fv.iter().collect();
        let v = serde_json::json!({
            "feature_set_version": fv.version(),
            "rpm": fv.speed.rpm(),
            "rpm_source": fv.speed.source.to_string(),
            "motion_form": fv.motion_form().to_string(),
            "features": m,
        });
        super::print(&super::to_json(&v)?);
    } else {
        let mut s = format!(
            "speed {:.1} rev/min ({}), {} revolutions, motion form {}\n",
            fv.speed.rpm(),
            fv.speed.source,
            fv.revolutions,
            fv.motion_form()
        );
        for (n, v) in fv.iter() {
            s.push_str(&format!(
                "  {:<26} {}\n",
                n,
                v.map(|v| format!("{v:.6e}"))
                    .unwrap_or_else(|| "absent".into())
            ));
        }
        super::print(&s);
    }
    Ok(())
}
