//! Inverse identification (reference: the simulator's known parameters, and what of them
//! the physics makes identifiable).

use crate::common::{bin, example, simulate_node6, stdout_of, write_z_mirrored};
use rotordx::identify::{refine, simulate_fit, FitParams, RefineParams};
use rotordx::model::presets;

/// The moderate example was generated on the `ma2011` preset at 4000 rev/min with
/// k_b1/k_b = 0.025, δ1 = 1 mm, c_bl = 2000 N·s/m (`rotordx::dataset::examples`).
const TRUE_RATIO: f64 = 0.025;
const TRUE_DELTA1_M: f64 = 1e-3;
const TRUE_CBL: f64 = 2000.0;
const RPM: f64 = 4000.0;

/// Stage 1 on the moderate example: the 90 % interval of k_b1/k_b contains the truth.
///
/// Stage 2 against the true parameters, to the extent they are identifiable:
/// - k_b1/k_b: along Ma et al. (2011) Table 2 (4000 rev/min, k_b = 4e7 N/m, δ1 = 1 mm) the
///   motion is P-1 at k_b1/k_b = 0.05, P-2 at 0.025 and P-3 at 0.0055. The fit reproduces
///   the measured sub-harmonic ratios (the features of a P-2 motion), so it must lie inside
///   the P-2 window bracketed by its neighbours: 0.0055 < k_b1/k_b < 0.05.
/// - δ1: with δ1 = 1 mm the pedestal never reaches the clearance (the paper's y_b ≤ δ1
///   regime, checked here on the true parameters), and then the force law, hence the
///   response, does not depend on δ1 at all: every δ1 above the pedestal's excursion is an
///   equally good fit. The identifiable statement is that the fitted model stays out of
///   contact as the truth does, i.e. δ1 exceeds the fitted run's peak pedestal displacement.
#[test]
fn identify_example_interval_covers_truth_and_refinement_finds_the_identifiable_truth() {
    let out = bin()
        .args([
            "identify",
            &example("moderate.csv"),
            "--json",
            "--refine",
            "--budget",
            "6",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let stage1 = |name: &str| {
        v["stage1"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["name"] == name)
            .unwrap()
            .clone()
    };
    let kb1 = stage1("kb1_ratio");
    let (lo, hi) = (
        kb1["interval90"][0].as_f64().unwrap(),
        kb1["interval90"][1].as_f64().unwrap(),
    );
    assert!(
        lo <= 0.025 && 0.025 <= hi,
        "interval [{lo}, {hi}] misses 0.025"
    );
    let s2 = &v["stage2"];
    assert!(s2["evaluations"].as_u64().unwrap() > 3);
    let ratio = s2["kb1_ratio"].as_f64().unwrap();
    let delta1 = s2["delta1_m"].as_f64().unwrap();
    assert!(
        0.0055 < ratio && ratio < 0.05,
        "fitted k_b1/k_b {ratio} outside the P-2 window (0.0055, 0.05) around the true {TRUE_RATIO}"
    );

    let base = presets::spec("ma2011").unwrap();
    let truth = simulate_fit(
        &base,
        &FitParams {
            rpm: RPM,
            kb1_ratio: TRUE_RATIO,
            delta1_m: TRUE_DELTA1_M,
            cbl_ns_m: TRUE_CBL,
        },
    )
    .unwrap();
    assert_eq!(
        truth.contact,
        Some(false),
        "the true run reaches δ1 (peak {:?} m): δ1 would be identifiable",
        truth.max_loose_y
    );
    // Stage 2 simulates with stage 1's c_bl estimate.
    let cbl_fit = stage1("cbl_ns_m")["value"].as_f64().unwrap();
    let fit = simulate_fit(
        &base,
        &FitParams {
            rpm: RPM,
            kb1_ratio: ratio,
            delta1_m: delta1,
            cbl_ns_m: cbl_fit,
        },
    )
    .unwrap();
    let peak = fit.max_loose_y.unwrap();
    assert!(
        fit.contact == Some(false) && delta1 > peak,
        "fitted δ1 = {delta1} m is reached (peak pedestal displacement {peak} m): \
         the fit is in another regime than the truth"
    );
}

#[test]
fn identify_rejects_a_bad_budget() {
    let out = bin()
        .args(["identify", &example("moderate.csv"), "--budget=-1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--budget"));
}

/// Reference: mirror symmetry. A record whose horizontal channel is counted the other way,
/// read with `--spin z-to-y`, is the original record again (negation is exact), so
/// `identify` gives the same estimates to the last digit.
#[test]
fn identify_with_spin_z_to_y_reads_a_mirrored_record_as_the_original() {
    let dir = crate::common::scratch("identify", "spin");
    let (orig, mirrored) = (dir.join("loose.csv"), dir.join("loose_mirrored.csv"));
    simulate_node6(&orig, "3000", "0.01");
    write_z_mirrored(&orig, &mirrored);
    let run = |file: &std::path::Path, extra: &[&str]| {
        let out = stdout_of(
            bin()
                .arg("identify")
                .arg(file)
                .args(["--rpm", "3000", "--json"])
                .args(extra),
        );
        serde_json::from_slice::<serde_json::Value>(&out).unwrap()["stage1"].clone()
    };
    let want = run(&orig, &[]);
    assert_eq!(run(&mirrored, &["--spin", "z-to-y"]), want);
    // As it stands the mirrored record is another orbit: the estimates move.
    assert_ne!(run(&mirrored, &[]), want);
}

/// Stage 2 simulates its start point once: with a budget that is spent before the grid
/// starts, the evaluations are the start and the simplex's two other vertices (three, each
/// reported to the progress callback), and the start's residual is the first of them.
#[test]
fn refinement_simulates_its_start_point_once() {
    let spec = presets::spec("ma2011").unwrap();
    let fit = FitParams {
        rpm: RPM,
        kb1_ratio: TRUE_RATIO,
        delta1_m: TRUE_DELTA1_M,
        cbl_ns_m: TRUE_CBL,
    };
    let signal = simulate_fit(&spec, &fit).unwrap().to_signal().unwrap();
    let fv = rotordx::features::extract(&signal, &Default::default()).unwrap();
    let params = RefineParams {
        kb1_ratio: 0.1,
        delta1_m: 1e-4,
        cbl_ns_m: TRUE_CBL,
        budget_s: 1e-9,
    };
    let calls = std::cell::Cell::new(Vec::new());
    let r = refine(&spec, &fv, &params, &|n, _| {
        let mut v = calls.take();
        v.push(n);
        calls.set(v);
    })
    .unwrap();
    assert_eq!(r.evaluations, 3, "{r:?}");
    assert_eq!(calls.take(), [1, 2, 3]);
    assert!(r.residual <= r.residual_start, "{r:?}");
    assert!(
        r.residual_start.is_finite() && r.residual_start > 0.0,
        "{r:?}"
    );
}

/// `--model` is the rotor file of `--refine` (as in `simulate`), and `--identify-model` the
/// stage-1 model: a rotor file missing its materials given as `--model` is refused as a
/// rotor file (exit 2, the file and the missing key named), not read as a stage-1 model
/// (which fails on its first byte, naming no key).
#[test]
fn identify_model_is_the_rotor_file_of_refine() {
    let bad = crate::common::tmp_file("identify-rotor", "rotor_x.toml");
    std::fs::write(&bad, "schema_version = 1\nname = \"x\"\n").unwrap();
    let out = bin()
        .args(["identify", &example("moderate.csv"), "--refine", "--model"])
        .arg(&bad)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("rotor_x.toml") && err.contains("`materials`"),
        "{err}"
    );
}

/// `identify --refine --baseline tight.csv`: stage 2 fits the change from the machine's
/// tight record (the moderate example's machine simulated with k_b1/k_b = 1 at its speed).
/// The identifiable truth is the P-2 window of Ma et al. (2011) Table 2, as above; the
/// tight record and the model are the same machine, so the fit must land inside it.
/// Without `--refine` the option is refused (exit 2), naming what it needs.
#[test]
fn refinement_against_a_tight_record_finds_the_identifiable_truth() {
    let tight = crate::common::tmp_file("identify-tight", "tight.csv");
    crate::common::simulate_node6(&tight, "4000", "1");
    let out = stdout_of(
        bin()
            .args(["identify", &example("moderate.csv"), "--json", "--refine"])
            .args(["--budget", "6", "--rpm", "4000", "--baseline"])
            .arg(&tight),
    );
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let ratio = v["stage2"]["kb1_ratio"].as_f64().unwrap();
    assert!(
        0.0055 < ratio && ratio < 0.05,
        "fitted k_b1/k_b {ratio} outside the P-2 window (0.0055, 0.05) around the true {TRUE_RATIO}"
    );
    let out = bin()
        .args(["identify", &example("moderate.csv"), "--baseline"])
        .arg(&tight)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--baseline needs --refine"), "{err}");
}
