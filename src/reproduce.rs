//! Reproduction of Ma, Zhao, Teng & Wen (2011): the 14 cases of Tables 2–4, 6 and 7, the
//! damping study that settles c_bl, Fig. 4, and bifurcation diagrams beyond the paper.
//!
//! Every case is simulated on the `ma2011` preset at constant speed from rest, classified on
//! a record taken after `settle_revs` revolutions (≈1000: with a lightly damped loose link
//! the transients last hundreds of revolutions), with the Poincaré section at exact strobe
//! times (the record is sampled at `samples_per_rev` points per revolution, starting on a
//! strobe) and [`classify_motion`](crate::signal::motion::classify_motion).
//!
//! # References
//! Ma H. et al., Shock and Vibration 18 (2011) 13–27: §3 (Tables 1–4, Figs 4–8), §4 (Tables
//! 5–7, Figs 9–10).

use crate::dynamics::{simulate, DynamicsError, LooseOverrides, Response, SimParams, SpeedProfile};
use crate::model::{presets, LooseLaw, ModelError, RotorSpec};
use crate::report::{dominant_lines, line_spectrum, Line};
use crate::signal::motion::{classify_motion, MotionConfig, MotionForm, PoincareSection};
use serde::Serialize;

/// Errors of the reproduction.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// Model error.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Simulation error.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// Classification error.
    #[error("motion classification failed: {0}")]
    Motion(String),
    /// Output error.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
    /// Plot error.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
}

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

/// Where the study's damping goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum DampingScope {
    /// Only the loose link's c_bl.
    LooseLink,
    /// All pedestal foundation links (both pedestals, y and z) and c_bl.
    AllPedestalLinks,
}

/// Parameters of a reproduction run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReproduceParams {
    /// Damping of the loose link (N·s/m).
    pub cbl: f64,
    /// Where the damping applies.
    pub scope: DampingScope,
    /// Force law.
    pub law: LooseLaw,
    /// Revolutions discarded before the record.
    pub settle_revs: usize,
    /// Revolutions recorded (120 is divisible by 2–6, 8, 10, 12: every k·X/n line on a bin).
    pub record_revs: usize,
    /// Output samples per revolution.
    pub samples_per_rev: usize,
    /// Integration steps per revolution.
    pub steps_per_rev: usize,
    /// Paper reading.
    pub reading: Reading,
}

/// The damping value this project adopts for the loose link (from the damping study).
pub const CHOSEN_CBL: f64 = 2.0e3;

impl Default for ReproduceParams {
    fn default() -> Self {
        Self {
            cbl: CHOSEN_CBL,
            scope: DampingScope::LooseLink,
            law: LooseLaw::Continuous,
            settle_revs: 1000,
            record_revs: 120,
            samples_per_rev: 64,
            steps_per_rev: 512,
            reading: Reading::default(),
        }
    }
}

/// The outcome of one case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    /// Table.
    pub table: u8,
    /// Case label.
    pub case: String,
    /// Figure.
    pub figure: Option<String>,
    /// Parameters used.
    pub params: CaseParams,
    /// The paper's form.
    pub paper_form: String,
    /// Our form.
    pub form: String,
    /// Whether they match.
    pub matched: bool,
    /// The paper's p-p (µm).
    pub paper_pp_um: f64,
    /// Our node-6 vertical p-p (µm).
    pub pp_um: f64,
    /// Our p-p over the paper's.
    pub pp_ratio: f64,
    /// Strongest node-6 vertical spectral lines.
    pub lines: Vec<Line>,
    /// The paper's spectrum description.
    pub paper_spectrum: String,
    /// The paper's orbit description.
    pub paper_orbit: String,
    /// 0–1 test K, when computed.
    pub k01: Option<f64>,
    /// Whether the pedestal reached the bolt head.
    pub contact: bool,
}

/// Parameters of a case as run.
#[derive(Debug, Clone, Serialize)]
pub struct CaseParams {
    /// rev/min.
    pub rpm: f64,
    /// N/m.
    pub kb_n_m: f64,
    /// N/m.
    pub kb1_n_m: f64,
    /// k_b1/k_b.
    pub kb1_ratio: f64,
    /// µm.
    pub delta1_um: f64,
    /// N·s/m.
    pub cbl_ns_m: f64,
    /// Law.
    pub law: LooseLaw,
}

/// The preset spec with a case's parameters applied.
pub fn case_spec(case: &PaperCase, p: &ReproduceParams) -> Result<RotorSpec, ReproduceError> {
    let mut spec = presets::spec("ma2011")?;
    LooseOverrides {
        kb: Some(case.kb),
        kb1: Some(case.kb1),
        delta1: Some(case.delta1),
        cbl: Some(p.cbl),
        law: Some(p.law),
        ..Default::default()
    }
    .apply(&mut spec)?;
    if p.scope == DampingScope::AllPedestalLinks {
        for ped in &mut spec.pedestals {
            ped.cy_ns_m = p.cbl;
            ped.cz_ns_m = p.cbl;
        }
    }
    Ok(spec)
}

/// Classify a response recorded at `spr` samples per revolution from a strobe.
pub fn motion_of(r: &Response, spr: usize) -> Result<(MotionForm, Option<f64>), ReproduceError> {
    let y = r
        .channel("n6y")
        .map(|i| &r.channels[i][..])
        .unwrap_or(&r.channels[0]);
    let chans: Vec<&[f64]> = match r.channel("n6z") {
        Some(i) => vec![y, &r.channels[i]],
        None => vec![y],
    };
    let sec = PoincareSection::from_angle_domain(&chans, spr, 8, 0.0)
        .map_err(|e| ReproduceError::Motion(e.to_string()))?;
    let rep = classify_motion(&sec, &MotionConfig::default())
        .map_err(|e| ReproduceError::Motion(e.to_string()))?;
    Ok((rep.form, rep.k01.is_finite().then_some(rep.k01)))
}

/// Simulation parameters of a case.
pub fn case_sim_params(rpm: f64, p: &ReproduceParams) -> SimParams {
    let rev = 60.0 / rpm;
    SimParams {
        speed: SpeedProfile::Constant(rpm),
        steps_per_rev: p.steps_per_rev,
        settle_s: p.settle_revs as f64 * rev,
        duration_s: p.record_revs as f64 * rev,
        fs_hz: p.samples_per_rev as f64 / rev,
        probes: vec!["n6y".into(), "n6z".into()],
        ..SimParams::default()
    }
}

/// Run one case.
pub fn run_case(
    case: &PaperCase,
    p: &ReproduceParams,
) -> Result<(CaseResult, Response), ReproduceError> {
    let model = case_spec(case, p)?.validate()?;
    let r = simulate(&model, &case_sim_params(case.rpm, p))?;
    let (form, k01) = motion_of(&r, p.samples_per_rev)?;
    let pp_um = r.peak_to_peak(0) * 1e6;
    let f_rot = case.rpm / 60.0;
    Ok((
        CaseResult {
            table: case.table,
            case: case.case.to_string(),
            figure: case.figure.map(String::from),
            params: CaseParams {
                rpm: case.rpm,
                kb_n_m: case.kb,
                kb1_n_m: case.kb1,
                kb1_ratio: case.kb1 / case.kb,
                delta1_um: case.delta1 * 1e6,
                cbl_ns_m: p.cbl,
                law: p.law,
            },
            paper_form: case.paper_form.to_string(),
            form: form.to_string(),
            matched: form_matches(case.paper_form, form),
            paper_pp_um: case.paper_pp_um,
            pp_um,
            pp_ratio: pp_um / case.paper_pp_um,
            lines: dominant_lines(&line_spectrum(&r.channels[0], r.fs_hz, f_rot), f_rot, 5),
            paper_spectrum: case.paper_spectrum.to_string(),
            paper_orbit: case.paper_orbit.to_string(),
            k01,
            contact: r.contact.unwrap_or(false),
        },
        r,
    ))
}

/// Run all cases in parallel; `progress(done, total)` is called as cases finish.
pub fn reproduce(
    p: &ReproduceParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<(CaseResult, Response)>, ReproduceError> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let cs = cases(p.reading);
    let done = AtomicUsize::new(0);
    cs.par_iter()
        .map(|c| {
            let r = run_case(c, p);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, cs.len());
            r
        })
        .collect()
}

/// One row of the damping study.
#[derive(Debug, Clone, Serialize)]
pub struct StudyRow {
    /// c_bl (N·s/m).
    pub cbl: f64,
    /// Scope.
    pub scope: DampingScope,
    /// Law.
    pub law: LooseLaw,
    /// Matched motion forms (of 14).
    pub matched: usize,
    /// Our forms in case order.
    pub forms: Vec<String>,
}

/// Scan c_bl values × scopes × laws; each row runs the 14 cases.
pub fn damping_study(
    values: &[f64],
    scopes: &[DampingScope],
    laws: &[LooseLaw],
    base: &ReproduceParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<StudyRow>, ReproduceError> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let mut jobs = Vec::new();
    for &scope in scopes {
        for &law in laws {
            for &cbl in values {
                for (i, c) in cases(base.reading).into_iter().enumerate() {
                    jobs.push((scope, law, cbl, i, c));
                }
            }
        }
    }
    let done = AtomicUsize::new(0);
    let total = jobs.len();
    let results: Result<Vec<(usize, String, bool)>, ReproduceError> = jobs
        .par_iter()
        .map(|(scope, law, cbl, i, c)| {
            let p = ReproduceParams {
                cbl: *cbl,
                scope: *scope,
                law: *law,
                ..base.clone()
            };
            let model = case_spec(c, &p)?.validate()?;
            let r = simulate(&model, &case_sim_params(c.rpm, &p))?;
            let (form, _) = motion_of(&r, p.samples_per_rev)?;
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok((*i, form.to_string(), form_matches(c.paper_form, form)))
        })
        .collect();
    let results = results?;
    let n = cases(base.reading).len();
    Ok(results
        .chunks(n)
        .zip(jobs.chunks(n))
        .map(|(res, job)| StudyRow {
            cbl: job[0].2,
            scope: job[0].0,
            law: job[0].1,
            matched: res.iter().filter(|r| r.2).count(),
            forms: res.iter().map(|r| r.1.clone()).collect(),
        })
        .collect())
}

/// Fig. 4: p-p (µm) of every shaft node's vertical response at the given speeds, tight rotor
/// (k_b = k_b1 = 4e7), from the frequency-domain unbalance solution.
pub fn fig4(rpms: &[f64]) -> Result<Vec<(f64, Vec<f64>)>, ReproduceError> {
    let mut spec = presets::spec("ma2011")?;
    LooseOverrides {
        kb1: Some(4e7),
        ..Default::default()
    }
    .apply(&mut spec)?;
    let model = spec.validate()?;
    let sys = crate::fe::assemble(&model, crate::fe::LinkStiffness::Tight);
    rpms.iter()
        .map(|&rpm| {
            let x = crate::dynamics::harmonic_response(&sys, crate::modal::rpm_to_rad_s(rpm))?;
            Ok((
                rpm,
                sys.shaft_yz
                    .iter()
                    .map(|&(y, _)| 2.0 * x[y].norm() * 1e6)
                    .collect(),
            ))
        })
        .collect()
}

/// Everything `rotordx reproduce` writes.
#[derive(Debug, Clone, Serialize)]
pub struct ReproduceReport {
    /// Parameters used.
    pub params: ReproduceParams,
    /// Case results (tables.json is this list).
    pub cases: Vec<CaseResult>,
    /// Matched count.
    pub matched: usize,
    /// Damping study rows (empty when not run).
    pub study: Vec<StudyRow>,
    /// Alternative readings tried: (description, matched).
    pub readings: Vec<(String, usize)>,
    /// Fig. 4 data: (rpm, p-p per node in µm).
    pub fig4: Vec<(f64, Vec<f64>)>,
}

fn figure_of(r: &Response, res: &CaseResult, spr: usize) -> crate::plot::ResponseFigure {
    let f_rot = res.params.rpm / 60.0;
    let keep = (30 * spr).min(r.len());
    let start = r.len() - keep;
    let y = &r.channels[0];
    let z = r.channel("n6z").map(|i| &r.channels[i]);
    crate::plot::ResponseFigure {
        title: format!(
            "Table {} — {}: {} (paper {}), p-p {:.1} µm (paper {:.1})",
            res.table, res.case, res.form, res.paper_form, res.pp_um, res.paper_pp_um
        ),
        t: (start..r.len()).map(|j| r.time(j)).collect(),
        y_um: y[start..].iter().map(|v| v * 1e6).collect(),
        z_um: z.map(|z| z[start..].iter().map(|v| v * 1e6).collect()),
        spectrum: line_spectrum(y, r.fs_hz, f_rot)
            .into_iter()
            .map(|(f, a)| (f, a * 1e6))
            .collect(),
        rpm: res.params.rpm,
        marks: vec![],
    }
}

struct Fig4Figure<'a>(&'a [(f64, Vec<f64>)]);

impl crate::plot::Figure for Fig4Figure<'_> {
    fn draw<DB: plotters::prelude::DrawingBackend>(
        &self,
        root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        use crate::plot::msg;
        use plotters::prelude::*;
        root.fill(&WHITE).map_err(msg)?;
        let n = self.0.first().map(|r| r.1.len()).unwrap_or(1) as f64;
        let hi = self
            .0
            .iter()
            .flat_map(|r| r.1.iter())
            .fold(1e-9f64, |a, v| a.max(*v))
            * 1.1;
        let mut ch = ChartBuilder::on(root)
            .caption(
                "Fig. 4 — p-p amplitude along the shaft, tight rotor",
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(1.0..n, 0.0..hi)
            .map_err(msg)?;
        ch.configure_mesh()
            .x_desc("node")
            .y_desc("vertical p-p (µm)")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(msg)?;
        for (i, (rpm, pp)) in self.0.iter().enumerate() {
            let c = [BLUE, RED, GREEN][i % 3];
            ch.draw_series(LineSeries::new(
                pp.iter().enumerate().map(|(k, v)| (k as f64 + 1.0, *v)),
                c.stroke_width(2),
            ))
            .map_err(msg)?
            .label(format!("{rpm:.0} rev/min"))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], c));
        }
        ch.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(msg)?;
        Ok(())
    }
}

/// Write `REPORT.md`, `tables.json` and the figures into `dir`.
pub fn write_outputs(
    dir: &std::path::Path,
    report: &ReproduceReport,
    responses: &[Response],
) -> Result<(), ReproduceError> {
    use std::fmt::Write;
    std::fs::create_dir_all(dir).map_err(|e| crate::io::WriteError {
        path: dir.display().to_string(),
        source: e,
    })?;
    let json = serde_json::to_string_pretty(&report.cases).unwrap_or_default();
    crate::io::write_atomic(&dir.join("tables.json"), json.as_bytes())?;
    for (res, r) in report.cases.iter().zip(responses) {
        if let Some(fig) = &res.figure {
            crate::plot::response_figure(
                &figure_of(r, res, report.params.samples_per_rev),
                &dir.join(format!("fig{fig}.svg")),
            )?;
        }
    }
    crate::plot::render(&Fig4Figure(&report.fig4), &dir.join("fig4.svg"), (800, 500))?;
    let p = &report.params;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Reproducing Ma, Zhao, Teng & Wen (2011) with rotordx\n"
    );
    let _ = writeln!(
        s,
        "Generated by `rotordx reproduce` (rotordx {}). Preset `ma2011` (see `models/rotors/README.md`), \
         node-6 (left bearing journal) vertical response, constant speed from rest, {} revolutions discarded, \
         {} recorded at {} samples/rev, {} Newmark steps/rev (average acceleration), loose-link damping \
         c_bl = {:.0} N·s/m ({:?}), force law `{:?}`.\n",
        env!("CARGO_PKG_VERSION"),
        p.settle_revs,
        p.record_revs,
        p.samples_per_rev,
        p.steps_per_rev,
        p.cbl,
        p.scope,
        p.law
    );
    let _ = writeln!(
        s,
        "**Motion forms matched: {} of {}.**\n",
        report.matched,
        report.cases.len()
    );
    let _ = writeln!(s, "| table | case | paper form | rotordx form | match | paper p-p (µm) | rotordx p-p (µm) | ratio | strongest lines (0-pk µm) | paper spectrum | contact |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for c in &report.cases {
        let lines: Vec<String> = c
            .lines
            .iter()
            .take(4)
            .map(|l| format!("{} {:.2}", l.name, l.amplitude_um))
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.2} | {} | {} | {} |",
            c.table,
            c.case,
            c.paper_form,
            c.form,
            if c.matched { "✓" } else { "✗" },
            c.paper_pp_um,
            c.pp_um,
            c.pp_ratio,
            lines.join(", "),
            c.paper_spectrum,
            if c.contact { "yes" } else { "no" }
        );
    }
    if !report.readings.is_empty() {
        let _ = writeln!(s, "\n## Readings of the paper's inconsistent values\n");
        let _ = writeln!(s, "| reading | matched |\n|---|---|");
        for (d, m) in &report.readings {
            let _ = writeln!(s, "| {d} | {m} |");
        }
    }
    if !report.study.is_empty() {
        let _ = writeln!(s, "\n## Damping study\n");
        let _ = writeln!(s, "Motion forms matched (of 14) for each loose-link damping c_bl, law and scope. The literal c_bl = 2e5 N·s/m is the first row of each block.\n");
        let _ = writeln!(
            s,
            "| scope | law | c_bl (N·s/m) | matched | forms (case order) |\n|---|---|---|---|---|"
        );
        for r in &report.study {
            let _ = writeln!(
                s,
                "| {:?} | {:?} | {:.0} | {} | {} |",
                r.scope,
                r.law,
                r.cbl,
                r.matched,
                r.forms.join(" ")
            );
        }
    }
    let _ = writeln!(
        s,
        "\n## Fig. 4 (tight rotor, frequency-domain unbalance response)\n"
    );
    let _ = writeln!(s, "| rev/min | node 1 p-p (µm) | node 6 p-p (µm) | node 15 p-p (µm) | node 19 p-p (µm) |\n|---|---|---|---|---|");
    for (rpm, pp) in &report.fig4 {
        let g = |i: usize| pp.get(i).copied().unwrap_or(f64::NAN);
        let _ = writeln!(
            s,
            "| {rpm:.0} | {:.2} | {:.2} | {:.2} | {:.2} |",
            g(0),
            g(5),
            g(14),
            g(18)
        );
    }
    s.push_str(NOTES);
    crate::io::write_atomic(&dir.join("REPORT.md"), s.as_bytes())?;
    Ok(())
}

const NOTES: &str = r#"
## Reinterpretations and why

1. **Loose-link damping.** Taken literally, c_bl = 2e5 N·s/m on the loose link is about 38 times
   critical in the soft regime (c_crit = 2√(k_b1·m_bl) ≈ 5.3e3 N·s/m for k_b1 = 2.2e5, m_bl = 32 kg):
   the pedestal creeps, the response is plain 1X with a mean lift, and only the cases that are P-1
   anyway match. The damping study above scans c_bl over decades; the paper's bifurcation route
   P-1 → P-2 → P-3 → P-5 appears only for c_bl ≈ 1.5e3–2e3 N·s/m, and c_bl = 2e3 (1/100 of the
   literal value) is adopted as the reconstruction. The literal value stays available
   (`--cbl 200000`).
2. **Gravity off.** Gravity preloads the left pedestal with about 540 N against a 30 N unbalance
   force at 4000 rev/min; with it every case is P-1. The paper evidently ignored it.
3. **Long settling.** At small c_bl the transients last hundreds of revolutions; forms are
   classified after 1000 revolutions. Short, paper-like records inflate p-p and mislabel forms.
4. **Implicit, exact link.** The regime is solved within each step; lagging it by a step creates
   spurious oscillation in the impacting cases of Table 7.
5. **§3.1 speed.** The text of §3.1 says 6000 rev/min where Tables 1–2 say 4000; 4000 is used
   (the tables, and the Table 3 case at 4000 equals the Table 2 case at k_b1/k_b = 0.0055).
6. **Amplitudes.** Our p-p values differ from the paper's (ratios above); the paper's rotor
   geometry between the nodes, its disc inertias and its effective damping are not given, so
   amplitudes are reproduced in order of magnitude and trend, not to the micrometre.
"#;

/// The swept parameter of a bifurcation diagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum BifParam {
    /// k_b1 / k_b.
    Kb1Ratio,
    /// Speed (rev/min).
    Rpm,
    /// k_b (N/m), k_b1 fixed.
    Kb,
    /// δ1 (m).
    Delta1,
}

impl std::str::FromStr for BifParam {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "kb1-ratio" => Ok(Self::Kb1Ratio),
            "rpm" | "speed" => Ok(Self::Rpm),
            "kb" => Ok(Self::Kb),
            "delta1" | "delta1-um" => Ok(Self::Delta1),
            o => Err(format!("must be kb1-ratio, rpm, kb or delta1, got `{o}`")),
        }
    }
}

/// One column of a bifurcation diagram: strobed node-6 y values (µm) at a parameter value.
#[derive(Debug, Clone, Serialize)]
pub struct BifColumn {
    /// Parameter value (SI; rev/min for speed).
    pub value: f64,
    /// Strobed y (µm), one per recorded revolution.
    pub strobes_um: Vec<f64>,
    /// Motion form.
    pub form: String,
}

/// Strobed node-6 y against a parameter (the preset's other values, `p`'s damping and law;
/// `rpm` for non-speed sweeps), in parallel; `progress(done, total)` as columns finish.
pub fn bifurcation(
    param: BifParam,
    values: &[f64],
    rpm: f64,
    p: &ReproduceParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<BifColumn>, ReproduceError> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let done = AtomicUsize::new(0);
    values
        .par_iter()
        .map(|&v| {
            let mut case = cases(p.reading)[5].clone(); // Table 3 / 4000 rev/min baseline
            case.rpm = rpm;
            match param {
                BifParam::Kb1Ratio => case.kb1 = v * case.kb,
                BifParam::Rpm => case.rpm = v,
                BifParam::Kb => case.kb = v.max(case.kb1),
                BifParam::Delta1 => case.delta1 = v,
            }
            let model = case_spec(&case, p)?.validate()?;
            let r = simulate(&model, &case_sim_params(case.rpm, p))?;
            let (form, _) = motion_of(&r, p.samples_per_rev)?;
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, values.len());
            Ok(BifColumn {
                value: v,
                strobes_um: r.channels[0]
                    .iter()
                    .step_by(p.samples_per_rev)
                    .map(|y| y * 1e6)
                    .collect(),
                form: form.to_string(),
            })
        })
        .collect()
}

/// Bifurcation figure: strobed points against the parameter, paper cases marked.
pub struct BifurcationFigure<'a> {
    /// Columns.
    pub columns: &'a [BifColumn],
    /// Parameter.
    pub param: BifParam,
    /// Logarithmic x axis.
    pub log: bool,
    /// Paper cases on this slice: (value, label).
    pub marks: Vec<(f64, String)>,
}

impl crate::plot::Figure for BifurcationFigure<'_> {
    fn draw<DB: plotters::prelude::DrawingBackend>(
        &self,
        root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        use crate::plot::msg;
        use plotters::prelude::*;
        root.fill(&WHITE).map_err(msg)?;
        let xs: Vec<f64> = self
            .columns
            .iter()
            .map(|c| if self.log { c.value.log10() } else { c.value })
            .collect();
        let (x0, x1) = (
            xs.iter().copied().fold(f64::INFINITY, f64::min),
            xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        let (x0, x1) = if x1 > x0 {
            (x0, x1)
        } else {
            (x0 - 1.0, x0 + 1.0)
        };
        let ys = self
            .columns
            .iter()
            .flat_map(|c| c.strobes_um.iter().copied());
        let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let (y0, y1) = if y1 > y0 {
            (y0 - 0.05 * (y1 - y0), y1 + 0.05 * (y1 - y0))
        } else {
            (y0 - 1.0, y0 + 1.0)
        };
        let name = match self.param {
            BifParam::Kb1Ratio => "k_b1/k_b",
            BifParam::Rpm => "speed (rev/min)",
            BifParam::Kb => "k_b (N/m)",
            BifParam::Delta1 => "δ1 (m)",
        };
        let mut ch = ChartBuilder::on(root)
            .caption(
                format!("Bifurcation diagram: strobed node-6 y against {name}"),
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(msg)?;
        let log = self.log;
        ch.configure_mesh()
            .x_desc(if log {
                format!("log10 {name}")
            } else {
                name.to_string()
            })
            .y_desc("strobed y (µm)")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(msg)?;
        for (c, &x) in self.columns.iter().zip(&xs) {
            ch.draw_series(
                c.strobes_um
                    .iter()
                    .map(|&y| Circle::new((x, y), 1, BLUE.filled())),
            )
            .map_err(msg)?;
        }
        for (v, label) in &self.marks {
            let x = if log { v.log10() } else { *v };
            if x >= x0 && x <= x1 {
                ch.draw_series(LineSeries::new([(x, y0), (x, y1)], RED.stroke_width(1)))
                    .map_err(msg)?;
                ch.draw_series([Text::new(
                    label.clone(),
                    (x, y1 - 0.04 * (y1 - y0)),
                    ("sans-serif", 12).into_font().color(&RED),
                )])
                .map_err(msg)?;
            }
        }
        Ok(())
    }
}

/// The paper's cases that lie on a slice (for marking on the diagram).
pub fn paper_marks(param: BifParam, rpm: f64, reading: Reading) -> Vec<(f64, String)> {
    cases(reading)
        .into_iter()
        .filter(|c| (c.delta1 - 1e-3).abs() < 1e-12)
        .filter_map(|c| match param {
            BifParam::Kb1Ratio if c.kb == 4e7 && c.rpm == rpm => {
                Some((c.kb1 / c.kb, c.paper_form.to_string()))
            }
            BifParam::Rpm if c.kb == 4e7 && (c.kb1 - 2.2e5).abs() < 1.0 => {
                Some((c.rpm, c.paper_form.to_string()))
            }
            BifParam::Kb if c.table == 4 && c.rpm == rpm => Some((c.kb, c.paper_form.to_string())),
            _ => None,
        })
        .collect()
}
