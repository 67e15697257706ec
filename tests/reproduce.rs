//! The paper (reference kind (b): Ma et al. 2011 Tables 2–7, transcribed here from the paper,
//! not from the library) and the committed report (golden master (c): regenerate with
//! `cargo run --release -- reproduce --study`).

use rotordx::reproduce::*;

#[derive(serde::Deserialize)]
struct Params {
    rpm: f64,
    kb1_ratio: f64,
    delta1_um: f64,
}

#[derive(serde::Deserialize)]
struct Row {
    table: u8,
    case: String,
    params: Params,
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

/// One case of the paper, transcribed from Ma et al. (2011) Tables 2–4, 6 and 7 (with k_b of
/// Tables 6 and 7 from Table 5): table, speed (rev/min), k_b1/k_b, δ1 (µm), motion form as
/// printed.
struct Paper {
    table: u8,
    rpm: f64,
    ratio: f64,
    delta1_um: f64,
    form: &'static str,
}

const fn paper(table: u8, rpm: f64, ratio: f64, delta1_um: f64, form: &'static str) -> Paper {
    Paper {
        table,
        rpm,
        ratio,
        delta1_um,
        form,
    }
}

/// k_b1 = 2.2e5 N/m over k_b = 4e6 / 4e8 N/m (Tables 5–7).
const PAPER: [Paper; 14] = [
    paper(2, 4000.0, 0.05, 1000.0, "Period-one (P-1)"),
    paper(2, 4000.0, 0.025, 1000.0, "P-2"),
    paper(2, 4000.0, 0.0055, 1000.0, "P-3"),
    paper(2, 4000.0, 0.0025, 1000.0, "P-5"),
    paper(3, 2000.0, 0.0055, 1000.0, "P-2"),
    paper(3, 4000.0, 0.0055, 1000.0, "P-3"),
    paper(3, 6000.0, 0.0055, 1000.0, "P-5"),
    paper(4, 4000.0, 0.00055, 1000.0, "P-6"),
    paper(4, 4000.0, 0.0055, 1000.0, "P-3"),
    paper(4, 4000.0, 0.055, 1000.0, "P-4"),
    paper(6, 4000.0, 2.2e5 / 4e6, 8.0, "P-1"),
    paper(6, 4000.0, 2.2e5 / 4e6, 7.0, "P-1"),
    paper(7, 4000.0, 2.2e5 / 4e8, 8.0, "Quasi-period"),
    paper(7, 4000.0, 2.2e5 / 4e8, 7.0, "Quasi-period or chaos"),
];

/// The library's short spelling of a printed form.
fn short(printed: &str) -> &str {
    match printed {
        "Period-one (P-1)" => "P-1",
        "Quasi-period" => "QP",
        "Quasi-period or chaos" => "QP or chaos",
        p => p,
    }
}

/// Whether our form (as `MotionForm` displays it) is the paper's printed form.
fn agrees(paper_form: &str, ours: &str) -> bool {
    match paper_form {
        "Period-one (P-1)" => ours == "P-1",
        "Quasi-period" => ours == "QP",
        "Quasi-period or chaos" => ours == "QP" || ours == "chaos",
        p => p == ours,
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs()
}

/// The library's case list is the paper's: parameters and forms against the transcription.
#[test]
fn cases_are_the_papers_cases() {
    let cs = cases(ReproduceParams::default().reading);
    assert_eq!(cs.len(), PAPER.len());
    for (c, p) in cs.iter().zip(&PAPER) {
        let what = format!("Table {} {}", c.table, c.case);
        assert_eq!(c.table, p.table, "{what}");
        assert!(close(c.rpm, p.rpm), "{what}: rpm {}", c.rpm);
        // Table 4 and the text disagree on k_b1 (2e5 against 2.2e5): ±10 % on the ratio.
        assert!(
            (c.kb1 / c.kb / p.ratio - 1.0).abs() <= 0.1 + 1e-9,
            "{what}: k_b1/k_b {}",
            c.kb1 / c.kb
        );
        assert!(
            close(c.delta1 * 1e6, p.delta1_um),
            "{what}: δ1 {}",
            c.delta1
        );
        assert_eq!(c.paper_form, short(p.form), "{what}");
    }
}

/// The committed report against the paper (not against itself): its cases are the paper's,
/// its `matched` flags agree with an independent comparison to the printed forms, and at
/// least 11 of the 14 forms are the paper's (the claim of the README).
#[test]
fn committed_report_matches_at_least_11_of_14_paper_forms() {
    let rows = committed();
    assert_eq!(rows.len(), PAPER.len());
    let mut matched = 0;
    for (r, p) in rows.iter().zip(&PAPER) {
        let what = format!("Table {} {}", r.table, r.case);
        assert_eq!(r.table, p.table, "{what}");
        assert!(close(r.params.rpm, p.rpm), "{what}");
        assert!(
            (r.params.kb1_ratio / p.ratio - 1.0).abs() <= 0.1 + 1e-9,
            "{what}"
        );
        assert!(close(r.params.delta1_um, p.delta1_um), "{what}");
        assert_eq!(r.paper_form, short(p.form), "{what}");
        let _: rotordx::signal::motion::MotionForm = r.form.parse().unwrap();
        let ok = agrees(p.form, &r.form);
        assert_eq!(r.matched, ok, "{what}: report says matched = {}", r.matched);
        assert_eq!(
            r.matched,
            form_matches(&r.paper_form, r.form.parse().unwrap()),
            "{what}"
        );
        matched += usize::from(ok);
    }
    assert!(
        matched >= 11,
        "only {matched} of 14 motion forms match the paper"
    );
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

/// A sweep grid spans LO…HI inclusive, evenly or log-spaced, and refuses a bad range.
#[test]
fn sweep_grid_spacing_and_limits() {
    use rotordx::reproduce::SweepGrid;
    let lin = SweepGrid {
        lo: 1.0,
        hi: 3.0,
        points: 3,
        log: false,
    }
    .values()
    .unwrap();
    assert_eq!(lin, vec![1.0, 2.0, 3.0]);
    let log = SweepGrid {
        lo: 1e-3,
        hi: 1e-1,
        points: 3,
        log: true,
    }
    .values()
    .unwrap();
    assert!(
        (log[1] - 1e-2).abs() < 1e-12 && (log[2] - 1e-1).abs() < 1e-12,
        "{log:?}"
    );
    for bad in [
        SweepGrid {
            lo: 1.0,
            hi: 0.1,
            points: 10,
            log: false,
        },
        SweepGrid {
            lo: 0.0,
            hi: 1.0,
            points: 10,
            log: true,
        },
        SweepGrid {
            lo: 1.0,
            hi: 2.0,
            points: 1,
            log: false,
        },
        SweepGrid {
            lo: 1.0,
            hi: f64::NAN,
            points: 10,
            log: false,
        },
    ] {
        assert!(bad.values().is_err(), "{bad:?}");
    }
}
