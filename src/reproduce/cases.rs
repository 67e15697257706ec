//! The paper's 14 cases (Tables 2–4, 6, 7), the readings of its inconsistent values, and
//! the comparison of motion forms.

use crate::signal::motion::MotionForm;
use serde::Serialize;

/// One case of the paper.
#[derive(Debug, Clone, Serialize)]
pub struct PaperCase {
    /// Table number.
    pub table: u8,
    /// Case label within the table (the varied parameter's value).
    pub case: &'static str,
    /// Figure of the paper showing it, if any.
    pub figure: Option<&'static str>,
    /// Speed (rev/min).
    pub rpm: f64,
    /// k_b (N/m).
    pub kb: f64,
    /// k_b1 (N/m).
    pub kb1: f64,
    /// δ1 (m).
    pub delta1: f64,
    /// The paper's motion form (`P-3`, `QP`, `QP or chaos`).
    pub paper_form: &'static str,
    /// The paper's node-6 p-p (µm).
    pub paper_pp_um: f64,
    /// The paper's spectrum description.
    pub paper_spectrum: &'static str,
    /// The paper's orbit description.
    pub paper_orbit: &'static str,
}

/// The 14 cases, with the paper's literal values (k_b1 = 2.2e5 where the tables say 2e5 but
/// the text and Table 1 say 2.2e5; see [`Reading`] for the alternatives).
pub fn cases(reading: Reading) -> Vec<PaperCase> {
    let kb1_t4 = if reading.table4_kb1_2e5 { 2.0e5 } else { 2.2e5 };
    let kb_t6 = if reading.table6_kb_4e7 { 4.0e7 } else { 4.0e6 };
    let c = |table,
             case,
             figure,
             rpm,
             kb: f64,
             kb1: f64,
             delta1,
             paper_form,
             paper_pp_um,
             paper_spectrum,
             paper_orbit| PaperCase {
        table,
        case,
        figure,
        rpm,
        kb,
        kb1,
        delta1,
        paper_form,
        paper_pp_um,
        paper_spectrum,
        paper_orbit,
    };
    vec![
        c(
            2,
            "kb1/kb = 0.05",
            Some("5a"),
            4000.0,
            4e7,
            0.05 * 4e7,
            1e-3,
            "P-1",
            6.1,
            "1X, 2X, 3X, …",
            "long, narrow ellipse",
        ),
        c(
            2,
            "kb1/kb = 0.025",
            Some("5b"),
            4000.0,
            4e7,
            0.025 * 4e7,
            1e-3,
            "P-2",
            9.3,
            "X/2, 1X, 3X/2, …",
            "'8' shape",
        ),
        c(
            2,
            "kb1/kb = 0.0055",
            Some("6a"),
            4000.0,
            4e7,
            0.0055 * 4e7,
            1e-3,
            "P-3",
            9.4,
            "1/3 fractional harmonics",
            "multiple inside '8'",
        ),
        c(
            2,
            "kb1/kb = 0.0025",
            Some("6b"),
            4000.0,
            4e7,
            0.0025 * 4e7,
            1e-3,
            "P-5",
            26.8,
            "1/5 fractional harmonics",
            "spiral",
        ),
        c(
            3,
            "2000 rev/min",
            Some("7a"),
            2000.0,
            4e7,
            2.2e5,
            1e-3,
            "P-2",
            8.2,
            "X/2, 1X, 3X/2, …",
            "'8' shape",
        ),
        c(
            3,
            "4000 rev/min",
            None,
            4000.0,
            4e7,
            2.2e5,
            1e-3,
            "P-3",
            9.4,
            "1/3 fractional harmonics",
            "multiple inside '8'",
        ),
        c(
            3,
            "6000 rev/min",
            Some("7b"),
            6000.0,
            4e7,
            2.2e5,
            1e-3,
            "P-5",
            20.0,
            "1/5 fractional harmonics",
            "spiral",
        ),
        c(
            4,
            "kb1/kb = 0.00055",
            Some("8a"),
            4000.0,
            kb1_t4 / 0.00055,
            kb1_t4,
            1e-3,
            "P-6",
            8.6,
            "X/6, X/3, 2X/3, …",
            "spiral",
        ),
        c(
            4,
            "kb1/kb = 0.0055",
            None,
            4000.0,
            kb1_t4 / 0.0055,
            kb1_t4,
            1e-3,
            "P-3",
            9.4,
            "1/3 fractional harmonics",
            "multiple inside '8'",
        ),
        c(
            4,
            "kb1/kb = 0.055",
            Some("8b"),
            4000.0,
            kb1_t4 / 0.055,
            kb1_t4,
            1e-3,
            "P-4",
            25.6,
            "1/4 fractional harmonics",
            "spiral",
        ),
        c(
            6,
            "δ1 = 8 µm",
            Some("9a"),
            4000.0,
            kb_t6,
            2.2e5,
            8e-6,
            "P-1",
            9.8,
            "1X, 2X, 3X, …",
            "inclined long ellipse",
        ),
        c(
            6,
            "δ1 = 7 µm",
            Some("9b"),
            4000.0,
            kb_t6,
            2.2e5,
            7e-6,
            "P-1",
            8.8,
            "multiple harmonics",
            "multiple nested ellipses",
        ),
        c(
            7,
            "δ1 = 8 µm",
            Some("10a"),
            4000.0,
            4e8,
            2.2e5,
            8e-6,
            "QP",
            8.2,
            "combination frequencies",
            "spiral limited top and bottom",
        ),
        c(
            7,
            "δ1 = 7 µm",
            Some("10b"),
            4000.0,
            4e8,
            2.2e5,
            7e-6,
            "QP or chaos",
            7.2,
            "continuous spectrum",
            "spiral limited top and bottom",
        ),
    ]
}

/// Which reading of the paper's inconsistent values to use.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Reading {
    /// Table 4 states k_b1 = 2e5 (Table 1 and the text: 2.2e5).
    pub table4_kb1_2e5: bool,
    /// Table 6 states k_b = 4e7 (Table 5 and the text: 4e6).
    pub table6_kb_4e7: bool,
}

/// Whether our motion form matches the paper's description.
pub fn form_matches(paper: &str, ours: MotionForm) -> bool {
    match paper {
        "QP" => ours == MotionForm::QuasiPeriodic,
        "QP or chaos" => matches!(ours, MotionForm::QuasiPeriodic | MotionForm::Chaotic),
        p => p == ours.to_string(),
    }
}
