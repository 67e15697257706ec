//! # Machine twins: a severity model for one machine, trained from its rotor file
//!
//! ```text
//! machine.toml ─load_rotor→ TwinRotor ─twin_spec(rpm, k_b)→ ValidGenerationSpec
//!   ─generate_records (in memory, reduced solver)→ [SignalRecord] ─records_dataset→ Dataset
//!   ─classify::train (gbt, calibration, grouped hold-out)→ ModelArtifact
//!   + ReferenceRanges + FittedOn ─TwinArtifact::save→ machine.rdxm
//! (tight.csv ─calibrate→ Calibration: k_b, unbalance, probe gain → narrower spec)
//! ```
//!
//! The generation spec is the shipped training spec (`datasets/specs/train.toml`, built in)
//! with its rotor families replaced by the one rotor file, its per-item machine variation
//! (`[variation.each]`: bearings ±40 %, foundations ±50 %, discs ±15 %, …), fault ranges,
//! unbalance, measurement, noise and confounder settings kept, the speed replaced by the
//! twin's range and the loose pedestal's k_b drawn around the file's own value:
//!
//! ```text
//! k_b ~ log-uniform [k_file / 10, 10 · k_file]        (design-only)
//! ```
//! Two decades: the span the training spec and the paper's sweep (4e6–4e8 N/m) give the
//! paper's rotor around its 4e7 N/m. The foundation is the least-known value of a design
//! (grout, shims, frame, bolt preload), so the twin must not trust the file's number; a
//! calibrated twin replaces this range by the fitted k_b ± 3σ.
//!
//! Signals are generated with the reduced solver ([`crate::dynamics::Solver::Reduced`]),
//! in memory, features extracted once per signal, on a rayon pool; the records depend only
//! on (seed, id), so a twin is identical for any thread count. Training is the default
//! model's: ordinal gradient boosting on the shape features with temperature calibration
//! on out-of-fold scores ([`crate::classify::train`]); the grouped hold-out (20 % of the
//! simulated machines, never seen by the fit) is printed beside the artifact.

// File and option data reach this module: no panicking shortcuts (RELIABILITY.md).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

mod artifact;
mod calibrate;

pub use artifact::{
    load_diagnoser, load_identify_model, load_model, FittedOn, HoldoutSummary, StoredBaseline,
    StoredChannel, TwinArtifact, TwinInfo, TWIN_MAGIC,
};
pub use calibrate::{calibrate, Calibration, CalibrationParams, Estimate, LinearityCheck};

use crate::classify::{self, AlgoChoice, Algorithm, Dataset, TrainParams, TrainReport};
use crate::dataset::{
    self, Dist, Family, GenerationSpec, RotorSource, SignalRecord, SpecSolver, StageTotals,
    ValidGenerationSpec,
};
use crate::diagnose::ReferenceRanges;
use crate::model::{Model, RotorSpec};
use std::path::{Path, PathBuf};

/// The training spec a twin follows (its variation, fault, measurement and confounders).
pub const TRAIN_SPEC_TOML: &str = include_str!("../../datasets/specs/train.toml");

/// Smallest and largest number of signals of a twin.
pub const SIGNALS_RANGE: std::ops::RangeInclusive<usize> = 40..=200_000;

/// Half-width of the design-only k_b range, in decades around the file's value.
pub const KB_DECADES_DESIGN: f64 = 1.0;

/// Errors of the twin stage.
#[derive(Debug, thiserror::Error)]
pub enum TwinError {
    /// The rotor file does not load or validate.
    #[error("rotor file {path}: {source}")]
    Rotor {
        /// Rotor file.
        path: String,
        /// Cause.
        #[source]
        source: crate::model::ModelError,
    },
    /// The rotor file lacks what a twin needs (a loose pedestal first, the node-6 probes).
    #[error("rotor file {path}: {}", crate::error::with_cause(.message, .cause.as_ref()))]
    RotorUnsuitable {
        /// Rotor file.
        path: String,
        /// What is missing.
        message: String,
        /// The underlying error, when there is one.
        #[source]
        cause: Option<crate::error::Cause>,
    },
    /// A parameter out of its range (the message names it).
    #[error("{0}")]
    Params(#[source] crate::error::ParamError),
    /// The features of the generated signals do not fit the extractor's names.
    #[error("{0}")]
    Features(String),
    /// The twin's generation spec does not hold or serialise (`what` says which).
    #[error("{what}: {source}")]
    Spec {
        /// What failed.
        what: &'static str,
        /// The spec error.
        source: crate::error::Cause,
    },
    /// A baseline record that cannot calibrate the twin (not linear, another speed, …).
    #[error("baseline {path}: {}", crate::error::with_cause(.message, .cause.as_ref()))]
    Baseline {
        /// The record.
        path: String,
        /// Why.
        message: String,
        /// The underlying error, when there is one.
        #[source]
        cause: Option<crate::error::Cause>,
    },
    /// A file that is not a twin artifact, or a damaged one.
    #[error("twin artifact {path}: {}", crate::error::with_cause(.message, .cause.as_ref()))]
    Artifact {
        /// File.
        path: String,
        /// What is wrong.
        message: String,
        /// The underlying error, when there is one.
        #[source]
        cause: Option<crate::error::Cause>,
    },
    /// Reading a file failed.
    #[error("cannot read {path}: {source}")]
    Read {
        /// File.
        path: String,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// Generation of the twin's signals.
    #[error(transparent)]
    Dataset(#[from] dataset::DatasetError),
    /// Training.
    #[error(transparent)]
    Classify(#[from] classify::ClassifyError),
    /// The linear model of the rotor (stability, harmonic response).
    #[error(transparent)]
    Dynamics(#[from] crate::dynamics::DynamicsError),
    /// Eigen-analysis of the rotor (stability check).
    #[error(transparent)]
    Modal(#[from] crate::modal::ModalError),
    /// Feature extraction of the baseline record.
    #[error(transparent)]
    Feature(#[from] crate::features::FeatureError),
    /// Writing the artifact.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
    /// Training or reading the twin's identification model.
    #[error(transparent)]
    Identify(#[from] crate::identify::IdentifyError),
}

impl TwinError {
    /// Bad rotor files, parameters, baselines and artifacts are input; a failure of the
    /// generation, training or linear algebra is internal unless its stage says otherwise.
    pub fn is_input(&self) -> bool {
        match self {
            TwinError::Rotor { .. }
            | TwinError::RotorUnsuitable { .. }
            | TwinError::Params(_)
            | TwinError::Features(_)
            | TwinError::Spec { .. }
            | TwinError::Baseline { .. }
            | TwinError::Artifact { .. }
            | TwinError::Read { .. } => true,
            TwinError::Dataset(e) => e.is_input(),
            TwinError::Classify(e) => e.is_input(),
            TwinError::Dynamics(e) => e.is_input(),
            TwinError::Modal(e) => e.is_input(),
            TwinError::Feature(e) => e.is_input(),
            TwinError::Write(e) => e.is_input(),
            TwinError::Identify(e) => e.is_input(),
        }
    }
}

/// A rotor file loaded for a twin: its spec, validated model, name and content hash.
#[derive(Debug, Clone)]
pub struct TwinRotor {
    /// The path it was read from (for messages).
    pub path: String,
    /// File name (no directory), as the artifact records it.
    pub file_name: String,
    /// `sha256:<hex>` of the file bytes.
    pub sha256: String,
    /// The raw spec (the generation varies it).
    pub spec: RotorSpec,
    /// The validated model.
    pub model: Model,
}

impl TwinRotor {
    /// The loose pedestal's foundation stiffness k_b in the file (N/m).
    pub fn kb_n_m(&self) -> f64 {
        self.spec.pedestals.first().map_or(f64::NAN, |p| p.ky_n_m)
    }
}

/// Read, parse and validate a rotor file for a twin. Errors name the file; a twin also
/// needs the diagnosis convention (the loose pedestal first, probes `n6y` and `n6z`).
pub fn load_rotor(path: &Path) -> Result<TwinRotor, TwinError> {
    let p = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| TwinError::Read {
        path: p.clone(),
        source,
    })?;
    let text = String::from_utf8(bytes.clone()).map_err(|e| TwinError::RotorUnsuitable {
        path: p.clone(),
        message: "not UTF-8 text".into(),
        cause: Some(Box::new(e)),
    })?;
    let rotor_err = |source| TwinError::Rotor {
        path: p.clone(),
        source,
    };
    let spec = RotorSpec::from_toml_str(&text, &p).map_err(rotor_err)?;
    let model = spec.validate().map_err(rotor_err)?;
    let unsuitable = |message: String| TwinError::RotorUnsuitable {
        cause: None,
        path: p.clone(),
        message,
    };
    if spec
        .pedestals
        .first()
        .is_none_or(|ped| ped.looseness.is_none())
    {
        return Err(unsuitable(
            "pedestals[0] must be the loose pedestal (with a [pedestals.looseness] table)".into(),
        ));
    }
    for probe in ["n6y", "n6z"] {
        if !spec.probes.iter().any(|q| q.name == probe) {
            return Err(unsuitable(format!(
                "needs a probe named `{probe}` on the loose pedestal's bearing journal"
            )));
        }
    }
    Ok(TwinRotor {
        path: p,
        file_name: path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        sha256: classify::sha256_tagged(&bytes),
        spec,
        model,
    })
}

/// Speeds (rev/min) a twin may be built for, as a diagnosis accepts them.
pub const RPM_RANGE: std::ops::RangeInclusive<f64> = crate::diagnose::RPM_RANGE;

/// Damping ratio below −this counts as unstable.
const STABILITY_TOLERANCE: f64 = 1e-4;

/// Speeds checked for linear stability across a twin's range.
const STABILITY_SPEEDS: usize = 7;

/// Check that the rotor file's linear (tight) model is stable at every speed of
/// `[lo, hi]` rev/min (sampled at [`STABILITY_SPEEDS`] speeds, ends included): a mode whose
/// damping ratio is below −10⁻⁴ (an eigenvalue λ of the state matrix with Re λ ≥ 0, typically the
/// bearings' cross-coupled stiffness k_yz − k_zy overcoming their damping) makes every
/// simulated response grow without bound, so the file cannot support a twin there.
/// Errors name the file, the speed and the bearing coefficients to look at.
pub fn check_speed_range(rotor: &TwinRotor, lo: f64, hi: f64) -> Result<(), TwinError> {
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return Err(TwinError::Params(crate::error::ParamError::new(
            "rpm_range",
            "the speed range",
            format!("must be LO,HI with LO ≤ HI, got {lo},{hi}"),
        )));
    }
    if !(RPM_RANGE.contains(&lo) && RPM_RANGE.contains(&hi)) {
        return Err(TwinError::Params(crate::error::ParamError::new(
            "rpm_range",
            "the speed range",
            format!(
                "{lo},{hi} rev/min lies outside {}–{} rev/min, the speeds a diagnosis accepts",
                RPM_RANGE.start(),
                RPM_RANGE.end()
            ),
        )));
    }
    let sys = crate::fe::assemble(&rotor.model, crate::fe::LinkStiffness::Tight);
    let n = if hi > lo { STABILITY_SPEEDS } else { 1 };
    for k in 0..n {
        let rpm = if n == 1 {
            lo
        } else {
            lo + (hi - lo) * k as f64 / (n - 1) as f64
        };
        let modes = crate::modal::modes(&sys, crate::modal::rpm_to_rad_s(rpm))?;
        // The modes the simulation resolves (below 20 orders of the top speed); a damping
        // ratio within round-off of 0 (the eigen-solver's error on a stiff mode) is not
        // an instability.
        let f_max = 20.0 * hi / 60.0;
        if let Some(m) = modes
            .iter()
            .find(|m| m.damping_ratio < -STABILITY_TOLERANCE && m.freq_hz() <= f_max)
        {
            return Err(TwinError::Params(crate::error::ParamError::new(
                "rpm_range",
                "the speed range",
                format!(
                    "{lo},{hi}: the rotor file {} is linearly unstable at {rpm:.0} rev/min (a {:.1} Hz mode with damping ratio {:.3}; check the bearings' cross-coupled k_yz/k_zy against their damping): its bearings do not allow this speed",
                    rotor.path,
                    m.freq_hz(),
                    m.damping_ratio
                ),
            )));
        }
    }
    Ok(())
}

/// Drawn machines whose linear stability is checked before a twin's generation.
const STABILITY_DRAWS: usize = 32;

/// The least-damped mode of one drawn machine, tight or soft, as [`drawn_machine_margin`]
/// finds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityMargin {
    /// The signal id whose machine this is.
    pub id: usize,
    /// Its speed (rev/min).
    pub rpm: f64,
    /// Least damping ratio ζ over the resolved modes of the tight and the soft system.
    pub zeta: f64,
    /// That mode's frequency (Hz).
    pub freq_hz: f64,
}

/// The stability margin of the machine signal `id` of `spec` simulates: its drawn bearings,
/// foundations and masses ([`crate::dataset::plan_rotor`]) at its own speed, with the loose
/// link tight (k_b) and soft (k_b1), over the modes below `f_max_hz`.
pub fn drawn_machine_margin(
    rotor: &TwinRotor,
    spec: &crate::dataset::GenerationSpec,
    families: &[Family],
    id: usize,
    f_max_hz: f64,
) -> Result<StabilityMargin, TwinError> {
    let p = crate::dataset::plan(spec, families, id)?;
    let model = crate::dataset::plan_rotor(&rotor.spec, &p)?
        .validate()
        .map_err(|source| TwinError::Rotor {
            path: format!("{} (drawn machine of signal {id})", rotor.path),
            source,
        })?;
    let w = crate::modal::rpm_to_rad_s(p.rpm);
    let mut worst = StabilityMargin {
        id,
        rpm: p.rpm,
        zeta: f64::INFINITY,
        freq_hz: 0.0,
    };
    for link in [
        crate::fe::LinkStiffness::Tight,
        crate::fe::LinkStiffness::Soft,
    ] {
        let modes = crate::modal::modes(&crate::fe::assemble(&model, link), w)?;
        for m in modes.iter().filter(|m| m.freq_hz() <= f_max_hz) {
            if m.damping_ratio < worst.zeta {
                (worst.zeta, worst.freq_hz) = (m.damping_ratio, m.freq_hz());
            }
        }
    }
    Ok(worst)
}

/// Check that the machines a twin will simulate are linearly stable, not only the file's
/// nominal one: [`STABILITY_DRAWS`] of the spec's signal plans (evenly spread over the ids),
/// each by [`drawn_machine_margin`], the modes below 20 orders of the top speed. A file
/// whose nominal model is stable only by a hair (ζ ≈ 0) has drawn machines that are not:
/// the variation of its bearings' damping tips the cross-coupled k_yz − k_zy over, and
/// their responses grow for the whole record. Refusing such a file up front replaces a run
/// that stops on a diverged signal after most of its generation (or, worse, trains on
/// growing responses). `param` is the option the error names (`rpm_range` or `rpm`).
pub fn check_drawn_machines(
    rotor: &TwinRotor,
    spec: &crate::dataset::GenerationSpec,
    families: &[Family],
    param: &'static str,
) -> Result<(), TwinError> {
    use rayon::prelude::*;
    let draws = STABILITY_DRAWS.min(spec.signals.max(1));
    let f_max = 20.0 * spec.operation.rpm.bounds().1 / 60.0;
    let margins: Vec<StabilityMargin> = (0..draws)
        .into_par_iter()
        .map(|k| drawn_machine_margin(rotor, spec, families, k * spec.signals / draws, f_max))
        .collect::<Result<_, _>>()?;
    let unstable = margins
        .iter()
        .filter(|m| m.zeta < -STABILITY_TOLERANCE)
        .count();
    let worst = margins.iter().min_by(|a, b| a.zeta.total_cmp(&b.zeta));
    if let Some(w) = worst.filter(|_| unstable > 0) {
        let each = spec.variation.each.unwrap_or_default();
        return Err(TwinError::Params(crate::error::ParamError::new(
            param,
            "the speed range",
            format!(
                "the rotor file {} is stable as written but linearly unstable for {unstable} of {} machines drawn within the twin's variation (bearing stiffness ±{:.0} %, damping ±{:.0} %, foundations ±{:.0} %; pedestal tight and soft); the worst at {:.0} rev/min, a {:.1} Hz mode with damping ratio {:.4}: its bearings' cross-coupled k_yz/k_zy leave no margin against their damping, so its bearings do not allow this speed for a twin",
                rotor.path,
                margins.len(),
                100.0 * each.bearing_stiffness,
                100.0 * each.bearing_damping,
                100.0 * each.foundation_stiffness,
                w.rpm,
                w.freq_hz,
                w.zeta
            ),
        )));
    }
    Ok(())
}

/// What a twin is generated over: speed, support stiffness and the calibrated values.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinDraws {
    /// Speed (rev/min).
    pub rpm: Dist,
    /// k_b of the loose pedestal (N/m).
    pub kb_n_m: Dist,
    /// Unbalance magnitude relative to the file's (None: the training spec's decade).
    pub unbalance_scale: Option<Dist>,
    /// Unbalance phase added to the file's (rad) (None: any phase).
    pub unbalance_phase_rad: Option<Dist>,
    /// SNR (dB) (None: the training spec's 10–40 dB).
    pub snr_db: Option<Dist>,
    /// Sampling rate (Hz) and record length (s) of the record to diagnose (None: the
    /// training spec's, the rate raised where it would not resolve 10X).
    pub fs_hz: Option<f64>,
    /// Record length (s).
    pub record_s: Option<f64>,
    /// Probe gain error ± half-range (None: the training spec's).
    pub gain_error: Option<f64>,
    /// Unbalance on the file's discs as written (calibrated) instead of on any disc.
    pub unbalance_as_file: bool,
}

impl TwinDraws {
    /// Design-only: the speed range and k_b over ± [`KB_DECADES_DESIGN`] decades around the
    /// file's value; everything else as the training spec.
    pub fn design(rotor: &TwinRotor, lo: f64, hi: f64) -> Self {
        let kb = rotor.kb_n_m();
        let f = 10f64.powf(KB_DECADES_DESIGN);
        Self {
            rpm: if hi > lo {
                Dist::Uniform { uniform: [lo, hi] }
            } else {
                Dist::Fixed(lo)
            },
            kb_n_m: Dist::LogUniform {
                log_uniform: [kb / f, kb * f],
            },
            unbalance_scale: None,
            unbalance_phase_rad: None,
            snr_db: None,
            fs_hz: None,
            record_s: None,
            gain_error: None,
            unbalance_as_file: false,
        }
    }
}

/// The twin's generation spec: [`TRAIN_SPEC_TOML`] with the one rotor, the twin's draws,
/// `signals`, `seed` and the reduced solver.
pub fn twin_spec(
    rotor: &TwinRotor,
    draws: &TwinDraws,
    signals: usize,
    seed: u64,
) -> Result<ValidGenerationSpec, TwinError> {
    let base = GenerationSpec::from_toml_str(TRAIN_SPEC_TOML, "datasets/specs/train.toml")?;
    let mut s = base.into_inner();
    s.name = "twin".into();
    s.signals = signals;
    s.seed = seed;
    s.rotor = RotorSource {
        preset: None,
        model: Some(rotor.file_name.clone()),
        family: Vec::new(),
    };
    s.fault.kb_n_m = draws.kb_n_m;
    s.operation.rpm = draws.rpm;
    if let Some(u) = draws.unbalance_scale {
        s.operation.unbalance_scale = u;
    }
    if let Some(p) = draws.unbalance_phase_rad {
        s.operation.unbalance_phase_rad = p;
    }
    if draws.unbalance_as_file {
        s.operation.unbalance_location = dataset::UnbalanceLocation::File;
    }
    let m = &mut s.measurement;
    m.solver = SpecSolver::Reduced;
    if let Some(snr) = draws.snr_db {
        m.snr_db = snr;
    }
    if let Some(g) = draws.gain_error {
        m.gain_error = g;
    }
    if let Some(r) = draws.record_s {
        m.record_s = r;
    }
    let (_, rpm_hi) = draws.rpm.bounds();
    // 10X must be resolved (2.5 samples per period of the 10th order).
    let need = 2.5 * 10.0 * rpm_hi / 60.0;
    m.fs_hz = draws.fs_hz.unwrap_or(m.fs_hz).max(need.ceil());
    // Samples come from the integration steps: a record's rate at a low speed (10240 Hz at
    // 2000 rev/min) needs more steps per revolution than the training spec's 256 (the
    // spec's own check; a confounder's speed wander only raises the step rate).
    let (rpm_lo, _) = draws.rpm.bounds();
    let steps = (m.fs_hz * 60.0 / rpm_lo).ceil() as usize;
    m.steps_per_rev = m.steps_per_rev.max(steps);
    s.validate().map_err(|e| TwinError::Spec {
        what: "twin spec",
        source: Box::new(e),
    })
}

/// Twin parameters (unchecked); [`TwinParams::validate`] is the way to use them.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinParams {
    /// Rotor file.
    pub rotor: PathBuf,
    /// Speed range (rev/min); a calibrated twin takes the baseline's speed instead.
    pub rpm_range: Option<(f64, f64)>,
    /// Signals to generate.
    pub signals: usize,
    /// Master seed (generation, splits, learner).
    pub seed: u64,
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
    /// Grouped CV folds of the training (the temperature calibration's out-of-fold scores).
    pub folds: usize,
    /// A tight record to calibrate on.
    pub baseline: Option<CalibrationParams>,
}

impl Default for TwinParams {
    fn default() -> Self {
        Self {
            rotor: PathBuf::new(),
            rpm_range: None,
            signals: 2000,
            seed: 42,
            threads: None,
            folds: 5,
            baseline: None,
        }
    }
}

/// Checked [`TwinParams`] with the rotor loaded.
#[derive(Debug, Clone)]
pub struct ValidTwinParams {
    params: TwinParams,
    rotor: TwinRotor,
}

impl ValidTwinParams {
    /// The parameters.
    pub fn get(&self) -> &TwinParams {
        &self.params
    }

    /// The loaded rotor.
    pub fn rotor(&self) -> &TwinRotor {
        &self.rotor
    }
}

impl TwinParams {
    /// Check the parameters and load the rotor file: signals in [`SIGNALS_RANGE`], folds
    /// 2–10, a speed range (or a baseline), the rotor loadable and stable over the range.
    pub fn validate(self) -> Result<ValidTwinParams, TwinError> {
        if !SIGNALS_RANGE.contains(&self.signals) {
            return Err(TwinError::Params(crate::error::ParamError::new(
                "signals",
                "the signal count",
                format!(
                    "must be in {}..={}, got {}",
                    SIGNALS_RANGE.start(),
                    SIGNALS_RANGE.end(),
                    self.signals
                ),
            )));
        }
        if !(2..=10).contains(&self.folds) {
            return Err(TwinError::Params(crate::error::ParamError::new(
                "folds",
                "folds",
                format!("must be in 2..=10, got {}", self.folds),
            )));
        }
        if let Some(t) = self.threads {
            if t == 0 || t > 1024 {
                return Err(TwinError::Params(crate::error::ParamError::new(
                    "threads",
                    "the thread count",
                    format!("must be in 1..=1024, got {t}"),
                )));
            }
        }
        if self.rpm_range.is_none() && self.baseline.is_none() {
            return Err(TwinError::Params(crate::error::ParamError::new(
                "rpm_range",
                "a speed range",
                "LO,HI (design-only twin) or a baseline record (calibrated twin) is needed",
            )));
        }
        let rotor = load_rotor(&self.rotor)?;
        if let Some((lo, hi)) = self.rpm_range {
            if self.baseline.is_none() && hi <= lo {
                return Err(TwinError::Params(crate::error::ParamError::new(
                    "rpm_range",
                    "the speed range",
                    format!("must be LO,HI with LO < HI, got {lo},{hi}"),
                )));
            }
            check_speed_range(&rotor, lo, hi)?;
        }
        Ok(ValidTwinParams {
            params: self,
            rotor,
        })
    }
}

/// Where a twin's time went.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct TwinTimes {
    /// Calibration on the baseline (s, wall).
    pub calibrate_s: f64,
    /// Generation (per-signal CPU sums and wall).
    pub generation: StageTotals,
    /// Training with CV, calibration and the grouped hold-out (s, wall).
    pub train_s: f64,
    /// Training the identification model (s, wall).
    pub identify_s: f64,
    /// Whole run (s, wall).
    pub total_s: f64,
    /// Process CPU time (user + system, s) of the generation and of the training, where
    /// the platform reports it ([`process_cpu_s`]); the per-signal stage times above are
    /// per-thread wall clock, which a loaded machine inflates.
    pub cpu_s: Option<(f64, f64)>,
}

/// User + system CPU time of this process so far (s), from `/proc/self/stat` (fields 14
/// and 15, in clock ticks of 1/100 s, Linux's `USER_HZ`); `None` elsewhere.
pub fn process_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/stat").ok()?;
    // After the parenthesised command name: state is field 3, utime 14, stime 15.
    let rest = text.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok());
    Some((tick(11)? + tick(12)?) / 100.0)
}

/// What [`build`] produced.
#[derive(Debug)]
pub struct TwinReport {
    /// The artifact (not yet written).
    pub artifact: TwinArtifact,
    /// The training report (CV, calibration temperature, grouped hold-out).
    pub train: TrainReport,
    /// The calibration, for a `--baseline` twin.
    pub calibration: Option<Calibration>,
    /// The grouped hold-out of the twin's identification model (stage 1 of `identify`).
    pub identify: crate::identify::IdentifyValidation,
    /// Timings.
    pub times: TwinTimes,
    /// Worker threads used.
    pub threads: usize,
}

/// Stages of [`build`] reported to the progress callback.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TwinStage {
    /// Fitting the linear model to the baseline.
    Calibrate,
    /// Generating signals: `(done, total)`.
    Generate,
    /// Training (`(0, 1)` at the start, `(1, 1)` at the end).
    Train,
}

/// Build a twin: (calibrate,) generate in memory, train, wrap with the reference ranges.
/// `progress(stage, done, total)` reports on the way (the CLI draws it on stderr).
pub fn build(
    params: &ValidTwinParams,
    progress: &(dyn Fn(TwinStage, usize, usize) + Sync),
) -> Result<TwinReport, TwinError> {
    let start = std::time::Instant::now();
    let p = params.get();
    let rotor = params.rotor();
    let mut times = TwinTimes::default();
    let mut stored = None;
    let (draws, calibration) = match &p.baseline {
        Some(cp) => {
            progress(TwinStage::Calibrate, 0, 1);
            let t = std::time::Instant::now();
            let (cal, record) = calibrate::calibrate_keeping_record(rotor, cp)?;
            stored = Some(StoredBaseline::new(&record, &cp.baseline, cal.rpm));
            times.calibrate_s = t.elapsed().as_secs_f64();
            progress(TwinStage::Calibrate, 1, 1);
            (cal.draws(rotor), Some(cal))
        }
        None => {
            let (lo, hi) = p.rpm_range.ok_or_else(|| {
                TwinError::Params(crate::error::ParamError::new(
                    "rpm_range",
                    "the speed range",
                    "is required",
                ))
            })?;
            (TwinDraws::design(rotor, lo, hi), None)
        }
    };
    let spec = twin_spec(rotor, &draws, p.signals, p.seed)?;
    let cpu0 = process_cpu_s();
    let families = vec![Family::single(&family_label(rotor), rotor.spec.clone())];
    let param = if p.baseline.is_some() {
        "rpm"
    } else {
        "rpm_range"
    };
    check_drawn_machines(rotor, &spec, &families, param)?;
    // The twin learns from the measured features and the plan's labels: no motion form.
    let labels = dataset::RecordLabels::MeasuredOnly;
    let (records, gen) =
        dataset::generate_records(&spec, &families, labels, p.threads, &|d, t| {
            progress(TwinStage::Generate, d, t)
        })?;
    times.generation = gen;
    let spec_toml = toml::to_string(&*spec).map_err(|e| TwinError::Spec {
        what: "twin spec does not serialise",
        source: Box::new(e),
    })?;
    let data = records_dataset(&records, &family_label(rotor))?.with_provenance(
        crate::features::FEATURE_SET_VERSION,
        classify::sha256_tagged(spec_toml.as_bytes()),
    );
    let cpu1 = process_cpu_s();
    progress(TwinStage::Train, 0, 1);
    let t = std::time::Instant::now();
    let tp = TrainParams {
        algo: AlgoChoice::One(Algorithm::Gbt),
        folds: p.folds,
        seed: p.seed,
        features: Some(crate::features::Feature::model_inputs()),
        ..TrainParams::default()
    }
    .validate()?;
    let train = classify::train(&data, &tp)?;
    times.train_s = t.elapsed().as_secs_f64();
    // The identification model of the machine (stage 1 of `identify`), on the same records.
    let t = std::time::Instant::now();
    let targets: Vec<[f64; 3]> = records
        .iter()
        .map(|r| {
            let p = &r.plan;
            [p.kb1_ratio.log10(), p.delta1_m.log10(), p.cbl_ns_m.log10()]
        })
        .collect();
    let (identify, identify_validation) = crate::identify::train_on(&data, &targets, p.seed)?;
    times.identify_s = t.elapsed().as_secs_f64();
    times.cpu_s = match (cpu0, cpu1, process_cpu_s()) {
        (Some(a), Some(b), Some(c)) => Some((b - a, c - b)),
        _ => None,
    };
    progress(TwinStage::Train, 1, 1);
    let ranges = ranges_of(&data);
    let (rpm_lo, rpm_hi) = draws.rpm.bounds();
    let (kb_lo, kb_hi) = draws.kb_n_m.bounds();
    let (balanced, false_alarm) = classify::loose_vs_tight(&train.holdout);
    let fitted_on = FittedOn {
        rotor_file: rotor.file_name.clone(),
        rotor_sha256: rotor.sha256.clone(),
        rotor_name: rotor.spec.name.clone(),
        rpm_range: (rpm_lo, rpm_hi),
        kb_range_n_m: (kb_lo, kb_hi),
        signals: p.signals as u64,
        seed: p.seed,
        spec_sha256: data.manifest_checksum.clone(),
        calibrated: calibration.as_ref().map(Calibration::summary),
        rotordx_version: env!("CARGO_PKG_VERSION").to_string(),
    };
    let holdout = HoldoutSummary {
        signals: train.holdout.n as u64,
        balanced_accuracy: train.holdout.balanced_accuracy,
        loose_balanced_accuracy: balanced,
        false_alarm_rate: false_alarm,
        ece: train.holdout.ece,
    };
    // The artifact holds its own copy of the model (decoded from its binary form, so
    // exactly what a saved artifact loads); the report keeps the one it prints.
    let model = classify::ModelArtifact::from_binary(&train.artifact.to_binary()?, "<memory>")?;
    let artifact = TwinArtifact::new(model, ranges, fitted_on, holdout)?;
    let artifact = match stored {
        Some(b) => artifact.with_baseline(b),
        None => artifact,
    }
    .with_identify_model(identify);
    times.total_s = start.elapsed().as_secs_f64();
    Ok(TwinReport {
        artifact,
        train,
        calibration,
        identify: identify_validation,
        times,
        threads: p.threads.unwrap_or_else(rayon::current_num_threads),
    })
}

/// The family label of a twin's records: the rotor file's stem.
fn family_label(rotor: &TwinRotor) -> String {
    Path::new(&rotor.file_name).file_stem().map_or_else(
        || rotor.spec.name.clone(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// The labelled feature table of in-memory records, as `Dataset::load` would read the
/// same records from disk: every feature of the extractor, label = severity index, group
/// = machine, SNR, speed, k_b1/k_b, stiffness loss and the confounder flag (a 2X force,
/// bow, probe runout or speed wander drawn).
pub fn records_dataset(records: &[SignalRecord], family: &str) -> Result<Dataset, TwinError> {
    let names: Vec<String> = crate::features::definitions()
        .iter()
        .map(|d| d.name.to_string())
        .collect();
    let n = records.len();
    let mut x = ndarray::Array2::<f64>::from_elem((n, names.len()), f64::NAN);
    for (i, r) in records.iter().enumerate() {
        if r.features.len() != names.len() {
            return Err(TwinError::Features(format!(
                "signal {}: {} features, the extractor names {}",
                r.plan.id,
                r.features.len(),
                names.len()
            )));
        }
        for (j, v) in r.features.iter().enumerate() {
            if let Some(cell) = x.get_mut([i, j]) {
                // An infinite feature would be refused by the dataset; it is absent.
                *cell = if v.is_finite() { *v } else { f64::NAN };
            }
        }
    }
    let labels = records.iter().map(|r| r.plan.severity).collect();
    let groups = records.iter().map(|r| r.plan.group).collect();
    let mut data = Dataset::new(x, names, labels, groups)?
        .with_ids(
            records
                .iter()
                .map(|r| format!("{:06}", r.plan.id))
                .collect(),
        )?
        .with_snr_db(records.iter().map(|r| r.plan.snr_db).collect())?
        .with_rpm(records.iter().map(|r| r.plan.rpm).collect())?
        .with_families(vec![family.to_string(); n])?;
    data.kb1_ratio = records.iter().map(|r| r.plan.kb1_ratio).collect();
    data.stiffness_loss = records.iter().map(|r| r.physics.stiffness_loss).collect();
    data.confounded = records
        .iter()
        .map(|r| {
            r.plan.confounders.as_ref().is_some_and(|c| {
                c.misalignment_2x > 0.0
                    || c.bow_m > 0.0
                    || c.slow_roll_1x[0] + c.slow_roll_2x[0] + c.glitch[0] > 0.0
                    || c.speed_wander[0] > 0.0
            })
        })
        .collect();
    Ok(data)
}

/// Reference ranges of an in-memory dataset: [`ReferenceRanges::from_data`].
pub fn ranges_of(data: &Dataset) -> ReferenceRanges {
    ReferenceRanges::from_data(data)
}

/// The text `rotordx twin` prints: what was fitted, the grouped hold-out, where the time went.
impl std::fmt::Display for TwinReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "{}", self.artifact.describe())?;
        if let Some(c) = &self.calibration {
            writeln!(f, "\ncalibration on the tight record:")?;
            for line in c.summary() {
                writeln!(f, "  {line}")?;
            }
        }
        let t = &self.times;
        let g = &t.generation;
        let per = |s: f64| 1e3 * s / g.signals.max(1) as f64;
        writeln!(
            f,
            "\ngeneration: {} signals in {:.1} s on {} threads (reduced solver, in memory); per signal (ms of thread wall time, summed over threads): setup {:.1}, integration {:.1}, measure + features {:.1}, total {:.1}",
            g.signals,
            g.wall_s,
            self.threads,
            per(g.cpu.setup_s),
            per(g.cpu.integrate_s),
            per(g.cpu.measure_features_s),
            per(g.cpu.simulate_s + g.cpu.measure_features_s)
        )?;
        writeln!(
            f,
            "training: {:.1} s; identification model {:.1} s; calibration {:.1} s; total {:.1} s",
            t.train_s, t.identify_s, t.calibrate_s, t.total_s
        )?;
        if let Some((gen_cpu, train_cpu)) = t.cpu_s {
            writeln!(
                f,
                "process CPU (user + system): generation {gen_cpu:.1} s ({:.1} ms per signal), training {train_cpu:.1} s",
                1e3 * gen_cpu / g.signals.max(1) as f64
            )?;
        }
        if let Some(cv) = &self.train.artifact.provenance.cv {
            writeln!(
                f,
                "grouped {}-fold CV: balanced accuracy {:.4} ± {:.4}",
                cv.folds, cv.balanced_accuracy_mean, cv.balanced_accuracy_std
            )?;
        }
        if let Some((temp, before, after)) = self.train.calibration {
            writeln!(
                f,
                "temperature on out-of-fold scores: T = {temp:.3}, NLL {before:.4} → {after:.4}"
            )?;
        }
        writeln!(
            f,
            "\ngrouped hold-out ({} signals of simulated machines the fit never saw, model alone):",
            self.train.holdout.n
        )?;
        write!(f, "{}", self.train.holdout.to_text())?;
        let h = &self.artifact.info.holdout;
        writeln!(
            f,
            "loose vs tight: balanced accuracy {:.4}, false alarms {:.1} %",
            h.loose_balanced_accuracy,
            100.0 * h.false_alarm_rate
        )?;
        writeln!(
            f,
            "identification model (`identify --identify-model`), grouped hold-out of {} signals:",
            self.identify.n_test
        )?;
        for (name, med, cov) in &self.identify.targets {
            writeln!(
                f,
                "  log10 {name:<10} median |error| {med:.3}   90 % interval coverage {:.1} %",
                cov * 100.0
            )?;
        }
        Ok(())
    }
}

/// Whether `path` holds a twin artifact (starts with [`TWIN_MAGIC`]); false when unreadable.
pub fn is_twin_file(path: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 8];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok()
        && &head == TWIN_MAGIC
}

/// `rotordx evaluate --model twin.rdxm`: the twin's model on a dataset directory, with the
/// metrics and the detection view of [`classify::evaluate_dir`] (no report files).
pub fn evaluate_dir(
    model: &Path,
    dataset: &Path,
    min_snr_db: Option<f64>,
) -> Result<classify::EvaluationReport, TwinError> {
    let (artifact, _) = load_model(model)?;
    let data = Dataset::load(dataset)?;
    let data = match min_snr_db {
        Some(min) => data.with_min_snr_db(min)?,
        None => data,
    };
    let metrics = classify::evaluate(&artifact, &data)?;
    let detection = classify::evaluate_detection(&artifact, &data)?;
    Ok(classify::EvaluationReport {
        algorithm: artifact.algorithm,
        metrics,
        detection,
        written: Vec::new(),
    })
}
