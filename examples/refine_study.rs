//! Study (issue 28): stage 2 of `identify` (the fit by simulation) on machines no model was
//! trained on, with the rotor file as it stands, with the file calibrated on the machine's
//! tight record, and with the calibrated file fitting the change from that record.
//!
//! `cargo run --release --example refine_study -- PAIRS_DATASET ROTOR FAMILY MACHINES [BUDGET_S]`
//!
//! The dataset is a stored baseline-pairs dataset (`datasets/specs/pairs_heldout.toml`): per
//! machine a tight first run and later runs after service drift. For the first MACHINES
//! machines of FAMILY (nominal rotor file ROTOR) the first run calibrates the file
//! (`twin::calibrate`); each later run is read by the shipped stage-1 model and then refined
//! three ways. Prints the median |error| of log10 k_b1/k_b and the 4-class balanced accuracy
//! of each reading (classes from k_b1/k_b as the datasets cut them).
use rayon::prelude::*;
use rotordx::dataset::{read_journal_channels, read_records, SignalRecord};
use rotordx::dynamics::signal_out::yz_signal;
use rotordx::features::{extract, FeatureConfig, FeatureVector};
use rotordx::identify::{self, RefineParams, TightReference};
use rotordx::twin::{self, CalibrationParams};
use std::collections::BTreeMap;
use std::path::Path;

type Res<T> = Result<T, Box<dyn std::error::Error + Send + Sync>>;

fn class_of(ratio: f64) -> usize {
    if ratio >= 0.5 {
        0
    } else if ratio >= 0.05 {
        1
    } else if ratio >= 0.01 {
        2
    } else {
        3
    }
}

fn balanced(pairs: &[(usize, usize)]) -> f64 {
    let mut recalls = Vec::new();
    for c in 0..4 {
        let n = pairs.iter().filter(|p| p.0 == c).count();
        if n > 0 {
            let hit = pairs.iter().filter(|p| p.0 == c && p.1 == c).count();
            recalls.push(hit as f64 / n as f64);
        }
    }
    recalls.iter().sum::<f64>() / recalls.len().max(1) as f64
}

struct Run {
    /// k_b of the later record calibrated as if tight, over the tight record's: the loose
    /// link's equivalent stiffness ratio where the record is linear (NaN: refused).
    recalibrated: f64,
    truth: f64,
    fv: FeatureVector,
    tight: TightReference,
    calibrated: rotordx::model::RotorSpec,
}

fn main() -> Res<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let (dir, rotor_path, family, machines) = match a.as_slice() {
        [d, r, f, m, ..] => (Path::new(d), r, f, m.parse::<usize>()?),
        _ => {
            return Err("usage: refine_study PAIRS_DATASET ROTOR FAMILY MACHINES [BUDGET_S]".into())
        }
    };
    let budget: f64 = a.get(4).map_or(Ok(30.0), |b| b.parse())?;
    let rotor = twin::load_rotor(Path::new(rotor_path))?;
    let records = read_records(dir)?;
    let mut groups: BTreeMap<u64, Vec<&SignalRecord>> = BTreeMap::new();
    for r in records
        .iter()
        .filter(|r| r.plan.family.as_deref() == Some(family.as_str()))
    {
        groups.entry(r.plan.group).or_default().push(r);
    }
    let tmp = std::env::temp_dir().join("rotordx_refine_study");
    std::fs::create_dir_all(&tmp)?;
    let mut runs = Vec::new();
    for (group, rs) in groups.iter().take(machines) {
        let (base, later) = rs.split_first().ok_or("empty group")?;
        let bsig = yz_signal(
            &read_journal_channels(dir, base)?,
            base.fs_hz,
            base.plan.rpm,
        )?;
        let csv = tmp.join(format!("base_{group}.csv"));
        rotordx::signal::save_csv(&bsig, &csv, None)?;
        let cal = match twin::calibrate(
            &rotor,
            &CalibrationParams {
                baseline: csv,
                rpm: Some(base.plan.rpm),
            },
        ) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("machine {group}: calibration refused: {e}");
                continue;
            }
        };
        let tight = TightReference {
            measured: extract(
                &bsig,
                &FeatureConfig::for_channels(None, None, Some(base.plan.rpm)),
            )?,
        };
        for rec in later {
            let s = yz_signal(&read_journal_channels(dir, rec)?, rec.fs_hz, rec.plan.rpm)?;
            let later_csv = tmp.join(format!("later_{}.csv", rec.plan.id));
            rotordx::signal::save_csv(&s, &later_csv, None)?;
            let recalibrated = twin::calibrate(
                &rotor,
                &CalibrationParams {
                    baseline: later_csv,
                    rpm: Some(rec.plan.rpm),
                },
            )
            .map_or(f64::NAN, |c2| c2.kb_n_m.value / cal.kb_n_m.value);
            let fv = extract(
                &s,
                &FeatureConfig::for_channels(None, None, Some(rec.plan.rpm)),
            )?;
            runs.push(Run {
                recalibrated,
                truth: rec.plan.kb1_ratio,
                fv,
                tight: tight.clone(),
                calibrated: cal.calibrated_spec(&rotor.spec),
            });
        }
    }
    let stage1 = identify::default_model()?;
    let t0 = std::time::Instant::now();
    // (truth, stage 1, file, calibrated, calibrated against the tight record)
    let refused = runs.iter().filter(|r| r.recalibrated.is_nan()).count();
    eprintln!(
        "{refused} of {} later records refused by the calibration (not linear)",
        runs.len()
    );
    let out: Vec<[f64; 5]> = runs
        .par_iter()
        .map(|r| -> Res<[f64; 5]> {
            let est = stage1.predict(&r.fv)?;
            let p = RefineParams::from_estimates(&est, budget);
            if budget <= 0.001 {
                // A BUDGET_S of 0: the two-calibration ratio (capped at 1) where the later
                // record is linear, else stage 1; in the three stage-2 rows.
                let two = if r.recalibrated.is_nan() {
                    p.kb1_ratio
                } else {
                    r.recalibrated.min(1.0)
                };
                return Ok([r.truth, p.kb1_ratio, two, two, two]);
            }
            let none = |_: usize, _: f64| {};
            let file = identify::refine(&rotor.spec, &r.fv, &p, &none)?;
            let cal = identify::refine(&r.calibrated, &r.fv, &p, &none)?;
            let rel = identify::refine_against(&r.calibrated, &r.fv, Some(&r.tight), &p, &none)?;
            Ok([
                r.truth,
                p.kb1_ratio,
                file.kb1_ratio,
                cal.kb1_ratio,
                rel.kb1_ratio,
            ])
        })
        .collect::<Res<_>>()?;
    println!(
        "{family}: {} later runs of {} machines, budget {budget} s, {:.0} s",
        out.len(),
        machines.min(groups.len()),
        t0.elapsed().as_secs_f64()
    );
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    for (k, name) in [
        (1, "stage 1 (shipped model)"),
        (2, "stage 2, the rotor file"),
        (3, "stage 2, calibrated file"),
        (4, "stage 2, calibrated, change from tight"),
    ] {
        let err = |keep: &dyn Fn(&[f64; 5]) -> bool| {
            median(
                out.iter()
                    .filter(|r| keep(r))
                    .map(|r| (r[k].log10() - r[0].log10()).abs())
                    .collect(),
            )
        };
        let classes: Vec<(usize, usize)> = out
            .iter()
            .map(|r| (class_of(r[0]), class_of(r[k])))
            .collect();
        let det: Vec<(usize, usize)> = classes
            .iter()
            .map(|&(t, p)| (usize::from(t > 0), usize::from(p > 0)))
            .collect();
        let fa = det.iter().filter(|d| d.0 == 0 && d.1 == 1).count();
        let healthy = det.iter().filter(|d| d.0 == 0).count();
        println!(
            "{name:40} median |err| all {:.3} loose {:.3}  4 classes {:.3}  FA {fa} of {healthy}",
            err(&|_| true),
            err(&|r| r[0] < 0.5),
            balanced(&classes)
        );
    }
    Ok(())
}
