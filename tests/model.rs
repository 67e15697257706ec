//! Rotor files: parsing, validation messages, presets.

use rotordx::model::{presets, RotorSpec};

#[test]
fn preset_parses_and_validates() {
    let m = presets::ma2011();
    assert_eq!(m.node_x.len(), 19);
    assert_eq!(m.dofs.len(), 19 * 4 + 2 * 2);
    assert!(
        (m.node_x[5] - 0.208).abs() < 1e-12,
        "node 6 is the left bearing at a = 0.208 m"
    );
    assert!(
        (m.node_x[14] - m.node_x[5] - 0.54).abs() < 1e-12,
        "impeller at l1 = 0.54 m"
    );
    assert!(
        (m.node_x[18] - m.node_x[5] - 0.8).abs() < 1e-12,
        "bearing span l = 0.8 m"
    );
    let idx = m.dofs.pedestal(0, rotordx::model::Dir::Y);
    assert_eq!(m.dofs.describe(idx), "pedestal `left`, y");
    assert_eq!(
        m.dofs.describe(m.dofs.node(5, rotordx::model::Dir::Y)),
        "node 6 (left bearing journal), y"
    );
}

fn with(edit: impl Fn(&mut String)) -> Result<rotordx::model::Model, String> {
    let mut text = presets::text("ma2011").unwrap().to_string();
    edit(&mut text);
    RotorSpec::from_toml_str(&text, "test.toml")
        .and_then(|s| s.validate())
        .map_err(|e| e.to_string())
}

#[test]
fn errors_name_the_key_and_constraint() {
    let e = with(|t| *t = t.replace("delta1_m = 1.0e-3", "delta1_m = -1.0e-3")).unwrap_err();
    assert_eq!(
        e,
        "pedestals[0].looseness.delta1_m must be > 0 m, got -0.001"
    );
    let e = with(|t| *t = t.replace("kb1_n_m = 2.2e5", "kb1_n_m = 5e7")).unwrap_err();
    assert!(
        e.starts_with("pedestals[0].looseness.kb1_n_m must be ≤ ky_n_m"),
        "{e}"
    );
    let e = with(|t| *t = t.replace("node = 15\nmass_kg", "node = 25\nmass_kg")).unwrap_err();
    assert_eq!(e, "discs[1].node must be a node number in 1..=19, got 25");
    let e = with(|t| *t = t.replace("law = \"continuous\"", "law = \"cubic\"")).unwrap_err();
    assert!(
        e.contains("pedestals[0].looseness.law must be `continuous` or `secant`"),
        "{e}"
    );
    let e = with(|t| *t = t.replace("pedestal = \"right\"", "pedestal = \"middle\"")).unwrap_err();
    assert!(e.contains("bearings[1].pedestal names no pedestal"), "{e}");
    let e = with(|t| *t = t.replace("0.268, 0.328", "0.328, 0.268")).unwrap_err();
    assert!(e.starts_with("nodes.x_m[7] must be >"), "{e}");
}

#[test]
fn unknown_keys_and_bad_toml_are_rejected_with_location() {
    let e = with(|t| *t = t.replace("mass_kg = 32.0", "mass_kg = 32.0\nmas_kg = 1")).unwrap_err();
    assert!(
        e.contains("test.toml") && e.contains("unknown field `mas_kg`"),
        "{e}"
    );
    let e = with(|t| t.push_str("\n[[[broken")).unwrap_err();
    assert!(e.contains("line"), "{e}");
}
