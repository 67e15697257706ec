//! The paper (reference kind (b), Ma et al. 2011 Tables 2–7) and the committed report
//! (golden master (c): regenerate with `cargo run --release -- reproduce --study`).

use rotordx::reproduce::*;

#[derive(serde::Deserialize)]
struct Row {
    table: u8,
    case: String,
    paper_form: String,
    form: String,
    matched: bool,
}

fn committed() -> Vec<Row> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/reports/ma2011/tables.json"
    ))
    .expect("reports/ma2011/tables.json is committed");
    serde_json::from_str(&text).unwrap()
}

#[test]
fn committed_report_matches_at_least_11_of_14_paper_forms() {
    let rows = committed();
    assert_eq!(rows.len(), 14);
    let matched = rows.iter().filter(|r| r.matched).count();
    assert!(
        matched >= 11,
        "only {matched} of 14 motion forms match the paper"
    );
    for r in &rows {
        let parsed: rotordx::signal::motion::MotionForm = r.form.parse().unwrap();
        assert_eq!(
            r.matched,
            form_matches(&r.paper_form, parsed),
            "{} {}",
            r.table,
            r.case
        );
    }
}

/// A fast subset rerun reproduces the committed forms, which are the paper's:
/// Table 2 P-1 → P-2 → P-3 and Table 3's P-2 at 2000 rev/min.
#[test]
fn fast_subset_rerun_reproduces_the_committed_motion_forms() {
    let rows = committed();
    let p = ReproduceParams::default();
    let cs = cases(p.reading);
    for idx in [0usize, 1, 2, 4] {
        let (res, _) = run_case(&cs[idx], &p).unwrap();
        let row = rows
            .iter()
            .find(|r| r.table == res.table && r.case == res.case)
            .unwrap();
        assert_eq!(res.form, row.form, "Table {} {}", res.table, res.case);
        assert_eq!(
            res.form, cs[idx].paper_form,
            "paper form of Table {} {}",
            res.table, res.case
        );
    }
}

/// The literal damping c_bl = 2e5 N·s/m gives plain 1X (the reason for the damping study).
#[test]
fn literal_damping_gives_period_one_for_the_p3_case() {
    let p = ReproduceParams {
        cbl: 2e5,
        settle_revs: 200,
        ..ReproduceParams::default()
    };
    let (res, _) = run_case(&cases(p.reading)[2], &p).unwrap();
    assert_eq!(res.form, "P-1");
}
