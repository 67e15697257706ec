//! What a pedestal channel adds to the journal record: every machine of a generation spec
//! is simulated once with a third probe, `ped_left_y` (the loose pedestal's own vertical
//! vibration: with the foundation as ground, the loose link's deformation, which the
//! piecewise-linear law acts on). The journal record, its noise and its confounders are
//! those of the dataset; the pedestal channel gets white noise at the record's SNR.
//!
//! Two statistics of the pedestal channel, beside the shipped `diagnose` of the journal:
//! - **transmissibility** `T = |P₁ₓ| / |Y₁ₓ|`, the 1X amplitude of the pedestal over that
//!   of the journal (scale-free: the unbalance cancels). A pedestal standing on a soft
//!   link moves with the shaft; a tight one barely moves. Its threshold `T*` is the 99th
//!   percentile of T on the healthy machines of the first (training) spec, never of a
//!   test spec.
//! - **lines**: `diagnose`'s training-free line test run on the pedestal channel alone
//!   (`nonlinearity.robust.present`): a touching pedestal is truncated where it is seen.
//!
//! `cargo run --release --example pedestal_channel_study -- TRAIN.toml TEST.toml … [--every K]
//! [--train-every K]` (every K-th signal of the test and the training specs)
//!
//! Loose = k_b1/k_b < 0.5, healthy = k_b1/k_b = 1 (as `examples/diagnose_survey.rs`).

use rayon::prelude::*;
use rotordx::classify::DetectionScore;
use rotordx::dataset::{dataset_extractor, generate_with_probes, load_spec, plan};
use rotordx::diagnose::{default_model, default_ranges, diagnose, DiagnoseParams};
use rotordx::dynamics::signal_out::yz_signal;
use rotordx::rng::Rng;
use rotordx::signal::{AngleDomain, RotorSpeed, SpectrumPlanner};
use std::path::Path;

/// The extra probe every rotor file of `models/rotors/` defines on the loose pedestal.
const PEDESTAL_PROBE: &str = "ped_left_y";

/// One machine: truth, the journal verdict and the pedestal statistics.
struct Row {
    family: usize,
    kb1_ratio: f64,
    severity: usize,
    confounded: bool,
    said: usize,
    transmissibility: f64,
    deflection: f64,
    pedestal_lines: bool,
}

/// 1X amplitude of `x` (m, sampled at `fs`, speed `rpm`) from the order spectrum the
/// features use: the last whole revolutions resampled to constant angle, bin 1X.
fn amplitude_1x(x: &[f64], fs: f64, rpm: f64) -> Option<f64> {
    let sig = yz_signal(&[x.to_vec()], fs, rpm).ok()?;
    let ad = AngleDomain::resample(&sig, &[0], &RotorSpeed::given_rpm(rpm), 0.0).ok()?;
    let o = ad.order_spectrum(&mut SpectrumPlanner::new(), 0)?;
    Some(o.amplitude(1, 1))
}

fn survey(path: &str, every: usize) -> Result<(Vec<Row>, Vec<String>), Box<dyn std::error::Error>> {
    let (spec, fams) = load_spec(Path::new(path))?;
    let names = fams.iter().map(|f| f.rotor.name.clone()).collect();
    let model = default_model()?;
    let ranges = default_ranges()?;
    let params = DiagnoseParams::default().validate()?;
    let ids: Vec<usize> = (0..spec.signals).step_by(every.max(1)).collect();
    let rows: Vec<Row> = ids
        .par_iter()
        .map_init(
            || dataset_extractor().expect("the dataset extractor's settings are valid"),
            |ex, &id| -> Option<Row> {
                let p = plan(&spec, &fams, id).ok()?;
                let family = p.machine.as_ref().map_or(0, |m| m.family_index);
                let base = &fams.get(family)?.rotor;
                let (rpm, snr_db, seed) = (p.rpm, p.snr_db, spec.seed);
                // The journal channels only: a keyphasor trace (V) may follow them.
                let journal_channels = p.journal_channels();
                let g = generate_with_probes(&spec, base, p, ex, &[PEDESTAL_PROBE, "n6y"]).ok()?;
                let journal = &g.measured[..journal_channels.min(g.measured.len())];
                let sig = yz_signal(journal, g.record.fs_hz, rpm).ok()?;
                let journal = diagnose(&sig, &model, &ranges, &params).ok()?;
                // The instruments, each with white noise at the record's SNR: a casing
                // sensor reads the pedestal P; a proximity probe on the housing reads the
                // shaft relative to it, D = Y − P.
                let [pc, yc] = g.extra.as_slice() else {
                    return None;
                };
                let mut rng = Rng::new(seed, id as u64, 77);
                let mut measure = |x: Vec<f64>| -> Vec<f64> {
                    let mean = x.iter().sum::<f64>() / x.len() as f64;
                    let rms =
                        (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64).sqrt();
                    let sigma = rms / 10f64.powf(snr_db / 20.0);
                    x.iter().map(|v| v + sigma * rng.normal()).collect()
                };
                let ped = measure(pc.clone());
                let rel = measure(yc.iter().zip(pc).map(|(y, p)| y - p).collect());
                let fs = g.record.fs_hz;
                let amp = |x: &[f64]| amplitude_1x(x, fs, rpm);
                let (a_p, a_d, a_y) = (amp(&ped)?, amp(&rel)?, amp(yc)?);
                let transmissibility = a_p / a_y;
                let deflection = a_d / a_p;
                let ped_sig = yz_signal(&[ped], fs, rpm).ok()?;
                let pedestal_lines = diagnose(&ped_sig, &model, &ranges, &params)
                    .ok()?
                    .nonlinearity
                    .robust
                    .present;
                let plan = &g.record.plan;
                Some(Row {
                    family,
                    kb1_ratio: plan.kb1_ratio,
                    severity: plan.severity as usize,
                    confounded: plan.confounders.is_some(),
                    said: journal.severity as usize,
                    transmissibility,
                    deflection,
                    pedestal_lines,
                })
            },
        )
        .filter_map(|r| r)
        .collect::<Vec<Row>>();
    if rows.len() < ids.len() {
        eprintln!(
            "{path}: {} of {} machines dropped (a simulation or a diagnosis failed)",
            ids.len() - rows.len(),
            ids.len()
        );
    }
    Ok((rows, names))
}

/// A per-machine statistic.
type Stat = fn(&Row) -> f64;

fn quantile(mut v: Vec<f64>, q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut every = 1usize;
    if let Some(i) = args.iter().position(|a| a == "--every") {
        every = args.remove(i + 1).parse()?;
        args.remove(i);
    }
    let mut train_every = every;
    if let Some(i) = args.iter().position(|a| a == "--train-every") {
        train_every = args.remove(i + 1).parse()?;
        args.remove(i);
    }
    let Some((train, tests)) = args.split_first() else {
        return Err(
            "usage: pedestal_channel_study TRAIN.toml TEST.toml … [--every K] [--train-every K]"
                .into(),
        );
    };
    let (train_rows, train_names) = survey(train, train_every)?;
    let healthy = |rows: &[Row], fam: Option<usize>, stat: Stat| -> Vec<f64> {
        rows.iter()
            .filter(|r| r.kb1_ratio >= 1.0 && fam.is_none_or(|f| r.family == f))
            .map(stat)
            .collect()
    };
    let t_of: Stat = |r| r.transmissibility;
    let r_of: Stat = |r| r.deflection;
    let t_star = quantile(healthy(&train_rows, None, t_of), 0.99);
    let r_star = quantile(healthy(&train_rows, None, r_of), 0.01);
    println!(
        "{train}: {} machines; on its healthy machines T* = 99th percentile of T = {t_star:.4}, R* = 1st percentile of R = {r_star:.4}",
        train_rows.len()
    );
    let describe = |rows: &[Row], names: &[String]| {
        for (k, name) in names.iter().enumerate() {
            let of = |sev: Option<usize>, stat: Stat| -> Vec<f64> {
                rows.iter()
                    .filter(|r| r.family == k)
                    .filter(|r| sev.map_or(r.kb1_ratio >= 1.0, |s| r.severity == s))
                    .map(stat)
                    .collect()
            };
            let n = of(None, t_of).len();
            if n == 0 {
                continue;
            }
            let med = |v: Vec<f64>| quantile(v, 0.5);
            println!(
                "    {name} (healthy n {n}, severe n {}): T median healthy {:.3} / severe {:.3}; R median healthy {:.4} (1 %: {:.4}) / slight {:.4} / moderate {:.4} / severe {:.4}",
                of(Some(3), t_of).len(),
                med(of(None, t_of)),
                med(of(Some(3), t_of)),
                med(of(None, r_of)),
                quantile(of(None, r_of), 0.01),
                med(of(Some(1), r_of)),
                med(of(Some(2), r_of)),
                med(of(Some(3), r_of)),
            );
        }
    };
    describe(&train_rows, &train_names);
    for test in tests {
        let (rows, names) = survey(test, every)?;
        println!("{test}: {} machines", rows.len());
        describe(&rows, &names);
        type Rule = (&'static str, Box<dyn Fn(&Row) -> bool>);
        let rules: [Rule; 5] = [
            (
                "journal alone (shipped diagnose)",
                Box::new(|r| r.said != 0),
            ),
            (
                "journal or pedestal lines",
                Box::new(|r| r.said != 0 || r.pedestal_lines),
            ),
            (
                "journal or T > T*",
                Box::new(move |r| r.said != 0 || r.transmissibility > t_star),
            ),
            (
                "journal or R < R*",
                Box::new(move |r| r.said != 0 || r.deflection < r_star),
            ),
            (
                "journal or pedestal lines or R < R*",
                Box::new(move |r| r.said != 0 || r.pedestal_lines || r.deflection < r_star),
            ),
        ];
        let kb1: Vec<f64> = rows.iter().map(|r| r.kb1_ratio).collect();
        let confounded: Vec<bool> = rows.iter().map(|r| r.confounded).collect();
        for (name, rule) in &rules {
            let called: Vec<bool> = rows.iter().map(rule).collect();
            let d = DetectionScore::compute(name, &called, &kb1, &confounded);
            let healthy = rows.iter().filter(|r| r.kb1_ratio >= 1.0).count();
            let fa = rows
                .iter()
                .zip(&called)
                .filter(|(r, &c)| r.kb1_ratio >= 1.0 && c)
                .count();
            println!(
                "  {name}: loose/healthy {:.3}, FA {fa} of {healthy}, loose {:.1} %, severe {:.1} %",
                d.balanced_accuracy,
                100.0 * d.recall_loose,
                100.0 * d.recall_severe
            );
        }
    }
    Ok(())
}
