//! Planning and simulating one signal, and the parallel, resumable, shardable driver.

use super::{DatasetError, Dist, GenerationSpec, Severity, UnbalanceLocation};
use crate::dynamics::signal_out::yz_signal;
use crate::dynamics::{LooseOverrides, SimParams, SpeedProfile};
use crate::features::{FeatureConfig, FeatureExtractor};
use crate::model::{presets, RotorSpec};
use crate::rng::Rng;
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
    /// Rotor family label; absent for a single-rotor spec (the label is then the spec's
    /// preset name or model file stem, see [`family_label`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub family: Option<String>,
    /// The machine's drawn values; absent when the spec uses neither `[[rotor.family]]` nor
    /// `[variation.each]` (then `variation` alone describes the machine, as before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub machine: Option<MachineDraw>,
    /// 1-based node carrying the whole unbalance (`operation.unbalance_location = "disc"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unbalance_node: Option<usize>,
}

impl SignalPlan {
    /// Measured journal channels: y alone for a y-only plan, else y and z. A stored record
    /// may carry a keyphasor trace (V) after them.
    pub fn journal_channels(&self) -> usize {
        if self.y_only {
            1
        } else {
            2
        }
    }
}

/// The drawn machine, in absolute SI values (common `[variation]` factors and per-item
/// `[variation.each]` factors already multiplied in), items in rotor-file order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MachineDraw {
    /// Index of the family in `rotor.family` (0 for a single rotor).
    pub family_index: usize,
    /// Disc masses (kg).
    pub disc_mass_kg: Vec<f64>,
    /// Disc polar inertias I_p (kg·m²).
    pub disc_ip_kg_m2: Vec<f64>,
    /// Disc diametral inertias I_d (kg·m²).
    pub disc_id_kg_m2: Vec<f64>,
    /// Factor on each shaft segment's outer and inner diameter.
    pub shaft_diameter_factor: Vec<f64>,
    /// Each bearing's `[k_yy, k_zz]` (N/m).
    pub bearing_k_n_m: Vec<[f64; 2]>,
    /// Each bearing's `[c_yy, c_zz]` (N·s/m).
    pub bearing_c_ns_m: Vec<[f64; 2]>,
    /// Pedestal masses (kg).
    pub pedestal_mass_kg: Vec<f64>,
    /// Each pedestal's foundation `[k_y, k_z]` (N/m); the loose pedestal's k_y is k_b, drawn
    /// per signal (the rest of the draw is the same in all runs of a machine).
    pub foundation_k_n_m: Vec<[f64; 2]>,
    /// Gravity along −y (m/s²), 0 = off.
    pub gravity_m_s2: f64,
}

/// A rotor family resolved for generation.
#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    /// Label written to `labels.csv`.
    pub label: String,
    /// Relative weight.
    pub weight: f64,
    /// The base rotor (validated once when resolved).
    pub rotor: RotorSpec,
    /// k_b distribution replacing `fault.kb_n_m`.
    pub kb_n_m: Option<Dist>,
    /// Gravity override (m/s²).
    pub gravity_m_s2: Option<f64>,
}

impl Family {
    /// A single-rotor family (weight 1, no overrides).
    pub fn single(label: &str, rotor: RotorSpec) -> Self {
        Self {
            label: label.to_string(),
            weight: 1.0,
            rotor,
            kb_n_m: None,
            gravity_m_s2: None,
        }
    }
}

/// Seed streams of [`plan`] (1–4 are the original machine, fault, measurement and noise
/// streams); new draws get their own streams so the old ones keep their sequences.
const STREAM_FAMILY: u64 = 20;
const STREAM_EACH: u64 = 21;
const STREAM_UNBALANCE_DISC: u64 = 22;
/// Shared operation / measurement streams of a machine's baseline pairs.
const STREAM_PAIR_OPERATION: u64 = 23;
const STREAM_PAIR_MEASUREMENT: u64 = 24;
/// Service drift of a baseline pair's later run ([`super::PairDrift`]).
const STREAM_PAIR_DRIFT: u64 = 25;

/// The family label of a plan (see [`SignalPlan::family`]).
pub fn family_label(spec: &GenerationSpec, p: &SignalPlan) -> String {
    p.family
        .clone()
        .unwrap_or_else(|| spec.rotor.single_label())
}

/// Draw the plan of signal `id` for the resolved `families` of the spec ([`families`]).
///
/// Streams (seed, index, stream): machine (group, 1), family choice (group, 20), per-item
/// variation (group, 21), fault and operation (id, 2), unbalance disc (id, 22),
/// measurement (id, 3). An unset option draws nothing, so old specs give old plans.
pub fn plan(
    spec: &GenerationSpec,
    families: &[Family],
    id: usize,
) -> Result<SignalPlan, DatasetError> {
    let group = (id / spec.variation.runs_per_machine) as u64;
    let multi = !spec.rotor.family.is_empty();
    let family_index = if multi {
        pick_family(families, &mut Rng::new(spec.seed, group, STREAM_FAMILY))
    } else {
        0
    };
    let fam = families.get(family_index).ok_or_else(|| {
        DatasetError::Spec(format!(
            "signal {id}: family {family_index} not resolved (families() first)"
        ))
    })?;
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
    let pairs = spec.variation.baseline_pairs;
    let baseline_run = pairs && id.is_multiple_of(spec.variation.runs_per_machine);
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
    let severity = if baseline_run {
        Severity::Tight
    } else {
        severity
    };
    let kb1_ratio = match severity {
        Severity::Tight if baseline_run => 1.0,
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
    // Baseline pairs draw what the runs share from the machine's streams.
    let mut shared = Rng::new(spec.seed, group, STREAM_PAIR_OPERATION);
    let r = if pairs { &mut shared } else { &mut r };
    let kb_n_m = fam.kb_n_m.unwrap_or(f.kb_n_m).sample(r);
    let delta1_m = f.delta1_m.sample(r);
    let cbl_ns_m = f.cbl_ns_m.sample(r);
    let rpm = o.rpm.sample(r);
    let unbalance_scale = o.unbalance_scale.sample(r);
    let unbalance_phase_rad = o.unbalance_phase_rad.sample(r);
    let m = &spec.measurement;
    let mut q = if pairs {
        Rng::new(spec.seed, group, STREAM_PAIR_MEASUREMENT)
    } else {
        Rng::new(spec.seed, id as u64, 3)
    };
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
    let machine = (multi || spec.variation.each.is_some()).then(|| {
        draw_machine(
            spec,
            fam,
            family_index,
            &variation,
            kb_n_m,
            &mut Rng::new(spec.seed, group, STREAM_EACH),
        )
    });
    // Service drift of a later run against its machine's baseline (its own stream, so a
    // spec without drift keeps its plans).
    let (mut rpm, mut unbalance_scale, mut unbalance_phase_rad, mut gain) =
        (rpm, unbalance_scale, unbalance_phase_rad, gain);
    let mut machine = machine;
    let mut variation = variation;
    let mut confounder_group = group;
    if let Some(d) = spec.variation.pair_drift.filter(|_| pairs && !baseline_run) {
        let mut dr = Rng::new(spec.seed, id as u64, STREAM_PAIR_DRIFT);
        unbalance_scale *= 1.0 + dr.range(-d.unbalance_scale, d.unbalance_scale);
        unbalance_phase_rad += dr
            .range(-d.unbalance_phase_deg, d.unbalance_phase_deg)
            .to_radians();
        rpm *= 1.0 + dr.range(-d.rpm, d.rpm);
        let fk = 1.0 + dr.range(-d.bearing_stiffness, d.bearing_stiffness);
        for g in &mut gain {
            *g *= 1.0 + dr.range(-d.gain, d.gain);
        }
        // The common factor carries the cross-coupled terms (and all of them without a
        // per-item draw); the per-item draw the direct ones.
        variation[1] *= fk;
        if let Some(m) = &mut machine {
            m.bearing_k_n_m.iter_mut().flatten().for_each(|k| *k *= fk);
        }
        if dr.chance(d.confounders_redraw) {
            // A group index no machine has: the run's own machine-level confounders.
            confounder_group = u64::MAX - id as u64;
        }
    }
    let unbalance_node = match spec.operation.unbalance_location {
        UnbalanceLocation::File => None,
        UnbalanceLocation::Disc if fam.rotor.discs.is_empty() => None,
        UnbalanceLocation::Disc => {
            let stream_index = if pairs { group } else { id as u64 };
            let mut u = Rng::new(spec.seed, stream_index, STREAM_UNBALANCE_DISC);
            fam.rotor
                .discs
                .get(u.below(fam.rotor.discs.len()))
                .map(|d| d.node)
        }
    };
    Ok(SignalPlan {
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
        confounders: super::confound::plan(spec, id, confounder_group),
        family: multi.then(|| fam.label.clone()),
        machine,
        unbalance_node,
    })
}

/// Family k with probability weight_k / Σ weight (one uniform draw).
fn pick_family(families: &[Family], r: &mut Rng) -> usize {
    let total: f64 = families.iter().map(|f| f.weight).sum();
    let u = r.uniform() * total;
    let mut acc = 0.0;
    for (k, f) in families.iter().enumerate() {
        acc += f.weight;
        if u < acc {
            return k;
        }
    }
    families.len().saturating_sub(1)
}

/// The per-item draws of one machine, in a fixed order: discs (mass, inertia), shaft
/// segments, bearings (k_yy, k_zz, c_yy, c_zz), pedestals (mass, k_y, k_z). `common` are the
/// `[variation]` factors (disc mass, bearing k, bearing c, pedestal mass).
fn draw_machine(
    spec: &GenerationSpec,
    fam: &Family,
    family_index: usize,
    common: &[f64; 4],
    kb_n_m: f64,
    r: &mut Rng,
) -> MachineDraw {
    let e = spec.variation.each.unwrap_or_default();
    let mut vary = |h: f64| 1.0 + r.range(-h, h);
    let s = &fam.rotor;
    let (mut disc_mass_kg, mut disc_ip_kg_m2, mut disc_id_kg_m2) = (vec![], vec![], vec![]);
    for d in &s.discs {
        let fm = common[0] * vary(e.disc_mass);
        let fi = fm * vary(e.disc_inertia);
        disc_mass_kg.push(d.mass_kg * fm);
        disc_ip_kg_m2.push(d.polar_inertia_kg_m2 * fi);
        disc_id_kg_m2.push(d.diametral_inertia_kg_m2 * fi);
    }
    let shaft_diameter_factor = s.shaft.iter().map(|_| vary(e.shaft_diameter)).collect();
    let (mut bearing_k_n_m, mut bearing_c_ns_m) = (vec![], vec![]);
    for b in &s.bearings {
        let ky = b.kyy_n_m * common[1] * vary(e.bearing_stiffness);
        let kz = b.kzz_n_m * common[1] * vary(e.bearing_stiffness);
        let cy = b.cyy_ns_m * common[2] * vary(e.bearing_damping);
        let cz = b.czz_ns_m * common[2] * vary(e.bearing_damping);
        bearing_k_n_m.push([ky, kz]);
        bearing_c_ns_m.push([cy, cz]);
    }
    let (mut pedestal_mass_kg, mut foundation_k_n_m) = (vec![], vec![]);
    for p in &s.pedestals {
        pedestal_mass_kg.push(p.mass_kg * common[3] * vary(e.pedestal_mass));
        let ky = p.ky_n_m * vary(e.foundation_stiffness);
        let kz = p.kz_n_m * vary(e.foundation_stiffness);
        // The loose link's k_b is the fault parameter (drawn above, applied last).
        let ky = if p.looseness.is_some() { kb_n_m } else { ky };
        foundation_k_n_m.push([ky, kz]);
    }
    MachineDraw {
        family_index,
        disc_mass_kg,
        disc_ip_kg_m2,
        disc_id_kg_m2,
        shaft_diameter_factor,
        bearing_k_n_m,
        bearing_c_ns_m,
        pedestal_mass_kg,
        foundation_k_n_m,
        gravity_m_s2: fam.gravity_m_s2.or(s.gravity_m_s2).unwrap_or(0.0),
    }
}

fn load_rotor(
    preset: &Option<String>,
    model: &Option<String>,
    dir: &std::path::Path,
) -> Result<RotorSpec, DatasetError> {
    match (preset, model) {
        (Some(p), _) => Ok(presets::spec(p)?),
        (None, Some(m)) => Ok(RotorSpec::load(&dir.join(m))?),
        (None, None) => Err(DatasetError::Spec(
            "rotor must give `preset` or `model`".into(),
        )),
    }
}

/// A generation spec read from `path`, with its rotor families (relative model paths
/// resolve beside the spec). Errors name the file.
pub fn load_spec(
    path: &std::path::Path,
) -> Result<(super::ValidGenerationSpec, Vec<Family>), DatasetError> {
    let text = std::fs::read_to_string(path).map_err(|e| DatasetError::io(path, e))?;
    let spec = GenerationSpec::from_toml_str(&text, &path.display().to_string())?;
    let dir = path.parent().unwrap_or(std::path::Path::new("."));
    let fams = families(&spec, dir)?;
    Ok((spec, fams))
}

/// A generation spec file as `rotordx generate` (and the Python `generate`) reads it:
/// the checked spec, with `count` (when given) replacing its number of signals, and the
/// text to keep for provenance (`spec.source.toml`), the override noted at its end.
pub fn read_spec(
    path: &std::path::Path,
    count: Option<usize>,
) -> Result<(super::ValidGenerationSpec, String), DatasetError> {
    let text = std::fs::read_to_string(path).map_err(|source| DatasetError::ReadSpec {
        path: path.display().to_string(),
        source,
    })?;
    let spec = GenerationSpec::from_toml_str(&text, &path.display().to_string())?;
    let Some(c) = count else {
        return Ok((spec, text));
    };
    let spec = GenerationSpec {
        signals: c,
        ..spec.into_inner()
    }
    .validate()
    .map_err(|source| DatasetError::Count { count: c, source })?;
    Ok((spec, format!("{text}\n# --count {c}\n")))
}

/// The rotor families of a spec, loaded and validated (`dir` resolves relative model paths).
/// A single `preset`/`model` is one family of weight 1. A `[[rotor.family]]` rotor must keep
/// the diagnosis convention: the loose pedestal first (`pedestals[0]` with a
/// `[pedestals.looseness]` table) and probes `n6y`, `n6z` on its journal.
pub fn families(spec: &GenerationSpec, dir: &std::path::Path) -> Result<Vec<Family>, DatasetError> {
    let r = &spec.rotor;
    if r.family.is_empty() {
        let rotor = load_rotor(&r.preset, &r.model, dir)?;
        rotor.validate()?;
        return Ok(vec![Family::single(&r.single_label(), rotor)]);
    }
    r.family
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let rotor = load_rotor(&f.preset, &f.model, dir)?;
            rotor.validate()?;
            let bad = |what: &str| {
                DatasetError::Spec(format!("rotor.family[{i}] (`{}`): {what}", f.label()))
            };
            if rotor
                .pedestals
                .first()
                .is_none_or(|p| p.looseness.is_none())
            {
                return Err(bad(
                    "pedestals[0] must be the loose pedestal (with a [pedestals.looseness] table)",
                ));
            }
            for probe in ["n6y", "n6z"] {
                if !rotor.probes.iter().any(|p| p.name == probe) {
                    return Err(bad(&format!(
                        "needs a probe named `{probe}` on the loose pedestal's bearing journal"
                    )));
                }
            }
            Ok(Family {
                label: f.label(),
                weight: f.weight,
                rotor,
                kb_n_m: f.kb_n_m,
                gravity_m_s2: f.gravity_m_s2,
            })
        })
        .collect()
}

/// The rotor of a plan: base rotor with the machine variation and the fault applied.
pub fn plan_rotor(base: &RotorSpec, p: &SignalPlan) -> Result<RotorSpec, DatasetError> {
    let mut s = base.clone();
    if let Some(m) = &p.machine {
        apply_machine(&mut s, m, p);
    } else {
        apply_common(&mut s, p);
    }
    for u in &mut s.unbalances {
        u.mr_kg_m *= p.unbalance_scale;
        u.phase_rad += p.unbalance_phase_rad;
    }
    if let Some(node) = p.unbalance_node {
        // The file's total m·r on one disc, at the first unbalance's phase.
        let mr: f64 = s.unbalances.iter().map(|u| u.mr_kg_m).sum();
        let phase_rad = s
            .unbalances
            .first()
            .map_or(p.unbalance_phase_rad, |u| u.phase_rad);
        s.unbalances = vec![crate::model::UnbalanceSpec {
            node,
            mr_kg_m: mr,
            phase_rad,
        }];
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

/// The drawn machine's absolute values (items beyond the draw's lists keep the file's).
fn apply_machine(s: &mut RotorSpec, m: &MachineDraw, p: &SignalPlan) {
    for (i, d) in s.discs.iter_mut().enumerate() {
        d.mass_kg = m.disc_mass_kg.get(i).copied().unwrap_or(d.mass_kg);
        d.polar_inertia_kg_m2 = m
            .disc_ip_kg_m2
            .get(i)
            .copied()
            .unwrap_or(d.polar_inertia_kg_m2);
        d.diametral_inertia_kg_m2 = m
            .disc_id_kg_m2
            .get(i)
            .copied()
            .unwrap_or(d.diametral_inertia_kg_m2);
    }
    for (seg, f) in s.shaft.iter_mut().zip(&m.shaft_diameter_factor) {
        seg.outer_diameter_m *= f;
        seg.inner_diameter_m *= f;
    }
    for (i, b) in s.bearings.iter_mut().enumerate() {
        if let Some([ky, kz]) = m.bearing_k_n_m.get(i) {
            (b.kyy_n_m, b.kzz_n_m) = (*ky, *kz);
        }
        if let Some([cy, cz]) = m.bearing_c_ns_m.get(i) {
            (b.cyy_ns_m, b.czz_ns_m) = (*cy, *cz);
        }
        b.kyz_n_m *= p.variation[1];
        b.kzy_n_m *= p.variation[1];
        b.cyz_ns_m *= p.variation[2];
        b.czy_ns_m *= p.variation[2];
    }
    for (i, ped) in s.pedestals.iter_mut().enumerate() {
        ped.mass_kg = m.pedestal_mass_kg.get(i).copied().unwrap_or(ped.mass_kg);
        if let Some([ky, kz]) = m.foundation_k_n_m.get(i) {
            (ped.ky_n_m, ped.kz_n_m) = (*ky, *kz);
        }
    }
    s.gravity_m_s2 = (m.gravity_m_s2 > 0.0).then_some(m.gravity_m_s2);
}

/// The common `[variation]` factors only (plans without a [`MachineDraw`]).
fn apply_common(s: &mut RotorSpec, p: &SignalPlan) {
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
    let n_ch = p.journal_channels();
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

/// Simulate, measure and extract one signal. Returns the record and the measured channels.
pub fn generate_one(
    spec: &GenerationSpec,
    families: &[Family],
    id: usize,
    extractor: &mut FeatureExtractor,
) -> Result<(SignalRecord, Vec<Vec<f64>>), DatasetError> {
    generate_one_timed(spec, families, id, extractor).map(|(r, c, _)| (r, c))
}

/// [`generate_one`] that also returns where the time went.
pub fn generate_one_timed(
    spec: &GenerationSpec,
    families: &[Family],
    id: usize,
    extractor: &mut FeatureExtractor,
) -> Result<(SignalRecord, Vec<Vec<f64>>, StageTimes), DatasetError> {
    generate_one_labelled(spec, families, id, extractor, RecordLabels::Full)
}

/// What a generated record holds beside the measured signal's features and the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordLabels {
    /// Everything `rotordx generate` writes, the motion form of the noise-free response
    /// included (a second feature extraction, of the clean channels).
    Full,
    /// No motion form (`motion_form` is empty): the clean channels are not analysed, which
    /// saves about half of the measurement-and-features time. For learners that read the
    /// features and the plan's labels only (a twin).
    MeasuredOnly,
}

fn generate_one_labelled(
    spec: &GenerationSpec,
    families: &[Family],
    id: usize,
    extractor: &mut FeatureExtractor,
    labels: RecordLabels,
) -> Result<(SignalRecord, Vec<Vec<f64>>, StageTimes), DatasetError> {
    let p = plan(spec, families, id)?;
    let k = p.machine.as_ref().map_or(0, |m| m.family_index);
    let base = families
        .get(k)
        .map(|f| &f.rotor)
        .ok_or_else(|| DatasetError::Spec(format!("signal {id}: family {k} not resolved")))?;
    generate_signal(spec, base, p, extractor, &[], labels).map(|g| (g.record, g.measured, g.times))
}

/// CPU time of one signal's stages (s): the simulation (model build, modal map, settle
/// and record; split into setup and integration), and the measurement chain with both
/// feature extractions.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Rotor model, modal map, settle and recorded integration.
    pub simulate_s: f64,
    /// Of `simulate_s`: rotor model, assembly and the solver's setup (decomposition).
    pub setup_s: f64,
    /// Of `simulate_s`: the time loop (settle and record).
    pub integrate_s: f64,
    /// Noise, confounders and the feature extractions (measured, and clean unless
    /// [`RecordLabels::MeasuredOnly`]).
    pub measure_features_s: f64,
}

/// Simulate, measure and extract a given plan (the measurement settings come from `spec`).
pub fn generate_from_plan(
    spec: &GenerationSpec,
    base: &RotorSpec,
    p: SignalPlan,
    extractor: &mut FeatureExtractor,
) -> Result<(SignalRecord, Vec<Vec<f64>>), DatasetError> {
    generate_from_plan_timed(spec, base, p, extractor).map(|(r, c, _)| (r, c))
}

/// [`generate_from_plan`] that also returns where the time went.
pub fn generate_from_plan_timed(
    spec: &GenerationSpec,
    base: &RotorSpec,
    p: SignalPlan,
    extractor: &mut FeatureExtractor,
) -> Result<(SignalRecord, Vec<Vec<f64>>, StageTimes), DatasetError> {
    generate_with_probes(spec, base, p, extractor, &[]).map(|g| (g.record, g.measured, g.times))
}

/// One generated signal with the noise-free channels of extra probes.
#[derive(Debug, Clone)]
pub struct GeneratedSignal {
    /// The dataset record (labels, features of the measured journal channels).
    pub record: SignalRecord,
    /// The measured journal channels (y, z unless y-only), then the keyphasor trace (V).
    pub measured: Vec<Vec<f64>>,
    /// The extra probes' channels (m), noise-free, on the record's time base.
    pub extra: Vec<Vec<f64>>,
    /// Where the time went.
    pub times: StageTimes,
}

/// [`generate_from_plan_timed`] with `extra_probes` of the rotor (e.g. `ped_left_y`, the
/// loose pedestal's own vibration) simulated beside the journal probes. The journal
/// record, its features and its measured channels are those of [`generate_from_plan`]:
/// the extra probes only read more degrees of freedom of the same response.
pub fn generate_with_probes(
    spec: &GenerationSpec,
    base: &RotorSpec,
    p: SignalPlan,
    extractor: &mut FeatureExtractor,
    extra_probes: &[&str],
) -> Result<GeneratedSignal, DatasetError> {
    generate_signal(spec, base, p, extractor, extra_probes, RecordLabels::Full)
}

fn generate_signal(
    spec: &GenerationSpec,
    base: &RotorSpec,
    mut p: SignalPlan,
    extractor: &mut FeatureExtractor,
    extra_probes: &[&str],
    labels: RecordLabels,
) -> Result<GeneratedSignal, DatasetError> {
    let t_sim = std::time::Instant::now();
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
        probes: ["n6y", "n6z"]
            .iter()
            .chain(extra_probes)
            .map(|s| s.to_string())
            .collect(),
        solver: m.solver.solver(),
        ..SimParams::default()
    };
    let r = super::confound::simulate_plan(&model, &params, &mut p, spec)?;
    let simulate_s = t_sim.elapsed().as_secs_f64();
    let integrate_s = r.timing.integrate_s.min(simulate_s);
    let t_feat = std::time::Instant::now();
    let n_out = (params.duration_s * params.fs_hz).round().max(1.0) as usize;
    let physics = r
        .link_stats
        .map(|s| super::PhysicsLabels::new(&s, p.kb_n_m))
        .unwrap_or(super::PhysicsLabels::ABSENT);
    let (contact, max_loose_y, fs, t0) = (r.contact, r.max_loose_y, r.fs_hz, r.t0);
    // The recorded (time-warped when the speed wanders) noise-free channels.
    let mut channels = super::confound::clean_channels(r.channels, fs, n_out, &p);
    let extra = channels.split_off(2.min(channels.len()));
    let feat_err = |e| DatasetError::Features { id, source: e };
    let motion_form = match labels {
        RecordLabels::Full => {
            let clean = yz_signal(&channels, fs, p.rpm).map_err(|e| feat_err(e.into()))?;
            let clean_fv = extractor.extract(&clean).map_err(feat_err)?;
            clean_fv.motion_form().to_string()
        }
        RecordLabels::MeasuredOnly => String::new(),
    };
    let mut measured = measure(spec, &p, &channels, fs);
    super::confound::add_measurement(spec, &p, &mut measured, &channels, fs, t0);
    let sig = yz_signal(&measured, fs, p.rpm).map_err(|e| feat_err(e.into()))?;
    let fv = extractor.extract(&sig).map_err(feat_err)?;
    let pp = |c: &[f64]| {
        let max = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = c.iter().copied().fold(f64::INFINITY, f64::min);
        max - min
    };
    let samples = channels.first().map(Vec::len).unwrap_or(0);
    // The keyphasor trace (V) travels as a last column; the store names it `keyphasor_V`.
    measured.extend(super::confound::keyphasor(&p, samples, fs, t0));
    let times = StageTimes {
        simulate_s,
        setup_s: simulate_s - integrate_s,
        integrate_s,
        measure_features_s: t_feat.elapsed().as_secs_f64(),
    };
    Ok(GeneratedSignal {
        record: SignalRecord {
            contact: contact.unwrap_or(false),
            motion_form,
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
        extra,
        times,
    })
}

/// The feature extractor used for datasets (defaults; speed given by the record).
pub fn dataset_extractor() -> Result<FeatureExtractor, DatasetError> {
    FeatureExtractor::new(FeatureConfig::default())
        .map_err(|e| DatasetError::Features { id: 0, source: e })
}

/// [`StageTimes`] summed over the signals of an in-memory run (CPU s, all threads).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTotals {
    /// Signals generated.
    pub signals: usize,
    /// Sum of the signals' [`StageTimes`].
    pub cpu: StageTimes,
    /// Wall time of the whole run (s).
    pub wall_s: f64,
}

/// Generate signals `0..spec.signals` **in memory**: simulated, measured and extracted
/// exactly as [`generate_one`] does for `rotordx generate` (with `labels` =
/// [`RecordLabels::MeasuredOnly`], without the clean signal's motion form), on `threads` workers
/// (`None`: rayon's global pool), with no file written and the measured samples dropped
/// once their features are taken. The records come back in id order and, like a dataset
/// on disk, do not depend on the thread count (one fresh extractor per signal; every
/// draw from (seed, id) streams). `progress(done, total)` is called after each signal.
pub fn generate_records(
    spec: &super::ValidGenerationSpec,
    families: &[Family],
    labels: RecordLabels,
    threads: Option<usize>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Vec<SignalRecord>, StageTotals), DatasetError> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    super::store::check_threads(threads)?;
    let start = std::time::Instant::now();
    let total = spec.signals;
    let done = AtomicUsize::new(0);
    progress(0, total);
    let out = super::store::on_threads(threads, || {
        (0..total)
            .into_par_iter()
            .map(|id| {
                let mut ex = dataset_extractor()?;
                let (rec, _, times) = generate_one_labelled(spec, families, id, &mut ex, labels)?;
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                Ok((rec, times))
            })
            .collect::<Result<Vec<_>, DatasetError>>()
    })?;
    let mut totals = StageTotals {
        signals: out.len(),
        ..StageTotals::default()
    };
    let records = out
        .into_iter()
        .map(|(rec, t)| {
            let c = &mut totals.cpu;
            c.simulate_s += t.simulate_s;
            c.setup_s += t.setup_s;
            c.integrate_s += t.integrate_s;
            c.measure_features_s += t.measure_features_s;
            rec
        })
        .collect();
    totals.wall_s = start.elapsed().as_secs_f64();
    Ok((records, totals))
}
