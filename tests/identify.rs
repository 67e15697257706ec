//! Inverse identification (reference: the simulator's known parameters).

use std::process::Command;

fn example(name: &str) -> String {
    format!("{}/datasets/examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Stage 1 on the moderate example (k_b1/k_b = 0.025, δ1 = 1 mm): the 90 % interval of
/// k_b1/k_b contains the truth; stage 2 lowers the feature residual.
#[test]
fn identify_example_interval_covers_truth_and_refinement_improves_the_fit() {
    let out = Command::new(env!("CARGO_BIN_EXE_rotordx"))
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
    let kb1 = v["stage1"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["name"] == "kb1_ratio")
        .unwrap()
        .clone();
    let (lo, hi) = (
        kb1["interval90"][0].as_f64().unwrap(),
        kb1["interval90"][1].as_f64().unwrap(),
    );
    assert!(
        lo <= 0.025 && 0.025 <= hi,
        "interval [{lo}, {hi}] misses 0.025"
    );
    let s2 = &v["stage2"];
    assert!(s2["residual"].as_f64().unwrap() <= s2["residual_start"].as_f64().unwrap());
    assert!(s2["evaluations"].as_u64().unwrap() > 3);
}

#[test]
fn identify_rejects_a_bad_budget() {
    let out = Command::new(env!("CARGO_BIN_EXE_rotordx"))
        .args(["identify", &example("moderate.csv"), "--budget=-1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--budget"));
}
