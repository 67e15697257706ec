//! `rotordx diagnose` end to end on the shipped examples and on bad input (exit codes,
//! located messages, no panics, nothing half-written).

use crate::common::{
    bin, example, output_of, scratch, simulate_node6, stdout_of, tmp_file, write_dataset,
    write_z_mirrored, Rng,
};
use rotordx::diagnose::ReferenceRanges;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    tmp_file("diag", name)
}

fn diagnose_json(args: &[&str]) -> serde_json::Value {
    serde_json::from_slice(&stdout_of(bin().arg("diagnose").args(args).arg("--json"))).unwrap()
}

/// `diagnose PATH ARGS --json`: the report and the notes on stderr.
fn diagnose_noted(path: &Path, args: &[&str]) -> (serde_json::Value, String) {
    let (stdout, notes) = output_of(bin().arg("diagnose").arg(path).args(args).arg("--json"));
    (serde_json::from_slice(&stdout).unwrap(), notes)
}

/// The data rows of the README example `severe.csv` (t_s, n6y_um, n6z_um), as cells.
fn severe_rows() -> Vec<Vec<String>> {
    std::fs::read_to_string(example("severe.csv"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("t_s"))
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

/// `diagnose --json` lists the class probabilities tight → slight → moderate → severe
/// (the severity order, not the alphabet), and so does `--windows --json`.
#[test]
fn json_probabilities_are_in_severity_order() {
    for extra in [vec![], vec!["--windows", "0.5"]] {
        let out = stdout_of(
            bin()
                .arg("diagnose")
                .arg(example("moderate.csv"))
                .args(&extra)
                .arg("--json"),
        );
        let text = String::from_utf8(out).unwrap();
        let at = text.find("\"probabilities\"").expect("probabilities");
        let pos: Vec<usize> = ["tight", "slight", "moderate", "severe"]
            .iter()
            .map(|c| at + text[at..].find(&format!("\"{c}\"")).expect(c))
            .collect();
        assert!(pos.windows(2).all(|w| w[0] < w[1]), "{extra:?}: {pos:?}");
    }
}

/// The examples are simulated at known fault states (reference: the simulator's labels).
/// The tight machine must read tight; every loose one must read loose (not tight) with its
/// true class among the two most probable (the shipped model confuses adjacent severities,
/// see models/classifiers/README.md).
#[test]
fn examples_are_diagnosed_with_their_class() {
    let cases = [
        ("tight.csv", "tight", vec![]),
        ("slight.csv", "slight", vec![]),
        ("moderate.csv", "moderate", vec![]),
        ("severe.csv", "severe", vec![]),
        ("severe_y_only.csv", "severe", vec![]),
        ("moderate_tacho.csv", "moderate", vec![]),
        ("severe_logger.csv", "severe", vec!["--rpm", "5000"]),
    ];
    for (file, truth, extra) in cases {
        let path = example(file);
        let mut args = vec![path.as_str()];
        args.extend(extra.iter().copied());
        let v = diagnose_json(&args);
        for key in [
            "severity",
            "probabilities",
            "motion_form",
            "rpm",
            "rpm_source",
            "features",
            "evidence",
            "warnings",
        ] {
            assert!(v.get(key).is_some(), "{file}: missing `{key}`");
        }
        let mut probs: Vec<(String, f64)> = v["probabilities"]
            .as_object()
            .unwrap()
            .iter()
            .map(|(k, p)| (k.clone(), p.as_f64().unwrap()))
            .collect();
        probs.sort_by(|a, b| b.1.total_cmp(&a.1));
        let sum: f64 = probs.iter().map(|p| p.1).sum();
        assert!(
            (sum - 1.0).abs() < 1e-6,
            "{file}: probabilities sum to {sum}"
        );
        if truth == "tight" {
            assert_eq!(v["severity"], "tight", "{file}");
        } else {
            assert_ne!(v["severity"], "tight", "{file}: looseness missed");
            assert!(
                probs[..2].iter().any(|p| p.0 == truth),
                "{file}: {truth} not in the top two {probs:?}"
            );
        }
    }
    let v = diagnose_json(&[&example("moderate_tacho.csv")]);
    assert_eq!(v["rpm_source"], "tacho");
    assert!((v["rpm"].as_f64().unwrap() - 3000.0).abs() < 3.0);
    let v = diagnose_json(&[&example("severe_y_only.csv")]);
    assert!(v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("no horizontal channel")));
}

/// Reference: the speeds the examples were simulated at (`dataset::examples::EXAMPLES`).
/// Without `--rpm`, the `# speed_hz` line or the tacho column, the speed read from the
/// spectrum is within 0.1 % — the P-5 logger record included, whose X/5 line is twice its
/// 1X (it was read as 1000 rev/min before the two-channel family search).
#[test]
fn example_speeds_are_estimated_without_rpm() {
    for ex in rotordx::dataset::EXAMPLES {
        let text = std::fs::read_to_string(example(ex.file)).unwrap();
        let stripped: String = text
            .split_inclusive('\n')
            .filter(|l| !l.contains("speed_hz"))
            .map(|l| match l.find(",tacho_V") {
                Some(_) => l.replacen(",tacho_V", "", 1),
                None if ex.file.contains("tacho") && !l.starts_with('#') => {
                    let cut = l.rfind(',').unwrap();
                    format!("{}\n", &l[..cut])
                }
                None => l.to_string(),
            })
            .collect();
        let path = tmp(&format!("nospeed_{}", ex.file));
        std::fs::write(&path, stripped).unwrap();
        let v = diagnose_json(&[path.to_str().unwrap()]);
        let rpm = v["rpm"].as_f64().unwrap();
        assert_eq!(v["rpm_source"], "estimated", "{}", ex.file);
        assert!(
            (rpm / ex.rpm - 1.0).abs() < 1e-3,
            "{}: estimated {rpm} rev/min, true {}",
            ex.file,
            ex.rpm
        );
    }
}

#[test]
fn html_report_and_plot_are_written() {
    let html = tmp("r.html");
    let svg = tmp("r.svg");
    let out = bin()
        .args(["diagnose", &example("severe.csv"), "--report"])
        .arg(&html)
        .arg("--plot")
        .arg(&svg)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let h = std::fs::read_to_string(&html).unwrap();
    assert!(h.starts_with("<!DOCTYPE html>") && h.contains("<svg") && h.contains("Severity"));
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("severity:") && text.contains("evidence"),
        "{text}"
    );
}

fn expect_exit_2(file: &std::path::Path, extra: &[&str], needle: &str) {
    let out = bin()
        .arg("diagnose")
        .arg(file)
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{}: {err}", file.display());
    assert!(
        err.contains(needle),
        "{}: `{err}` lacks `{needle}`",
        file.display()
    );
    assert!(!err.contains("panicked"));
}

#[test]
fn bad_inputs_exit_2_with_the_location() {
    let w = |name: &str, bytes: &[u8]| {
        let p = tmp(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    expect_exit_2(&w("empty.csv", b""), &[], "empty.csv");
    expect_exit_2(&w("header.csv", b"t_s,y_um\n"), &[], "header.csv");
    let mut rows = String::from("t_s,y_um\n");
    for i in 0..2000 {
        rows.push_str(&format!(
            "{},{}\n",
            i as f64 / 1000.0,
            if i == 700 {
                "abc".to_string()
            } else {
                format!("{}", (i as f64 * 0.4).sin())
            }
        ));
    }
    expect_exit_2(&w("cell.csv", rows.as_bytes()), &[], "cell.csv:702:2");
    expect_exit_2(
        &w("nan.csv", b"t_s,y_um\n0,1\n0.001,NaN\n0.002,1\n"),
        &[],
        "nan.csv",
    );
    expect_exit_2(
        &w("back.csv", b"t_s,y_um\n0,1\n0.002,1\n0.001,1\n0.003,1\n"),
        &[],
        "back.csv:4",
    );
    expect_exit_2(
        &w("vel.csv", b"t_s,y_mm_s\n0,1\n0.001,2\n"),
        &[],
        "velocity",
    );
    expect_exit_2(
        &w("bin.csv", &[0u8, 159, 146, 150, 255, 0, 1, 2]),
        &[],
        "bin.csv",
    );
    expect_exit_2(&tmp(""), &[], "directory");
    expect_exit_2(
        std::path::Path::new("/nonexistent/signal.csv"),
        &[],
        "/nonexistent/signal.csv",
    );
    expect_exit_2(
        std::path::Path::new(&example("tight.csv")),
        &["--rpm", "50"],
        "--rpm must be in 100–30000",
    );
    let mut zero = String::from("t_s,y_um\n");
    for i in 0..4000 {
        zero.push_str(&format!("{},0\n", i as f64 / 2000.0));
    }
    let p = w("zero.csv", zero.as_bytes());
    let out = bin()
        .arg("diagnose")
        .arg(&p)
        .args(["--rpm", "3000"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "all-zero signal: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A record with only a horizontal channel is refused (exit 2, the columns found and the
/// `--y` option named) instead of being diagnosed as if z were vertical; `--y z` accepts it.
#[test]
fn horizontal_only_records_need_y() {
    let text = std::fs::read_to_string(example("tight.csv")).unwrap();
    for (name, keep) in [("z_only.csv", "z_um"), ("n6z_only.csv", "n6z_um")] {
        let z_only: String = text
            .lines()
            .filter(|l| !l.starts_with('#'))
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                let z = if f[2] == "n6z_um" { keep } else { f[2] };
                format!("{},{z}\n", f[0])
            })
            .collect();
        let p = tmp(name);
        std::fs::write(&p, &z_only).unwrap();
        expect_exit_2(&p, &["--rpm", "4000"], keep);
        expect_exit_2(&p, &["--rpm", "4000"], "--y");
        let ch = keep.trim_end_matches("_um");
        let v = diagnose_json(&[p.to_str().unwrap(), "--rpm", "4000", "--y", ch]);
        assert_eq!(v["rpm"].as_f64(), Some(4000.0), "the given speed, exactly");
    }
}

#[test]
fn gigantic_values_are_refused() {
    let p = tmp("huge.csv");
    let mut s = String::from("t_s,y_m\n");
    for i in 0..4000 {
        s.push_str(&format!(
            "{},{}\n",
            i as f64 / 2000.0,
            5.0 * (i as f64 * 0.2).sin()
        ));
    }
    std::fs::write(&p, s).unwrap();
    expect_exit_2(&p, &["--rpm", "3000"], "not a shaft displacement");
}

/// The embedded model passes the full checksum verification (which the fast embedded
/// load path skips) and expects exactly the running extractor's features.
#[test]
fn embedded_model_verifies_and_matches_the_feature_set() {
    let full = rotordx::classify::ModelArtifact::from_bytes(
        rotordx::diagnose::DEFAULT_MODEL_BYTES,
        "embedded",
    )
    .unwrap();
    rotordx::diagnose::check_model(&full).unwrap();
    let fast = rotordx::diagnose::default_model().unwrap();
    let x: Vec<f64> = (0..full.feature_names.len())
        .map(|i| i as f64 * 0.01)
        .collect();
    assert_eq!(
        full.predict(&x).unwrap().probabilities,
        fast.predict(&x).unwrap().probabilities
    );
}

// ---------------------------------------------------------------- reference ranges

/// A labelled table with two features whose tight rows are known by construction:
/// row i has class i % 4, `f_a` = i, `f_b` = 100 + 2i, rpm 1000 + 10 i.
fn ranges_dataset() -> rotordx::classify::Dataset {
    let n = 24;
    let x = ndarray::Array2::from_shape_fn((n, 2), |(i, j)| {
        if j == 0 {
            i as f64
        } else {
            100.0 + 2.0 * i as f64
        }
    });
    let labels = (0..n)
        .map(|i| rotordx::dataset::Severity::ALL[i % 4])
        .collect();
    rotordx::classify::Dataset::new(
        x,
        vec!["f_a".into(), "f_b".into()],
        labels,
        (0..n as u64).collect(),
    )
    .unwrap()
    .with_rpm((0..n).map(|i| 1000.0 + 10.0 * i as f64).collect())
    .unwrap()
}

/// Reference: the percentiles of the tight rows (i = 0, 4, …, 20) by hand, linear
/// interpolation between order statistics; the same after shuffling labels.csv rows, which
/// only a join by id gives.
#[test]
fn reference_ranges_join_labels_by_id() {
    let dir = scratch("ranges", "shuffled");
    write_dataset(&dir, &ranges_dataset());
    let ordered = ReferenceRanges::from_dataset(&dir).unwrap();
    // f_a over the tight rows: 0, 4, 8, 12, 16, 20 → p5 at position 0.25 → 1, p50 = 10,
    // p95 at position 4.75 → 19; f_b = 100 + 2·f_a.
    let near = |got: [f64; 5], want: [f64; 5]| {
        assert!(
            got.iter().zip(&want).all(|(g, w)| (g - w).abs() <= 1e-9),
            "{got:?} ≠ {want:?}"
        );
    };
    let r = |f: &str| {
        let a = ordered.features[f];
        [a.healthy_p5, a.healthy_p50, a.healthy_p95, a.min, a.max]
    };
    near(r("f_a"), [1.0, 10.0, 19.0, 0.0, 23.0]);
    near(r("f_b"), [102.0, 120.0, 138.0, 100.0, 146.0]);
    assert_eq!(ordered.rpm, (1000.0, 1230.0));

    let text = std::fs::read_to_string(dir.join("labels.csv")).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let mut rows = lines.split_off(1);
    Rng::from_seed(13).shuffle(&mut rows);
    assert_ne!(
        rows,
        text.lines().skip(1).collect::<Vec<_>>(),
        "the shuffle moved rows"
    );
    lines.extend(rows);
    std::fs::write(dir.join("labels.csv"), lines.join("\n") + "\n").unwrap();
    assert_eq!(ReferenceRanges::from_dataset(&dir).unwrap(), ordered);
}

/// A signal without a labels row, or with two, is an error naming the file, line and id.
#[test]
fn reference_ranges_refuse_a_missing_or_duplicate_id() {
    let dir = scratch("ranges", "missing");
    write_dataset(&dir, &ranges_dataset());
    let text = std::fs::read_to_string(dir.join("labels.csv")).unwrap();
    let missing: String = text
        .split_inclusive('\n')
        .filter(|l| !l.starts_with("s5,"))
        .collect();
    std::fs::write(dir.join("labels.csv"), &missing).unwrap();
    let e = ReferenceRanges::from_dataset(&dir).unwrap_err().to_string();
    // s5 is data line 6 of features.csv, after the header: line 7.
    assert!(e.contains("features.csv:7:") && e.contains("`s5`"), "{e}");
    assert!(e.contains("no row in labels.csv"), "{e}");

    let s5 = text.lines().find(|l| l.starts_with("s5,")).unwrap();
    std::fs::write(dir.join("labels.csv"), format!("{text}{s5}\n")).unwrap();
    let e = ReferenceRanges::from_dataset(&dir).unwrap_err().to_string();
    assert!(
        e.contains("labels.csv:26:") && e.contains("duplicate id `s5`"),
        "{e}"
    );
}

// ---------------------------------------------------------------- the diagnose figure

/// The points of every `<polyline>` drawn in `stroke` (plotters' SVG output), in pixels.
fn polylines(svg: &str, stroke: &str) -> Vec<Vec<(f64, f64)>> {
    svg.split("<polyline")
        .skip(1)
        .filter(|p| p.split("/>").next().unwrap_or("").contains(stroke))
        .map(|p| {
            let pts = p
                .split("points=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            pts.split_whitespace()
                .map(|xy| {
                    let (x, y) = xy.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

/// Reference: a circle must be drawn round. A circular orbit of radius 4 µm beside a y-range
/// set by a 12 µm-wide waveform spans the same number of pixels across as down; the spectrum
/// axis is in orders and the three lines built into the signal (1X/3, 1X, 2X) are named.
#[test]
fn diagnose_figure_has_an_order_axis_with_named_lines_and_a_round_orbit() {
    use rotordx::plot::{to_svg_string, ResponseFigure};
    use std::f64::consts::TAU;
    let (fs, speed, n) = (3200.0, 50.0, 64 * 150);
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let y_um: Vec<f64> = t
        .iter()
        .map(|t| {
            6.0 + 4.0 * (TAU * speed * t).cos()
                + 2.0 * (TAU * speed / 3.0 * t).cos()
                + 1.0 * (TAU * 2.0 * speed * t).cos()
        })
        .collect();
    let spectrum = rotordx::signal::SpectrumPlanner::new().line_spectrum(&y_um, fs, speed);
    // The orbit: y ∈ 10 ± 4 µm, z ∈ 0 ± 4 µm; y_um's own range (≈ −1 … 13 µm) is wider.
    let orbit_y: Vec<f64> = t
        .iter()
        .map(|t| 10.0 + 4.0 * (TAU * speed * t).cos())
        .collect();
    let orbit_z: Vec<f64> = t.iter().map(|t| 4.0 * (TAU * speed * t).sin()).collect();
    let fig = ResponseFigure {
        title: "figure test".into(),
        t: t.clone(),
        y_um: orbit_y,
        z_um: Some(orbit_z),
        spectrum,
        rpm: speed * 60.0,
        marks: vec![],
    };
    let svg = to_svg_string(&fig, (900, 1000)).unwrap();
    let texts: Vec<&str> = svg
        .split("<text")
        .skip(1)
        .filter_map(|t| {
            t.split_once('>')
                .and_then(|(_, r)| r.split("</text>").next())
        })
        .map(str::trim)
        .collect();
    assert!(
        texts.iter().any(|t| t.starts_with("order (× rotor speed")),
        "no order axis: {texts:?}"
    );
    for name in ["1X", "X/3", "2X"] {
        assert!(texts.contains(&name), "line {name} not labelled: {texts:?}");
    }
    assert!(
        !texts.contains(&"3X"),
        "a line that is not there is labelled"
    );

    let orbit = polylines(&svg, "#FF0000");
    assert_eq!(orbit.len(), 1);
    let ext = |k: usize| {
        let v = orbit[0].iter().map(|p| if k == 0 { p.0 } else { p.1 });
        let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
            (l.min(x), h.max(x))
        });
        (lo, hi)
    };
    let ((x0, x1), (y0, y1)) = (ext(0), ext(1));
    // 8 µm across on ≈ 270 px: pixel rounding moves each edge by ≤ 1 px.
    assert!(y1 - y0 > 100.0, "orbit too small: {} px", y1 - y0);
    assert!(
        ((x1 - x0) - (y1 - y0)).abs() <= 2.0,
        "orbit {} px wide, {} px tall",
        x1 - x0,
        y1 - y0
    );
    // Centred: the orbit's centre is the middle of the orbit panel's plotting area
    // (x: 8 + 56 … 900 − 8 px).
    let xc = (x0 + x1) / 2.0;
    assert!(
        (xc - (8.0 + 56.0 + 900.0 - 8.0) / 2.0).abs() <= 2.0,
        "orbit centred at x = {xc} px"
    );
}

/// `--baseline`: the tight example against itself is unchanged and stays tight; the
/// severe example of the same machine at the same speed (reference: the simulator's
/// labels — same preset, speed and unbalance, k_b1/k_b 1 vs 0.0055) has a changed 1X
/// response and reads loose; a baseline at another speed is refused for the 1X comparison.
#[test]
fn baseline_comparison_separates_the_same_machine_tight_and_loose() {
    let (tight, severe) = (example("tight.csv"), example("severe.csv"));
    let (t, s) = (tight.as_str(), severe.as_str());
    let same = diagnose_json(&[t, "--baseline", t, "--rpm", "4000"]);
    assert_eq!(same["baseline"]["changed"], false, "{}", same["baseline"]);
    assert_eq!(same["severity"], "tight");
    let loose = diagnose_json(&[s, "--baseline", t, "--rpm", "4000"]);
    assert_eq!(loose["baseline"]["changed"], true, "{}", loose["baseline"]);
    assert_ne!(loose["severity"], "tight");
    assert!(!loose["baseline"]["findings"].as_array().unwrap().is_empty());
    // The record-only diagnosis has no baseline block.
    assert!(diagnose_json(&[t])["baseline"].is_null());
}

/// A noise-free simulation of a tight machine is linear (reference: physics — with
/// k_b1 = k_b the model is linear and unbalance forces only 1X), so its numerically tiny
/// non-1X lines (≈ 10⁻⁵ of 1X: the residual transient) are no looseness evidence: the line
/// test alone flags them, the −60 dB content floor of the evidence gate does not.
#[test]
fn a_noise_free_tight_simulation_reads_tight() {
    let out = tmp("noise_free_tight.csv");
    let sim = bin()
        .args([
            "simulate",
            "--rpm",
            "4000",
            "--kb1-ratio",
            "1",
            "--settle",
            "1",
        ])
        .args(["--duration", "1", "--fs", "5120", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let p = out.to_str().unwrap();
    let d = diagnose_json(&[p, "--y", "n6y", "--z", "n6z", "--rpm", "4000"]);
    assert_eq!(d["severity"], "tight", "{}", d["probabilities"]);
    assert_eq!(d["nonlinearity"]["robust"]["present"], false);
    assert!(d["loose_probability"].as_f64().unwrap() < 0.2);
}

/// The library refuses a speed outside the accepted range and zero revolutions, before
/// any analysis, with an input error naming the parameter.
#[test]
fn diagnose_params_are_validated_in_the_library() {
    use rotordx::diagnose::{DiagnoseError, DiagnoseParams};
    for rpm in [50.0, 40_000.0, f64::NAN] {
        let p = DiagnoseParams {
            rpm: Some(rpm),
            ..DiagnoseParams::default()
        };
        let e = p.validate().unwrap_err();
        assert!(
            matches!(&e, DiagnoseError::Input(m) if m.contains("rpm")),
            "{e}"
        );
    }
    let p = DiagnoseParams {
        last_revs: Some(0),
        ..DiagnoseParams::default()
    };
    assert!(matches!(p.validate(), Err(DiagnoseError::Input(m)) if m.contains("last_revs")));
    let ok = DiagnoseParams {
        rpm: Some(4000.0),
        last_revs: Some(20),
        ..DiagnoseParams::default()
    };
    assert!(ok.validate().is_ok());
}

/// One exit-code rule: each stage error says whether the input is at fault, and the
/// crate-level error keeps that answer and the source.
#[test]
fn stage_errors_classify_input_and_keep_their_source() {
    use rotordx::dynamics::DynamicsError;
    use std::error::Error as _;
    let diverged = DynamicsError::Diverged {
        step: 3,
        time: 0.1,
        what: "NaN".into(),
    };
    assert!(!rotordx::Error::from(diverged).is_input());
    let probe = DynamicsError::UnknownProbe("n9".into(), "n6".into());
    assert!(rotordx::Error::from(probe).is_input());
    // A baseline failure is input when its cause is, and the cause is its source.
    let inner = rotordx::diagnose::DiagnoseError::Input("too short".into());
    let e = rotordx::diagnose::DiagnoseError::Baseline(Box::new(inner));
    assert!(e.is_input());
    assert_eq!(e.to_string(), "baseline: too short");
    assert_eq!(
        e.source().map(|s| s.to_string()).as_deref(),
        Some("too short")
    );
    let model = rotordx::diagnose::DiagnoseError::Model("broken".into());
    assert!(!rotordx::Error::from(model).is_input());
}

/// A severity model that answers fixed class probabilities.
struct StubModel(Vec<(String, f64)>);

impl rotordx::diagnose::SeverityModel for StubModel {
    fn feature_names(&self) -> Vec<String> {
        vec!["pp_m".into(), "nl_score".into()]
    }
    fn probabilities(
        &self,
        _features: &[f64],
    ) -> Result<Vec<(String, f64)>, rotordx::classify::ClassifyError> {
        Ok(self.0.clone())
    }
    fn describe(&self) -> String {
        "stub".into()
    }
}

impl StubModel {
    /// A stub answering the four severities with `p` (tight, slight, moderate, severe).
    fn severities(p: [f64; 4]) -> Self {
        StubModel(
            rotordx::dataset::Severity::NAMES
                .iter()
                .zip(p)
                .map(|(n, p)| (n.to_string(), p))
                .collect(),
        )
    }
}

/// The severe example (an X/3 family: robust line evidence, so the gate keeps a stub's
/// probabilities), the shipped reference ranges and the default checked parameters.
fn severe_example_setup() -> (
    rotordx::signal::Signal,
    rotordx::diagnose::ReferenceRanges,
    rotordx::diagnose::ValidDiagnoseParams,
) {
    let path = example("severe.csv");
    let bytes = std::fs::read(&path).unwrap();
    let signal =
        rotordx::signal::read_csv(&bytes, &path, &rotordx::signal::ReadOptions::default()).unwrap();
    let ranges = rotordx::diagnose::default_ranges().unwrap();
    let params = rotordx::diagnose::DiagnoseParams::default()
        .validate()
        .unwrap();
    (signal, ranges, params)
}

/// The library's `diagnose` with a stub model: the severity is the most probable class
/// after the evidence gate, typed; the line evidence of the severe example (an X/3 family)
/// keeps the stub's looseness odds; a class that is not a severity, or none, is a model
/// failure (not the input's).
#[test]
fn library_diagnose_with_a_stub_model() {
    use rotordx::dataset::Severity;
    use rotordx::diagnose::diagnose;
    let (signal, ranges, params) = severe_example_setup();
    let r = diagnose(
        &signal,
        &StubModel::severities([0.1, 0.2, 0.6, 0.1]),
        &ranges,
        &params,
    )
    .unwrap();
    assert_eq!(r.severity, Severity::Moderate);
    assert_eq!(r.action, rotordx::diagnose::action_of(Severity::Moderate));
    assert!(
        r.nonlinearity.robust.present,
        "the X/3 family is robust evidence"
    );
    assert!(
        (r.loose_probability - 0.9).abs() < 1e-9,
        "{}",
        r.loose_probability
    );
    assert_eq!(r.motion_form.to_string(), "P-3");
    assert_eq!(r.model, "stub");
    let v = serde_json::to_value(&r).unwrap();
    assert_eq!(v["severity"], "moderate");
    assert_eq!(v["rpm_source"], "given");
    for bad in [StubModel(vec![("loose".into(), 1.0)]), StubModel(vec![])] {
        let e = diagnose(&signal, &bad, &ranges, &params).unwrap_err();
        assert!(!e.is_input(), "{e}");
        assert!(e.to_string().starts_with("model: "), "{e}");
    }
}

/// A record whose class reads tight while P(loose) ≥ ½ (the loose share spread over the
/// three severities) is reported as suspect: a warning and the monitoring action, not
/// "none". Below ½ it is plainly tight. (The severe example carries line evidence, so the
/// gate leaves the stub's probabilities as they are.)
#[test]
fn tight_class_with_p_loose_above_one_half_is_suspect() {
    use rotordx::dataset::Severity;
    use rotordx::diagnose::{action_of, diagnose, SUSPECT_ACTION};
    let (signal, ranges, params) = severe_example_setup();
    let stub = StubModel::severities;
    let r = diagnose(&signal, &stub([0.37, 0.14, 0.21, 0.28]), &ranges, &params).unwrap();
    assert_eq!(r.severity, Severity::Tight);
    assert!((r.loose_probability - 0.63).abs() < 1e-9);
    assert_eq!(r.action, SUSPECT_ACTION);
    assert!(
        r.warnings
            .iter()
            .any(|w| w.starts_with("suspect: P(loose) 63 %")),
        "{:?}",
        r.warnings
    );

    let r = diagnose(&signal, &stub([0.6, 0.1, 0.2, 0.1]), &ranges, &params).unwrap();
    assert_eq!(r.severity, Severity::Tight);
    assert_eq!(r.action, action_of(Severity::Tight));
    assert!(
        !r.warnings.iter().any(|w| w.starts_with("suspect")),
        "{:?}",
        r.warnings
    );
}

/// A linear machine's (y, z) record at 5120 Hz and 4000 rev/min, `n` samples: unbalance
/// 1X (0.8 µm vertical, 0.5 µm horizontal, forward) and a misalignment 2X of `a2` µm
/// vertical and 0.8·`a2` horizontal, with 30 dB noise seeded by `seed` and `seed + 40`.
fn strong_2x_record(n: usize, a2: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    use crate::common::synth::{add_noise, line, synth};
    let (fs, speed, um) = (5120.0, 4000.0 / 60.0, 1e-6);
    let mut y = synth(
        fs,
        speed,
        n,
        &[line(1.0, 1.0, 0.8 * um, 0.0), line(2.0, 1.0, a2 * um, 0.7)],
    );
    let mut z = synth(
        fs,
        speed,
        n,
        &[
            line(1.0, 1.0, 0.5 * um, -std::f64::consts::FRAC_PI_2),
            line(2.0, 1.0, 0.8 * a2 * um, 2.0),
        ],
    );
    add_noise(&mut y, 30.0, seed);
    add_noise(&mut z, 30.0, seed + 40);
    (y, z)
}

/// Reference: physics and the construction of the record. A linear machine driven at 1X
/// (unbalance) and 2X (misalignment) has no looseness, and its speed is the 1X by
/// construction. When its 2X is as strong as (or stronger than) its 1X on both channels, a
/// spectrum alone fits the speed 2X as well, and read there the true 1X looks like an X/2
/// subharmonic. `diagnose` without `--rpm` must read it tight at the true speed and say
/// the speed was ambiguous (before the second reading it read *slight* at 8000 rev/min).
#[test]
fn a_healthy_record_with_a_strong_2x_reads_tight_without_rpm() {
    use crate::common::synth::sig_yz;
    use rotordx::diagnose::{default_model, default_ranges, diagnose, DiagnoseParams};
    let model = default_model().unwrap();
    let ranges = default_ranges().unwrap();
    let params = DiagnoseParams::default().validate().unwrap();
    let fs = 5120.0;
    let n = (2.0 * fs) as usize;
    for (i, a2) in [0.3, 0.6, 1.2, 2.0].into_iter().enumerate() {
        let (y, z) = strong_2x_record(n, a2, 40 + i as u64);
        let r = diagnose(&sig_yz(fs, y, z), &model, &ranges, &params).unwrap();
        assert_eq!(
            r.severity,
            rotordx::dataset::Severity::Tight,
            "2X/1X {a2}: {:?}",
            r.warnings
        );
        assert!(
            (r.rpm / 4000.0 - 1.0).abs() < 1e-3,
            "2X/1X {a2}: read at {} rev/min",
            r.rpm
        );
        if a2 >= 1.0 {
            assert!(
                r.warnings.iter().any(|w| w.starts_with("speed ambiguous")),
                "2X/1X {a2}: {:?}",
                r.warnings
            );
        }
    }
}

/// The same machine on a record whose clock starts late (t0 = 2.0137 s, 60.5 revolutions
/// at the true speed): the second reading, at the estimator's runner-up speed, must place
/// its angle grid from the record's start, where 60 whole revolutions fit, as it does for
/// the record starting at 0. (An origin at t = 0 would start the grid 0.75 revolution into
/// the record, leave 59 and analyse 48.)
#[test]
fn the_second_reading_of_a_late_starting_record_keeps_its_revolutions() {
    use rotordx::diagnose::{default_model, default_ranges, diagnose, DiagnoseParams};
    use rotordx::signal::{Channel, LengthUnit, Signal};
    let model = default_model().unwrap();
    let ranges = default_ranges().unwrap();
    let params = DiagnoseParams::default().validate().unwrap();
    let (fs, speed) = (5120.0, 4000.0 / 60.0);
    let (y, z) = strong_2x_record((60.5 * fs / speed) as usize, 2.0, 43);
    let record = |t0: f64| {
        Signal::new(
            fs,
            t0,
            vec![
                Channel::from_metres("y", LengthUnit::Um, y.clone()),
                Channel::from_metres("z", LengthUnit::Um, z.clone()),
            ],
        )
        .unwrap()
    };
    for t0 in [0.0, 2.0137] {
        let r = diagnose(&record(t0), &model, &ranges, &params).unwrap();
        assert!(
            (r.rpm / 4000.0 - 1.0).abs() < 1e-3,
            "t0 {t0}: read at {} rev/min, {:?}",
            r.rpm,
            r.warnings
        );
        assert!(
            r.warnings.iter().any(|w| w.starts_with("speed ambiguous")),
            "t0 {t0}: {:?}",
            r.warnings
        );
        assert_eq!(r.revolutions, 60, "t0 {t0}");
    }
}

/// Reference: mirror symmetry. A healthy machine spinning the other way (its horizontal
/// probe read with the opposite sign) is still a linear, healthy machine; its 1X orbit
/// whirls backward in the y→z sense, which on the training machines' spin sense is a
/// looseness cue. Read as it stands (`--spin y-to-z`), the mirrored record at 2750 rev/min
/// reads loose; `diagnose` also reads it mirrored back and reports that reading, with a
/// warning; `--spin z-to-y` reads it exactly as the unmirrored record. (At 3000 rev/min,
/// the speed used before, the record now reads tight as it stands, P(loose) 0.49, so the
/// re-reading no longer triggers there.)
#[test]
fn a_healthy_machine_of_the_other_spin_sense_is_not_suspected() {
    let (out, mirror) = (tmp("spin_tight.csv"), tmp("spin_tight_mirrored.csv"));
    simulate_node6(&out, "2750", "1");
    write_z_mirrored(&out, &mirror);
    let args = ["--y", "n6y", "--z", "n6z", "--rpm", "2750"];
    let p = out.to_str().unwrap();
    let d = diagnose_json(&[&[p][..], &args[..]].concat());
    assert_eq!(d["severity"], "tight");
    assert_eq!(d["features"]["orbit_precession"], 1.0);
    let m = mirror.to_str().unwrap();
    let d = diagnose_json(&[&[m][..], &args[..]].concat());
    assert_eq!(d["severity"], "tight", "{}", d["probabilities"]);
    assert!(
        d["loose_probability"].as_f64().unwrap() < 0.5,
        "{}",
        d["loose_probability"]
    );
    let warnings = d["warnings"].to_string();
    assert!(warnings.contains("spin sense"), "{warnings}");
    assert_eq!(d["channels"], serde_json::json!(["n6y", "n6z"]));
    // Told the spin sense, the mirrored file is read as the original: the same features.
    let told = diagnose_json(&[&[m][..], &args[..], &["--spin", "z-to-y"][..]].concat());
    let original = diagnose_json(&[&[p][..], &args[..]].concat());
    assert_eq!(told["features"], original["features"]);
    assert_eq!(told["probabilities"], original["probabilities"]);
    assert!(!told["warnings"].to_string().contains("spin sense"));
    // Told the training sense, the backward whirl is taken as it stands, with no re-reading.
    let as_is = diagnose_json(&[&[m][..], &args[..], &["--spin", "y-to-z"][..]].concat());
    assert_eq!(as_is["features"]["orbit_precession"], -1.0);
    assert!(!as_is["warnings"].to_string().contains("spin sense"));
}

/// Reference: scale invariance. Every model input is scale-free, so a file whose columns
/// carry no unit suffix, read as µm with a note, gets the class and probabilities of the same
/// file with `_um` suffixes; a suffix that is no length unit (`_V`, a probe's raw volts) is
/// still refused.
#[test]
fn a_file_without_unit_suffixes_is_read_in_um_with_a_note() {
    let text = std::fs::read_to_string(example("severe.csv")).unwrap();
    let with_header = |h: &str| -> String {
        text.lines()
            .map(|l| {
                if l.starts_with("t_s") {
                    format!("{h}\n")
                } else {
                    format!("{l}\n")
                }
            })
            .collect()
    };
    let (bare, volts) = (tmp("no_units.csv"), tmp("volts.csv"));
    std::fs::write(&bare, with_header("time,y,z")).unwrap();
    std::fs::write(&volts, with_header("t_s,y_V,z_V")).unwrap();
    let want = diagnose_json(&[&example("severe.csv"), "--rpm", "4000"]);
    let (got, notes) = diagnose_noted(&bare, &["--rpm", "4000"]);
    assert!(notes.contains("no unit suffix"), "{notes}");
    assert_eq!(got["severity"], want["severity"]);
    assert_eq!(got["probabilities"], want["probabilities"]);
    assert_eq!(got["pp_um"], want["pp_um"]);
    expect_exit_2(&volts, &[], "unknown unit `V`");
    // An axis as the last word (`disp_y`) is a name without a unit, not a unit `y`.
    let worded = tmp("axis_words.csv");
    std::fs::write(&worded, with_header("time,disp_y,disp_z")).unwrap();
    let got = diagnose_json(&[worded.to_str().unwrap(), "--rpm", "4000"]);
    assert_eq!(got["channels"], serde_json::json!(["disp_y", "disp_z"]));
    assert_eq!(got["probabilities"], want["probabilities"]);
}

/// Reference: the unit definitions. The same record written without unit suffixes in metres
/// (a simulator writing SI) and in millimetres is recognised by its magnitude: the p-p in µm
/// equals the `_um` file's to the 4 significant digits written, and the note names the unit.
#[test]
fn an_unlabelled_file_in_metres_or_mm_is_recognised_by_its_magnitude() {
    let rows = severe_rows();
    let scaled = |factor: f64| -> String {
        let mut out = String::from("time,y,z\n");
        for c in &rows {
            let v: Vec<f64> = c.iter().map(|c| c.parse().unwrap()).collect();
            out += &format!("{},{:.6e},{:.6e}\n", v[0], v[1] * factor, v[2] * factor);
        }
        out
    };
    let want = diagnose_json(&[&example("severe.csv"), "--rpm", "4000"]);
    let want_pp = want["pp_um"].as_f64().unwrap();
    for (name, factor, unit) in [("in_m.csv", 1e-6, "as m,"), ("in_mm.csv", 1e-3, "as mm,")] {
        let path = tmp(name);
        std::fs::write(&path, scaled(factor)).unwrap();
        let (got, note) = diagnose_noted(&path, &["--rpm", "4000"]);
        assert!(note.contains(unit), "{name}: {note}");
        let pp = got["pp_um"].as_f64().unwrap();
        assert!(
            (pp - want_pp).abs() <= 1e-4 * want_pp,
            "{name}: {pp} vs {want_pp}"
        );
        assert_eq!(got["severity"], want["severity"], "{name}");
        // Streamed window by window, the unit comes from the first rows: the same note, and
        // every window's p-p in µm (the record is 1.5 s, three windows of 0.5 s).
        let (got, note) = diagnose_noted(&path, &["--rpm", "4000", "--windows", "0.5"]);
        assert!(note.contains(unit), "{name} streamed: {note}");
        for w in got["windows"].as_array().unwrap() {
            let pp = w["pp_um"].as_f64().unwrap();
            assert!(
                (pp / want_pp - 1.0).abs() < 0.1,
                "{name} window: {pp} vs {want_pp}"
            );
        }
    }
}

/// Reference: the same numbers. A file holding several nodes of a simulated rotor is read at
/// node 6 (the left bearing, the model's probe), whatever the column order: the features and
/// probabilities equal those of the node-6 file, and a note names the column taken.
#[test]
fn a_file_with_several_nodes_is_read_at_node_6() {
    let mut out = String::from("t_s,n1y_um,n1z_um,n6y_um,n6z_um,n15y_um\n");
    for c in severe_rows() {
        let y: f64 = c[1].parse().unwrap();
        out += &format!(
            "{},{:.4},{:.4},{},{},{:.4}\n",
            c[0],
            0.3 * y,
            -y,
            c[1],
            c[2],
            2.0 * y
        );
    }
    let path = tmp("several_nodes.csv");
    std::fs::write(&path, out).unwrap();
    let (got, notes) = diagnose_noted(&path, &["--rpm", "4000"]);
    assert!(notes.contains("`n6y` is analysed"), "{notes}");
    let want = diagnose_json(&[&example("severe.csv"), "--rpm", "4000"]);
    assert_eq!(got["channels"], serde_json::json!(["n6y", "n6z"]));
    assert_eq!(got["features"], want["features"]);
    assert_eq!(got["probabilities"], want["probabilities"]);
}

/// Reference: the sampling theorem of the order analysis (24 samples per revolution). The
/// README example (4000 rev/min, 5120 Hz) kept every 4th sample has 1280 Hz: only speeds up
/// to 1280·60/24 = 3200 rev/min can be searched, so the estimate is uncertain, and the warning
/// says how fast a machine this sampling rate can read.
#[test]
fn an_uncertain_speed_names_the_fastest_speed_the_sampling_rate_allows() {
    let kept: Vec<Vec<String>> = severe_rows().into_iter().step_by(4).collect();
    let mut out = String::from("t_s,n6y_um,n6z_um\n");
    for c in &kept {
        out += &format!("{}\n", c.join(","));
    }
    let t = |c: &[String]| -> f64 { c[0].parse().unwrap() };
    let fs_hz = (kept.len() - 1) as f64 / (t(&kept[kept.len() - 1]) - t(&kept[0]));
    let path = tmp("every_4th.csv");
    std::fs::write(&path, out).unwrap();
    let d = diagnose_json(&[path.to_str().unwrap()]);
    let ceiling = format!("up to {:.0} rev/min", 60.0 * fs_hz / 24.0);
    let w = d["warnings"].to_string();
    assert!(
        w.contains("speed uncertain") && w.contains(&ceiling),
        "{ceiling}: {w}"
    );
}

/// Reference: physics and the measurement chain. A tight rotor under unbalance answers at
/// 1X only; a noise-free record can still carry lines far below −60 dB of 1X (a decaying
/// start-up transient, integration round-off: here a 3X line at −100 dB, exact), which the
/// line test alone calls significant at −log10 p ≫ 3 against a round-off floor. No
/// measurement chain resolves them, so the verdict is "not significant" with the reason
/// given; a loose pedestal's lines (k_b1/k_b = 0.3, ≈ 0.1 of 1X) stay significant.
#[test]
fn lines_below_the_dynamic_range_of_a_measurement_are_not_significant() {
    let sim = |name: &str, kb1_ratio: &str| {
        let out = tmp(name);
        stdout_of(
            bin()
                .args(["simulate", "--rpm", "4000", "--kb1-ratio", kb1_ratio])
                .args(["--settle", "2", "--duration", "1", "--fs", "10240"])
                .args(["--probes", "n6y,n6z", "--out"])
                .arg(&out),
        );
        diagnose_json(&[out.to_str().unwrap(), "--rpm", "4000"])
    };
    let (fs, f) = (10_240.0, 4000.0 / 60.0);
    let mut csv = String::from("t_s,n6y_um,n6z_um\n");
    for i in 0..10_240 {
        let th = std::f64::consts::TAU * f * i as f64 / fs;
        let y = 10.0 * th.cos() + 1e-4 * (3.0 * th + 0.4).cos();
        csv += &format!("{:.9},{y:.12},{:.12}\n", i as f64 / fs, 8.0 * th.sin());
    }
    let path = tmp("tight_with_a_line_at_minus_100_db.csv");
    std::fs::write(&path, csv).unwrap();
    let d = diagnose_json(&[path.to_str().unwrap(), "--rpm", "4000"]);
    let nl = &d["nonlinearity"];
    assert!(nl["score"].as_f64().unwrap() >= 3.0, "{nl}");
    assert!(nl["nl_ratio"].as_f64().unwrap() < 1e-3, "{nl}");
    assert_eq!(nl["significant"], false, "{nl}");
    assert_eq!(nl["below_dynamic_range"], true, "{nl}");
    assert_eq!(d["severity"], "tight");
    // A simulated tight rotor, noise-free: tight, and its residue (if any) not significant.
    let d = sim("noise_free_tight.csv", "1");
    let nl = &d["nonlinearity"];
    assert!(nl["nl_ratio"].as_f64().unwrap() < 1e-3, "{nl}");
    assert_eq!(nl["significant"], false, "{nl}");
    assert_eq!(d["severity"], "tight");
    let d = sim("noise_free_loose.csv", "0.3");
    let nl = &d["nonlinearity"];
    assert!(nl["nl_ratio"].as_f64().unwrap() > 1e-2, "{nl}");
    assert_eq!(nl["significant"], true, "{nl}");
    assert_eq!(nl["below_dynamic_range"], false, "{nl}");
}

/// `--last-revs N` analyses N whole revolutions wherever the record's clock starts: with a
/// given speed the angle grid starts at a strobe (θ ≡ 0 from t = 0), which can fall up to a
/// revolution into the cut. Reference: counting. A record starting at t = 0.0137 s (0.91
/// of a revolution past a strobe at 4000 rev/min) cut to its last 12 and 60 revolutions.
#[test]
fn last_revs_analyses_that_many_revolutions_of_a_late_starting_record() {
    use rotordx::diagnose::{default_model, default_ranges, diagnose, DiagnoseParams};
    use rotordx::signal::{Channel, LengthUnit, RotorSpeed, Signal};
    let (fs, f) = (10_240.0, 4000.0 / 60.0);
    let n = (100.3 * fs / f) as usize;
    let t0 = 0.0137;
    let wave = |ph: f64| -> Vec<f64> {
        (0..n)
            .map(|i| {
                let th = std::f64::consts::TAU * f * (t0 + i as f64 / fs);
                1e-6 * (10.0 * (th + ph).cos() + 2.0 * (0.5 * th).cos())
            })
            .collect()
    };
    let sig = Signal::new(
        fs,
        t0,
        vec![
            Channel::from_metres("y", LengthUnit::Um, wave(0.0)),
            Channel::from_metres("z", LengthUnit::Um, wave(-1.4)),
        ],
    )
    .unwrap()
    .with_speed(RotorSpeed::given_hz(f))
    .unwrap();
    let (model, ranges) = (default_model().unwrap(), default_ranges().unwrap());
    for revs in [12, 60] {
        let params = DiagnoseParams {
            last_revs: Some(revs),
            ..DiagnoseParams::default()
        }
        .validate()
        .unwrap();
        let r = diagnose(&sig, &model, &ranges, &params).unwrap();
        assert_eq!(r.revolutions, revs, "--last-revs {revs}");
    }
}

/// Reference: physics. A healthy (linear) rotor in steady state moves period-1 under
/// unbalance; the start-up transient left in a record (`--settle 0`) makes the Poincaré
/// section read aperiodic. The text report of such a tight record says where an aperiodic
/// form on a tight machine most often comes from; its steady part (`--last-revs 30` with
/// the speed given) reads P-1, without the note.
#[test]
fn an_aperiodic_form_on_a_tight_start_up_record_is_explained() {
    let out = tmp("startup_1500.csv");
    stdout_of(
        bin()
            .args([
                "simulate",
                "--rpm",
                "1500",
                "--kb1-ratio",
                "1",
                "--settle",
                "0",
            ])
            .args(["--duration", "2", "--probes", "n6y,n6z", "--out"])
            .arg(&out),
    );
    let text = |extra: &[&str]| {
        let stdout = stdout_of(
            bin()
                .arg("diagnose")
                .arg(&out)
                .args(["--y", "n6y", "--z", "n6z"])
                .args(extra),
        );
        String::from_utf8(stdout).unwrap()
    };
    let whole = text(&[]);
    assert!(whole.contains("severity: TIGHT"), "{whole}");
    let form = whole
        .lines()
        .find(|l| l.starts_with("motion form:"))
        .unwrap();
    assert!(
        form.starts_with("motion form: chaos (") || form.starts_with("motion form: QP ("),
        "{form}"
    );
    assert!(form.contains("transient"), "{form}");
    let steady = text(&["--rpm", "1500", "--last-revs", "30"]);
    assert!(steady.contains("severity: TIGHT"), "{steady}");
    assert!(steady.contains("motion form: P-1\n"), "{steady}");
}
