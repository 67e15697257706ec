//! The re-readings of a record whose first reading is loose on frame-dependent cues only:
//! at the alternative speed the spectrum also fits, with the horizontal channel mirrored
//! (the other spin sense), and in the API 670 probe frames. Each keeps a reading that shows
//! no looseness only with a warning naming both; also the frame rotation and the mirror.

use super::*;

/// The probe frames an unknown frame is also read in: API 670 X/Y probes, 45° either side
/// of the vertical, in both orders. (45°, −45°) taken as (0°, 90°) is a reflection: it
/// reverses the whirl sense, so it is tried only when the spin sense is unknown.
pub const UNKNOWN_FRAME_CANDIDATES: [ProbeFrame; 2] = [
    ProbeFrame::API_670,
    ProbeFrame {
        first_deg: -45.0,
        second_deg: 45.0,
    },
];

/// The proper rotations by ±45° (the whirl sense kept): the candidates when the spin sense
/// is given.
pub const UNKNOWN_FRAME_ROTATIONS: [ProbeFrame; 2] = [
    ProbeFrame {
        first_deg: -45.0,
        second_deg: 45.0,
    },
    ProbeFrame {
        first_deg: 45.0,
        second_deg: 135.0,
    },
];

/// A record whose probe frame was not given, taken as vertical/horizontal, that reads loose
/// or suspect without confounder-proof lines: read it with the probes at ±45°
/// ([`UNKNOWN_FRAME_CANDIDATES`]; [`UNKNOWN_FRAME_ROTATIONS`] when the spin sense is given)
/// too, and keep the first such reading that is tight with a
/// lower P(loose). The cues such a verdict rests on (the vertical channel's truncation and
/// distortion against the horizontal, the orbit's inclination) belong to the frame; a healthy
/// machine measured by API 670 probes read as vertical/horizontal shows them (13.7 % false
/// alarms on the held-out pairs re-expressed at ±45°, `examples/context_study.rs`). Only a
/// loose or suspect verdict is ever withdrawn; give `--probe-angles` to read one frame only.
pub(super) fn frame_reading(
    ex: &mut FeatureExtractor,
    signal: &Signal,
    first: DiagnosisReport,
    model: &dyn SeverityModel,
    ranges: &ReferenceRanges,
    spin: SpinSense,
) -> Result<DiagnosisReport, DiagnoseError> {
    let index = |n: &String| signal.channels().iter().position(|c| &c.name == n);
    let (Some(y), Some(z)) = (index(&first.channels[0]), index(&first.channels[1])) else {
        return Ok(first);
    };
    let mut first = first;
    let candidates = if spin == SpinSense::Auto {
        UNKNOWN_FRAME_CANDIDATES
    } else {
        UNKNOWN_FRAME_ROTATIONS
    };
    for frame in candidates {
        let Ok(rotated) = frame.rotate(signal, y, z) else {
            continue;
        };
        let before = first.loose_probability;
        first = keep_if_tight(ex, &rotated, first, model, ranges, |first, _| {
            format!(
                "probe frame unknown: read with {} vertical and {} horizontal the record is {} (P(loose) {:.2}) on frame-dependent cues only (no fractional or 3X–6X line); read as probes at {:.0}°/{:.0}° from vertical (API 670) it shows no looseness, which is reported; give --probe-angles to read one frame only",
                first.channels[0], first.channels[1], first.severity, first.loose_probability, frame.first_deg, frame.second_deg
            )
        })?;
        if first.loose_probability < before {
            break;
        }
    }
    Ok(first)
}

/// Least 1X ellipticity b/a for [`diagnose`] to read a backward-whirling record mirrored.
/// With the training machines' spin sense a backward 1X whirl comes with a thin ellipse
/// (median b/a 0.05 on the training spec, 90 % below 0.25), while a healthy machine of the
/// other spin sense shows its forward ellipse backward (63 % above 0.3). Chosen on every
/// 10th record of the training spec (`examples/diagnose_survey.rs --negate y`): 0.15, 0.2
/// and 0.3 gave 4.7, 4.7 and 5.5 % false alarms mirrored (7.5 % without the rule) at a
/// loose recall of 74.6, 74.7 and 74.9 % as recorded (74.9 % without).
pub const MIRROR_MIN_ELLIPTICITY: f64 = 0.2;

/// A record whose 1X orbit whirls backward (from +z towards +y), without confounder-proof
/// lines, that reads loose or suspect (P(loose) ≥ ½): read it mirrored too (z negated, as
/// for a rotor spinning the other way or a horizontal probe counted the other way), and keep
/// the mirrored reading when it is tight with a lower P(loose).
///
/// The training machines spin from +y towards +z, where a backward 1X whirl is a looseness
/// cue (a soft vertical support puts the speed between the two criticals). On a machine of
/// the other spin sense that cue fires on healthy records: 4–13 % false alarms on the
/// held-out families mirrored, before this re-reading (`reports/detection/`, "Spin sense").
/// Only a loose or suspect verdict is ever withdrawn.
pub(super) fn mirror_reading(
    ex: &mut FeatureExtractor,
    signal: &Signal,
    first: DiagnosisReport,
    model: &dyn SeverityModel,
    ranges: &ReferenceRanges,
) -> Result<DiagnosisReport, DiagnoseError> {
    let Some(z_name) = first.channels.get(1).cloned() else {
        return Ok(first);
    };
    let Some(z) = signal.channels().iter().position(|c| c.name == z_name) else {
        return Ok(first);
    };
    // At the speed the first reading used (the estimator's, or its runner-up's).
    let speed = signal
        .speed()
        .copied()
        .unwrap_or(crate::signal::RotorSpeed::unreferenced(
            first.rpm / 60.0,
            signal.t0_s(),
            first.rpm_source,
        ));
    let mirrored = mirror_channel(signal, z)?
        .without_speed()
        .with_speed(speed)?;
    keep_if_tight(ex, &mirrored, first, model, ranges, |first, _| {
        let (y, z) = (&first.channels[0], &z_name);
        format!(
            "spin sense: the 1X orbit whirls from +{z} towards +{y}; read as it stands the record is {} (P(loose) {:.2}), read with {z} mirrored (a rotor spinning from +{y} towards +{z}, as the training machines do) it shows no looseness, which is reported; if the rotor does spin from +{y} towards +{z}, the backward whirl itself points to a soft support: give --spin y-to-z, or check with --baseline",
            first.severity, first.loose_probability,
        )
    })
}

/// Least score ratio of the estimator's runner-up speed (at an integer ratio of the chosen
/// one) for [`diagnose`] to read the record at that speed too. Chosen on 2,000 records of
/// the training spec (`examples/diagnose_survey.rs`, `reports/detection/`): 0.1, 0.3 and 0.5
/// gave loose-vs-healthy 0.865, 0.861 and 0.862 against 0.837 without the second reading.
pub const ALTERNATIVE_SPEED_MIN_SCORE: f64 = 0.1;

/// An estimated speed that the spectrum cannot tell from an integer multiple or fraction
/// of it (a healthy machine's strong 2X read as its 1X makes the true 1X look like an X/2
/// subharmonic): when the record reads loose at the chosen speed, read it at the
/// alternative too, and keep the alternative when it reads tight there with a lower
/// P(loose). Only a *loose* verdict is ever withdrawn this way, never a tight one.
pub(super) fn second_reading(
    ex: &mut FeatureExtractor,
    signal: &Signal,
    first: DiagnosisReport,
    alt_hz: f64,
    model: &dyn SeverityModel,
    ranges: &ReferenceRanges,
) -> Result<DiagnosisReport, DiagnoseError> {
    let speed = crate::signal::RotorSpeed::unreferenced(alt_hz, signal.t0_s(), first.rpm_source);
    let Ok(alt_signal) = signal.clone().with_speed(speed) else {
        return Ok(first);
    };
    // The alternative may be unreadable (too few revolutions, undersampled): keep the first.
    keep_if_tight(ex, &alt_signal, first, model, ranges, |first, second| {
        format!(
            "speed ambiguous: the spectrum fits {:.0} and {:.0} rev/min; at {:.0} the record reads {} (P(loose) {:.2}), at {:.0} it shows no looseness, which is reported; give --rpm or a tacho column to settle it",
            first.rpm, second.rpm, first.rpm, first.severity, first.loose_probability, second.rpm
        )
    })
}

/// The second reading shared by the speed and spin-sense re-readings: read `alt` (the
/// record taken another way) and report it, with the warning `why(first, second)` in
/// front, when it is tight with a lower P(loose) than `first`; else keep `first`. A record
/// whose features cannot be extracted that way keeps `first`. Only a loose or suspect
/// verdict is ever withdrawn.
pub(super) fn keep_if_tight(
    ex: &mut FeatureExtractor,
    alt: &Signal,
    first: DiagnosisReport,
    model: &dyn SeverityModel,
    ranges: &ReferenceRanges,
    why: impl FnOnce(&DiagnosisReport, &DiagnosisReport) -> String,
) -> Result<DiagnosisReport, DiagnoseError> {
    let Ok(fv) = ex.extract(alt) else {
        return Ok(first);
    };
    let mut second = report(alt, &fv, model, ranges, None)?;
    if second.severity == Severity::Tight && second.loose_probability < first.loose_probability {
        let warning = why(&first, &second);
        second.warnings.insert(0, warning);
        Ok(second)
    } else {
        Ok(first)
    }
}

/// `signal` rotated from the probe frame into vertical/horizontal ([`ProbeFrame::rotate`]):
/// the channels that `cfg` selects as y and z take the vertical and horizontal displacement
/// they measure. A frame other than (0°, 90°) needs both channels.
pub fn with_frame(
    signal: Signal,
    cfg: &FeatureConfig,
    frame: Option<ProbeFrame>,
) -> Result<Signal, DiagnoseError> {
    let Some(frame) = frame.filter(|f| !f.is_vertical_horizontal()) else {
        return Ok(signal);
    };
    match crate::features::channel_indices(&signal, cfg)? {
        (y, Some(z)) if cfg.use_z => Ok(frame.rotate(&signal, y, z)?),
        _ => Err(DiagnoseError::Input(format!(
            "probe angles {},{}: rotating into vertical/horizontal needs two probe channels, the record has one (a single probe off the vertical cannot be rotated)",
            frame.first_deg, frame.second_deg
        ))),
    }
}

/// `signal` in the training machines' spin sense: with [`SpinSense::ZToY`] the horizontal
/// channel that `cfg` selects ([`crate::features::channel_indices`], the one the features
/// will read) negated; otherwise, or without a horizontal channel, unchanged.
pub fn with_spin(
    signal: Signal,
    cfg: &FeatureConfig,
    spin: SpinSense,
) -> Result<Signal, DiagnoseError> {
    if spin != SpinSense::ZToY {
        return Ok(signal);
    }
    match crate::features::channel_indices(&signal, cfg)? {
        (_, Some(z)) => mirror_channel(&signal, z),
        (_, None) => Ok(signal),
    }
}

/// `signal` with channel `index` negated (the mirror image of the orbit), speed kept.
pub(super) fn mirror_channel(signal: &Signal, index: usize) -> Result<Signal, DiagnoseError> {
    let channels = signal
        .channels()
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut c = c.clone();
            if i == index {
                c.samples_m.iter_mut().for_each(|v| *v = -*v);
            }
            c
        })
        .collect();
    let mirrored = Signal::new(signal.fs_hz(), signal.t0_s(), channels)?;
    Ok(match signal.speed() {
        Some(s) => mirrored.with_speed(*s)?,
        None => mirrored,
    })
}
