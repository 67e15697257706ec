//! Signals and their analysis: the [`Signal`] type, the CSV format, spectra, order
//! analysis, speed estimation, Poincaré sections and the motion-form classifier.
//!
//! ```text
//! signal.csv ─read_csv→ Signal ─┬─ SpectrumPlanner::amplitude_spectrum → Spectrum   (Hz)
//!   Response ─(lead)→ Signal    ├─ AngleDomain::resample → order spectrum           (orders)
//!                               ├─ estimate_speed (harmonic comb) → SpeedEstimate
//!                               └─ PoincareSection → classify_motion → MotionForm
//! ```
//!
//! # Conventions
//! - Samples are stored in metres; the unit a channel was read in is kept only for writing.
//! - Time is in seconds; `t_k = t0 + k / fs`.
//! - Rotor speed is carried in Hz (`speed_hz`, revolutions per second) together with the
//!   time of a reference angle (`angle_origin_s`, a keyphasor pulse or `0 s`); the shaft
//!   angle is `θ(t) = 2π·speed_hz·(t − angle_origin_s)`.
//! - Single-sided amplitude spectra are coherent-gain corrected: a tone `A cos(2π f t + φ)`
//!   whose frequency falls on a bin reads `A` (see [`spectrum`]).
//! - Phases are cosine phases: `x(θ) ≈ A cos(kθ + φ)`.

pub mod csv;
pub mod frame;
pub mod motion;
pub mod order;
pub mod reduce;
pub mod spectrum;
pub mod speed;
mod unlabelled;

pub use self::csv::{
    load_csv, read_csv, save_csv, write_csv, CsvStream, ReadOptions, DEFAULT_MAX_ROWS,
};
pub use frame::ProbeFrame;
pub use motion::{
    classify_motion, zero_one_test, MotionConfig, MotionForm, MotionReport, PoincareSection,
};
pub use order::{AngleDomain, OrderSpectrum};
pub use spectrum::{FullSpectrum, Spectrum, SpectrumPlanner, Window};
pub use speed::{
    estimate_speed, estimate_speed_in, speed_from_pulses, SpeedEstimate, SpeedScratch, SpeedSearch,
    MAINS_HZ,
};
pub use unlabelled::{
    check_default_vertical, checked_default_vertical, lacks_unit_suffix, read_csv_any_unit,
    UNIT_PROBE_ROWS,
};

use serde::{Deserialize, Serialize};
use std::fmt;

/// Length unit of a displacement channel as written in a CSV header suffix (CLI names:
/// `m`, `mm`, `um`, also `µm`, and `mil`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum LengthUnit {
    /// metre (`_m`).
    #[serde(rename = "m")]
    #[value(name = "m")]
    M,
    /// millimetre (`_mm`).
    #[serde(rename = "mm")]
    #[value(name = "mm")]
    Mm,
    /// micrometre (`_um`, also `_µm`).
    #[serde(rename = "um")]
    #[value(name = "um", alias = "µm", alias = "μm")]
    Um,
    /// mil, a thousandth of an inch: 25.4 µm (`_mil`, also `_mils`; US probe readouts).
    #[serde(rename = "mil")]
    #[value(name = "mil", alias = "mils")]
    Mil,
}

impl LengthUnit {
    /// Metres per unit: `x_m = x_unit · factor`.
    pub fn to_metres(self) -> f64 {
        match self {
            LengthUnit::M => 1.0,
            LengthUnit::Mm => 1e-3,
            LengthUnit::Um => 1e-6,
            LengthUnit::Mil => 25.4e-6,
        }
    }

    /// The header suffix (`m`, `mm`, `um`).
    pub fn suffix(self) -> &'static str {
        match self {
            LengthUnit::M => "m",
            LengthUnit::Mm => "mm",
            LengthUnit::Um => "um",
            LengthUnit::Mil => "mil",
        }
    }

    /// Parse a suffix (`m`, `mm`, `um`, `µm`, `μm`, `mil`, `mils`); `None` for anything else.
    pub fn from_suffix(s: &str) -> Option<Self> {
        crate::spelling::parse(s)
    }
}

impl fmt::Display for LengthUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.suffix())
    }
}

impl std::str::FromStr for LengthUnit {
    type Err = crate::error::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        LengthUnit::from_suffix(s)
            .ok_or_else(|| {
                format!(
                    "unknown length unit `{s}` (use {})",
                    crate::spelling::one_of::<Self>("")
                )
            })
            .map_err(Into::into)
    }
}

/// Largest peak-to-peak, in the file's own numbers, that an unlabelled displacement record
/// may show and still be read as metres by [`unit_of_unlabelled`]: 10⁻³ (1 mm of motion).
pub const UNLABELLED_METRES_MAX_PP: f64 = 1e-3;

/// Largest peak-to-peak, in the file's own numbers, that an unlabelled displacement record
/// may show and still be read as millimetres by [`unit_of_unlabelled`]: 0.1 (100 µm).
pub const UNLABELLED_MM_MAX_PP: f64 = 0.1;

/// How [`SignalError::NoSpeed`] ends: what the caller can do (a front end names its own
/// option for it).
pub const SPEED_HINT: &str = "give it explicitly";

/// How [`CsvProblem::TooManyRows`] ends: what the caller can do (a front end names its own
/// option for it).
pub const MAX_ROWS_HINT: &str = "raise the row limit";

/// What a header error says a record without a time column needs (a front end names its
/// own option for it).
pub const FS_HINT: &str = "give the sampling rate";

/// How a header error says the sampling rate was given although the file has a time
/// column (a front end names its own option for it).
pub const FS_GIVEN: &str = "a sampling rate is given";

/// The unit of a record whose displacement columns carry no unit suffix, from the largest
/// channel peak-to-peak `pp` in the file's own numbers (the DC gap drops out):
///
/// ```text
/// unit = m    if 0 < pp < 10⁻³
///        mm   if 10⁻³ ≤ pp < 0.1
///        µm   otherwise
/// ```
///
/// Read as µm, a p-p under 0.1 would be a motion under 100 nm, below what a shaft probe
/// resolves, whereas the same numbers are ordinary shaft vibration in metres (a simulator
/// writing SI) or in millimetres (1–100 µm). Proximity-probe logs in µm carry larger
/// numbers. What this gets wrong is a record in mm with under 1 µm of motion (taken for
/// metres) or in metres with over 1 mm (taken for mm): the caller says which unit it chose,
/// so the user can override it.
pub fn unit_of_unlabelled(pp: f64) -> LengthUnit {
    if pp > 0.0 && pp < UNLABELLED_METRES_MAX_PP {
        LengthUnit::M
    } else if pp > 0.0 && pp < UNLABELLED_MM_MAX_PP {
        LengthUnit::Mm
    } else {
        LengthUnit::Um
    }
}

/// Where the rotor speed of a [`Signal`] came from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SpeedSource {
    /// Given by the caller (`--rpm`, the simulation, or a `# speed_hz =` line in the CSV).
    Given,
    /// Measured from a once-per-revolution tacho / keyphasor column.
    Tacho,
    /// Estimated from the spectrum by [`estimate_speed`]; `confidence` ∈ [0, 1].
    Estimated {
        /// Confidence ∈ [0, 1] (see [`SpeedEstimate::confidence`]).
        confidence: f64,
    },
}

impl SpeedSource {
    /// The kind alone: `given`, `tacho` or `estimated`.
    pub fn kind(&self) -> &'static str {
        match self {
            SpeedSource::Given => "given",
            SpeedSource::Tacho => "tacho",
            SpeedSource::Estimated { .. } => "estimated",
        }
    }

    /// The confidence of an estimated speed.
    pub fn confidence(&self) -> Option<f64> {
        match self {
            SpeedSource::Estimated { confidence } => Some(*confidence),
            SpeedSource::Given | SpeedSource::Tacho => None,
        }
    }
}

impl fmt::Display for SpeedSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpeedSource::Given => f.write_str("given"),
            SpeedSource::Tacho => f.write_str("tacho"),
            SpeedSource::Estimated { confidence } => {
                write!(f, "estimated (confidence {confidence:.2})")
            }
        }
    }
}

/// A constant rotor speed with its source and angle reference.
///
/// ```text
/// θ(t) = 2π · speed_hz · (t − angle_origin_s)        Ω = 2π · speed_hz  [rad/s]
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RotorSpeed {
    /// Revolutions per second (Hz).
    pub speed_hz: f64,
    /// Time (s) at which the shaft angle is zero: the first keyphasor pulse, 0 s for a
    /// given speed, the record's start for an estimated one.
    pub angle_origin_s: f64,
    /// Where the value came from.
    pub source: SpeedSource,
}

impl RotorSpeed {
    /// A given speed in Hz with the angle origin at `t = 0 s`.
    pub fn given_hz(speed_hz: f64) -> Self {
        RotorSpeed {
            speed_hz,
            angle_origin_s: 0.0,
            source: SpeedSource::Given,
        }
    }

    /// A speed with no angle reference (estimated from the spectrum): the angle origin is
    /// the record's start `t0_s`, so the analysis grid begins with the record and loses no
    /// revolution to an arbitrary origin.
    pub fn unreferenced(speed_hz: f64, t0_s: f64, source: SpeedSource) -> Self {
        RotorSpeed {
            speed_hz,
            angle_origin_s: t0_s,
            source,
        }
    }

    /// A given speed in rev/min with the angle origin at `t = 0 s`.
    pub fn given_rpm(speed_rpm: f64) -> Self {
        Self::given_hz(speed_rpm / 60.0)
    }

    /// Angular speed Ω = 2π·speed_hz in rad/s.
    pub fn omega_rad_s(&self) -> f64 {
        std::f64::consts::TAU * self.speed_hz
    }

    /// Speed in rev/min: [`hz_to_rpm`] of `speed_hz` (a given `--rpm 4000` reads back 4000).
    pub fn rpm(&self) -> f64 {
        hz_to_rpm(self.speed_hz)
    }
}

/// Whether a lower-case name is `axis` alone or ends in `axis` after `_`, `-`, `.` or a digit.
fn ends_in_axis(lower: &str, axis: char) -> bool {
    match lower.strip_suffix(axis) {
        Some("") => true,
        Some(rest) => {
            rest.ends_with(['_', '-', '.']) || rest.ends_with(|c: char| c.is_ascii_digit())
        }
        None => false,
    }
}

/// Whether a lower-case word is the letter `axis` alone or followed by digits: `y`, `y1`,
/// `z6`.
pub(crate) fn is_axis_token(word: &str, axis: char) -> bool {
    word.strip_prefix(axis)
        .is_some_and(|rest| rest.chars().all(|c| c.is_ascii_digit()))
}

/// Whether a channel name reads as a displacement along `axis`: the name ending in `axis`
/// after `_`, `-`, `.` or a digit, a word (split at `_`, `-`, `.`, space) that is an
/// [axis token](is_axis_token), the one-letter name `letter`, or a name starting with
/// `prefix`; case-insensitive.
fn is_axis_name(name: &str, axis: char, letter: &str, prefix: &str) -> bool {
    let lower = name.to_ascii_lowercase();
    ends_in_axis(&lower, axis)
        || lower
            .split(['_', '-', '.', ' '])
            .any(|w| is_axis_token(w, axis))
        || lower == letter
        || lower.starts_with(prefix)
}

/// Whether a channel name reads as a horizontal displacement: `z` or `h`, a name ending in
/// `z` after `_`, `-`, `.` or a digit (`n6z`, `brg_l_z`), a word `z` or `z1` in it (`z_left`),
/// or starting with `hor` (`horizontal`), case-insensitive. (`x` is the shaft axis here, so
/// it is neither.)
pub fn is_horizontal_name(name: &str) -> bool {
    is_axis_name(name, 'z', "h", "hor")
}

/// Whether a channel name reads as a vertical displacement: `y` or `v`, a name ending in
/// `y` after `_`, `-`, `.` or a digit (`n6y`, `brg_l_y`), a word `y` or `y1` in it
/// (`y_left`), or starting with `vert` (`vertical`), case-insensitive.
pub fn is_vertical_name(name: &str) -> bool {
    is_axis_name(name, 'y', "v", "vert")
}

/// Whether a vertical channel name is that of node 6, the left bearing journal where the
/// model's training probe sits: `n6y`, `n6_y`, `node6y`, `node_6_y`, `N6-Y` (case and the
/// separators `_`, `-`, `.`, space ignored).
pub fn is_node6_vertical_name(name: &str) -> bool {
    let lower = name.to_ascii_lowercase();
    if !ends_in_axis(&lower, 'y') {
        return false;
    }
    let stem: String = lower[..lower.len() - 1]
        .chars()
        .filter(|c| !matches!(c, '_' | '-' | '.' | ' '))
        .collect();
    stem == "n6" || stem == "node6"
}

/// The vertical channel of a record when none is named: the channel named `y`, else node 6's
/// ([`is_node6_vertical_name`]: a file holding several nodes of a simulated rotor), else the
/// first vertical-looking name ([`is_vertical_name`]), else the first channel that is not
/// horizontal-looking, else the first.
pub fn default_vertical(names: &[&str]) -> usize {
    names
        .iter()
        .position(|n| *n == "y")
        .or_else(|| names.iter().position(|n| is_node6_vertical_name(n)))
        .or_else(|| names.iter().position(|n| is_vertical_name(n)))
        .or_else(|| names.iter().position(|n| !is_horizontal_name(n)))
        .unwrap_or(0)
}

/// The horizontal channel beside vertical channel `y` when none is named: the channel named
/// `z`, else the vertical name's partner (`brg_l_y` → `brg_l_z`), else the first
/// horizontal-looking one, else the other of exactly two; never `y` itself.
pub fn default_horizontal(names: &[&str], y: usize) -> Option<usize> {
    let partner = names.get(y).and_then(|n| {
        let lower = n.to_ascii_lowercase();
        ends_in_axis(&lower, 'y').then(|| format!("{}z", &lower[..lower.len() - 1]))
    });
    names
        .iter()
        .position(|n| *n == "z")
        .or_else(|| {
            partner
                .as_ref()
                .and_then(|p| names.iter().position(|n| n.to_ascii_lowercase() == *p))
        })
        .or_else(|| {
            names
                .iter()
                .enumerate()
                .position(|(i, n)| i != y && is_horizontal_name(n))
        })
        .or((names.len() == 2).then(|| 1 - y.min(1)))
        .filter(|&z| z != y)
}

/// Both channels when none is named: [`default_vertical`], then [`default_horizontal`].
pub fn default_channels(names: &[&str]) -> (usize, Option<usize>) {
    let y = default_vertical(names);
    (y, default_horizontal(names, y))
}

/// Rev/min of a speed in Hz, as the shortest decimal that converts back exactly.
///
/// ```text
/// rpm = the r with the fewest significant digits (≤ 17) such that r / 60 == speed_hz,
///       else speed_hz · 60
/// ```
/// `speed_hz · 60` alone turns a given 4000 rev/min (stored as 4000/60 Hz) into
/// 3999.9999999999995 or 4000.0000000000005; the shortest round-tripping decimal is the
/// value the user gave whenever they gave one with ≤ 16 digits.
pub fn hz_to_rpm(speed_hz: f64) -> f64 {
    let r = speed_hz * 60.0;
    if !r.is_finite() || r == 0.0 {
        return r;
    }
    for digits in 1..=17usize {
        let c: f64 = format!("{r:.*e}", digits - 1).parse().unwrap_or(r);
        if c / 60.0 == speed_hz {
            return c;
        }
    }
    r
}

/// One named displacement channel, samples in metres.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// Name without the unit suffix (`y`, `z`, `brg_l_y`).
    pub name: String,
    /// Unit the channel was read in or should be written in.
    pub unit: LengthUnit,
    /// Samples in metres.
    pub samples_m: Vec<f64>,
}

impl Channel {
    /// Peak-to-peak of the samples (m): max − min; 0 for an empty channel.
    pub fn peak_to_peak_m(&self) -> f64 {
        let (lo, hi) = reduce::min_max(&self.samples_m);
        if hi >= lo {
            hi - lo
        } else {
            0.0
        }
    }

    /// A channel from samples in `unit` (converted to metres; the channel is written
    /// back in `unit`): `Channel::new("y", LengthUnit::Mm, mm)` reads millimetres.
    pub fn new(name: impl Into<String>, unit: LengthUnit, samples: Vec<f64>) -> Self {
        let k = unit.to_metres();
        let samples_m = samples.into_iter().map(|v| v * k).collect();
        Self::from_metres(name, unit, samples_m)
    }

    /// A channel from samples already in metres, written in `unit`.
    pub fn from_metres(name: impl Into<String>, unit: LengthUnit, samples_m: Vec<f64>) -> Self {
        Channel {
            name: name.into(),
            unit,
            samples_m,
        }
    }
}

/// A uniformly sampled multi-channel displacement record.
///
/// Invariants (checked by [`Signal::new`]): `fs_hz > 0` and finite, at least one channel,
/// all channels of equal length ≥ 2, all samples finite, channel names unique and non-empty.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    fs_hz: f64,
    t0_s: f64,
    channels: Vec<Channel>,
    speed: Option<RotorSpeed>,
}

impl Signal {
    /// Build a signal; `t0_s` is the time of the first sample.
    pub fn new(fs_hz: f64, t0_s: f64, channels: Vec<Channel>) -> Result<Self, SignalError> {
        if !(fs_hz.is_finite() && fs_hz > 0.0) {
            return Err(SignalError::Invalid(format!(
                "sampling rate must be finite and > 0 Hz, got {fs_hz}"
            )));
        }
        if !t0_s.is_finite() {
            return Err(SignalError::Invalid(format!(
                "start time must be finite, got {t0_s}"
            )));
        }
        let Some(first) = channels.first() else {
            return Err(SignalError::Invalid(
                "a signal needs at least one channel".into(),
            ));
        };
        let n = first.samples_m.len();
        if n < 2 {
            return Err(SignalError::Invalid(format!(
                "a signal needs at least 2 samples, channel `{}` has {n}",
                first.name
            )));
        }
        for (i, c) in channels.iter().enumerate() {
            if c.name.is_empty() {
                return Err(SignalError::Invalid(format!(
                    "channel {i} has an empty name"
                )));
            }
            if channels[..i].iter().any(|o| o.name == c.name) {
                return Err(SignalError::Invalid(format!(
                    "duplicate channel name `{}`",
                    c.name
                )));
            }
            if c.samples_m.len() != n {
                return Err(SignalError::Invalid(format!(
                    "channel `{}` has {} samples, channel `{}` has {n}",
                    c.name,
                    c.samples_m.len(),
                    first.name
                )));
            }
            if let Some(k) = c.samples_m.iter().position(|v| !v.is_finite()) {
                return Err(SignalError::Invalid(format!(
                    "channel `{}` sample {k} is not finite ({})",
                    c.name, c.samples_m[k]
                )));
            }
        }
        Ok(Signal {
            fs_hz,
            t0_s,
            channels,
            speed: None,
        })
    }

    /// Attach a rotor speed (replaces any previous one).
    pub fn with_speed(mut self, speed: RotorSpeed) -> Result<Self, SignalError> {
        if !(speed.speed_hz.is_finite() && speed.speed_hz > 0.0) {
            return Err(SignalError::Invalid(format!(
                "rotor speed must be finite and > 0 Hz, got {}",
                speed.speed_hz
            )));
        }
        if !speed.angle_origin_s.is_finite() {
            return Err(SignalError::Invalid("angle origin must be finite".into()));
        }
        self.speed = Some(speed);
        Ok(self)
    }

    /// The `len` samples from sample `start` of every channel as a signal of their own:
    /// the same rate, names and units, the speed (and its angle origin, an absolute time)
    /// of this signal, and the start time of sample `start`:
    ///
    /// ```text
    /// t0_window = t0 + start / fs
    /// ```
    /// Errors when the window is not inside the record or is shorter than two samples.
    pub fn window(&self, start: usize, len: usize) -> Result<Signal, SignalError> {
        let end = start
            .checked_add(len)
            .filter(|&end| end <= self.len())
            .ok_or_else(|| {
                SignalError::Invalid(format!(
                    "window of {len} samples from sample {start} is outside the record's {}",
                    self.len()
                ))
            })?;
        let channels = self
            .channels
            .iter()
            .map(|c| Channel::from_metres(c.name.clone(), c.unit, c.samples_m[start..end].to_vec()))
            .collect();
        let w = Signal::new(self.fs_hz, self.t0_s + start as f64 / self.fs_hz, channels)?;
        match self.speed {
            Some(sp) => w.with_speed(sp),
            None => Ok(w),
        }
    }

    /// The same record with its speed forgotten (feature extraction then estimates it).
    pub fn without_speed(mut self) -> Self {
        self.speed = None;
        self
    }

    /// Sampling rate in Hz.
    pub fn fs_hz(&self) -> f64 {
        self.fs_hz
    }

    /// Sampling interval `1/fs` in s.
    pub fn dt_s(&self) -> f64 {
        1.0 / self.fs_hz
    }

    /// Time of the first sample in s.
    pub fn t0_s(&self) -> f64 {
        self.t0_s
    }

    /// Number of samples per channel.
    pub fn len(&self) -> usize {
        self.channels[0].samples_m.len()
    }

    /// Always false (a signal has ≥ 2 samples); present for API symmetry.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Duration `(len − 1)/fs` in s.
    pub fn duration_s(&self) -> f64 {
        (self.len() - 1) as f64 / self.fs_hz
    }

    /// The channels in file order.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// The channel called `name`.
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.name == name)
    }

    /// The rotor speed, if known.
    pub fn speed(&self) -> Option<&RotorSpeed> {
        self.speed.as_ref()
    }
}

/// Where in a file an error is: 1-based line and 1-based CSV column (field index).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// File path or origin name (`<memory>`).
    pub file: String,
    /// 1-based line.
    pub line: u64,
    /// 1-based column = field index in the record (1 = the `t_s` column).
    pub column: usize,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// What is wrong at a [`Location`] of a signal CSV.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CsvProblem {
    /// No header and no data.
    #[error("empty file: expected a header `t_s,<name>_<unit>,...`")]
    Empty,
    /// A header but no data rows.
    #[error("no data rows after the header")]
    NoData,
    /// Only one data row: the sampling rate is undefined.
    #[error("only one data row: at least 2 samples are needed to define the sampling rate")]
    TooFewRows,
    /// The first record is numeric or does not start with `t_s`.
    #[error("bad header: {0}")]
    Header(String),
    /// A unit suffix that is not a length.
    #[error(
        "column `{column}`: unknown unit `{unit}` (use m, mm, um or mil, or pass a unit override)"
    )]
    UnknownUnit {
        /// Header cell.
        column: String,
        /// Offending suffix.
        unit: String,
    },
    /// A velocity or acceleration column.
    #[error(
        "column `{column}` is a {quantity} ({unit}); rotordx needs displacement: integrate it \
         first (e.g. divide each spectral line by jω per integration, or integrate in time \
         after a high-pass filter) and write the column as `<name>_um`"
    )]
    NotDisplacement {
        /// Header cell.
        column: String,
        /// `velocity` or `acceleration`.
        quantity: &'static str,
        /// The unit seen.
        unit: String,
    },
    /// A cell that is not a number.
    #[error("`{0}` is not a number")]
    NotANumber(String),
    /// NaN or ±inf.
    #[error("`{0}` is not finite")]
    NonFinite(String),
    /// Wrong number of cells in a record.
    #[error("expected {expected} cells, found {found}")]
    FieldCount {
        /// Header width.
        expected: usize,
        /// Cells in this record.
        found: usize,
    },
    /// Time decreases.
    #[error("time goes backwards: {t_s} s after {prev_s} s")]
    TimeBackwards {
        /// This row's time.
        t_s: f64,
        /// Previous row's time.
        prev_s: f64,
    },
    /// Two rows with the same time.
    #[error("duplicate timestamp {0} s")]
    DuplicateTime(f64),
    /// The time deviates from the uniform grid `t0 + k·dt` by more than the tolerance.
    #[error(
        "non-uniform sampling: t = {t_s} s deviates from the uniform grid by {dev:.3}·dt \
         (dt = {dt_s} s, tolerance {tol}·dt)"
    )]
    NonUniform {
        /// This row's time.
        t_s: f64,
        /// Deviation in units of dt.
        dev: f64,
        /// Grid interval.
        dt_s: f64,
        /// Tolerance in units of dt.
        tol: f64,
    },
    /// The tacho column has fewer than two pulses.
    #[error("tacho column has {0} pulse(s); at least 2 are needed to measure the speed")]
    TachoPulses(usize),
    /// A window of a streamed record ([`csv::CsvStream`]) whose tacho column has fewer
    /// than two pulses.
    #[error(
        "tacho column has {count} pulse(s) in the window starting at t = {t0_s} s; at least \
         2 per window are needed (use longer windows)"
    )]
    WindowTachoPulses {
        /// Pulses found in the window.
        count: usize,
        /// Start of the window (s).
        t0_s: f64,
    },
    /// A `# speed_hz =` comment with a bad value.
    #[error("bad speed comment: {0}")]
    SpeedComment(String),
    /// More data rows than [`ReadOptions::max_rows`](crate::signal::ReadOptions::max_rows).
    #[error("more than {max} data rows ({MAX_ROWS_HINT})")]
    TooManyRows {
        /// The limit.
        max: usize,
    },
    /// The record's time column does not give a usable step (what is wrong).
    #[error("{0}")]
    Parser(String),
    /// The CSV parser itself failed (e.g. an I/O error while reading).
    #[error("{0}")]
    Reader(#[source] CsvReaderError),
}

/// The CSV parser's own error, shared so that a [`CsvProblem`] stays `Clone`; two are
/// equal when they say the same.
#[derive(Clone, Debug, thiserror::Error)]
#[error("{0}")]
pub struct CsvReaderError(pub std::sync::Arc<::csv::Error>);

impl PartialEq for CsvReaderError {
    fn eq(&self, other: &Self) -> bool {
        self.0.to_string() == other.0.to_string()
    }
}

impl From<::csv::Error> for CsvReaderError {
    fn from(e: ::csv::Error) -> Self {
        CsvReaderError(std::sync::Arc::new(e))
    }
}

/// Errors of the signal stage.
#[derive(Debug, thiserror::Error)]
pub enum SignalError {
    /// The file could not be opened or read.
    #[error("cannot read {file}: {source}")]
    Io {
        /// Path.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// The file could not be written.
    #[error("cannot write {file}: {source}")]
    Write {
        /// Path or `<writer>`.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A problem at a file location.
    #[error("{at}: {problem}")]
    Csv {
        /// File, line and column.
        at: Location,
        /// What is wrong.
        problem: CsvProblem,
    },
    /// A constraint on programmatic input is violated.
    #[error("invalid signal: {0}")]
    Invalid(String),
    /// A reading parameter that breaks its constraint (a front end names it its own way).
    #[error("invalid signal: {origin}: {source}")]
    Param {
        /// The record the parameter was given for.
        origin: String,
        /// The parameter and its constraint.
        #[source]
        source: crate::error::ParamError,
    },
    /// The record is too short for the requested analysis.
    #[error("record too short: {0}")]
    TooShort(String),
    /// Fewer samples per revolution than the analysis needs.
    #[error(
        "undersampled: {samples_per_rev:.1} samples per revolution, at least {needed} needed \
         (the order band 0–10X needs a Nyquist order above 10)"
    )]
    Undersampled {
        /// fs / speed_hz.
        samples_per_rev: f64,
        /// Minimum.
        needed: usize,
    },
    /// No channel is named vertical and the one a diagnosis would take is horizontal.
    #[error("no vertical displacement column (found {}; `{horizontal}` is horizontal)", .found.join(", "))]
    NoVertical {
        /// The displacement columns (`name_unit`).
        found: Vec<String>,
        /// The horizontal channel that would have been taken.
        horizontal: String,
    },
    /// No speed could be estimated (no spectral lines in the search range).
    #[error("cannot estimate the rotor speed: {0}; {SPEED_HINT}")]
    NoSpeed(String),
}

impl SignalError {
    /// Every signal error is caused by the file, record or option given.
    pub fn is_input(&self) -> bool {
        true
    }

    /// The location of a CSV error, if this is one.
    pub fn location(&self) -> Option<&Location> {
        match self {
            SignalError::Csv { at, .. } => Some(at),
            _ => None,
        }
    }

    /// The CSV problem, if this is one.
    pub fn csv_problem(&self) -> Option<&CsvProblem> {
        match self {
            SignalError::Csv { problem, .. } => Some(problem),
            _ => None,
        }
    }
}
