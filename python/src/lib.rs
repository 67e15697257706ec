//! Python bindings of rotordx (`import rotordx`): thin, as the CLI is over clap.
//!
//! Each function converts its arguments, releases the GIL ([`Python::detach`]), calls one
//! library function and converts the result back; nothing is computed here that the
//! library or the CLI would compute differently. Errors: a library error whose
//! [`rotordx::Error::is_input`] is true raises `ValueError`, any other `RuntimeError`, with
//! the message (and its sources) the CLI prints after `error:`.
//!
//! Arrays: a 1-D numpy float64 array is read in place (a non-contiguous one is gathered
//! once); any other dtype is refused with a `ValueError` that names the fix. The library's
//! [`Signal`] owns its samples, so they are copied once into it, with the GIL released.

// Python data reach this module: no panicking shortcuts.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rotordx::classify::ModelArtifact;
use rotordx::diagnose::{Context, DiagnoseParams, Diagnoser, DiagnosisReport, ReferenceRanges};
use rotordx::signal::{Channel, LengthUnit, ProbeFrame, Signal};
use std::borrow::Cow;
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

/// The allocator of the library's buffers inside the extension. Under glibc malloc in a
/// Python process every buffer above the mmap threshold (a 2^16-sample channel is 512 KiB)
/// was mapped and unmapped on each call — page faults that made `diagnose` 1.4-1.6x the
/// same call in a Rust binary and serialised threads on the kernel's memory map.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The Python exception of a library error: `ValueError` for bad input, else
/// `RuntimeError`; the message is the error and its sources, `: `-separated (a source the
/// message already shows is not repeated), as the CLI prints it.
fn py_err(e: impl Into<rotordx::Error>) -> PyErr {
    let e: rotordx::Error = e.into();
    let mut text = e.to_string();
    let mut source = std::error::Error::source(&e);
    while let Some(s) = source {
        let s_text = s.to_string();
        if !text.contains(&s_text) {
            text.push_str(": ");
            text.push_str(&s_text);
        }
        source = s.source();
    }
    if e.is_input() {
        PyValueError::new_err(text)
    } else {
        PyRuntimeError::new_err(text)
    }
}

/// A 1-D numpy float64 array named `what`, borrowed; any other object or dtype is
/// refused with the conversion that fixes it.
fn samples<'py>(what: &str, a: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArray1<'py, f64>> {
    if let Ok(arr) = a.cast::<PyArray1<f64>>() {
        return Ok(arr.readonly());
    }
    let got = match (a.getattr("dtype"), a.getattr("ndim")) {
        (Ok(dtype), Ok(ndim)) => format!("a {ndim}-D array of dtype {dtype}"),
        _ => format!("{}", a.get_type()),
    };
    Err(PyValueError::new_err(format!(
        "{what} must be a 1-D numpy float64 array, got {got}: convert it with numpy.asarray({what}, dtype=numpy.float64) (and .ravel() for more than one dimension)"
    )))
}

/// The samples of a borrowed array: the array's own memory when contiguous, else
/// gathered once (under the GIL, so the view can cross [`Python::detach`]).
fn view<'a>(a: &'a PyReadonlyArray1<'_, f64>) -> Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// The rotor of `simulate` and of `identify`'s stage 2: the file `rotor`, else the built-in
/// `preset`, else `ma2011` (the callers refuse both given).
fn rotor_spec(
    preset: Option<&str>,
    rotor: Option<&std::path::Path>,
) -> Result<rotordx::model::RotorSpec, rotordx::Error> {
    Ok(match (preset, rotor) {
        (_, Some(path)) => rotordx::model::RotorSpec::load(path)?,
        (Some(name), None) => rotordx::model::presets::spec(name)?,
        (None, None) => rotordx::model::presets::spec("ma2011")?,
    })
}

/// The signal of the y (vertical) and optional z (horizontal) samples, in metres.
fn signal(y: Vec<f64>, z: Option<Vec<f64>>, fs_hz: f64) -> Result<Signal, rotordx::Error> {
    let mut channels = vec![Channel::new("y", LengthUnit::M, y)];
    if let Some(z) = z {
        channels.push(Channel::new("z", LengthUnit::M, z));
    }
    Ok(Signal::new(fs_hz, 0.0, channels)?)
}

/// A `clap::ValueEnum` option by its CLI spelling (`auto`, `y-to-z`, …).
fn choice<T: clap::ValueEnum>(what: &str, s: &str) -> PyResult<T> {
    T::from_str(s, true).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value().map(|p| p.get_name().to_string()))
            .collect();
        PyValueError::new_err(format!(
            "{what} must be one of {}, got `{s}`",
            names.join(", ")
        ))
    })
}

/// A library value as its JSON value (the report `--json` prints), made with the GIL
/// released: maps, lists, numbers and strings, non-finite numbers as `null`, exactly as
/// the CLI's JSON. Its failure is an internal error, raised by [`to_py`].
fn json_value<T: serde::Serialize>(v: &T) -> Result<serde_json::Value, String> {
    serde_json::to_value(v).map_err(|e| format!("the result as JSON: {e}"))
}

/// Python objects of a JSON value (dict, list, float, int, str, bool, None), built
/// directly: the only part of a call's result that needs the GIL, and no text is parsed.
fn to_py<'py>(
    py: Python<'py>,
    v: Result<serde_json::Value, String>,
) -> PyResult<Bound<'py, PyAny>> {
    let v = v.map_err(PyRuntimeError::new_err)?;
    pythonize::pythonize(py, &v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Simulate the rotor with the loose pedestal (Newmark-β), as `rotordx simulate`.
///
/// Options are those of `rotordx simulate` in SI units: ``preset`` (default ``"ma2011"``)
/// or ``rotor`` (a rotor TOML file); the loose-pedestal overrides ``kb1_ratio``
/// (k_b1/k_b), ``kb_n_m``, ``delta1_m``, ``cbl_ns_m``, ``law`` (``"continuous"`` or
/// ``"secant"``); ``rpm`` or ``ramp=(from_rpm, to_rpm)``; ``steps_per_rev``, ``settle_s``,
/// ``duration_s``, ``fs_hz``, ``from_steady_state``, ``solver`` (``"auto"``,
/// ``"reference"``, ``"modal"``, ``"reduced"``) and ``probes`` (default: the left
/// bearing's ``n6y``, ``n6z``).
///
/// Returns a dict: ``t_s``, ``y_m``, ``z_m`` (numpy float64; the ``n6y``/``n6z`` probes,
/// absent when not recorded), ``channels`` (probe name -> samples in m), ``fs_hz``,
/// ``rpm``, ``motion_form`` (of the y/z record, ``None`` when the record is too short to
/// classify), ``summary`` (what ``rotordx simulate --json`` prints).
///
/// Raises ``ValueError`` for a bad option (with the constraint), ``RuntimeError`` when
/// the simulation fails (divergence).
#[pyfunction]
#[pyo3(signature = (
    *, preset=None, rotor=None, rpm=4000.0, ramp=None, kb1_ratio=None, kb_n_m=None,
    delta1_m=None, cbl_ns_m=None, law=None, steps_per_rev=512, settle_s=2.0, duration_s=2.0,
    fs_hz=10240.0, from_steady_state=false, solver="auto", probes=None
))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    preset: Option<String>,
    rotor: Option<PathBuf>,
    rpm: f64,
    ramp: Option<(f64, f64)>,
    kb1_ratio: Option<f64>,
    kb_n_m: Option<f64>,
    delta1_m: Option<f64>,
    cbl_ns_m: Option<f64>,
    law: Option<&str>,
    steps_per_rev: usize,
    settle_s: f64,
    duration_s: f64,
    fs_hz: f64,
    from_steady_state: bool,
    solver: &str,
    probes: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyDict>> {
    use rotordx::dynamics::{InitialState, LooseOverrides, SimParams, SpeedProfile};
    if preset.is_some() && rotor.is_some() {
        return Err(PyValueError::new_err("give preset or rotor, not both"));
    }
    let law = law.map(|l| choice("law", l)).transpose()?;
    let solver = choice("solver", solver)?;
    let probes = probes.unwrap_or_else(|| vec!["n6y".into(), "n6z".into()]);
    let run = || -> Result<_, rotordx::Error> {
        let mut spec = rotor_spec(preset.as_deref(), rotor.as_deref())?;
        LooseOverrides {
            kb: kb_n_m,
            kb1_ratio,
            kb1: None,
            delta1: delta1_m,
            cbl: cbl_ns_m,
            law,
        }
        .apply(&mut spec)?;
        let model = spec.validate()?;
        let params = SimParams {
            speed: match ramp {
                Some((from, to)) => SpeedProfile::Ramp { from, to },
                None => SpeedProfile::Constant(rpm),
            },
            steps_per_rev,
            settle_s,
            duration_s,
            fs_hz,
            initial: if from_steady_state {
                InitialState::LinearSteadyState
            } else {
                InitialState::Rest
            },
            solver,
            probes,
            ..SimParams::default()
        }
        .validate()?;
        let t = std::time::Instant::now();
        let resp = rotordx::dynamics::simulate(&model, &params)?;
        let summary = rotordx::report::SimulationSummary::new(&resp, t.elapsed().as_secs_f64());
        let summary = json_value(&summary);
        // The motion form of the journal record (y, then z when recorded), as `features`
        // classifies it; a record too short to classify has none.
        let yz: Vec<Vec<f64>> = ["n6y", "n6z"]
            .iter()
            .filter_map(|n| resp.channel(n).and_then(|i| resp.channels.get(i)).cloned())
            .collect();
        let motion_form = rotordx::dynamics::signal_out::yz_signal(&yz, resp.fs_hz, resp.rpm)
            .ok()
            .and_then(|s| {
                rotordx::features::extract(&s, &rotordx::features::FeatureConfig::default()).ok()
            })
            .map(|fv| fv.motion_form().to_string());
        Ok((resp, summary, motion_form))
    };
    let (resp, summary, motion_form) = py.detach(run).map_err(py_err)?;
    let out = PyDict::new(py);
    let n = resp.channels.first().map_or(0, Vec::len);
    let t: Vec<f64> = (0..n).map(|j| resp.time(j)).collect();
    out.set_item("t_s", PyArray1::from_vec(py, t))?;
    let channels = PyDict::new(py);
    for (name, c) in resp.names.iter().zip(resp.channels) {
        let arr = PyArray1::from_vec(py, c);
        match name.as_str() {
            "n6y" => out.set_item("y_m", &arr)?,
            "n6z" => out.set_item("z_m", &arr)?,
            _ => {}
        }
        channels.set_item(name, arr)?;
    }
    out.set_item("channels", channels)?;
    out.set_item("fs_hz", resp.fs_hz)?;
    out.set_item("rpm", resp.rpm)?;
    out.set_item("motion_form", motion_form)?;
    out.set_item("summary", to_py(py, summary)?)?;
    Ok(out)
}

/// The feature vector of a record, as `rotordx features --json` gives it.
///
/// ``y`` is the vertical displacement (m) of the left bearing, ``z`` the horizontal one
/// (optional: orbit features need it), both 1-D numpy float64 arrays of equal length
/// sampled at ``fs_hz``. ``rpm`` is the rotor speed (rev/min); without it the speed is
/// estimated from the spectrum; ``probe_angles=(a, b)`` (degrees) rotates probes that are
/// not vertical and horizontal into that frame first, as ``diagnose`` does.
///
/// Returns a dict feature name -> float in the extractor's order (``nan`` where a feature
/// is absent, e.g. the orbit features without ``z``). Raises ``ValueError`` for a record
/// that cannot be analysed (too short, non-finite samples, wrong dtype).
#[pyfunction]
#[pyo3(signature = (y, *, fs_hz, z=None, rpm=None, probe_angles=None))]
fn features<'py>(
    py: Python<'py>,
    y: &Bound<'py, PyAny>,
    fs_hz: f64,
    z: Option<&Bound<'py, PyAny>>,
    rpm: Option<f64>,
    probe_angles: Option<(f64, f64)>,
) -> PyResult<Bound<'py, PyDict>> {
    let y = samples("y", y)?;
    let z = z.map(|z| samples("z", z)).transpose()?;
    let (y, z) = (view(&y), z.as_ref().map(view));
    let fv = py
        .detach(|| -> Result<_, rotordx::Error> {
            let cfg = rotordx::features::FeatureConfig {
                speed_hz: rpm.map(|r| r / 60.0),
                ..Default::default()
            };
            let s = signal(y.into_owned(), z.map(Cow::into_owned), fs_hz)?;
            let s = rotordx::diagnose::with_frame(s, &cfg, frame(probe_angles)?)?;
            Ok(rotordx::features::extract(&s, &cfg)?)
        })
        .map_err(py_err)?;
    let out = PyDict::new(py);
    for (name, v) in fv.iter() {
        out.set_item(name, v.unwrap_or(f64::NAN))?;
    }
    Ok(out)
}

/// The embedded models' [`Diagnoser`], built once per process.
static EMBEDDED: OnceLock<Arc<Diagnoser>> = OnceLock::new();

/// The [`Diagnoser`] of `rotordx diagnose [--model M] [--ranges R] [--baseline-model B]`.
fn diagnoser(
    model: Option<PathBuf>,
    ranges: Option<PathBuf>,
    baseline_model: Option<PathBuf>,
) -> Result<Arc<Diagnoser>, rotordx::Error> {
    use rotordx::diagnose::{default_model, default_ranges, DiagnoseError};
    let embedded = model.is_none() && ranges.is_none() && baseline_model.is_none();
    if let Some(d) = EMBEDDED.get().filter(|_| embedded) {
        return Ok(d.clone());
    }
    let named = |p: &std::path::Path, e: &dyn std::fmt::Display| {
        DiagnoseError::Input(format!("{}: {e}", p.display()))
    };
    let r: Option<ReferenceRanges> = match &ranges {
        Some(p) => {
            let t = std::fs::read_to_string(p)
                .map_err(|e| DiagnoseError::Input(format!("cannot read {}: {e}", p.display())))?;
            Some(serde_json::from_str(&t).map_err(|e| named(p, &e))?)
        }
        None => None,
    };
    // A twin carries its ranges and (calibrated) its tight record, as `diagnose --model`.
    let d = match &model {
        Some(p) => rotordx::twin::load_diagnoser(p, r)?.0,
        None => Diagnoser::new(
            default_model()?,
            match r {
                Some(r) => r,
                None => default_ranges()?,
            },
        )?,
    };
    let d = match &baseline_model {
        Some(p) => d
            .with_pair_model(ModelArtifact::load(p)?)
            .map_err(|e| named(p, &e))?,
        None => d,
    };
    let d = Arc::new(d);
    if embedded {
        let _ = EMBEDDED.set(d.clone());
    }
    Ok(d)
}

/// The probe frame of `probe_angles=(a, b)` (degrees; `None`: vertical and horizontal).
fn frame(probe_angles: Option<(f64, f64)>) -> Result<Option<ProbeFrame>, rotordx::Error> {
    Ok(probe_angles
        .map(|(a, b)| ProbeFrame::from_degrees(a, b))
        .transpose()?)
}

/// The one library call of [`diagnose`]: the record in its context, through the
/// [`Diagnoser`] that the CLI uses too.
fn run_diagnosis(
    d: &Diagnoser,
    signal: &Signal,
    context: &Context,
) -> Result<DiagnosisReport, rotordx::Error> {
    Ok(d.diagnose(signal, context)?)
}

/// A baseline record `(y, z, fs_hz)` (z may be ``None``).
type Baseline<'py> = (Bound<'py, PyAny>, Option<Bound<'py, PyAny>>, f64);

/// A baseline record's arrays, borrowed and checked as [`samples`] checks them.
type BaselineArrays<'py> = (
    PyReadonlyArray1<'py, f64>,
    Option<PyReadonlyArray1<'py, f64>>,
    f64,
);

/// The arrays of `baseline` (`diagnose` and `identify` take it alike).
fn baseline_arrays<'py>(baseline: Option<&Baseline<'py>>) -> PyResult<Option<BaselineArrays<'py>>> {
    baseline
        .map(|(by, bz, bfs)| {
            Ok((
                samples("baseline y", by)?,
                bz.as_ref().map(|z| samples("baseline z", z)).transpose()?,
                *bfs,
            ))
        })
        .transpose()
}

/// Diagnose a left-bearing record for pedestal looseness, as `rotordx diagnose --json`.
///
/// ``y`` (vertical) and ``z`` (horizontal, optional) are 1-D numpy float64 arrays of the
/// displacement in metres, sampled at ``fs_hz``. Options as the CLI's: ``rpm`` (rev/min,
/// 100-30000; estimated when not given: give it when known), ``last_revs`` (analyse only
/// the last N revolutions), ``spin`` (``"auto"``, ``"y-to-z"``, ``"z-to-y"``),
/// ``probe_angles=(a, b)`` (degrees: where the y and z probes point, when not vertical and
/// horizontal), ``baseline=(y, z, fs_hz)`` (a record of the same machine when it was
/// tight) with ``baseline_rpm`` (its speed when known), ``model`` (a model artifact file or
/// a twin, see ``twin``; default the embedded model; a calibrated twin reads the record
/// against the tight record it keeps unless ``baseline`` is given), ``ranges`` (its
/// reference-ranges JSON) and
/// ``baseline_model`` (the pair model used with a baseline).
///
/// Returns the report as a dict, equal to what ``rotordx diagnose --json`` prints:
/// ``severity``, ``probabilities``, ``loose_probability``, ``nonlinearity``,
/// ``motion_form``, ``rpm``, ``zone``, ``features``, ``evidence``, ``warnings``, ...
/// Raises ``ValueError`` for bad input (speed out of range, too short a record, wrong
/// dtype, an unreadable model file) and ``RuntimeError`` for an internal failure.
#[pyfunction]
#[pyo3(signature = (
    y, *, fs_hz, z=None, rpm=None, last_revs=None, spin="auto", probe_angles=None,
    baseline=None, baseline_rpm=None, model=None, ranges=None, baseline_model=None
))]
#[allow(clippy::too_many_arguments)]
fn diagnose<'py>(
    py: Python<'py>,
    y: &Bound<'py, PyAny>,
    fs_hz: f64,
    z: Option<&Bound<'py, PyAny>>,
    rpm: Option<f64>,
    last_revs: Option<usize>,
    spin: &str,
    probe_angles: Option<(f64, f64)>,
    baseline: Option<Baseline<'py>>,
    baseline_rpm: Option<f64>,
    model: Option<PathBuf>,
    ranges: Option<PathBuf>,
    baseline_model: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let spin = choice("spin", spin)?;
    let y = samples("y", y)?;
    let z = z.map(|z| samples("z", z)).transpose()?;
    let base = baseline_arrays(baseline.as_ref())?;
    let (y, z) = (view(&y), z.as_ref().map(view));
    let base = base
        .as_ref()
        .map(|(by, bz, bfs)| (view(by), bz.as_ref().map(view), *bfs));
    let report = py
        .detach(|| -> Result<_, rotordx::Error> {
            let mut context = Context::new(DiagnoseParams {
                rpm,
                last_revs,
                spin,
                probe_frame: frame(probe_angles)?,
                ..DiagnoseParams::default()
            })?;
            let d = diagnoser(model, ranges, baseline_model)?;
            let s = signal(y.into_owned(), z.map(Cow::into_owned), fs_hz)?;
            if let Some((by, bz, bfs)) = base {
                let b = signal(by.into_owned(), bz.map(Cow::into_owned), bfs)?;
                context = context.with_baseline(b, baseline_rpm)?;
            }
            Ok(json_value(&run_diagnosis(&d, &s, &context)?))
        })
        .map_err(py_err)?;
    to_py(py, report)
}

/// Generate a labelled dataset from a generation spec, as `rotordx generate`.
///
/// ``spec`` is the spec file (TOML, e.g. ``datasets/specs/tiny.toml``), ``out`` the
/// dataset directory, ``threads`` the worker threads (default: all cores). ``shard=(i, n)``
/// produces shard i of n only (merge the shards with ``rotordx dataset merge``),
/// ``count`` overrides the spec's number of signals, ``signals`` is the signal storage
/// (``"npy"``, ``"csv"``, ``"none"``). An existing directory of the same spec is
/// verified and completed (resumable).
///
/// Returns the dataset directory. A complete dataset holds ``dataset.parquet`` (one row
/// per signal: labels, parameters, features) and, with ``"npy"`` signals,
/// ``signals.arrow`` beside the CSV/NPY layout (see ``datasets/README.md``).
#[pyfunction]
#[pyo3(signature = (spec, out, threads=None, *, shard=None, count=None, signals="npy"))]
fn generate(
    py: Python<'_>,
    spec: PathBuf,
    out: PathBuf,
    threads: Option<usize>,
    shard: Option<(usize, usize)>,
    count: Option<usize>,
    signals: &str,
) -> PyResult<String> {
    let signals = choice("signals", signals)?;
    let dir = out.clone();
    py.detach(|| -> Result<_, rotordx::Error> {
        let (valid, text) = rotordx::dataset::read_spec(&spec, count)?;
        let opts = rotordx::dataset::GenerateOptions {
            out,
            signals,
            shard: shard.unwrap_or((0, 1)),
            threads,
            spec_dir: spec.parent().map(PathBuf::from).unwrap_or_default(),
            spec_text: text,
        };
        rotordx::dataset::generate(&valid, &opts, &|_, _| {})?;
        Ok(())
    })
    .map_err(py_err)?;
    Ok(dir.display().to_string())
}

/// rotordx: pedestal-looseness simulation and diagnosis for rotating machinery.
/// Estimate the looseness parameters of a record, as `rotordx identify --json` (stage 1).
///
/// ``y`` (vertical) and optional ``z`` (horizontal) are the left-bearing (node 6)
/// displacements in m at ``fs_hz``; ``rpm`` the speed (else estimated); ``spin`` and
/// ``probe_angles`` as ``diagnose``; ``model`` an ``identify train`` model or a twin (``rotordx twin``), whose own
/// identification model is then used (default: the embedded model).
///
/// ``refine=True`` also runs stage 2, as ``identify --refine``: a fit by simulation of the
/// rotor file ``rotor`` (or the built-in ``preset``, default ``"ma2011"``) within
/// ``budget_s`` seconds; with ``baseline=(y, z, fs_hz)``, a record of the same machine with
/// its bolts tight at the same speed, it fits the change from that record
/// (``identify --refine --baseline``). Trust stage 2 only where the file matches the
/// machine (docs/USAGE.md).
///
/// Returns a dict: ``rpm``, ``stage2`` (``None`` unless ``refine``; else ``kb1_ratio``,
/// ``delta1_m``, the residuals, ``evaluations``, ``wall_s``) and ``stage1``, a list of
/// ``{name, value, interval90}`` for ``kb1_ratio`` (k_b1/k_b), ``delta1_m`` and
/// ``cbl_ns_m`` (90 % conformal intervals).
#[pyfunction]
#[pyo3(signature = (
    y, *, fs_hz, z=None, rpm=None, spin="auto", probe_angles=None, model=None,
    refine=false, rotor=None, preset=None, baseline=None, budget_s=30.0
))]
#[allow(clippy::too_many_arguments)]
fn identify<'py>(
    py: Python<'py>,
    y: &Bound<'py, PyAny>,
    fs_hz: f64,
    z: Option<&Bound<'py, PyAny>>,
    rpm: Option<f64>,
    spin: &str,
    probe_angles: Option<(f64, f64)>,
    model: Option<PathBuf>,
    refine: bool,
    rotor: Option<PathBuf>,
    preset: Option<String>,
    baseline: Option<Baseline<'py>>,
    budget_s: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let spin = choice("spin", spin)?;
    if preset.is_some() && rotor.is_some() {
        return Err(PyValueError::new_err("give preset or rotor, not both"));
    }
    if !refine && (baseline.is_some() || rotor.is_some() || preset.is_some()) {
        return Err(PyValueError::new_err(
            "baseline, rotor and preset are stage 2's: give refine=True",
        ));
    }
    let y = samples("y", y)?;
    let z = z.map(|z| samples("z", z)).transpose()?;
    let base = baseline_arrays(baseline.as_ref())?;
    let (y, z) = (view(&y), z.as_ref().map(view));
    let base = base
        .as_ref()
        .map(|(by, bz, bfs)| (view(by), bz.as_ref().map(view), *bfs));
    let v = py
        .detach(|| -> Result<_, rotordx::Error> {
            let m = match &model {
                Some(p) => rotordx::twin::load_identify_model(p)?,
                None => rotordx::identify::default_model()?,
            };
            let cfg = rotordx::features::FeatureConfig {
                speed_hz: rpm.map(|r| r / 60.0),
                ..Default::default()
            };
            let s = signal(y.into_owned(), z.map(Cow::into_owned), fs_hz)?;
            let probe_frame = frame(probe_angles)?;
            let (_, fv, est) = rotordx::identify::identify_record(&m, s, &cfg, probe_frame, spin)?;
            let stage2 = if refine {
                let spec = rotor_spec(preset.as_deref(), rotor.as_deref())?;
                let tight = base
                    .map(|(by, bz, bfs)| signal(by.into_owned(), bz.map(Cow::into_owned), bfs))
                    .transpose()?;
                Some(rotordx::identify::refine_record(
                    &spec,
                    &fv,
                    &est,
                    tight,
                    &cfg,
                    probe_frame,
                    spin,
                    budget_s,
                    &|_, _| {},
                )?)
            } else {
                None
            };
            Ok(rotordx::identify::IdentifyReport {
                rpm: fv.speed.rpm(),
                stage1: est,
                stage2,
            })
        })
        .map_err(py_err)?;
    to_py(py, serde_json::to_value(&v).map_err(|e| e.to_string()))
}

/// Build a machine twin from a rotor file and write it to ``out``, as `rotordx twin`.
///
/// Either ``rpm_range=(lo, hi)`` (rev/min; design-only) or ``baseline``, a tight record
/// of the machine (CSV as ``diagnose`` reads it; calibrated: the twin keeps the record and
/// ``diagnose(..., model=out)`` reads later records against it), with its ``rpm`` when
/// known. ``signals`` simulated (≥ 40), ``seed``, ``threads`` (default: all cores).
///
/// Returns a dict: ``path``, ``description``, ``holdout`` (the grouped hold-out of its
/// severity model), ``identify`` (its identification model's hold-out), ``calibration``
/// (``None`` design-only), ``times`` and ``report`` (the text ``rotordx twin`` prints).
#[pyfunction]
#[pyo3(signature = (rotor, out, *, rpm_range=None, baseline=None, rpm=None, signals=2000, seed=42, threads=None))]
#[allow(clippy::too_many_arguments)]
fn twin<'py>(
    py: Python<'py>,
    rotor: PathBuf,
    out: PathBuf,
    rpm_range: Option<(f64, f64)>,
    baseline: Option<PathBuf>,
    rpm: Option<f64>,
    signals: usize,
    seed: u64,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    use rotordx::twin::{CalibrationParams, TwinParams};
    match (&rpm_range, &baseline, rpm) {
        (Some(_), Some(_), _) => {
            return Err(PyValueError::new_err(
                "give rpm_range (a design-only twin) or baseline (a calibrated twin), not both",
            ))
        }
        (None, None, _) => {
            return Err(PyValueError::new_err(
                "rpm_range=(lo, hi) (a design-only twin) or baseline=\"tight.csv\" (a calibrated twin) is needed",
            ))
        }
        (_, None, Some(_)) => {
            return Err(PyValueError::new_err(
                "rpm is the baseline's speed: give it with baseline",
            ))
        }
        _ => {}
    }
    let v = py
        .detach(|| -> Result<_, rotordx::Error> {
            let params = TwinParams {
                rotor,
                rpm_range,
                signals,
                seed,
                threads,
                baseline: baseline.map(|b| CalibrationParams { baseline: b, rpm }),
                ..TwinParams::default()
            }
            .validate()?;
            let report = rotordx::twin::build(&params, &|_, _, _| {})?;
            report.artifact.save(&out)?;
            Ok(serde_json::json!({
                "path": out.display().to_string(),
                "description": report.artifact.describe(),
                "holdout": report.artifact.info.holdout,
                "identify": report.identify,
                "calibration": report.calibration,
                "times": report.times,
                "report": report.to_string(),
            }))
        })
        .map_err(py_err)?;
    to_py(py, Ok(v))
}

#[pymodule]
fn _rotordx(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(features, m)?)?;
    m.add_function(wrap_pyfunction!(diagnose, m)?)?;
    m.add_function(wrap_pyfunction!(generate, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(twin, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "FEATURE_SET_VERSION",
        rotordx::features::FEATURE_SET_VERSION,
    )?;
    let names: Vec<&str> = rotordx::features::definitions()
        .iter()
        .map(|d| d.name)
        .collect();
    m.add("FEATURE_NAMES", names)?;
    Ok(())
}
