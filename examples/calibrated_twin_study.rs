//! Study (issue 28): calibrated twins on machines no model was trained on, one twin per
//! machine, each calibrated on that machine's own tight record.
//!
//! `cargo run --release --example calibrated_twin_study -- PAIRS_DATASET ROTOR FAMILY MACHINES SIGNALS`
//!
//! The dataset is a stored baseline-pairs dataset (`datasets/specs/pairs_heldout.toml`): per
//! machine a tight first run and later runs after service drift, tight as often as loose.
//! For the first MACHINES machines of FAMILY (its nominal rotor file ROTOR): the first run
//! is written as a CSV and given to `twin::build` as the baseline (SIGNALS signals); each
//! later run is then read four ways — by the machine's twin alone, by the embedded
//! one-record model, by the embedded baseline model against the first run, and by the twin
//! saved and loaded as `diagnose --model twin.rdxm` reads it (against the first run it
//! stores, pooled with the baseline model) — and the 4-class and loose-vs-healthy scores of
//! each are printed.
use rotordx::dataset::{read_journal_channels, read_records, SignalRecord};
use rotordx::diagnose::{Context, DiagnoseParams, Diagnoser};
use rotordx::dynamics::signal_out::yz_signal;
use rotordx::twin::{self, CalibrationParams, TwinParams};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

type Res<T> = Result<T, Box<dyn std::error::Error + Send + Sync>>;

/// Balanced accuracy over the classes present.
fn balanced(pairs: &[(usize, usize)], classes: usize) -> f64 {
    let mut recalls = Vec::new();
    for c in 0..classes {
        let n = pairs.iter().filter(|p| p.0 == c).count();
        if n > 0 {
            let hit = pairs.iter().filter(|p| p.0 == c && p.1 == c).count();
            recalls.push(hit as f64 / n as f64);
        }
    }
    recalls.iter().sum::<f64>() / recalls.len().max(1) as f64
}

fn main() -> Res<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let [dir, rotor, family, machines, signals] = a.as_slice() else {
        return Err(
            "usage: calibrated_twin_study PAIRS_DATASET ROTOR FAMILY MACHINES SIGNALS".into(),
        );
    };
    let dir = Path::new(dir);
    let (machines, signals): (usize, usize) = (machines.parse()?, signals.parse()?);
    let records = read_records(dir)?;
    let mut groups: BTreeMap<u64, Vec<&SignalRecord>> = BTreeMap::new();
    for r in records
        .iter()
        .filter(|r| r.plan.family.as_deref() == Some(family.as_str()))
    {
        groups.entry(r.plan.group).or_default().push(r);
    }
    let generic = Diagnoser::embedded()?;
    let tmp = std::env::temp_dir().join("rotordx_calibrated_twin_study");
    std::fs::create_dir_all(&tmp)?;
    // (truth, said) per reader: twin, one record, baseline model, and the twin with its
    // stored tight record (`diagnose --model twin.rdxm`: pooled with the baseline model),
    // and the stored record read by the baseline model alone.
    let mut said: [Vec<(usize, usize)>; 5] = Default::default();
    let mut refused = 0;
    // Later runs the stored-baseline twin read as one record (speed or channels apart).
    let mut read_alone = 0;
    // (truth class, |error| of the twin's identify, of the shipped one) in log10 k_b1/k_b.
    let mut ident: Vec<(usize, f64, f64)> = Vec::new();
    let generic_identify = rotordx::identify::default_model()?;
    let t0 = std::time::Instant::now();
    for (k, (group, runs)) in groups.iter().take(machines).enumerate() {
        let (base, later) = runs.split_first().ok_or("empty group")?;
        let bch = read_journal_channels(dir, base)?;
        let bsig = yz_signal(&bch, base.fs_hz, base.plan.rpm)?;
        let csv: PathBuf = tmp.join(format!("base_{group}.csv"));
        rotordx::signal::save_csv(&bsig, &csv, None)?;
        let params = TwinParams {
            rotor: PathBuf::from(rotor),
            signals,
            seed: 42 + group,
            baseline: Some(CalibrationParams {
                baseline: csv.clone(),
                rpm: Some(base.plan.rpm),
            }),
            ..TwinParams::default()
        }
        .validate()?;
        let report = match twin::build(&params, &|_, _, _| {}) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("machine {group}: twin refused: {e}");
                refused += 1;
                continue;
            }
        };
        // The shipped path: the artifact saved and read back as `diagnose --model` does.
        let path = tmp.join(format!("twin_{group}.rdxm"));
        report.artifact.save(&path)?;
        let (stored, _) = twin::load_diagnoser(&path, None)?;
        // The same stored record read by the baseline model alone (no pooling).
        let (m2, info) = twin::load_model(&path)?;
        let info = info.ok_or("a twin")?;
        let kept = info.baseline.ok_or("a calibrated twin keeps its record")?;
        let unpooled = Diagnoser::new(m2, info.ranges)?
            .with_stored_baseline(kept.baseline()?, kept.describe());
        let twin_identify = twin::load_identify_model(&path)?;
        let art = report.artifact;
        let mine = Diagnoser::new(art.model, art.info.ranges)?;
        for rec in later {
            let c = read_journal_channels(dir, rec)?;
            let s = yz_signal(&c, rec.fs_hz, rec.plan.rpm)?;
            let ctx = Context::new(DiagnoseParams {
                rpm: Some(rec.plan.rpm),
                ..Default::default()
            })?;
            let truth = rec.plan.severity as usize;
            said[0].push((truth, mine.diagnose(&s, &ctx)?.severity as usize));
            said[1].push((truth, generic.diagnose(&s, &ctx)?.severity as usize));
            let b = yz_signal(&bch, base.fs_hz, base.plan.rpm)?;
            let bctx = ctx.clone().with_baseline(b, Some(base.plan.rpm))?;
            said[2].push((truth, generic.diagnose(&s, &bctx)?.severity as usize));
            let r = stored.diagnose(&s, &ctx)?;
            if r.baseline_model
                .as_ref()
                .and_then(|m| m.stored.as_ref())
                .is_none()
            {
                read_alone += 1;
            }
            said[3].push((truth, r.severity as usize));
            said[4].push((truth, unpooled.diagnose(&s, &ctx)?.severity as usize));
            // identify: |log10 k_b1/k_b| error of the twin's and the shipped stage-1 model.
            let fv = rotordx::features::extract(
                &s,
                &rotordx::features::FeatureConfig::for_channels(None, None, Some(rec.plan.rpm)),
            )?;
            let err = |m: &rotordx::identify::IdentifyModel| -> Res<f64> {
                let e = m.predict(&fv)?;
                let k = e.first().ok_or("no estimate")?;
                Ok((k.value.log10() - rec.plan.kb1_ratio.log10()).abs())
            };
            ident.push((truth, err(&twin_identify)?, err(&generic_identify)?));
        }
        eprintln!(
            "machine {} of {machines} (group {group}): k_b {:.2e} N/m, {:.0} s so far",
            k + 1,
            base.plan.kb_n_m,
            t0.elapsed().as_secs_f64()
        );
    }
    let n = said[0].len();
    println!("{family}: {n} later runs of {} machines ({refused} twins refused), {signals} signals per twin; {read_alone} runs read without the stored record", machines.min(groups.len()));
    for (name, s) in [
        "calibrated twin, one record",
        "generic model, one record",
        "generic baseline model",
        "twin with its stored record",
        "stored record, baseline model only",
    ]
    .iter()
    .zip(&said)
    {
        let det: Vec<(usize, usize)> = s
            .iter()
            .map(|&(t, p)| (usize::from(t > 0), usize::from(p > 0)))
            .collect();
        let healthy = det.iter().filter(|d| d.0 == 0).count();
        let fa = det.iter().filter(|d| d.0 == 0 && d.1 == 1).count();
        println!(
            "{name:30} 4 classes {:.3}  detection {:.3}  false alarms {fa} of {healthy}",
            balanced(s, 4),
            balanced(&det, 2)
        );
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    for (what, keep) in [("all runs", 0usize), ("loose runs", 1)] {
        let sel: Vec<&(usize, f64, f64)> = ident.iter().filter(|r| r.0 >= keep).collect();
        println!(
            "identify, {what} ({}): median |error| of log10 k_b1/k_b: twin {:.3}, shipped model {:.3}",
            sel.len(),
            median(sel.iter().map(|r| r.1).collect()),
            median(sel.iter().map(|r| r.2).collect())
        );
    }
    Ok(())
}
