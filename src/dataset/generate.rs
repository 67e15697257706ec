//! Planning and simulating one signal, and the parallel, resumable, shardable driver.

use super::{DatasetError, GenerationSpec, Severity};
use crate::dynamics::{LooseOverrides, SimParams, SpeedProfile};
use crate::features::{FeatureConfig, FeatureExtractor};
use crate::model::{presets, RotorSpec};
use crate::rng::Rng;
use crate::signal::{Channel, LengthUnit, RotorSpeed, Signal};
use serde::{Deserialize, Serialize};

/// Everything drawn for one signal (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignalPlan {
    /// Index.
    pub id: usize,
    /// Simulated machine (rotor variant).
    pub group: u64,
    /// Label.
    pub severity: Severity,
    /// k_b1/k_b.
    pub kb1_ratio: f64,
    /// k_b (N/m).
    pub kb_n_m: f64,
    /// δ1 (m).
    pub delta1_m: f64,
    /// c_bl (N·s/m).
    pub cbl_ns_m: f64,
    /// Speed (rev/min).
    pub rpm: f64,
    /// Unbalance scale.
    pub unbalance_scale: f64,
    /// Unbalance phase (rad).
    pub unbalance_phase_rad: f64,
    /// Machine variation factors: disc mass, bearing k, bearing c, pedestal mass.
    pub variation: [f64; 4],
    /// SNR (dB).
    pub snr_db: f64,
    /// Gain factors (y, z).
    pub gain: [f64; 2],
    /// DC bias (m) (y, z).
    pub dc_bias_m: [f64; 2],
    /// Runout amplitude (m), frequency (Hz), phase (rad).
    pub runout: [f64; 3],
    /// Vertical channel only.
    pub y_only: bool,
    /// Confounders drawn for this signal (absent when the spec has none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confounders: Option<super::ConfounderPlan>,
}

/// Draw the plan of signal `id`.
pub fn plan(spec: &GenerationSpec, id: usize) -> SignalPlan {
    let group = (id / spec.variation.runs_per_machine) as u64;
    let mut mr = Rng::new(spec.seed, group, 1);
    let v = &spec.variation;
    let vary = |r: &mut Rng, h: f64| 1.0 + r.range(-h, h);
    let variation = [
        vary(&mut mr, v.disc_mass),
        vary(&mut mr, v.bearing_stiffness),
        vary(&mut mr, v.bearing_damping),
        vary(&mut mr, v.pedestal_mass),
    ];
    let mut r = Rng::new(spec.seed, id as u64, 2);
    let w = spec.fault.severity_weights;
    let total = w.tight + w.slight + w.moderate + w.severe;
    let u = r.uniform() * total;
    let severity = if u < w.tight {
        Severity::Tight
    } else if u < w.tight + w.slight {
        Severity::Slight
    } else if u < w.tight + w.slight + w.moderate {
        Severity::Moderate
    } else {
        Severity::Severe
    };
    let kb1_ratio = match severity {
        Severity::Tight => {
            if r.chance(0.5) {
                1.0
            } else {
                r.log_range(0.5, 1.0)
            }
        }
        Severity::Slight => r.log_range(0.05, 0.5),
        Severity::Moderate => r.log_range(0.01, 0.05),
        Severity::Severe => r.log_range(spec.fault.kb1_ratio_min, 0.01),
    };
    let f = &spec.fault;
    let o = &spec.operation;
    let kb_n_m = f.kb_n_m.sample(&mut r);
    let delta1_m = f.delta1_m.sample(&mut r);
    let cbl_ns_m = f.cbl_ns_m.sample(&mut r);
    let rpm = o.rpm.sample(&mut r);
    let unbalance_scale = o.unbalance_scale.sample(&mut r);
    let unbalance_phase_rad = o.unbalance_phase_rad.sample(&mut r);
    let m = &spec.measurement;
    let mut q = Rng::new(spec.seed, id as u64, 3);
    let snr_db = m.snr_db.sample(&mut q);
    let gain = [
        1.0 + q.range(-m.gain_error, m.gain_error),
        1.0 + q.range(-m.gain_error, m.gain_error),
    ];
    let dc_bias_m = [
        q.range(-m.dc_bias_um, m.dc_bias_um) * 1e-6,
        q.range(-m.dc_bias_um, m.dc_bias_um) * 1e-6,
    ];
    let runout = [
        q.range(0.0, m.runout_um) * 1e-6,
        q.range(0.1, 1.0),
        q.range(0.0, std::f64::consts::TAU),
    ];
    let y_only = q.chance(m.y_only_fraction);
    SignalPlan {
        id,
        group,
        severity,
        kb1_ratio,
        kb_n_m,
        delta1_m,
        cbl_ns_m,
        rpm,
        unbalance_scale,
        unbalance_phase_rad,
        variation,
        snr_db,
        gain,
        dc_bias_m,
        runout,
        y_only,
        confounders: super::confound::plan(spec, id, group),
    }
}

/// The base rotor of a spec (`dir` resolves a relative model path).
pub fn base_rotor(spec: &GenerationSpec, dir: &std::path::Path) -> Result<RotorSpec, DatasetError> {
    match (&spec.rotor.preset, &spec.rotor.model) {
        (Some(p), _) => Ok(presets::spec(p)?),
        (None, Some(m)) => Ok(RotorSpec::load(&dir.join(m))?),
        (None, None) => Err(DatasetError::Spec(
            "rotor must give `preset` or `model`".into(),
        )),
    }
}

/// The rotor of a plan: base rotor with the machine variation and the fault applied.
pub fn plan_rotor(base: &RotorSpec, p: &SignalPlan) -> Result<RotorSpec, DatasetError> {
    let mut s = base.clone();
    for d in &mut s.discs {
        d.mass_kg *= p.variation[0];
        d.polar_inertia_kg_m2 *= p.variation[0];
        d.diametral_inertia_kg_m2 *= p.variation[0];
    }
    for b in &mut s.bearings {
        for k in [
            &mut b.kyy_n_m,
            &mut b.kzz_n_m,
            &mut b.kyz_n_m,
            &mut b.kzy_n_m,
        ] {
            *k *= p.variation[1];
        }
        for c in [
            &mut b.cyy_ns_m,
            &mut b.czz_ns_m,
            &mut b.cyz_ns_m,
            &mut b.czy_ns_m,
        ] {
            *c *= p.variation[2];
        }
    }
    for ped in &mut s.pedestals {
        ped.mass_kg *= p.variation[3];
    }
    for u in &mut s.unbalances {
        u.mr_kg_m *= p.unbalance_scale;
        u.phase_rad += p.unbalance_phase_rad;
    }
    LooseOverrides {
        kb: Some(p.kb_n_m),
        kb1_ratio: Some(p.kb1_ratio),
        delta1: Some(p.delta1_m),
        cbl: Some(p.cbl_ns_m),
        ..Default::default()
    }
    .apply(&mut s)
    .map_err(|e| DatasetError::Simulation {
        id: p.id,
        source: e,
    })?;
    Ok(s)
}

/// One generated signal: labels, parameters, features and the measured samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignalRecord {
    /// The plan.
    pub plan: SignalPlan,
    /// Whether the pedestal passed δ1 during the record.
    pub contact: bool,
    /// Motion form of the noise-free response.
    pub motion_form: String,
    /// Largest pedestal displacement (µm).
    pub max_yb_um: f64,
    /// Clean node-6 vertical p-p (µm).
    pub pp_um: f64,
    /// Features of the measured signal, in extractor order (NaN = absent).
    #[serde(with = "nan_vec")]
    pub features: Vec<f64>,
    /// SHA-256 of the signal file (empty when signals are not stored).
    pub signal_sha256: String,
    /// Sampling rate (Hz).
    pub fs_hz: f64,
    /// Samples per channel.
    pub samples: usize,
    /// What the simulator knows of the loose link (regime fractions, k_eq).
    #[serde(default = "absent_physics")]
    pub physics: super::PhysicsLabels,
}

fn absent_physics() -> super::PhysicsLabels {
    super::PhysicsLabels::ABSENT
}

mod nan_vec {
    //! JSON has no NaN: absent features are written as null.
    use serde::{Deserialize, Deserializer, Serializer};
    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(
            v.iter()
                .map(|x| if x.is_finite() { Some(*x) } else { None }),
        )
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let v: Vec<Option<f64>> = Vec::deserialize(d)?;
        Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
    }
}

/// Measured channels: clean response with gain, bias, runout and noise (fixed seed streams).
fn measure(spec: &GenerationSpec, p: &SignalPlan, clean: &[Vec<f64>], fs: f64) -> Vec<Vec<f64>> {
    let mut noise = Rng::new(spec.seed, p.id as u64, 4);
    let n_ch = if p.y_only { 1 } else { 2 };
    (0..n_ch)
        .map(|c| {
            let x = &clean[c];
            let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
            let rms =
                (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len().max(1) as f64).sqrt();
            let sigma = rms / 10f64.powf(p.snr_db / 20.0);
            x.iter()
                .enumerate()
                .map(|(j, v)| {
                    let t = j as f64 / fs;
                    let runout = if c == 0 {
                        p.runout[0] * (std::f64::consts::TAU * p.runout[1] * t + p.runout[2]).sin()
                    } else {
                        0.0
                    };
                    p.gain[c] * v + p.dc_bias_m[c] + runout + sigma * noise.normal()
                })
                .collect()
        })
        .collect()
}

/// The measured signal of a record as a [`Signal`] with the known speed.
pub fn to_signal(channels: &[Vec<f64>], fs: f64, rpm: f64) -> Result<Signal, String> {
    let names = ["y", "z"];
    let ch = channels
        .iter()
        .enumerate()
        .map(|(i, c)| Channel::new(names[i.min(1)], LengthUnit::Um, c.clone()))
        .collect();
    Signal::new(fs, 0.0, ch)
        .and_then(|s| s.with_speed(RotorSpeed::given_rpm(rpm)))
        .map_err(|e| e.to_string())
}

/// Simulate, measure and extract one signal. Returns the record and the measured channels.
pub fn generate_one(
    spec: &GenerationSpec,
    base: &RotorSpec,
    id: usize,
    extractor: &mut FeatureExtractor,
) -> Result<(SignalRecord, Vec<Vec<f64>>), DatasetError> {
    generate_from_plan(spec, base, plan(spec, id), extractor)
}

/// Simulate, measure and extract a given plan (the measurement settings come from `spec`).
pub fn generate_from_plan(
    spec: &GenerationSpec,
    base: &RotorSpec,
    mut p: SignalPlan,
    extractor: &mut FeatureExtractor,
) -> Result<(SignalRecord, Vec<Vec<f64>>), DatasetError> {
    let id = p.id;
    let model = plan_rotor(base, &p)?.validate()?;
    let m = &spec.measurement;
    let rev = 60.0 / p.rpm;
    let params = SimParams {
        speed: SpeedProfile::Constant(p.rpm),
        steps_per_rev: m.steps_per_rev,
        settle_s: m.settle_revs * rev,
        duration_s: m.record_s,
        fs_hz: m.fs_hz,
        probes: vec!["n6y".into(), "n6z".into()],
        ..SimParams::default()
    };
    let r = super::confound::simulate_plan(&model, &params, &mut p, spec)?;
    let n_out = (params.duration_s * params.fs_hz).round().max(1.0) as usize;
    let physics = r
        .link_stats
        .map(|s| super::PhysicsLabels::new(&s, p.kb_n_m))
        .unwrap_or(super::PhysicsLabels::ABSENT);
    let (contact, max_loose_y, fs, t0) = (r.contact, r.max_loose_y, r.fs_hz, r.t0);
    // The recorded (time-warped when the speed wanders) noise-free channels.
    let channels = super::confound::clean_channels(r.channels, fs, n_out, &p);
    let feat_err = |e: String| DatasetError::Features { id, message: e };
    let clean = to_signal(&channels, fs, p.rpm).map_err(feat_err)?;
    let clean_fv = extractor
        .extract(&clean)
        .map_err(|e| feat_err(e.to_string()))?;
    let mut measured = measure(spec, &p, &channels, fs);
    super::confound::add_measurement(spec, &p, &mut measured, &channels, fs, t0);
    let sig = to_signal(&measured, fs, p.rpm).map_err(feat_err)?;
    let fv = extractor
        .extract(&sig)
        .map_err(|e| feat_err(e.to_string()))?;
    let pp = |c: &[f64]| {
        let max = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = c.iter().copied().fold(f64::INFINITY, f64::min);
        max - min
    };
    let samples = channels.first().map(Vec::len).unwrap_or(0);
    // The keyphasor trace (V) travels as a last column; the store names it `keyphasor_V`.
    measured.extend(super::confound::keyphasor(&p, samples, fs, t0));
    Ok((
        SignalRecord {
            contact: contact.unwrap_or(false),
            motion_form: clean_fv.motion_form().to_string(),
            max_yb_um: max_loose_y.unwrap_or(f64::NAN) * 1e6,
            pp_um: channels.first().map(|c| pp(c)).unwrap_or(f64::NAN) * 1e6,
            features: fv.values().to_vec(),
            signal_sha256: String::new(),
            fs_hz: fs,
            samples,
            physics,
            plan: p,
        },
        measured,
    ))
}

/// The feature extractor used for datasets (defaults; speed given by the record).
pub fn dataset_extractor() -> Result<FeatureExtractor, DatasetError> {
    FeatureExtractor::new(FeatureConfig::default()).map_err(|e| DatasetError::Features {
        id: 0,
        message: e.to_string(),
    })
}
