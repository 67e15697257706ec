//! Time integration of `M q̈ + (C + ΩG) q̇ + K q = f_unbalance(t) + f_static − e·r(y)`,
//! where r(y) = F(y) − k_ref·y is the loose link's nonlinear remainder at its DOF e.
//!
//! Three solvers integrate the *same* discrete Newmark-β map (the third on a reduced basis):
//! - [`Solver::Reference`]: the displacement-form Newmark step with a dense LU of the effective
//!   matrix per stiffness regime (cached), iterating on the regime until it is consistent.
//!   Handles speed ramps (refactorising per step) and any model.
//! - [`Solver::Modal`]: at constant speed the linear part of the map
//!   `x_{n+1} = A x_n + B₀ f_n + B₁ f_{n+1}` (x = [q; q̇]) is diagonalised once, `A = V Λ V⁻¹`;
//!   the unbalance and static parts are the map's exact discrete steady state, and the loose
//!   link enters as a scalar force solved exactly each step. Same result to round-off, ~10×
//!   faster.
//! - [`Solver::Reduced`] (opt-in): the same map on a Ritz basis — the undamped modes below a
//!   cut-off tied to the excitation and the pedestal frequency plus the residual flexibility
//!   at the loose DOF ([`ModalMap::reduced`]); the forcing steady states stay exact. About 5×
//!   faster than the full map on the 2 s ma2011 case; node-6 p-p within 0.5 % of it on the
//!   periodic paper cases and training machines (tests/reduced.rs, benches/README.md).
//!
//! The loose link is always implicit and exact: the step's regime is the self-consistent one.
//! Synchronous fault forces ([`crate::fe::HarmonicLoad`], e.g. a 2X misalignment force) are
//! added to f(t) by the reference path and enter the modal map as further exact discrete
//! steady states at their own frequency hΩ.

mod bode;
mod harmonic;
mod link_stats;
mod loose;
mod modal_map;
mod newmark;
mod recorder;
pub mod signal_out;

pub use bode::{bode_figure, BodeFigure};
pub use harmonic::*;
pub use link_stats::LinkStats;
pub use loose::*;
pub use modal_map::{LinearNewmark, ModalMap, Reduction};
pub use newmark::*;
pub use recorder::*;

use crate::fe::{assemble, LinkStiffness, System};
use crate::modal::rpm_to_rad_s;
use crate::model::Model;
use serde::Serialize;

/// Errors of the dynamics stage.
#[derive(Debug, thiserror::Error)]
pub enum DynamicsError {
    /// A parameter violates its constraint.
    #[error("{name} {constraint}")]
    Invalid {
        /// Parameter name (CLI-style, e.g. `steps_per_rev`).
        name: &'static str,
        /// Constraint and value.
        constraint: String,
    },
    /// The state became non-finite or absurdly large.
    #[error("simulation diverged at step {step} (t = {time:.6} s): {what}")]
    Diverged {
        /// Step index.
        step: usize,
        /// Time (s).
        time: f64,
        /// What was detected.
        what: String,
    },
    /// The effective matrix was singular.
    #[error("effective Newmark matrix is singular ({0})")]
    Singular(String),
    /// A probe name is unknown.
    #[error("unknown probe `{0}` (the model defines: {1})")]
    UnknownProbe(String, String),
    /// The modal map could not be built (e.g. a free rotor with a defective A).
    #[error("modal map unavailable: {0}")]
    ModalMap(String),
    /// The eigen-decomposition behind the modal map failed.
    #[error("modal map unavailable: {0}")]
    Eigen(#[source] crate::linalg::LinalgError),
    /// The reduced basis could not be built.
    #[error("modal map unavailable: {0}")]
    Basis(#[source] Box<crate::modal::ModalError>),
}

impl DynamicsError {
    /// A bad parameter or probe name is input; divergence, a singular matrix or a missing
    /// modal map is an internal failure.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            DynamicsError::Invalid { .. } | DynamicsError::UnknownProbe(..)
        )
    }
}

fn invalid(name: &'static str, constraint: String) -> DynamicsError {
    DynamicsError::Invalid { name, constraint }
}

/// Speed of the rotor over the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum SpeedProfile {
    /// Constant speed (rev/min).
    Constant(f64),
    /// Linear ramp from `from` to `to` rev/min over the whole run (settle + duration).
    Ramp {
        /// Start speed (rev/min).
        from: f64,
        /// End speed (rev/min).
        to: f64,
    },
}

/// How the state starts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum InitialState {
    /// q = 0, q̇ = 0.
    Rest,
    /// Given displacements and velocities (SI, one entry per DOF).
    Given {
        /// q(0).
        q: Vec<f64>,
        /// q̇(0).
        v: Vec<f64>,
    },
    /// The discrete steady state of the linear system with the loose link at k_b (tight):
    /// shortens the transient when the link stays mostly tight; constant speed only.
    LinearSteadyState,
}

/// Which integrator (CLI names: `auto`, `reference`, `modal`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
pub enum Solver {
    /// Modal map at constant speed, reference otherwise (and if the modal map is unavailable).
    Auto,
    /// Banded/dense LU Newmark with regime cache.
    Reference,
    /// Diagonalised Newmark map (constant speed only).
    Modal,
    /// The diagonalised map on a reduced basis: modes below a cut-off plus residual
    /// flexibility at the loose DOF ([`ModalMap::reduced`], [`Reduction::default`]);
    /// constant speed only, opt-in (never chosen by `auto`).
    Reduced,
}

/// Simulation parameters; [`SimParams::validate`] checks them before any work.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimParams {
    /// Speed profile.
    pub speed: SpeedProfile,
    /// Newmark parameters.
    pub newmark: NewmarkParams,
    /// Time steps per revolution (at the highest speed of the profile).
    pub steps_per_rev: usize,
    /// Time discarded before recording (s).
    pub settle_s: f64,
    /// Recorded duration (s).
    pub duration_s: f64,
    /// Output sampling rate (Hz).
    pub fs_hz: f64,
    /// Initial state.
    pub initial: InitialState,
    /// Solver choice.
    pub solver: Solver,
    /// Probe names to record; empty = all of the model's probes.
    pub probes: Vec<String>,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            speed: SpeedProfile::Constant(4000.0),
            newmark: NewmarkParams::AVERAGE_ACCELERATION,
            steps_per_rev: 512,
            settle_s: 2.0,
            duration_s: 2.0,
            fs_hz: 10240.0,
            initial: InitialState::Rest,
            solver: Solver::Auto,
            probes: Vec::new(),
        }
    }
}

/// Checked [`SimParams`], the only form [`simulate`] and [`simulate_system`] accept
/// (linfa's `Params → check() → ValidParams`): made by [`SimParams::validate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct ValidSimParams(SimParams);

impl std::ops::Deref for ValidSimParams {
    type Target = SimParams;
    fn deref(&self) -> &SimParams {
        &self.0
    }
}

impl ValidSimParams {
    /// The parameters, to derive others from (which must be checked again).
    pub fn into_inner(self) -> SimParams {
        self.0
    }
}

impl SimParams {
    /// Check every parameter; errors name it and its constraint.
    pub fn validate(self) -> Result<ValidSimParams, DynamicsError> {
        self.newmark.validate()?;
        let check_rpm = |name: &'static str, r: f64| {
            if r.is_finite() && r > 0.0 && r <= 200_000.0 {
                Ok(())
            } else {
                Err(invalid(
                    name,
                    format!("must be in (0, 200000] rev/min, got {r}"),
                ))
            }
        };
        match self.speed {
            SpeedProfile::Constant(r) => check_rpm("rpm", r)?,
            SpeedProfile::Ramp { from, to } => {
                check_rpm("rpm (ramp start)", from)?;
                check_rpm("rpm (ramp end)", to)?;
            }
        }
        if !(16..=1_000_000).contains(&self.steps_per_rev) {
            return Err(invalid(
                "steps_per_rev",
                format!("must be in 16..=1000000, got {}", self.steps_per_rev),
            ));
        }
        if !(self.settle_s.is_finite() && self.settle_s >= 0.0) {
            return Err(invalid(
                "settle",
                format!("must be ≥ 0 s, got {}", self.settle_s),
            ));
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(invalid(
                "duration",
                format!("must be > 0 s, got {}", self.duration_s),
            ));
        }
        if !(self.fs_hz.is_finite() && self.fs_hz > 0.0) {
            return Err(invalid("fs", format!("must be > 0 Hz, got {}", self.fs_hz)));
        }
        let dt = self.dt();
        if self.fs_hz * dt > 1.0 + 1e-9 {
            return Err(invalid(
                "fs",
                format!(
                    "must not exceed the integration rate {:.1} Hz (raise steps_per_rev), got {}",
                    1.0 / dt,
                    self.fs_hz
                ),
            ));
        }
        let steps = ((self.settle_s + self.duration_s) / dt).ceil();
        if steps > 2.0e8 {
            return Err(invalid(
                "duration",
                format!("needs {steps:.0} steps (limit 2e8)"),
            ));
        }
        if (self.duration_s * self.fs_hz) > 1.0e8 {
            return Err(invalid(
                "duration",
                "gives more than 1e8 output samples".into(),
            ));
        }
        if matches!(self.speed, SpeedProfile::Ramp { .. }) {
            if matches!(self.solver, Solver::Modal | Solver::Reduced) {
                return Err(invalid(
                    "solver",
                    "modal and reduced solvers need a constant speed".into(),
                ));
            }
            if matches!(self.initial, InitialState::LinearSteadyState) {
                return Err(invalid(
                    "initial",
                    "linear steady state needs a constant speed".into(),
                ));
            }
        }
        Ok(ValidSimParams(self))
    }

    /// Highest speed of the profile (rad/s).
    pub fn max_omega(&self) -> f64 {
        match self.speed {
            SpeedProfile::Constant(r) => rpm_to_rad_s(r),
            SpeedProfile::Ramp { from, to } => rpm_to_rad_s(from.max(to)),
        }
    }

    /// Time step: one revolution at the highest speed over `steps_per_rev`.
    pub fn dt(&self) -> f64 {
        2.0 * std::f64::consts::PI / (self.max_omega() * self.steps_per_rev as f64)
    }

    /// Speed Ω (rad/s), angle θ (rad) and acceleration Ω̇ at time t.
    pub fn kinematics(&self, t: f64) -> (f64, f64, f64) {
        match self.speed {
            SpeedProfile::Constant(r) => {
                let w = rpm_to_rad_s(r);
                (w, w * t, 0.0)
            }
            SpeedProfile::Ramp { from, to } => {
                let (w0, w1) = (rpm_to_rad_s(from), rpm_to_rad_s(to));
                let total = self.settle_s + self.duration_s;
                let alpha = (w1 - w0) / total;
                (w0 + alpha * t, w0 * t + 0.5 * alpha * t * t, alpha)
            }
        }
    }
}

/// Counters that tests pin.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Stats {
    /// Time steps taken.
    pub steps: usize,
    /// Steps whose regime differs from the previous step's.
    pub regime_switches: usize,
    /// Total regime iterations (≥ steps when a loose link exists).
    pub iterations: usize,
    /// LU factorisations of effective matrices.
    pub factorizations: usize,
    /// Steps held on a regime boundary (secant-law jump).
    pub boundary_steps: usize,
}

/// A simulated response: probe channels (m) sampled at `fs_hz` after the settle time.
#[derive(Debug, Clone, Serialize)]
pub struct Response {
    /// Time of the first sample (s).
    pub t0: f64,
    /// Sampling rate (Hz).
    pub fs_hz: f64,
    /// Channel names (probe names).
    pub names: Vec<String>,
    /// Samples per channel (m).
    pub channels: Vec<Vec<f64>>,
    /// Speed at each... constant runs: the speed (rev/min); ramps: the start speed.
    pub rpm: f64,
    /// Largest loose-pedestal displacement over the recorded window (m), if a loose link exists.
    pub max_loose_y: Option<f64>,
    /// Whether the pedestal passed δ1 (reached the bolt head) in the recorded window.
    pub contact: Option<bool>,
    /// Regime fractions and effective stiffness of the loose link over the whole revolutions
    /// of the recorded window, if a loose link exists.
    pub link_stats: Option<LinkStats>,
    /// Counters.
    pub stats: Stats,
    /// Solver actually used.
    pub solver: Solver,
    /// Where the run's time went (wall clock; not serialised: outputs stay deterministic).
    #[serde(skip)]
    pub timing: SimTiming,
}

/// Wall time of a simulation's two stages (s): setup (assembly, factorisation or
/// eigen-decomposition, steady states) and integration (the time loop and recording).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SimTiming {
    /// Model assembly and the solver's setup.
    pub setup_s: f64,
    /// The time loop.
    pub integrate_s: f64,
}

/// Simulate a model. The loose link's nonlinear part is the force; K holds k_ref = k_b.
pub fn simulate(model: &Model, params: &ValidSimParams) -> Result<Response, DynamicsError> {
    let t = std::time::Instant::now();
    let sys = assemble(model, LinkStiffness::Tight);
    let probes = resolve_probes(model, &params.probes)?;
    let assembly_s = t.elapsed().as_secs_f64();
    let mut r = simulate_system(&sys, &probes, params)?;
    r.timing.setup_s += assembly_s;
    Ok(r)
}

/// One constant-speed modal map reused across the loose-link laws of one machine: sweeps
/// over k_b1/k_b or δ1 (the fault states of a bifurcation diagram) change only the law,
/// and [`ModalMap::set_law`] is exact for any law on the same linear part, so one
/// eigen-decomposition serves every value.
///
/// [`LawSweep::simulate`] gives the same bytes as [`simulate`] (the map is the one
/// `simulate` would build); a model whose linear part differs from the base (another k_b,
/// c_bl, speed or machine) is simulated from scratch.
#[derive(Debug, Clone)]
pub struct LawSweep {
    sys: System,
    map: ModalMap,
}

impl LawSweep {
    /// The map of `base` under `params`; `None` when [`simulate`] would not take the modal
    /// map for it (a speed ramp, the reference or the reduced solver, or a map that cannot
    /// be built), so the caller simulates each value as usual.
    pub fn new(base: &Model, params: &ValidSimParams) -> Option<Self> {
        if !takes_full_modal_map(params) {
            return None;
        }
        let sys = assemble(base, LinkStiffness::Tight);
        sys.loose?;
        let map = ModalMap::new(&sys, params).ok()?;
        Some(Self { sys, map })
    }

    /// Whether `model` has the base's linear part (M, C, G, K, loads, the link's DOF and
    /// k_ref), so that [`LawSweep::simulate`] reuses the map for it.
    pub fn reuses(&self, model: &Model) -> bool {
        self.same_linear_part(&assemble(model, LinkStiffness::Tight))
    }

    fn same_linear_part(&self, a: &System) -> bool {
        let b = &self.sys;
        a.m == b.m
            && a.c == b.c
            && a.g == b.g
            && a.k == b.k
            && a.f_static == b.f_static
            && a.unbalances == b.unbalances
            && a.harmonic_loads == b.harmonic_loads
            && a.loose.map(|l| (l.dof, l.k_in_matrix)) == b.loose.map(|l| (l.dof, l.k_in_matrix))
    }

    /// Simulate `model`: with the shared map and the model's own law when its linear part
    /// is the base's, else with [`simulate`].
    pub fn simulate(
        &self,
        model: &Model,
        params: &ValidSimParams,
    ) -> Result<Response, DynamicsError> {
        let t = std::time::Instant::now();
        let sys = assemble(model, LinkStiffness::Tight);
        let (Some(info), true) = (newmark::link_info(&sys), self.same_linear_part(&sys)) else {
            return simulate(model, params);
        };
        let probes = resolve_probes(model, &params.probes)?;
        let mut map = self.map.clone();
        map.set_law(info.law)?;
        run_timed(&map, &probes, params, t)
    }
}

/// Probe channels to record: `(name, global DOF)`.
pub fn resolve_probes(
    model: &Model,
    names: &[String],
) -> Result<Vec<(String, usize)>, DynamicsError> {
    let all: Vec<(String, usize)> = model
        .probes
        .iter()
        .map(|p| (p.name.clone(), model.probe_dof(p)))
        .collect();
    if names.is_empty() {
        return Ok(all);
    }
    names
        .iter()
        .map(|n| {
            all.iter().find(|(a, _)| a == n).cloned().ok_or_else(|| {
                DynamicsError::UnknownProbe(
                    n.clone(),
                    all.iter()
                        .map(|(a, _)| a.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                )
            })
        })
        .collect()
}

/// Whether [`simulate_system`] runs the full modal map for these parameters (`modal`, or
/// `auto` at a constant speed); the reference path otherwise, or if the map cannot be built.
fn takes_full_modal_map(params: &SimParams) -> bool {
    match params.solver {
        Solver::Modal => true,
        Solver::Auto => matches!(params.speed, SpeedProfile::Constant(_)),
        Solver::Reference | Solver::Reduced => false,
    }
}

/// Run a built map, timing setup (since `t`) and integration.
fn run_timed(
    map: &ModalMap,
    probes: &[(String, usize)],
    params: &ValidSimParams,
    t: std::time::Instant,
) -> Result<Response, DynamicsError> {
    let setup_s = t.elapsed().as_secs_f64();
    let mut r = map.run(probes, params)?;
    r.timing = SimTiming {
        setup_s,
        integrate_s: t.elapsed().as_secs_f64() - setup_s,
    };
    Ok(r)
}

/// Simulate an assembled system (K must hold k_b at the loose DOF).
pub fn simulate_system(
    sys: &System,
    probes: &[(String, usize)],
    params: &ValidSimParams,
) -> Result<Response, DynamicsError> {
    let t = std::time::Instant::now();
    let timed = |map: ModalMap| run_timed(&map, probes, params, t);
    if params.solver == Solver::Reduced {
        return timed(ModalMap::reduced(sys, params, &Reduction::default())?);
    }
    if takes_full_modal_map(params) {
        match ModalMap::new(sys, params) {
            Ok(map) => return timed(map),
            Err(e) if params.solver == Solver::Modal => return Err(e),
            Err(_) => {}
        }
    }
    // The reference path factorises inside its loop (per regime, lazily): all integration.
    let mut r = run_reference(sys, probes, params)?;
    r.timing.integrate_s = t.elapsed().as_secs_f64();
    Ok(r)
}

impl Response {
    /// The recorded time of sample j (s).
    pub fn time(&self, j: usize) -> f64 {
        self.t0 + j as f64 / self.fs_hz
    }

    /// Number of samples per channel.
    pub fn len(&self) -> usize {
        self.channels.first().map(Vec::len).unwrap_or(0)
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// CSV text: header `t_s,<probe>_um,...`, displacements in µm (the format `diagnose` reads).
    pub fn to_csv(&self) -> String {
        use std::fmt::Write;
        let mut s = String::with_capacity(self.len() * (12 + 14 * self.channels.len()));
        s.push_str("t_s");
        for n in &self.names {
            let _ = write!(s, ",{n}_um");
        }
        s.push('\n');
        for j in 0..self.len() {
            let _ = write!(s, "{:.9}", self.time(j));
            for c in &self.channels {
                let _ = write!(s, ",{:.6}", c[j] * 1e6);
            }
            s.push('\n');
        }
        s
    }

    /// Write the CSV atomically.
    pub fn write_csv(&self, path: &std::path::Path) -> Result<(), crate::io::WriteError> {
        crate::io::write_atomic(path, self.to_csv().as_bytes())
    }

    /// Peak-to-peak of a channel (m).
    pub fn peak_to_peak(&self, channel: usize) -> f64 {
        let c = &self.channels[channel];
        let max = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = c.iter().copied().fold(f64::INFINITY, f64::min);
        max - min
    }

    /// Index of a channel by name.
    pub fn channel(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
}

/// Overrides of the loose pedestal's parameters (CLI and dataset sweeps), applied to a spec
/// before validation so the usual key-path errors apply.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct LooseOverrides {
    /// k_b (N/m) of the loose pedestal's vertical link.
    pub kb: Option<f64>,
    /// k_b1 / k_b.
    pub kb1_ratio: Option<f64>,
    /// k_b1 (N/m), absolute.
    pub kb1: Option<f64>,
    /// δ1 (m).
    pub delta1: Option<f64>,
    /// c_bl (N·s/m).
    pub cbl: Option<f64>,
    /// Force law.
    pub law: Option<crate::model::LooseLaw>,
}

impl LooseOverrides {
    /// True when nothing is overridden.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

    /// Apply to the first pedestal with a looseness table.
    pub fn apply(&self, spec: &mut crate::model::RotorSpec) -> Result<(), DynamicsError> {
        if self.is_empty() {
            return Ok(());
        }
        let Some(p) = spec.pedestals.iter_mut().find(|p| p.looseness.is_some()) else {
            return Err(invalid(
                "looseness",
                "overrides given but the model has no pedestal with a [pedestals.looseness] table"
                    .into(),
            ));
        };
        if let Some(kb) = self.kb {
            p.ky_n_m = kb;
        }
        let kb = p.ky_n_m;
        let l = p
            .looseness
            .as_mut()
            .ok_or_else(|| invalid("looseness", "missing".into()))?;
        if self.kb1.is_some() && self.kb1_ratio.is_some() {
            return Err(invalid(
                "kb1",
                "give either k_b1 or k_b1/k_b, not both".into(),
            ));
        }
        if let Some(r) = self.kb1_ratio {
            if !(r.is_finite() && r > 0.0 && r <= 1.0) {
                return Err(invalid("kb1-ratio", format!("must be in (0, 1], got {r}")));
            }
            l.kb1_n_m = r * kb;
        }
        if let Some(k) = self.kb1 {
            l.kb1_n_m = k;
        }
        if let Some(d) = self.delta1 {
            l.delta1_m = d;
        }
        if let Some(c) = self.cbl {
            l.cbl_ns_m = c;
        }
        if let Some(law) = self.law {
            l.law = Some(match law {
                crate::model::LooseLaw::Continuous => "continuous".into(),
                crate::model::LooseLaw::Secant => "secant".into(),
            });
        }
        Ok(())
    }
}
