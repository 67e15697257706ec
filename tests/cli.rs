//! The real binary on temp dirs: exit codes, messages and output files.

use crate::common::{bin, tmp_file};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    tmp_file("cli", name)
}

#[test]
fn modal_json_has_critical_speeds_and_frequencies() {
    let out = bin()
        .args([
            "modal",
            "--preset",
            "ma2011",
            "--json",
            "--speeds",
            "0:6000:200",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cs = v["critical_speeds"].as_array().unwrap();
    assert!(cs.iter().any(|c| c["whirl"] == "forward"));
    let rpm: Vec<f64> = cs.iter().map(|c| c["rpm"].as_f64().unwrap()).collect();
    assert!(rpm.windows(2).all(|w| w[0] <= w[1]), "ascending");
    let f = v["natural_frequencies_hz"].as_array().unwrap();
    assert!(f[0].as_f64().unwrap() > 60.0 && f[0].as_f64().unwrap() < 75.0);
}

#[test]
fn simulate_writes_csv_and_plot_atomically() {
    let csv = tmp("run.csv");
    let svg = tmp("run.svg");
    let out = bin()
        .args([
            "simulate",
            "--rpm",
            "4000",
            "--kb1-ratio",
            "0.0055",
            "--settle",
            "0.1",
            "--duration",
            "0.2",
        ])
        .arg("--out")
        .arg(&csv)
        .arg("--plot")
        .arg(&svg)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "t_s,n6y_um,n6z_um,ped_left_y_um");
    assert_eq!(lines.count(), 2048);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["probes"][0]["pp_um"].as_f64().unwrap() > 0.0);
    // The given speed, exactly (the modal map once printed 3999.9999999999995).
    assert_eq!(v["rpm"].as_f64(), Some(4000.0));
    // No temporary files left behind.
    let leftovers: Vec<_> = std::fs::read_dir(csv.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

fn expect_usage_error(args: &[&str], needle: &str) {
    let out = bin().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(
        err.contains(needle),
        "{args:?}: stderr `{err}` lacks `{needle}`"
    );
    assert!(!err.contains("panicked"), "{err}");
}

/// Options over a fixed set refuse any other value with exit 2, naming the option and
/// listing the accepted values; the accepted aliases still parse (the run then fails later,
/// on the deliberately bad range or the missing file, not on the option).
#[test]
fn fixed_set_options_list_their_values() {
    for (args, values) in [
        (
            &["simulate", "--solver", "fast"][..],
            "auto, reference, modal",
        ),
        (&["simulate", "--law", "linear"][..], "continuous, secant"),
        (&["reproduce", "--law", "linear"][..], "continuous, secant"),
        (
            &["study", "damping", "--laws", "continuous,linear"][..],
            "continuous, secant",
        ),
        (
            &["generate", "x.toml", "--signals", "wav"][..],
            "npy, csv, none",
        ),
        (
            &[
                "train",
                "--dataset",
                "d",
                "--out",
                "m.json",
                "--algo",
                "xgb",
            ][..],
            "rf, knn, tree, nb, logistic, svm, linfa-tree, baseline, gbt, gbt-ovr, all",
        ),
        (&["diagnose", "s.csv", "--unit", "km"][..], "m, mm, um"),
        (
            &[
                "bifurcation",
                "--range",
                "1:2",
                "--out",
                "b.svg",
                "--param",
                "mass",
            ][..],
            "kb1-ratio, rpm, kb, delta1",
        ),
    ] {
        let option = args[args.len() - 2];
        let bad = args[args.len() - 1].rsplit(',').next().unwrap();
        expect_usage_error(args, &format!("invalid value '{bad}' for '{option} <"));
        expect_usage_error(args, values);
    }
    expect_usage_error(
        &["diagnose", "/nonexistent/s.csv", "--unit", "µm"],
        "cannot read",
    );
    for p in ["speed", "delta1-um"] {
        expect_usage_error(
            &[
                "bifurcation",
                "--param",
                p,
                "--range",
                "2:1",
                "--out",
                "b.svg",
            ],
            "--range must be LO:HI",
        );
    }
}

#[test]
fn bad_input_exits_2_with_a_located_message() {
    expect_usage_error(&["modal", "--preset", "nope"], "unknown preset `nope`");
    expect_usage_error(&["modal", "--speeds", "0:x:10"], "`x` is not a number");
    expect_usage_error(
        &["modal", "--model", "/nonexistent/rotor.toml"],
        "/nonexistent/rotor.toml",
    );
    expect_usage_error(
        &["simulate", "--kb1-ratio", "2"],
        "kb1-ratio must be in (0, 1]",
    );
    expect_usage_error(&["simulate", "--rpm=-5"], "rpm must be in");
    expect_usage_error(&["simulate", "--steps-per-rev", "3"], "steps_per_rev");
    expect_usage_error(
        &["simulate", "--delta1-um=-3"],
        "pedestals[0].looseness.delta1_m must be > 0 m",
    );
    let bad = tmp("bad.toml");
    std::fs::write(&bad, "schema_version = 1\nname = 3\n").unwrap();
    expect_usage_error(&["modal", "--model", bad.to_str().unwrap()], "bad.toml");
}

/// An error keeps its source, and the printed chain shows each cause once: the io error
/// that a message already names is not repeated after it.
#[test]
fn error_chain_prints_each_cause_once() {
    for args in [
        &["simulate", "--model", "/nonexistent/rotor.toml"][..],
        &[
            "train",
            "--dataset",
            "/nonexistent",
            "--out",
            "/nonexistent/m.rdxm",
        ][..],
        &["features", "/nonexistent/signal.csv"][..],
    ] {
        let out = bin().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.matches("os error").count(), 1, "{args:?}: {err}");
    }
}
