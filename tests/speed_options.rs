//! The opt-in speed paths' options: `--solver reduced`, `modal --full` and the generation
//! spec's `measurement.solver` (absent = the full path, and absent from the serialised spec).

use crate::common::bin;
use rotordx::dataset::{GenerationSpec, SpecSolver};

#[test]
fn reduced_solver_needs_a_constant_speed() {
    let out = bin()
        .args([
            "simulate",
            "--solver",
            "reduced",
            "--ramp",
            "1000:2000",
            "--settle",
            "0",
            "--duration",
            "0.1",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("reduced") && err.contains("constant speed"),
        "{err}"
    );
}

#[test]
fn modal_full_is_the_reference_and_the_default_notes_its_range() {
    let run = |full: bool| -> serde_json::Value {
        let mut c = bin();
        c.args([
            "modal",
            "--preset",
            "ma2011",
            "--json",
            "--speeds",
            "0:3000:1000",
        ]);
        if full {
            c.arg("--full");
        }
        let out = c.output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (red, full) = (run(false), run(true));
    assert!((red["campbell_f_max_hz"].as_f64().unwrap() - 200.0).abs() < 1e-9);
    assert!(full.get("campbell_f_max_hz").is_none());
    // The full path lists every mode, the reduced one those below 200 Hz.
    let count = |v: &serde_json::Value| v["campbell"]["modes"][1].as_array().unwrap().len();
    assert!(count(&full) > count(&red) && count(&red) >= 4);
}

#[test]
fn spec_solver_defaults_to_full_and_is_not_serialised() {
    let text = std::fs::read_to_string("datasets/specs/default.toml").unwrap();
    let spec = GenerationSpec::from_toml_str(&text, "default.toml").unwrap();
    assert_eq!(spec.measurement.solver, SpecSolver::Full);
    assert!(!serde_json::to_string(&spec).unwrap().contains("solver"));
    let reduced = text.replace(
        "y_only_fraction = 0.2",
        "y_only_fraction = 0.2\nsolver = \"reduced\"",
    );
    let spec = GenerationSpec::from_toml_str(&reduced, "r.toml").unwrap();
    assert_eq!(spec.measurement.solver, SpecSolver::Reduced);
    assert_eq!(
        spec.measurement.solver.solver(),
        rotordx::dynamics::Solver::Reduced
    );
    assert!(serde_json::to_string(&spec)
        .unwrap()
        .contains("\"solver\":\"reduced\""));
    let bad = text.replace(
        "y_only_fraction = 0.2",
        "y_only_fraction = 0.2\nsolver = \"fast\"",
    );
    assert!(GenerationSpec::from_toml_str(&bad, "b.toml").is_err());
}
