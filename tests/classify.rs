//! Classifier stage. Kinds of reference, named per test:
//! (a) independent construction: synthetic classes separated by a margin far above the
//!     noise (any consistent classifier is exact), the looseness rule applied by hand,
//!     metrics computed by hand on a small confusion matrix;
//! (b) invariants: grouped splits, checksums, determinism, round trips;
//! (c) the real binary on temp dirs (train → evaluate, bad input ⇒ exit 2 with file:line).

use crate::common::{bin, scratch, write_dataset, Rng};
use ndarray::Array2;
use rotordx::classify::*;
use rotordx::dataset::Severity;
use std::path::PathBuf;

const LEARNED: [Algorithm; 7] = [
    Algorithm::Rf,
    Algorithm::Knn,
    Algorithm::Tree,
    Algorithm::Nb,
    Algorithm::Logistic,
    Algorithm::Svm,
    Algorithm::LinfaTree,
];

/// `groups` machines × `per_group` signals, class = group % 4, `n_feat` features:
/// feature 0 and features 3.. = 3·class·(j+1) + U(−0.2, 0.2), the 2X/3X ratios follow the
/// looseness rule's pattern; every 7th row has its last feature absent (NaN).
fn separable(groups: u64, per_group: usize, n_feat: usize, seed: u64) -> Dataset {
    assert!(n_feat >= 4);
    let mut rng = Rng::from_seed(seed);
    let n = groups as usize * per_group;
    let mut x = Array2::zeros((n, n_feat));
    let (mut y, mut g, mut snr, mut rpm) = (vec![], vec![], vec![], vec![]);
    for gi in 0..groups {
        let class = (gi % 4) as usize;
        for s in 0..per_group {
            let i = gi as usize * per_group + s;
            x[(i, 0)] = 3.0 * class as f64 + rng.range(-0.2, 0.2);
            // tight: no line; slight/moderate: 2X line; severe: both lines.
            x[(i, 1)] = if class >= 1 { 0.6 } else { 0.1 } + rng.range(-0.05, 0.05);
            x[(i, 2)] = if class == 3 { 0.6 } else { 0.1 } + rng.range(-0.05, 0.05);
            for j in 3..n_feat {
                x[(i, j)] = 3.0 * (class * (j + 1)) as f64 + rng.range(-0.2, 0.2);
            }
            if i.is_multiple_of(7) {
                x[(i, n_feat - 1)] = f64::NAN;
            }
            y.push(class);
            g.push(gi);
            snr.push([5.0, 15.0, 25.0, 35.0, f64::INFINITY][s % 5]);
            rpm.push(1000.0 + 100.0 * (gi % 20) as f64);
        }
    }
    let mut names = vec![
        "f_class".to_string(),
        "h2x_over_rms".to_string(),
        "h3x_over_rms".to_string(),
    ];
    names.extend((3..n_feat).map(|j| format!("f_{j}")));
    let y = y.into_iter().map(|c| Severity::ALL[c]).collect();
    Dataset::new(x, names, y, g)
        .unwrap()
        .with_snr_db(snr)
        .unwrap()
        .with_rpm(rpm)
        .unwrap()
        .with_provenance(1, "sha256:test".into())
}

fn params(algo: AlgoChoice, folds: usize, seed: u64) -> ValidTrainParams {
    TrainParams {
        algo,
        folds,
        seed,
        ..TrainParams::default()
    }
    .validate()
    .unwrap()
}

/// (a) Classes 3 units apart with ±0.2 noise on a standardised axis: every learned model
/// must classify held-out *groups* perfectly.
#[test]
fn separable_data_gives_accuracy_one_for_every_algorithm() {
    let data = separable(24, 10, 6, 1);
    let ho = grouped_holdout(&data.label_indices(), &data.groups, 4, 0.25, 7).unwrap();
    let (train, test) = (data.subset(&ho.train), data.subset(&ho.test));
    for a in LEARNED {
        let art = fit_artifact(a, &train, 42, &BaselineParams::default(), None).unwrap();
        let m = evaluate(&art, &test).unwrap();
        assert_eq!(m.accuracy, 1.0, "{a}: {}", m.to_text());
        assert_eq!(m.balanced_accuracy, 1.0, "{a}");
        assert_eq!(m.macro_f1, 1.0, "{a}");
    }
}

/// (a) The public rule applied by hand: 0 lines ⇒ tight, 1 ⇒ moderate, 2 ⇒ severe.
#[test]
fn baseline_rule_matches_the_rule_applied_by_hand() {
    let data = separable(16, 5, 5, 2);
    let art = fit_artifact(
        Algorithm::Baseline,
        &data,
        0,
        &BaselineParams::default(),
        None,
    )
    .unwrap();
    for i in 0..data.len() {
        let row = data.features.row(i).to_vec();
        let lines = usize::from(row[1] > 0.3) + usize::from(row[2] > 0.3);
        let want = ["tight", "moderate", "severe"][lines];
        assert_eq!(art.predict(&row).unwrap().class, want, "row {i}");
    }
    // The rule takes its feature names as parameters.
    let renamed = BaselineParams {
        h2x_feature: "f_2x".into(),
        ..BaselineParams::default()
    };
    let err = fit_artifact(Algorithm::Baseline, &data, 0, &renamed, None).unwrap_err();
    assert!(err.to_string().contains("f_2x"), "{err}");
}

/// (b) Save → load gives bit-identical probabilities for every algorithm.
#[test]
fn artifact_round_trip_gives_identical_predictions() {
    let data = separable(12, 6, 5, 3);
    for a in Algorithm::ALL {
        let art = fit_artifact(a, &data, 9, &BaselineParams::default(), None).unwrap();
        let bytes = art.to_bytes().unwrap();
        let back = ModelArtifact::from_bytes(&bytes, "test").unwrap();
        let p0 = art.predict_proba(data.features.view()).unwrap();
        let p1 = back.predict_proba(data.features.view()).unwrap();
        assert_eq!(p0, p1, "{a}");
        assert_eq!(back.to_bytes().unwrap(), bytes, "{a}: re-serialised bytes");
        let one = back.predict(&data.features.row(0).to_vec()).unwrap();
        let total: f64 = one.probabilities.iter().map(|(_, p)| p).sum();
        assert!(
            (total - 1.0).abs() < 1e-6,
            "{a}: probabilities sum to {total}"
        );
    }
}

/// (b) A `.gz` path writes a compressed, reproducible artifact that loads to the same model.
#[test]
fn gzip_artifact_round_trips() {
    let data = separable(12, 6, 5, 15);
    let art = fit_artifact(Algorithm::Rf, &data, 2, &BaselineParams::default(), None).unwrap();
    let dir = tmp_dir("gz");
    let (plain, gz) = (dir.join("m.json"), dir.join("m.json.gz"));
    art.save(&plain).unwrap();
    art.save(&gz).unwrap();
    let gz_bytes = std::fs::read(&gz).unwrap();
    assert!(gz_bytes.len() * 3 < std::fs::read(&plain).unwrap().len());
    let back = ModelArtifact::load(&gz).unwrap();
    assert_eq!(back.checksum, art.checksum);
    assert_eq!(
        back.predict_proba(data.features.view()).unwrap(),
        art.predict_proba(data.features.view()).unwrap()
    );
    art.save(&gz).unwrap();
    assert!(
        std::fs::read(&gz).unwrap() == gz_bytes,
        "gzip output is reproducible"
    );
    let mut broken = gz_bytes.clone();
    broken.truncate(gz_bytes.len() / 2);
    assert!(ModelArtifact::from_bytes(&broken, "m.json.gz").is_err());
}

/// (b) Any edit of the content fails the checksum; a wrong format version is refused.
#[test]
fn tampered_artifact_is_rejected() {
    let data = separable(8, 4, 4, 4);
    let art = fit_artifact(
        Algorithm::Logistic,
        &data,
        1,
        &BaselineParams::default(),
        None,
    )
    .unwrap();
    let text = String::from_utf8(art.to_bytes().unwrap()).unwrap();
    let tampered = text.replacen("\"tight\"", "\"tigh7\"", 1);
    assert_ne!(tampered, text);
    let err = ModelArtifact::from_bytes(tampered.as_bytes(), "m.json").unwrap_err();
    assert!(err.to_string().contains("checksum mismatch"), "{err}");
    let err = ModelArtifact::from_bytes(b"{not json", "m.json").unwrap_err();
    assert!(err.to_string().contains("not valid JSON"), "{err}");
    let v2 = text.replacen("\"format_version\":1", "\"format_version\":2", 1);
    let err = ModelArtifact::from_bytes(v2.as_bytes(), "m.json").unwrap_err();
    assert!(err.to_string().contains("format_version 2"), "{err}");
}

/// (b) A different feature list fails, naming the missing, extra and reordered names.
#[test]
fn wrong_feature_names_error_lists_them() {
    let data = separable(8, 4, 5, 5);
    let art = fit_artifact(Algorithm::Nb, &data, 1, &BaselineParams::default(), None).unwrap();
    let names: Vec<&str> = data.feature_names.iter().map(|s| s.as_str()).collect();
    assert!(art.check_features(&names).is_ok());
    let given = ["h2x_over_rms", "f_class", "h3x_over_rms", "f_3", "kurtosis"];
    let err = art.check_features(&given).unwrap_err();
    assert_eq!(err.missing, vec!["f_4".to_string()]);
    assert_eq!(err.extra, vec!["kurtosis".to_string()]);
    assert_eq!(err.reordered.len(), 2);
    let msg = err.to_string();
    for n in ["f_4", "kurtosis", "f_class", "h2x_over_rms"] {
        assert!(msg.contains(n), "{msg}");
    }
    // evaluate() on a dataset with other names fails the same way.
    let mut other = data.clone();
    other.feature_names[4] = "kurtosis".into();
    let e = evaluate(&art, &other).unwrap_err();
    assert!(e.to_string().contains("kurtosis"), "{e}");
}

/// (b) Property over seeds and shapes: no group on both sides, every row tested once,
/// and the folds roughly stratified.
#[test]
fn grouped_split_never_shares_a_group() {
    let mut rng = Rng::from_seed(11);
    for trial in 0..50u64 {
        let n = 40 + (rng.next_u64() % 200) as usize;
        let n_groups = 6 + rng.next_u64() % 30;
        let groups: Vec<u64> = (0..n).map(|_| rng.next_u64() % n_groups).collect();
        let labels: Vec<usize> = groups.iter().map(|g| (g % 4) as usize).collect();
        let distinct = groups
            .iter()
            .collect::<std::collections::BTreeSet<_>>()
            .len();
        let k = 5.min(distinct);
        let folds = grouped_stratified_kfold(&labels, &groups, 4, k, trial).unwrap();
        let mut tested = vec![0; n];
        for f in &folds {
            let tg: std::collections::BTreeSet<u64> = f.test.iter().map(|&i| groups[i]).collect();
            assert!(
                f.train.iter().all(|&i| !tg.contains(&groups[i])),
                "trial {trial}: a group is on both sides"
            );
            assert_eq!(f.train.len() + f.test.len(), n);
            for &i in &f.test {
                tested[i] += 1;
            }
        }
        assert!(tested.iter().all(|&t| t == 1), "trial {trial}");
    }
    let ho = grouped_holdout(&[0, 1, 0, 1, 0, 1], &[1, 2, 3, 4, 5, 6], 2, 0.5, 3).unwrap();
    assert_eq!(ho.test.len(), 3);
    assert!(grouped_stratified_kfold(&[0, 1], &[1, 1], 2, 2, 0).is_err());
}

/// (b) Same data + seed ⇒ identical predictions and identical artifact bytes, run twice.
#[test]
fn same_seed_gives_identical_artifact_bytes() {
    let data = separable(12, 6, 6, 6);
    for a in Algorithm::ALL {
        let b1 = fit_artifact(a, &data, 5, &BaselineParams::default(), None)
            .unwrap()
            .to_bytes()
            .unwrap();
        let b2 = fit_artifact(a, &data, 5, &BaselineParams::default(), None)
            .unwrap()
            .to_bytes()
            .unwrap();
        assert!(
            b1 == b2,
            "{a}: artifact bytes differ between identical runs"
        );
    }
    let r1 = train(&data, &params(AlgoChoice::One(Algorithm::Rf), 3, 8)).unwrap();
    let r2 = train(&data, &params(AlgoChoice::One(Algorithm::Rf), 3, 8)).unwrap();
    assert_eq!(
        r1.artifact.to_bytes().unwrap(),
        r2.artifact.to_bytes().unwrap()
    );
    assert_eq!(r1.artifact.provenance.seed, 8);
    assert!(r1.artifact.provenance.cv.is_some());
}

/// (a) Hand-computed metrics of a 3-class example.
/// truth 0 0 0 1 1 2, pred 0 0 1 1 2 2 ⇒ recalls 2/3, 1/2, 1; precisions 1, 1/2, 1/2.
#[test]
fn metrics_match_hand_computation() {
    let truth = [0, 0, 0, 1, 1, 2];
    let pred = [0, 0, 1, 1, 2, 2];
    let conf = [0.95, 0.85, 0.65, 0.55, 0.75, 0.95];
    let mut p = Array2::zeros((6, 3));
    for i in 0..6 {
        p[(i, pred[i])] = conf[i];
        let rest = (1.0 - conf[i]) / 2.0;
        for c in 0..3 {
            if c != pred[i] {
                p[(i, c)] = rest;
            }
        }
    }
    let names: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
    let snr = [5.0, 25.0, 25.0, 25.0, f64::INFINITY, f64::NAN];
    let rpm = [1000.0, 1000.0, 2000.0, 2000.0, 3000.0, f64::NAN];
    let m = Metrics::compute(&truth, p.view(), &names, &snr, &rpm);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(close(m.accuracy, 4.0 / 6.0));
    assert!(close(m.balanced_accuracy, (2.0 / 3.0 + 0.5 + 1.0) / 3.0));
    let f1 = |p: f64, r: f64| 2.0 * p * r / (p + r);
    assert!(close(
        m.macro_f1,
        (f1(1.0, 2.0 / 3.0) + f1(0.5, 0.5) + f1(0.5, 1.0)) / 3.0
    ));
    assert_eq!(
        m.confusion.counts,
        vec![vec![2, 1, 0], vec![0, 1, 1], vec![0, 0, 1]]
    );
    assert!(close(m.per_class[2].precision, 0.5));
    // ECE: bins (0.9,1]: {0.95 ✓, 0.95 ✓}; (0.8,0.9]: {0.85 ✓}; (0.7,0.8]: {0.75 ✗};
    // (0.6,0.7]: {0.65 ✗}; (0.5,0.6]: {0.55 ✓}.
    let ece = (2.0 * (1.0f64 - 0.95).abs()
        + (1.0f64 - 0.85).abs()
        + (0.0f64 - 0.75).abs()
        + (0.0f64 - 0.65).abs()
        + (1.0f64 - 0.55).abs())
        / 6.0;
    assert!(close(m.ece, ece), "{} vs {ece}", m.ece);
    assert_eq!(m.reliability.iter().map(|b| b.count).sum::<u64>(), 6);
    let snr_bins: Vec<(&str, u64)> = m
        .by_snr
        .iter()
        .map(|b| (b.label.as_str(), b.count))
        .collect();
    assert_eq!(
        snr_bins,
        vec![
            ("< 10 dB", 1),
            ("20-30 dB", 3),
            ("clean", 1),
            ("unknown", 1)
        ]
    );
    assert_eq!(m.by_rpm.iter().map(|b| b.count).sum::<u64>(), 6);
    assert!(m.confusion.to_text().contains("true\\pred"));
}

/// (b) Scaler: fitted on training rows only, NaN ⇒ training mean ⇒ z = 0.
#[test]
fn scaler_imputes_absent_features_with_the_training_mean() {
    let x = ndarray::array![[1.0, f64::NAN], [3.0, 2.0], [5.0, 4.0]];
    let s = Scaler::fit(x.view());
    assert_eq!(s.mean, vec![3.0, 3.0]);
    assert!((s.std[0] - (8.0f64 / 3.0).sqrt()).abs() < 1e-12);
    let z = s.transform(x.view());
    assert_eq!(z[(0, 1)], 0.0);
    assert!((z[(1, 0)]).abs() < 1e-15);
    let constant = Scaler::fit(ndarray::array![[2.0], [2.0]].view());
    assert_eq!(constant.std, vec![1.0]);
}

// ---------------------------------------------------------------- on-disk datasets & CLI

fn tmp_dir(name: &str) -> PathBuf {
    scratch("classify", name)
}

#[test]
fn dataset_round_trips_through_disk() {
    let data = separable(8, 3, 5, 12);
    let dir = tmp_dir("load");
    write_dataset(&dir, &data);
    let back = Dataset::load(&dir).unwrap();
    assert_eq!(back.ids, data.ids);
    assert_eq!(back.labels, data.labels);
    assert_eq!(back.groups, data.groups);
    assert_eq!(back.feature_names, data.feature_names);
    assert_eq!(back.feature_set_version, 1);
    assert!(back.manifest_checksum.starts_with("sha256:"));
    for (a, b) in back.features.iter().zip(data.features.iter()) {
        assert!(a == b || (a.is_nan() && b.is_nan()));
    }
}

#[test]
fn bad_dataset_files_name_file_line_and_column() {
    let data = separable(8, 3, 5, 13);
    let dir = tmp_dir("bad");
    write_dataset(&dir, &data);
    let labels = std::fs::read_to_string(dir.join("labels.csv")).unwrap();
    let bad = labels.replacen(",tight,", ",loose-ish,", 1);
    std::fs::write(dir.join("labels.csv"), bad).unwrap();
    let e = Dataset::load(&dir).unwrap_err().to_string();
    assert!(
        e.contains("labels.csv:2:3") && e.contains("loose-ish"),
        "{e}"
    );

    write_dataset(&dir, &data);
    let feats = std::fs::read_to_string(dir.join("features.csv")).unwrap();
    let mut lines: Vec<String> = feats.lines().map(String::from).collect();
    let mut row: Vec<String> = lines[3].split(',').map(String::from).collect();
    row[1] = "abc".into();
    lines[3] = row.join(",");
    std::fs::write(dir.join("features.csv"), lines.join("\n") + "\n").unwrap();
    let e = Dataset::load(&dir).unwrap_err().to_string();
    assert!(e.contains("features.csv:4:2") && e.contains("abc"), "{e}");

    write_dataset(&dir, &data);
    std::fs::write(
        dir.join("manifest.json"),
        "{\"feature_set_version\": 1,\n \"feature_names\": [1]}",
    )
    .unwrap();
    let e = Dataset::load(&dir).unwrap_err().to_string();
    assert!(e.contains("manifest.json:2:"), "{e}");
}

/// (b) `evaluate` works on a dataset the model never saw (another seed, other machines,
/// shifted speeds): same names ⇒ metrics; other feature-set version ⇒ error.
#[test]
fn evaluate_on_a_shifted_dataset() {
    let train_set = separable(16, 5, 5, 21);
    let mut shifted = separable(8, 5, 5, 22);
    shifted.rpm.iter_mut().for_each(|r| *r += 5000.0);
    let art = fit_artifact(
        Algorithm::Rf,
        &train_set,
        1,
        &BaselineParams::default(),
        None,
    )
    .unwrap();
    let m = evaluate(&art, &shifted).unwrap();
    assert_eq!(m.n, 40);
    assert!(m.by_rpm.iter().all(|b| b.label.contains("rpm")));
    let other = shifted.with_provenance(2, "x".into());
    let e = evaluate(&art, &other).unwrap_err().to_string();
    assert!(
        e.contains("feature-set version 1") && e.contains("has 2"),
        "{e}"
    );
}

/// (b) A manifest SHA-256 that does not match the CSV bytes is reported.
#[test]
fn manifest_checksum_mismatch_is_reported() {
    let data = separable(8, 3, 4, 23);
    let dir = tmp_dir("sum");
    write_dataset(&dir, &data);
    let manifest = serde_json::json!({
        "feature_set_version": 1,
        "feature_names": data.feature_names,
        "checksums": {"features.csv": format!("sha256:{}", "0".repeat(64)), "labels.csv": "crc32:1234"},
    });
    std::fs::write(dir.join("manifest.json"), manifest.to_string()).unwrap();
    let e = Dataset::load(&dir).unwrap_err().to_string();
    assert!(e.contains("checksum of features.csv"), "{e}");
}

/// (c) The real binary: train --algo all, then evaluate with a report directory; the
/// written artifact reloads, and bad input exits 2 with file and line.
#[test]
fn cli_train_all_then_evaluate() {
    let data = separable(12, 5, 5, 14);
    let root = tmp_dir("cli");
    let ds = root.join("ds");
    std::fs::create_dir_all(&ds).unwrap();
    write_dataset(&ds, &data);
    let model = root.join("model.json");
    let out = bin()
        .args(["train", "--algo", "all", "--folds", "3", "--seed", "3"])
        .arg("--dataset")
        .arg(&ds)
        .arg("--out")
        .arg(&model)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for a in Algorithm::ALL {
        assert!(stdout.contains(a.name()), "{a} missing from\n{stdout}");
    }
    assert!(stdout.contains("kept:"), "{stdout}");
    let art = ModelArtifact::load(&model).unwrap();
    assert_eq!(art.provenance.seed, 3);
    // Determinism across processes: the same data and seed give the same file bytes.
    let again = root.join("again.json");
    let out = bin()
        .args([
            "train",
            "--algo",
            art.algorithm.name(),
            "--folds",
            "3",
            "--seed",
            "3",
        ])
        .arg("--dataset")
        .arg(&ds)
        .arg("--out")
        .arg(&again)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::read(&model).unwrap() == std::fs::read(&again).unwrap());

    let report = root.join("report");
    let out = bin()
        .arg("evaluate")
        .arg("--model")
        .arg(&model)
        .arg("--dataset")
        .arg(&ds)
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("balanced accuracy"), "{stdout}");
    for f in [
        "confusion.svg",
        "reliability.svg",
        "metrics.json",
        "metrics.txt",
    ] {
        let bytes = std::fs::read(report.join(f)).unwrap();
        assert!(bytes.len() > 100, "{f}");
    }

    // Bad input: a severity that does not exist ⇒ exit 2, file:line:column.
    let labels = std::fs::read_to_string(ds.join("labels.csv")).unwrap();
    std::fs::write(
        ds.join("labels.csv"),
        labels.replacen(",tight,", ",tigt,", 1),
    )
    .unwrap();
    let out = bin()
        .arg("evaluate")
        .arg("--model")
        .arg(&model)
        .arg("--dataset")
        .arg(&ds)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("labels.csv:2:3"), "{err}");
    // A tampered model ⇒ exit 2 naming the checksum.
    std::fs::write(ds.join("labels.csv"), labels).unwrap();
    let text = std::fs::read_to_string(&model).unwrap();
    std::fs::write(&model, text.replacen("\"severe\"", "\"sev3re\"", 1)).unwrap();
    let out = bin()
        .arg("evaluate")
        .arg("--model")
        .arg(&model)
        .arg("--dataset")
        .arg(&ds)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("checksum"), "{err}");
    // A missing dataset directory ⇒ exit 2.
    let out = bin()
        .args(["train", "--dataset", "/nonexistent/ds", "--out"])
        .arg(root.join("x.json"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// The two-stage decision of the detection study: tight exactly when P(loose) = 1 − P(tight)
/// is below τ, else the most probable loose class; the plain arg-max without a tight class.
#[test]
fn threshold_decision_is_tight_exactly_when_p_loose_is_below_tau() {
    use rotordx::classify::decide_at;
    // Arg-max would say tight (0.4), but P(loose) = 0.6.
    assert_eq!(decide_at(&[0.4, 0.1, 0.3, 0.2], Some(0), 0.5), 2);
    assert_eq!(decide_at(&[0.4, 0.1, 0.3, 0.2], Some(0), 0.7), 0);
    assert_eq!(decide_at(&[0.51, 0.0, 0.0, 0.49], Some(0), 0.5), 0);
    // Tight need not be the first class.
    assert_eq!(decide_at(&[0.3, 0.25, 0.45], Some(2), 0.5), 0);
    assert_eq!(decide_at(&[0.2, 0.1, 0.7], Some(2), 0.5), 2);
    assert_eq!(decide_at(&[0.2, 0.1, 0.7], None, 0.5), 2);
    // At exactly τ the call is loose.
    assert_eq!(decide_at(&[0.5, 0.5, 0.0, 0.0], Some(0), 0.5), 1);
    for seed in 0..200u64 {
        let mut r = rotordx::classify::SplitMix64::from_seed(seed);
        let mut p: Vec<f64> = (0..4).map(|_| r.uniform()).collect();
        let s: f64 = p.iter().sum();
        p.iter_mut().for_each(|v| *v /= s);
        let tau = 0.3 + 0.6 * r.uniform();
        let c = decide_at(&p, Some(0), tau);
        assert_eq!(c == 0, 1.0 - p[0] < tau, "{p:?} τ {tau} → {c}");
        if c != 0 {
            assert!(p[1..].iter().all(|v| *v <= p[c]), "{p:?} → {c}");
        }
    }
}
