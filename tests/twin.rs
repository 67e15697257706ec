//! Machine twins (`rotordx twin`): the in-memory generator against the on-disk one
//! (reference (a): the same records through the path `rotordx generate` takes), thread
//! independence, the artifact and its ranges in `diagnose`, the calibration against the
//! simulator's own inputs (reference (a): a time-domain simulation of a known k_b and
//! unbalance, fitted in the frequency domain), and bad input through the real binary.

use crate::common::{bin, repo, simulate_node6, tmp_file};
use rotordx::dataset::{self, Family};
use rotordx::twin::{self, CalibrationParams, TwinDraws};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    tmp_file("twin", name)
}

fn ma2011() -> twin::TwinRotor {
    twin::load_rotor(&repo("models/rotors/ma2011.toml")).unwrap()
}

/// A small twin spec of the paper's rotor (the training spec's variation, reduced solver).
fn small_spec(signals: usize) -> (rotordx::dataset::ValidGenerationSpec, Vec<Family>) {
    let rotor = ma2011();
    let spec = twin::twin_spec(
        &rotor,
        &TwinDraws::design(&rotor, 3000.0, 5000.0),
        signals,
        7,
    )
    .unwrap();
    (spec, vec![Family::single("ma2011", rotor.spec.clone())])
}

#[test]
fn in_memory_records_are_the_generators_for_any_thread_count() {
    let (spec, fams) = small_spec(6);
    assert_eq!(
        spec.measurement.solver,
        rotordx::dataset::SpecSolver::Reduced
    );
    let only = dataset::RecordLabels::MeasuredOnly;
    let (one, totals) = dataset::generate_records(&spec, &fams, only, Some(1), &|_, _| {}).unwrap();
    let (two, _) = dataset::generate_records(&spec, &fams, only, Some(2), &|_, _| {}).unwrap();
    let (full, _) = dataset::generate_records(
        &spec,
        &fams,
        dataset::RecordLabels::Full,
        Some(2),
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(totals.signals, 6);
    assert!(totals.cpu.integrate_s > 0.0 && totals.cpu.setup_s >= 0.0);
    for (id, (a, b)) in one.iter().zip(&two).enumerate() {
        assert_eq!(a.plan.id, id, "id order");
        let bits = |r: &rotordx::dataset::SignalRecord| -> Vec<u64> {
            r.features.iter().map(|v| v.to_bits()).collect()
        };
        assert_eq!(
            bits(a),
            bits(b),
            "signal {id}: threads changed the features"
        );
        // The record `rotordx generate` writes for the same spec and id.
        let mut ex = dataset::dataset_extractor().unwrap();
        let (disk, _) = dataset::generate_one(&spec, &fams, id, &mut ex).unwrap();
        assert_eq!(
            bits(a),
            bits(&disk),
            "signal {id}: differs from generate_one"
        );
        assert_eq!(a.plan, disk.plan);
        // Without the clean analysis only the motion form is missing.
        assert!(a.motion_form.is_empty() && !disk.motion_form.is_empty());
        let mut labelled = a.clone();
        labelled.motion_form.clone_from(&disk.motion_form);
        // As JSON, where an absent (NaN) feature is null and compares equal.
        let json = |r: &rotordx::dataset::SignalRecord| serde_json::to_string(r).unwrap();
        assert_eq!(
            json(&labelled),
            json(&disk),
            "signal {id}: more than the motion form differs"
        );
        assert_eq!(
            json(&full[id]),
            json(&disk),
            "signal {id}: the full in-memory record"
        );
    }
    // The twin draws k_b over two decades around the file's 4e7 N/m.
    let kb: Vec<f64> = one.iter().map(|r| r.plan.kb_n_m).collect();
    assert!(kb.iter().all(|k| (4e6..=4e8).contains(k)), "{kb:?}");
    assert!(one.iter().all(|r| (3000.0..=5000.0).contains(&r.plan.rpm)));
}

#[test]
fn records_dataset_carries_labels_groups_and_detection_columns() {
    let (spec, fams) = small_spec(8);
    let only = dataset::RecordLabels::MeasuredOnly;
    let (recs, _) = dataset::generate_records(&spec, &fams, only, None, &|_, _| {}).unwrap();
    let data = twin::records_dataset(&recs, "ma2011").unwrap();
    assert_eq!(data.len(), 8);
    assert_eq!(
        data.groups,
        vec![0, 0, 0, 0, 1, 1, 1, 1],
        "4 runs per machine"
    );
    for (i, r) in recs.iter().enumerate() {
        assert_eq!(data.labels[i], r.plan.severity);
        assert_eq!(data.kb1_ratio[i], r.plan.kb1_ratio);
        assert_eq!(data.rpm[i], r.plan.rpm);
    }
    let ranges = twin::ranges_of(&data);
    let rpm: Vec<f64> = recs.iter().map(|r| r.plan.rpm).collect();
    let lo = rpm.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = rpm.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(ranges.rpm, (lo, hi));
    let j = data
        .feature_names
        .iter()
        .position(|n| n == "nl_score")
        .unwrap();
    let col: Vec<f64> = (0..8).map(|i| data.features[[i, j]]).collect();
    let r = ranges.features["nl_score"];
    assert_eq!(r.min, col.iter().copied().fold(f64::INFINITY, f64::min));
    assert_eq!(r.max, col.iter().copied().fold(f64::NEG_INFINITY, f64::max));
}

/// The real binary: a small twin, then `diagnose --model` with its ranges. The twin is
/// built for 3000–5000 rev/min, so a 6500 rev/min record is outside *its* range (the
/// default model's covers 1500–7000 and does not warn).
#[test]
fn twin_cli_writes_an_artifact_that_diagnose_uses_with_its_ranges() {
    let out = tmp("small.rdxm");
    let _ = std::fs::remove_file(&out);
    let rotor = repo("models/rotors/ma2011.toml");
    let run = bin()
        .args(["twin", "--rotor"])
        .arg(&rotor)
        .args([
            "--rpm-range",
            "3000,5000",
            "--signals",
            "60",
            "--seed",
            "3",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(stdout.contains("grouped hold-out"), "{stdout}");
    assert!(
        stdout.contains("per signal (ms of thread wall time"),
        "{stdout}"
    );
    let (model, info) = twin::load_model(&out).unwrap();
    let info = info.expect("a twin");
    assert_eq!(model.algorithm.name(), "gbt");
    let f = &info.fitted_on;
    assert_eq!(f.rotor_file, "ma2011.toml");
    let bytes = std::fs::read(&rotor).unwrap();
    assert_eq!(f.rotor_sha256, rotordx::classify::sha256_tagged(&bytes));
    assert_eq!((f.signals, f.seed, f.rpm_range), (60, 3, (3000.0, 5000.0)));
    assert!(info.ranges.rpm.0 >= 3000.0 && info.ranges.rpm.1 <= 5000.0);
    // Nothing but the artifact in its directory from this run (the temp file renamed).
    let dir = out.parent().unwrap();
    assert!(!std::fs::read_dir(dir).unwrap().any(|e| e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains("small.rdxm.tmp")));

    let rec = tmp("fast.csv");
    simulate_node6(&rec, "6500", "1");
    let diag = |model: Option<&PathBuf>| {
        let mut c = bin();
        c.arg("diagnose").arg(&rec);
        if let Some(m) = model {
            c.arg("--model").arg(m);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (twin_out, twin_err) = diag(Some(&out));
    assert!(twin_err.contains("twin of ma2011.toml"), "{twin_err}");
    assert!(
        twin_out.contains("outside the training range 3"),
        "the twin's own speed range: {twin_out}"
    );
    let (default_out, _) = diag(None);
    assert!(
        !default_out.contains("outside the training range"),
        "{default_out}"
    );
}

/// The calibration recovers the simulator's k_b and unbalance from a tight record: the
/// record is a time-domain simulation of the paper's rotor with k_b = 1.2e8 N/m (the file
/// says 4e7) and the file's unbalance, fitted with the frequency-domain response.
#[test]
fn calibration_recovers_the_simulated_support_stiffness() {
    let rec = tmp("tight_kb.csv");
    let run = bin()
        .args([
            "simulate",
            "--rpm",
            "3000",
            "--kb",
            "1.2e8",
            "--kb1-ratio",
            "1",
        ])
        .args([
            "--settle",
            "1",
            "--duration",
            "2",
            "--probes",
            "n6y,n6z",
            "--out",
        ])
        .arg(&rec)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let cal = twin::calibrate(
        &ma2011(),
        &CalibrationParams {
            baseline: rec,
            rpm: Some(3000.0),
        },
    )
    .unwrap();
    assert!(!cal.linearity.nonlinear);
    let kb = cal.kb_n_m;
    let decades = (kb.value / 1.2e8).log10().abs();
    let stated = 2.0 * kb.sigma.log10();
    assert!(
        decades <= stated.max(0.05),
        "k_b {:.3e} ×/÷ {:.2} against the simulated 1.2e8",
        kb.value,
        kb.sigma
    );
    // The unmodified file cannot explain it as well as the fit: k_b matters at node 6.
    assert!(decades < (1.2e8f64 / 4e7).log10());
    let s = cal.unbalance_scale;
    assert!(
        (s.value.ln()).abs() <= 2.0 * s.sigma.ln() + 0.05,
        "unbalance scale {} ×/÷ {}",
        s.value,
        s.sigma
    );
}

fn expect_input_error(args: &[&str], out: &PathBuf, needles: &[&str]) {
    let o = bin().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in: {err}");
    }
    // An existing artifact is left as it was.
    assert_eq!(
        std::fs::read(out).unwrap(),
        b"old",
        "{args:?} touched the output"
    );
}

#[test]
fn bad_input_names_the_file_or_parameter_and_writes_nothing() {
    let out = tmp("keep.rdxm");
    std::fs::write(&out, b"old").unwrap();
    let o = out.to_str().unwrap();
    let broken = tmp("broken.toml");
    std::fs::write(&broken, "schema_version = 1\nname = \"x\"\n[[shaft]\n").unwrap();
    let b = broken.to_str().unwrap();
    expect_input_error(
        &["twin", "--rotor", b, "--rpm-range", "1500,7000", "--out", o],
        &out,
        &["broken.toml"],
    );
    let missing = tmp("no-such-rotor.toml");
    let m = missing.to_str().unwrap();
    expect_input_error(
        &["twin", "--rotor", m, "--rpm-range", "1500,7000", "--out", o],
        &out,
        &["no-such-rotor.toml"],
    );
    // A negative clearance: the key path and the file.
    let text = std::fs::read_to_string(repo("models/rotors/ma2011.toml")).unwrap();
    let bad_delta = tmp("bad_delta.toml");
    std::fs::write(
        &bad_delta,
        text.replacen("delta1_m = 1.0e-3", "delta1_m = -1.0e-3", 1),
    )
    .unwrap();
    assert_ne!(std::fs::read_to_string(&bad_delta).unwrap(), text);
    expect_input_error(
        &[
            "twin",
            "--rotor",
            bad_delta.to_str().unwrap(),
            "--rpm-range",
            "1500,7000",
            "--out",
            o,
        ],
        &out,
        &["bad_delta.toml", "delta1"],
    );
    let r = repo("models/rotors/ma2011.toml");
    let r = r.to_str().unwrap();
    expect_input_error(
        &["twin", "--rotor", r, "--rpm-range", "20,90", "--out", o],
        &out,
        &["--rpm-range"],
    );
    expect_input_error(
        &["twin", "--rotor", r, "--rpm-range", "5000,3000", "--out", o],
        &out,
        &["--rpm-range"],
    );
    expect_input_error(
        &[
            "twin",
            "--rotor",
            r,
            "--rpm-range",
            "1500,7000",
            "--signals",
            "3",
            "--out",
            o,
        ],
        &out,
        &["--signals"],
    );
}

/// Cross-coupled bearing stiffness far above the bearings' damping (k_yz = −k_zy =
/// 2e9 N/m): the file's nominal model is stable by a hair, but 15 % of the machines drawn
/// within the twin's variation are not (`examples/twin_stability_scan.rs`: 307 of 2000,
/// ζ down to −0.008). The twin refuses the file before generating, naming it and the
/// option, and leaves the old artifact alone.
#[test]
fn an_unstable_rotor_file_is_refused_with_its_speed() {
    let out = tmp("keep_unstable.rdxm");
    std::fs::write(&out, b"old").unwrap();
    let text = std::fs::read_to_string(repo("models/rotors/ma2011.toml")).unwrap();
    let unstable = tmp("unstable.toml");
    let patched = text.replacen(
        "kzz_n_m = 2.2e8",
        "kzz_n_m = 2.2e8\nkyz_n_m = 2.0e9\nkzy_n_m = -2.0e9",
        1,
    );
    assert_ne!(patched, text, "the patch must apply");
    std::fs::write(&unstable, patched).unwrap();
    expect_input_error(
        &[
            "twin",
            "--rotor",
            unstable.to_str().unwrap(),
            "--rpm-range",
            "1500,7000",
            "--out",
            out.to_str().unwrap(),
        ],
        &out,
        &["unstable.toml", "linearly unstable", "--rpm-range"],
    );
}

/// A calibrated twin generates at its record's rate: 10240 Hz at 2000 rev/min is more than
/// the training spec's 256 steps per revolution give (8533 Hz), so the twin raises them.
/// (Before, the generation stopped at the first slow signal: "fs must not exceed the
/// integration rate".)
#[test]
fn a_twin_spec_at_a_low_speed_and_a_high_rate_integrates_fast_enough() {
    let draws = TwinDraws {
        rpm: rotordx::dataset::Dist::Uniform {
            uniform: [1980.0, 2020.0],
        },
        fs_hz: Some(10240.0),
        ..TwinDraws::design(&ma2011(), 1980.0, 2020.0)
    };
    let spec = twin::twin_spec(&ma2011(), &draws, 40, 7).unwrap();
    let m = &spec.measurement;
    assert_eq!(m.fs_hz, 10240.0);
    assert!(
        m.steps_per_rev as f64 * 1980.0 / 60.0 >= m.fs_hz,
        "{}",
        m.steps_per_rev
    );
}

/// A tight record with 3X–6X lines but no sub-harmonics (a misalignment, a glitch) is a
/// valid baseline, as `diagnose --baseline` takes it: the calibration accepts it and says
/// so. Sub-harmonic lines still refuse it (the loose case in the next test).
#[test]
fn a_tight_baseline_with_upper_harmonics_only_is_accepted_with_a_note() {
    let tight = tmp("tight3000_h.csv");
    simulate_node6(&tight, "3000", "1");
    // Add 3X, 4X, 5X at 10 % of the record's peak to y and z (the shaft at 3000 rev/min),
    // and white noise at 2 % of it (a measured record has a noise floor; a noise-free one
    // makes any leakage into the fractional orders "significant").
    let text = std::fs::read_to_string(&tight).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter_map(|l| l.split(',').map(|v| v.parse::<f64>().ok()).collect())
        .collect();
    let peak = rows.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
    let header = text.lines().find(|l| l.starts_with("t_s")).unwrap();
    let mut out = format!("{header}\n");
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut noise = || {
        // xorshift64: uniform in [-1, 1), then scaled; √3 makes its rms 1.
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        ((state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * 3f64.sqrt() * 0.02 * peak
    };
    for r in &rows {
        let w = 2.0 * std::f64::consts::PI * 50.0 * r[0];
        let h: f64 = (3..=5)
            .map(|k| 0.1 * peak * (k as f64 * w + k as f64).cos())
            .sum();
        let (ny, nz) = (noise(), noise());
        out.push_str(&format!(
            "{},{},{}\n",
            r[0],
            r[1] + h + ny,
            r[2] + 0.5 * h + nz
        ));
    }
    let with_h = tmp("tight3000_upper.csv");
    std::fs::write(&with_h, out).unwrap();
    let cal = twin::calibrate(
        &ma2011(),
        &CalibrationParams {
            baseline: with_h,
            rpm: Some(3000.0),
        },
    )
    .unwrap();
    assert!(cal.linearity.upper_harmonic_score >= rotordx::classify::ROBUST_EVIDENCE_SCORE);
    assert!(cal.linearity.upper_lines_only && !cal.linearity.nonlinear);
    assert!(cal
        .summary()
        .iter()
        .any(|l| l.contains("3X–6X lines") && l.contains("accepted")));
}

#[test]
fn a_baseline_of_another_speed_or_a_loose_one_is_refused() {
    let out = tmp("keep_base.rdxm");
    std::fs::write(&out, b"old").unwrap();
    let o = out.to_str().unwrap();
    let r = repo("models/rotors/ma2011.toml");
    let r = r.to_str().unwrap();
    let tight = tmp("tight3000.csv");
    simulate_node6(&tight, "3000", "1");
    expect_input_error(
        &[
            "twin",
            "--rotor",
            r,
            "--baseline",
            tight.to_str().unwrap(),
            "--rpm",
            "4500",
            "--out",
            o,
        ],
        &out,
        &["tight3000.csv", "another speed"],
    );
    let loose = tmp("loose4000.csv");
    simulate_node6(&loose, "4000", "0.0055");
    expect_input_error(
        &[
            "twin",
            "--rotor",
            r,
            "--baseline",
            loose.to_str().unwrap(),
            "--rpm",
            "4000",
            "--out",
            o,
        ],
        &out,
        &["loose4000.csv", "not a linear record"],
    );
}

/// A calibrated twin keeps its tight record and reads a later record of the machine against
/// it with the baseline model: the paper's loose case at 4000 rev/min (k_b1/k_b = 0.0055,
/// sub-harmonic, refused above as a baseline) reads loose against it, the same machine
/// still tight reads tight, and a record at another speed is read as one record, saying why.
/// The stored record is the CSV's samples, as the signal reader reads them.
#[test]
fn a_calibrated_twin_reads_later_records_against_its_stored_tight_record() {
    let tight = tmp("stored_tight4000.csv");
    simulate_node6(&tight, "4000", "1");
    let art = tmp("stored.rdxm");
    let run = bin()
        .args(["twin", "--rotor"])
        .arg(repo("models/rotors/ma2011.toml"))
        .arg("--baseline")
        .arg(&tight)
        .args(["--rpm", "4000", "--signals", "60", "--seed", "5", "--out"])
        .arg(&art)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let (_, info) = twin::load_model(&art).unwrap();
    let stored = info
        .unwrap()
        .baseline
        .expect("a calibrated twin keeps its record");
    assert_eq!(
        (stored.file.as_str(), stored.rpm),
        ("stored_tight4000.csv", 4000.0)
    );
    let read = rotordx::signal::read_csv(
        &std::fs::read(&tight).unwrap(),
        "tight",
        &rotordx::signal::ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(stored.signal().unwrap().channels(), read.channels());
    assert_eq!(stored.fs_hz, read.fs_hz());

    let diagnose = |rec: &PathBuf| -> serde_json::Value {
        let o = bin()
            .arg("diagnose")
            .arg(rec)
            .arg("--model")
            .arg(&art)
            .arg("--json")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let loose = tmp("stored_loose4000.csv");
    simulate_node6(&loose, "4000", "0.0055");
    let j = diagnose(&loose);
    assert_ne!(j["severity"], "tight", "{j}");
    assert!(
        j["baseline_model"]["stored"]
            .as_str()
            .is_some_and(|s| s.contains("stored_tight4000.csv")),
        "{j}"
    );
    let j = diagnose(&tight);
    assert_eq!(j["severity"], "tight", "{j}");
    assert!(j["baseline_model"]["stored"].is_string(), "{j}");
    // identify takes the twin (its own identification model): an estimate of each target.
    let o = bin()
        .arg("identify")
        .arg(&loose)
        .arg("--identify-model")
        .arg(&art)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> = j["stage1"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["kb1_ratio", "delta1_m", "cbl_ns_m"]);
    let other = tmp("stored_tight3000.csv");
    simulate_node6(&other, "3000", "1");
    let j = diagnose(&other);
    assert!(j["baseline_model"].is_null(), "{j}");
    assert!(
        j["warnings"].as_array().unwrap().iter().any(|w| w
            .as_str()
            .unwrap()
            .contains("read as one record, not against the twin's tight record")),
        "{j}"
    );
}
