//! Reliability promises of RELIABILITY.md, each backed here by a test that can fail:
//! determinism of `simulate`/`generate`/`train` across runs and thread counts, crash
//! safety of `generate` and `train` under SIGKILL, numerical robustness of the simulator
//! over seeded random models, the CSV reader's memory bound, and the fuzz crashers kept
//! as regression tests.
//!
//! Kinds of reference: (a) an independent method — an uninterrupted run is the reference
//! for a killed-and-resumed one, one thread the reference for two; no golden files.

use crate::common::simulate;
use crate::common::{bin, repo, Rng};
use rotordx::dynamics::{DynamicsError, SimParams, SpeedProfile};
use rotordx::model::{presets, RotorSpec};
use rotordx::signal::{read_csv, CsvProblem, ReadOptions, SignalError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

// ---------------------------------------------------------------------------------------
// CLI harness
// ---------------------------------------------------------------------------------------

/// A fresh directory under the system temp dir, unique per test name and process.
fn scratch(name: &str) -> PathBuf {
    crate::common::scratch("reliab", name)
}

fn run_ok(cmd: &mut Command) {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every file under `dir` (relative path → bytes).
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// A temporary sibling left by `write_atomic` in a killed process (`.NAME.tmp-PID`).
fn is_temp(rel: &str) -> bool {
    let name = rel.rsplit('/').next().unwrap_or(rel);
    name.starts_with('.') && name.contains(".tmp-")
}

/// Assert two trees are equal, naming the first difference.
fn assert_same_tree(a: &BTreeMap<String, Vec<u8>>, b: &BTreeMap<String, Vec<u8>>, what: &str) {
    let ka: Vec<&String> = a.keys().collect();
    let kb: Vec<&String> = b.keys().collect();
    assert_eq!(ka, kb, "{what}: file lists differ");
    for (k, v) in a {
        assert!(v == &b[k], "{what}: {k} differs");
    }
}

fn tiny_spec() -> PathBuf {
    repo("datasets/specs/tiny.toml")
}

/// The uninterrupted one-thread `generate` of tiny.toml, made once per test run.
fn reference_dataset() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("reference-dataset").join("ds");
        run_ok(
            bin()
                .arg("generate")
                .arg(tiny_spec())
                .arg("--out")
                .arg(&dir)
                .args(["--threads", "1"]),
        );
        dir
    })
}

/// A training set large enough that `train --algo rf --folds 2` runs for about a second:
/// the tiny dataset's rows repeated 40 times with fresh ids and groups and 1 % seeded
/// jitter on every feature (manifest checksums of the CSVs dropped, so not checked).
fn training_dataset() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let src = reference_dataset();
        let dir = scratch("training-dataset");
        let features = std::fs::read_to_string(src.join("features.csv")).unwrap();
        let labels = std::fs::read_to_string(src.join("labels.csv")).unwrap();
        let (fh, frows) = features.split_once('\n').unwrap();
        let (lh, lrows) = labels.split_once('\n').unwrap();
        let frows: Vec<&str> = frows.lines().collect();
        let lrows: Vec<&str> = lrows.lines().collect();
        let groups = 1 + lrows
            .iter()
            .map(|l| l.split(',').nth(1).unwrap().parse::<usize>().unwrap())
            .max()
            .unwrap();
        let mut rng = Rng::from_seed(99);
        let (mut fo, mut lo) = (format!("{fh}\n"), format!("{lh}\n"));
        for r in 0..40 {
            for (i, (f, l)) in frows.iter().zip(&lrows).enumerate() {
                let id = r * frows.len() + i;
                let mut fc: Vec<String> = f.split(',').map(str::to_string).collect();
                fc[0] = id.to_string();
                for c in fc.iter_mut().skip(1) {
                    if let Ok(v) = c.parse::<f64>() {
                        if v.is_finite() {
                            *c = format!("{}", v * (1.0 + 0.01 * rng.uniform()));
                        }
                    }
                }
                let mut lc: Vec<String> = l.split(',').map(str::to_string).collect();
                lc[0] = id.to_string();
                lc[1] = (lc[1].parse::<usize>().unwrap() + r * groups).to_string();
                fo.push_str(&fc.join(","));
                fo.push('\n');
                lo.push_str(&lc.join(","));
                lo.push('\n');
            }
        }
        std::fs::write(dir.join("features.csv"), fo).unwrap();
        std::fs::write(dir.join("labels.csv"), lo).unwrap();
        let mut m: serde_json::Value =
            serde_json::from_slice(&std::fs::read(src.join("manifest.json")).unwrap()).unwrap();
        m["checksums"] = serde_json::json!({});
        std::fs::write(dir.join("manifest.json"), serde_json::to_vec(&m).unwrap()).unwrap();
        dir
    })
}

fn train_cmd(out: &Path, seed: u64) -> Command {
    let mut c = bin();
    c.arg("train")
        .arg("--dataset")
        .arg(training_dataset())
        .args(["--algo", "rf", "--folds", "2", "--seed", &seed.to_string()])
        .arg("--out")
        .arg(out);
    c
}

// ---------------------------------------------------------------------------------------
// Determinism
// ---------------------------------------------------------------------------------------

#[test]
fn simulate_gives_byte_identical_csv_twice() {
    let dir = scratch("simulate-twice");
    let run = |name: &str| {
        let out = dir.join(name);
        run_ok(
            bin()
                .args(["simulate", "--rpm", "4000", "--kb1-ratio", "0.0055"])
                .args(["--settle", "0.1", "--duration", "0.2", "--out"])
                .arg(&out),
        );
        std::fs::read(out).unwrap()
    };
    let (a, b) = (run("a.csv"), run("b.csv"));
    assert!(a.len() > 1000);
    assert!(a == b, "simulate output differs between two runs");
}

#[test]
fn generate_is_byte_identical_with_one_and_two_threads() {
    let dir = scratch("generate-threads").join("ds");
    run_ok(
        bin()
            .arg("generate")
            .arg(tiny_spec())
            .arg("--out")
            .arg(&dir)
            .args(["--threads", "2"]),
    );
    let one = tree(reference_dataset());
    assert!(one.contains_key("manifest.json") && one.len() > 24);
    assert_same_tree(&one, &tree(&dir), "--threads 1 vs --threads 2");
}

/// A thread count out of range is refused with the option named (the library names the
/// parameter in words, the CLI its option: issue 30 item 6).
#[test]
fn generate_refuses_zero_threads_naming_the_option() {
    let dir = scratch("generate-zero-threads").join("ds");
    let out = bin()
        .arg("generate")
        .arg(tiny_spec())
        .arg("--out")
        .arg(&dir)
        .args(["--threads", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--threads must be in 1..=1024, got 0"),
        "{err}"
    );
}

#[test]
fn multi_family_generate_is_byte_identical_with_one_and_two_threads() {
    let dir = scratch("generate-families-threads");
    let run = |name: &str, threads: &str| {
        let out = dir.join(name);
        run_ok(
            bin()
                .arg("generate")
                .arg(repo("datasets/specs/tiny_families.toml"))
                .args(["--count", "8", "--threads", threads, "--out"])
                .arg(&out),
        );
        tree(&out)
    };
    let one = run("one", "1");
    let labels = String::from_utf8(one["labels.csv"].clone()).unwrap();
    let col = labels
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == "family")
        .unwrap();
    let families: std::collections::BTreeSet<&str> = labels
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap())
        .collect();
    assert!(families.len() >= 2, "{families:?}");
    assert_same_tree(&one, &run("two", "2"), "multi-family --threads 1 vs 2");
}

#[test]
fn train_is_byte_identical_twice_and_across_rayon_thread_counts() {
    let dir = scratch("train-threads");
    let mut outs = Vec::new();
    for (name, threads) in [("a", "1"), ("b", "1"), ("c", "2")] {
        let out = dir.join(format!("{name}.json.gz"));
        run_ok(train_cmd(&out, 42).env("RAYON_NUM_THREADS", threads));
        outs.push(std::fs::read(out).unwrap());
    }
    assert!(outs[0] == outs[1], "train differs between two runs");
    assert!(
        outs[0] == outs[2],
        "train differs with RAYON_NUM_THREADS=1 vs 2"
    );
}

// ---------------------------------------------------------------------------------------
// Crash safety
// ---------------------------------------------------------------------------------------

/// Start `cmd`, SIGKILL it after `after`; true when it was killed (not already done).
fn kill_after(cmd: &mut Command, after: Duration) -> bool {
    let mut child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while start.elapsed() < after {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    // `Child::kill` sends SIGKILL on Unix: no destructor, no flush, no cleanup runs.
    let _ = child.kill();
    let _ = child.wait();
    true
}

#[test]
fn generate_killed_at_random_points_resumes_to_the_uninterrupted_dataset() {
    let dir = scratch("generate-kill").join("ds");
    let mut rng = Rng::from_seed(2024);
    let gen = || {
        let mut c = bin();
        c.arg("generate")
            .arg(tiny_spec())
            .arg("--out")
            .arg(&dir)
            .args(["--threads", "2"]);
        c
    };
    // Kill times are fractions of one uninterrupted run, timed here: fixed times stopped
    // interrupting once generation got faster. Five kills at ≤ 20 % each cannot finish it.
    let timing = scratch("generate-kill-timing").join("ds");
    let t = Instant::now();
    run_ok(
        bin()
            .arg("generate")
            .arg(tiny_spec())
            .arg("--out")
            .arg(&timing)
            .args(["--threads", "2"]),
    );
    let full = t.elapsed();
    let mut killed = 0;
    for _ in 0..5 {
        let after = full.mul_f64(rng.range(0.05, 0.2));
        killed += usize::from(kill_after(&mut gen(), after));
    }
    assert!(
        killed >= 3,
        "only {killed} runs were interrupted (one run: {full:?})"
    );
    run_ok(&mut gen());
    run_ok(bin().args(["dataset", "verify"]).arg(&dir));
    let (temps, files): (BTreeMap<_, _>, BTreeMap<_, _>) =
        tree(&dir).into_iter().partition(|(k, _)| is_temp(k));
    // Leftover temporaries of killed runs are hidden `.NAME.tmp-PID` files: no reader
    // opens such a name and the manifest lists none; everything else equals the reference.
    eprintln!("{killed} kills, {} leftover temporaries", temps.len());
    assert_same_tree(
        &tree(reference_dataset()),
        &files,
        "killed+resumed vs uninterrupted",
    );
    // A further run trusts every file and changes nothing.
    let out = gen().output().unwrap();
    let text =
        String::from_utf8_lossy(&out.stderr).into_owned() + &String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("(0 generated, 24 reused)"),
        "{text}"
    );
    let (_, again): (BTreeMap<_, _>, BTreeMap<_, _>) =
        tree(&dir).into_iter().partition(|(k, _)| is_temp(k));
    assert_same_tree(&files, &again, "a run over a complete dataset");
}

#[test]
fn train_killed_mid_run_leaves_the_old_or_the_complete_new_artifact() {
    let dir = scratch("train-kill");
    // The complete outputs of two seeds, uninterrupted, and how long one run takes.
    let new_ref = dir.join("new.json.gz");
    let t = Instant::now();
    run_ok(&mut train_cmd(&new_ref, 42));
    let full = t.elapsed();
    let old_ref = dir.join("old.json.gz");
    run_ok(&mut train_cmd(&old_ref, 7));
    let (new, old) = (
        std::fs::read(&new_ref).unwrap(),
        std::fs::read(&old_ref).unwrap(),
    );
    assert!(new != old);
    let out = dir.join("model.json.gz");
    let mut rng = Rng::from_seed(77);
    let mut killed = 0;
    for round in 0..6 {
        // Even rounds start with no file, odd ones with the old model in place.
        if round % 2 == 0 {
            let _ = std::fs::remove_file(&out);
        } else {
            std::fs::copy(&old_ref, &out).unwrap();
        }
        // Kill points spread over the whole run (some land at or after the write).
        let after = full.mul_f64(rng.range(0.1, 1.1));
        killed += usize::from(kill_after(&mut train_cmd(&out, 42), after));
        match std::fs::read(&out) {
            Err(_) => assert_eq!(round % 2, 0, "round {round}: the old model vanished"),
            Ok(b) => assert!(
                b == new || (round % 2 == 1 && b == old),
                "round {round}: the artifact is neither the old nor the complete new one"
            ),
        }
        if let Ok(b) = std::fs::read(&out) {
            rotordx::classify::ModelArtifact::from_bytes(&b, "model.json.gz").unwrap();
        }
    }
    assert!(killed >= 2, "only {killed} runs were interrupted");
}

// ---------------------------------------------------------------------------------------
// Numerical robustness
// ---------------------------------------------------------------------------------------

fn ma2011() -> RotorSpec {
    presets::spec("ma2011").unwrap()
}

/// Perturb the preset: disc masses ×0.5–2, bearing stiffness ×0.1–10, k_b1/k_b 1e-4–1,
/// δ1 1 µm–2 mm, unbalance ×0.1–100 (log-uniform where the range spans decades).
fn random_model(rng: &mut Rng) -> RotorSpec {
    let log = |rng: &mut Rng, lo: f64, hi: f64| (rng.range(lo.ln(), hi.ln())).exp();
    let mut s = ma2011();
    for d in &mut s.discs {
        let f = log(rng, 0.5, 2.0);
        d.mass_kg *= f;
        d.polar_inertia_kg_m2 *= f;
        d.diametral_inertia_kg_m2 *= f;
    }
    for b in &mut s.bearings {
        let f = log(rng, 0.1, 10.0);
        b.kyy_n_m *= f;
        b.kzz_n_m *= f;
    }
    for p in &mut s.pedestals {
        let ky = p.ky_n_m;
        if let Some(l) = &mut p.looseness {
            l.kb1_n_m = ky * log(rng, 1e-4, 1.0);
            l.delta1_m = log(rng, 1e-6, 2e-3);
        }
    }
    for u in &mut s.unbalances {
        u.mr_kg_m *= log(rng, 0.1, 100.0);
    }
    s
}

fn short_run(rpm: f64) -> SimParams {
    SimParams {
        speed: SpeedProfile::Constant(rpm),
        steps_per_rev: 128,
        settle_s: 0.0,
        duration_s: 0.05,
        // Record every integration step (the fastest rate the solver allows).
        fs_hz: rpm / 60.0 * 128.0,
        ..SimParams::default()
    }
}

/// All samples finite (`Ok(true)`), or a clear error (`Ok(false)`: the divergence check,
/// a singular matrix).
fn check_run(spec: &RotorSpec, rpm: f64, what: &str) -> Result<bool, String> {
    let model = spec
        .validate()
        .map_err(|e| format!("{what}: the perturbed model must stay valid: {e}"))?;
    match simulate(&model, &short_run(rpm)) {
        Ok(r) => {
            assert!(!r.channels.is_empty() && r.channels[0].len() > 40, "{what}");
            for (name, c) in r.names.iter().zip(&r.channels) {
                if let Some(v) = c.iter().find(|v| !v.is_finite()) {
                    return Err(format!("{what}: channel {name} has the sample {v}"));
                }
            }
            Ok(true)
        }
        Err(e @ (DynamicsError::Diverged { .. } | DynamicsError::Singular(_))) => {
            let msg = e.to_string();
            assert!(!msg.is_empty(), "{what}");
            eprintln!("{what}: {msg}");
            Ok(false)
        }
        Err(e) => Err(format!("{what}: unexpected error kind: {e}")),
    }
}

/// Property (seeded): random valid models at random speeds give finite samples or a
/// clear `DynamicsError`; the assembled M stays symmetric positive definite, G skew.
#[test]
fn random_valid_models_simulate_to_finite_samples_or_a_clear_error() {
    let mut rng = Rng::from_seed(0x5EED_0009);
    let mut finite = 0;
    for case in 0..24 {
        let spec = random_model(&mut rng);
        let rpm = (rng.range(500f64.ln(), 20000f64.ln())).exp();
        let model = spec.validate().unwrap();
        let sys = rotordx::fe::assemble(&model, rotordx::fe::LinkStiffness::Tight);
        let n = sys.m.nrows();
        let scale = sys.m.amax() * n as f64 * f64::EPSILON * 16.0;
        assert!(
            (&sys.m - sys.m.transpose()).amax() <= scale,
            "case {case}: M symmetric"
        );
        assert!(sys.m.clone().cholesky().is_some(), "case {case}: M SPD");
        assert!(
            (&sys.g + sys.g.transpose()).amax() <= sys.g.amax() * 1e-12,
            "case {case}"
        );
        finite += usize::from(
            check_run(&spec, rpm, &format!("case {case} at {rpm:.0} rev/min")).unwrap(),
        );
    }
    // Most perturbed models are ordinary machines: a solver that errs on many is broken.
    assert!(finite >= 20, "only {finite} of 24 random models simulated");
}

/// Edge parameters of a valid model still simulate to finite samples: in every case the
/// system is linear or piecewise linear with positive stiffness in each regime (k_b1 > 0,
/// and a pedestal that drifts through a tiny k_b1 meets the bolt's k_b at δ1) and positive
/// damping, so under bounded forcing its response is bounded, and the average-acceleration
/// Newmark step is unconditionally stable; even the ×10⁴ unbalance at the critical speed
/// stays far below the divergence check's 10 m. A `Diverged` or `Singular` error on any of
/// them is a solver fault, not a clear refusal.
#[test]
fn parameter_edges_simulate_to_finite_samples() {
    let looseness = |s: &mut RotorSpec, kb1_ratio: f64, delta1: f64| {
        let p = s
            .pedestals
            .iter_mut()
            .find(|p| p.looseness.is_some())
            .unwrap();
        let ky = p.ky_n_m;
        let l = p.looseness.as_mut().unwrap();
        l.kb1_n_m = ky * kb1_ratio;
        l.delta1_m = delta1;
    };
    let mut cases: Vec<(String, RotorSpec, f64)> = Vec::new();
    for (r, d) in [
        (1e-9, 1e-3),
        (1e-6, 1e-6),
        (1e-4, 1e-9),
        (1e-9, 1e-9),
        (1.0, 1e-9),
    ] {
        let mut s = ma2011();
        looseness(&mut s, r, d);
        cases.push((format!("k_b1/k_b = {r:e}, δ1 = {d:e} m"), s, 4000.0));
    }
    cases.push(("at the 4135.6 rev/min critical".into(), ma2011(), 4135.6));
    let mut huge = ma2011();
    for u in &mut huge.unbalances {
        u.mr_kg_m *= 1e4;
    }
    cases.push(("unbalance ×10⁴".into(), huge.clone(), 4135.6));
    looseness(&mut huge, 1e-9, 1e-9);
    cases.push(("unbalance ×10⁴, k_b1 and δ1 tiny".into(), huge, 20000.0));
    for (what, spec, rpm) in &cases {
        assert!(
            check_run(spec, *rpm, what).unwrap(),
            "{what}: no finite response"
        );
    }
}

#[test]
fn edge_parameters_that_are_invalid_are_refused_with_the_key_path() {
    let mut s = ma2011();
    s.pedestals[0].looseness.as_mut().unwrap().delta1_m = 0.0;
    let msg = s.validate().unwrap_err().to_string();
    assert!(msg.contains("pedestals[0].looseness.delta1"), "{msg}");
    let mut s = ma2011();
    s.pedestals[0].looseness.as_mut().unwrap().kb1_n_m = 0.0;
    let msg = s.validate().unwrap_err().to_string();
    assert!(msg.contains("pedestals[0].looseness.kb1"), "{msg}");
    let model = ma2011().validate().unwrap();
    let msg = simulate(&model, &short_run(f64::NAN))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("rev/min"), "{msg}");
}

// ---------------------------------------------------------------------------------------
// Resource limits
// ---------------------------------------------------------------------------------------

/// Heap accounting for the current thread only, so parallel tests do not disturb it.
mod heap {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local! {
        static NOW: Cell<isize> = const { Cell::new(0) };
        static PEAK: Cell<isize> = const { Cell::new(0) };
    }

    pub struct Counting;

    fn add(d: isize) {
        let _ = NOW.try_with(|n| {
            let v = n.get() + d;
            n.set(v);
            let _ = PEAK.try_with(|p| p.set(p.get().max(v)));
        });
    }

    // SAFETY: forwards to the system allocator; the bookkeeping does not allocate.
    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, l: Layout) -> *mut u8 {
            add(l.size() as isize);
            unsafe { System.alloc(l) }
        }
        unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
            add(-(l.size() as isize));
            unsafe { System.dealloc(p, l) }
        }
        unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
            add(new as isize - l.size() as isize);
            unsafe { System.realloc(p, l, new) }
        }
    }

    /// Peak extra heap (bytes) of this thread while `f` runs.
    pub fn peak_of<T>(f: impl FnOnce() -> T) -> (T, usize) {
        let base = NOW.with(|n| n.get());
        PEAK.with(|p| p.set(base));
        let out = f();
        let peak = PEAK.with(|p| p.get()) - base;
        (out, peak.max(0) as usize)
    }
}

#[global_allocator]
static HEAP: heap::Counting = heap::Counting;

/// A CSV of `rows` uniform samples; `terse` writes the shortest cells possible.
fn csv_text(rows: usize, terse: bool) -> Vec<u8> {
    use std::fmt::Write;
    let mut s = String::from("t_s,y_um,z_um\n");
    for k in 0..rows {
        if terse {
            let _ = writeln!(s, "{k},{},{}", k % 10, (k + 3) % 10);
        } else {
            let t = k as f64 / 5120.0;
            let _ = writeln!(s, "{t},{},{}", (t * 300.0).sin() * 12.5, (t * 300.0).cos());
        }
    }
    s.into_bytes()
}

#[test]
fn csv_reader_peak_memory_stays_below_seven_times_the_file() {
    for (terse, limit) in [(true, 7.0), (false, 2.5)] {
        let bytes = csv_text(200_000, terse);
        let (signal, peak) = heap::peak_of(|| read_csv(&bytes, "big.csv", &ReadOptions::default()));
        let signal = signal.unwrap();
        assert_eq!(signal.len(), 200_000);
        let ratio = peak as f64 / bytes.len() as f64;
        assert!(
            ratio < limit,
            "terse = {terse}: peak heap {peak} B for a {} B file ({ratio:.2}×)",
            bytes.len()
        );
    }
}

#[test]
fn csv_reader_refuses_more_rows_than_max_rows_at_that_line() {
    let bytes = csv_text(100, false);
    let opts = ReadOptions {
        max_rows: 50,
        ..ReadOptions::default()
    };
    match read_csv(&bytes, "rows.csv", &opts) {
        Err(SignalError::Csv { at, problem }) => {
            assert_eq!((at.line, at.column), (52, 1));
            assert!(matches!(problem, CsvProblem::TooManyRows { max: 50 }));
            let msg = SignalError::Csv { at, problem }.to_string();
            assert!(
                msg.contains("rows.csv")
                    && msg.contains("raise the row limit")
                    && !msg.contains("--"),
                "{msg}"
            );
        }
        other => panic!("expected TooManyRows, got {other:?}"),
    }
    let opts = ReadOptions {
        max_rows: 100,
        ..ReadOptions::default()
    };
    assert_eq!(read_csv(&bytes, "rows.csv", &opts).unwrap().len(), 100);
}

#[test]
fn csv_errors_after_parsing_still_name_the_right_line() {
    // Comment and blank lines inside the data shift lines; the second pass must follow.
    let text = b"# c\nt_s,y_um\n0,1\n\n# gap\n0.001,1\n0.002,1\n0.0015,1\n";
    match read_csv(text, "l.csv", &ReadOptions::default()) {
        Err(SignalError::Csv { at, problem }) => {
            assert_eq!(at.line, 8, "{problem}");
            assert!(matches!(problem, CsvProblem::TimeBackwards { .. }));
        }
        other => panic!("expected TimeBackwards, got {other:?}"),
    }
    let text = b"t_s,y_um\r\n0,1\r\n\r\n0.001,1\r\n0.002,1\r\n0.0035,1\r\n0.0045,1\r\n";
    match read_csv(text, "l.csv", &ReadOptions::default()) {
        Err(SignalError::Csv { at, problem }) => {
            assert_eq!(at.line, 6, "{problem}");
            assert!(matches!(problem, CsvProblem::NonUniform { .. }));
        }
        other => panic!("expected NonUniform, got {other:?}"),
    }
}

#[test]
fn diagnose_max_rows_option_gives_one_error_line() {
    let dir = scratch("max-rows");
    let csv = dir.join("s.csv");
    std::fs::write(&csv, csv_text(300, false)).unwrap();
    let out = bin()
        .arg("features")
        .arg(&csv)
        .args(["--max-rows", "100"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("s.csv") && err.contains("more than 100 data rows"),
        "{err}"
    );
    // The library says what to do; the CLI names its option for it.
    assert!(err.contains("(raise the limit with --max-rows)"), "{err}");
}

// ---------------------------------------------------------------------------------------
// Fuzz crashers (minimised inputs from fuzz/, RELIABILITY.md), kept as regressions
// ---------------------------------------------------------------------------------------

/// What a fuzz target does with one input (the same code as `fuzz/fuzz_targets/*.rs`).
fn replay(target: &str, data: &[u8]) {
    use rotordx::classify::{sha256_tagged, ModelArtifact};
    use rotordx::signal::LengthUnit;
    let text = || std::str::from_utf8(data).ok();
    match target {
        "signal_csv" => {
            let Some((&mode, bytes)) = data.split_first() else {
                return;
            };
            let unit = match mode % 4 {
                0 => None,
                1 => Some(LengthUnit::Um),
                2 => Some(LengthUnit::Mm),
                _ => Some(LengthUnit::M),
            };
            let opts = ReadOptions {
                unit,
                ..ReadOptions::default()
            };
            if let Ok(s) = read_csv(bytes, "fuzz.csv", &opts) {
                assert!(s.fs_hz().is_finite() && s.fs_hz() > 0.0);
                for c in s.channels() {
                    assert!(c.samples_m.iter().all(|v| v.is_finite()));
                }
            }
        }
        "rotor_toml" => {
            if let Some(spec) = text().and_then(|t| RotorSpec::from_toml_str(t, "f.toml").ok()) {
                let _ = spec.validate();
            }
        }
        "generation_spec" => {
            if let Some(t) = text() {
                let _ = rotordx::dataset::GenerationSpec::from_toml_str(t, "f.toml");
            }
        }
        "model_artifact" => {
            let Some((&mode, bytes)) = data.split_first() else {
                return;
            };
            if mode & 1 == 0 {
                let _ = ModelArtifact::from_bytes(bytes, "fuzz.json");
                return;
            }
            let Ok(mut v) = serde_json::from_slice::<serde_json::Value>(bytes) else {
                return;
            };
            let Some(obj) = v.as_object_mut() else {
                return;
            };
            obj.remove("checksum");
            let sum = sha256_tagged(&serde_json::to_vec(&v).unwrap());
            v.as_object_mut()
                .unwrap()
                .insert("checksum".into(), serde_json::Value::String(sum));
            let file = serde_json::to_vec(&v).unwrap();
            // A panic caught inside `from_bytes` still counts: the fuzzer aborts on it.
            let caught = std::panic::catch_unwind(|| {
                let _ = ModelArtifact::from_bytes(&file, "fuzz.json");
            });
            assert!(caught.is_ok());
        }
        other => panic!("unknown fuzz target {other}"),
    }
}

/// Every crasher the fuzzers found, replayed (tests/fuzz-crashers/<target>/<name>): each
/// must now give `Ok` or `Err` without a panic anywhere, caught or not.
#[test]
fn fuzz_crashers_no_longer_panic() {
    let root = repo("tests/fuzz-crashers");
    let mut n = 0;
    for target in std::fs::read_dir(&root).unwrap() {
        let target = target.unwrap().path();
        let name = target.file_name().unwrap().to_string_lossy().into_owned();
        for f in std::fs::read_dir(&target).unwrap() {
            let f = f.unwrap().path();
            let data = std::fs::read(&f).unwrap();
            let hook = PanicCounter::install();
            replay(&name, &data);
            assert_eq!(hook.count(), 0, "{} panicked (even if caught)", f.display());
            n += 1;
        }
    }
    assert!(n >= 1);
}

/// Counts panics on this thread (caught ones included) while alive.
struct PanicCounter;

thread_local! {
    static PANICS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

impl PanicCounter {
    fn install() -> Self {
        static HOOK: std::sync::Once = std::sync::Once::new();
        HOOK.call_once(|| {
            let default = std::panic::take_hook();
            std::panic::set_hook(Box::new(move |info| {
                PANICS.with(|p| p.set(p.get() + 1));
                default(info);
            }));
        });
        PANICS.with(|p| p.set(0));
        PanicCounter
    }
    fn count(&self) -> usize {
        PANICS.with(|p| p.get())
    }
}
