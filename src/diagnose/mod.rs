//! Diagnosis of a measured left-bearing displacement signal: severity with class
//! probabilities, motion form, the strongest evidence against the healthy range of the
//! training data, shaft-vibration zone, warnings.
//!
//! ```text
//! signal.csv ─load→ Signal ─extract→ FeatureVector ─model→ probabilities
//!                                         └──── ReferenceRanges → evidence, range warnings
//! ```
//!
//! Shaft-vibration zones follow ISO 7919-3 (industrial machines, relative shaft
//! displacement S_pp in µm, n in rev/min): A/B = 4800/√n, B/C = 9000/√n, C/D = 13200/√n.
//!
//! This file is the front page: [`diagnose`], the one decision path of a reading. The
//! concepts live beside it: `params` (what a caller chooses), `input` (the record checks
//! and the last-revolutions cut), `assess` (one reading: evidence gate, probabilities,
//! warnings), `rereading` (the speed, spin and probe-frame re-readings), `report` and
//! `limits` (the report types), `render` (text, figure, HTML), `model` (model, reference
//! ranges, bundled defaults), `error`, `baseline` (a reading against baseline records)
//! and `diagnoser` (the checked-once entry point).

use crate::classify::{gate_probabilities, RobustEvidence, ROBUST_EVIDENCE_SCORE};

mod assess;
mod baseline;
mod diagnoser;
mod error;
mod input;
mod limits;
mod model;
mod params;
mod render;
mod report;
mod rereading;
use crate::dataset::Severity;
use crate::features::{Feature, FeatureConfig, FeatureExtractor, FeatureVector};
use crate::signal::{MotionForm, ProbeFrame, Signal, SpeedSource};
pub use assess::clipped_fraction;
use assess::report;
pub use baseline::{
    diagnose_against, pool_probabilities, Baseline, BaselineSummary,
    LOOSE_BASELINE_FRACTIONAL_SCORE, PAIR_LOOSE_THRESHOLD, PAIR_SPEED_TOLERANCE,
};
pub use diagnoser::{
    check_pair_model, default_pair_model, Context, Diagnoser, PAIR_MODEL_BYTES, PAIR_MODEL_HINT,
};
pub use error::{DiagnoseError, UNIT_HINT};
use input::{check_signal, last_revolutions};
pub use limits::Limits;
pub use model::{
    check_model, default_model, default_ranges, FeatureRange, ReferenceRanges, SeverityModel,
    DEFAULT_MODEL_BYTES,
};
pub use params::{DiagnoseParams, SpinSense, ValidDiagnoseParams, RPM_RANGE};
use render::fmt_value;
pub use render::{figure, html_report};
pub use report::{
    action_of, zone_of, DiagnosisReport, Evidence, Nonlinearity, Zone, NONLINEARITY_SIGNIFICANT,
    SUSPECT_ACTION,
};
use rereading::{frame_reading, mirror_reading, second_reading};
pub use rereading::{
    with_frame, with_spin, ALTERNATIVE_SPEED_MIN_SCORE, MIRROR_MIN_ELLIPTICITY,
    UNKNOWN_FRAME_CANDIDATES, UNKNOWN_FRAME_ROTATIONS,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Diagnose a signal with a model and the training data's reference ranges.
pub fn diagnose(
    signal: &Signal,
    model: &dyn SeverityModel,
    ranges: &ReferenceRanges,
    params: &ValidDiagnoseParams,
) -> Result<DiagnosisReport, DiagnoseError> {
    let mut ex = extractor(params)?;
    let (signal, fv) = prepared_features(&mut ex, signal, params)?;
    let first = report(&signal, &fv, model, ranges, None)?;
    let first = match ex.speed_alternative() {
        Some((alt_hz, ratio))
            if ratio >= ALTERNATIVE_SPEED_MIN_SCORE && first.severity != Severity::Tight =>
        {
            second_reading(&mut ex, &signal, first, alt_hz, model, ranges)?
        }
        _ => first,
    };
    // Only a record without confounder-proof lines is read another way: a healthy machine
    // is linear, and a loose one that shows fractional or 3X–6X lines keeps its verdict.
    let reads_loose = |r: &DiagnosisReport| {
        (r.severity != Severity::Tight || r.loose_probability >= 0.5)
            && !r.nonlinearity.robust.present
    };
    let first = if params.spin == SpinSense::Auto {
        let backward = first
            .feature(Feature::OrbitPrecession)
            .is_some_and(|p| p < 0.0)
            && first
                .feature(Feature::OrbitEllipticity)
                .is_some_and(|e| e >= MIRROR_MIN_ELLIPTICITY);
        if backward && reads_loose(&first) {
            mirror_reading(&mut ex, &signal, first, model, ranges)?
        } else {
            first
        }
    } else {
        first
    };
    if params.probe_frame.is_none() && first.channels.len() == 2 && reads_loose(&first) {
        frame_reading(&mut ex, &signal, first, model, ranges, params.spin)
    } else {
        Ok(first)
    }
}

/// The feature extractor of a diagnosis (channels and speed from `params`).
fn extractor(params: &ValidDiagnoseParams) -> Result<FeatureExtractor, DiagnoseError> {
    let cfg = FeatureConfig {
        y_channel: params.y.clone(),
        z_channel: params.z.clone(),
        speed_hz: params.rpm.map(|r| r / 60.0),
        ..FeatureConfig::default()
    };
    Ok(FeatureExtractor::new(cfg)?)
}

/// The analysed part of a record (`last_revs`), checked, and its features.
fn prepared_features(
    ex: &mut FeatureExtractor,
    signal: &Signal,
    params: &ValidDiagnoseParams,
) -> Result<(Signal, FeatureVector), DiagnoseError> {
    let signal = match params.last_revs {
        Some(n) => last_revolutions(signal, n, params.rpm)?,
        None => signal.clone(),
    };
    check_signal(&signal, params.y.as_deref())?;
    let signal = with_frame(signal, ex.config(), params.probe_frame)?;
    let signal = with_spin(signal, ex.config(), params.spin)?;
    let fv = ex.extract(&signal)?;
    Ok((signal, fv))
}
