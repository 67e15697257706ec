//! The context study of issue 27, end to end through [`rotordx::diagnose::Diagnoser`] on a
//! stored dataset of baseline pairs (`variation.baseline_pairs`, signals stored as `.npy`):
//! every later run of a machine read
//!
//! - `one record`: alone, speed given (the one-record path);
//! - `±45° given`: re-expressed as API 670 probes at 45°/−45° and read with the angles;
//! - `±45° unknown`: the same probes read as if they were vertical/horizontal;
//! - `baseline`: against its machine's first (tight) run, each at its own given speed;
//! - `baseline, est.`: the same with the baseline's speed estimated near the record's;
//! - `baseline, mirrored`: both records with z negated (a machine of the other spin sense).
//!
//! `cargo run --release --example context_study -- DATASET [--every K] [--dump FILE] [--pairs-model FILE] [--model FILE]`
//!
//! Per mode: 4-class balanced accuracy, loose (k_b1/k_b < 0.5) against healthy (k_b1 = k_b)
//! balanced accuracy, false alarms on healthy runs, loose and severe recall; and how often
//! the `±45°` readings keep the one-record class and loose-or-not.
use rayon::prelude::*;
use rotordx::dataset::{read_journal_channels, read_records};
use rotordx::diagnose::{Context, DiagnoseParams, Diagnoser};
use rotordx::dynamics::signal_out::yz_signal;
use rotordx::signal::{ProbeFrame, Signal};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

const MODES: [&str; 6] = [
    "one record",
    "±45° given",
    "±45° unknown",
    "baseline",
    "baseline, est.",
    "baseline, mirrored",
];

struct Row {
    id: usize,
    truth: usize,
    kb1: f64,
    family: String,
    said: [Option<(usize, f64)>; 6],
}

fn as_probes(chans: &[Vec<f64>], frame: ProbeFrame) -> Vec<Vec<f64>> {
    let (u1, u2): (Vec<f64>, Vec<f64>) = chans[0]
        .iter()
        .zip(&chans[1])
        .map(|(&y, &z)| frame.to_probes(y, z))
        .unzip();
    vec![u1, u2]
}

fn mirrored(chans: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut c = chans.to_vec();
    if let Some(z) = c.get_mut(1) {
        z.iter_mut().for_each(|v| *v = -*v);
    }
    c
}

fn main() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut every = 1usize;
    if let Some(i) = args.iter().position(|a| a == "--every") {
        every = args.remove(i + 1).parse()?;
        args.remove(i);
    }
    let mut dump: Option<std::fs::File> = None;
    if let Some(i) = args.iter().position(|a| a == "--dump") {
        dump = Some(std::fs::File::create(args.remove(i + 1))?);
        args.remove(i);
    }
    // --pairs-model FILE: another baseline model than the embedded one.
    let mut pairs_model = None;
    if let Some(i) = args.iter().position(|a| a == "--pairs-model") {
        pairs_model = Some(args.remove(i + 1));
        args.remove(i);
    }
    // --model FILE: another one-record model than the embedded one (the embedded ranges).
    let mut one_record_model = None;
    if let Some(i) = args.iter().position(|a| a == "--model") {
        one_record_model = Some(args.remove(i + 1));
        args.remove(i);
    }
    let dir =
        Path::new(args.first().ok_or(
            "usage: context_study DATASET [--every K] [--pairs-model FILE] [--model FILE]",
        )?);
    let records = read_records(dir)?;
    let first: BTreeMap<u64, usize> = records
        .iter()
        .enumerate()
        .rev()
        .map(|(i, r)| (r.plan.group, i))
        .collect();
    let diagnoser = match &one_record_model {
        Some(p) => Diagnoser::new(
            rotordx::classify::ModelArtifact::load(Path::new(p))?,
            rotordx::diagnose::default_ranges()?,
        )?,
        None => Diagnoser::embedded()?,
    };
    let diagnoser = match &pairs_model {
        Some(p) => {
            diagnoser.with_pair_model(rotordx::classify::ModelArtifact::load(Path::new(p))?)?
        }
        None => diagnoser,
    };
    let later: Vec<usize> = (0..records.len())
        .filter(|&i| first[&records[i].plan.group] != i)
        .step_by(every.max(1))
        .collect();
    let rows: Vec<Row> = later
        .par_iter()
        .map(|&i| {
            let rec = &records[i];
            let base = &records[first[&rec.plan.group]];
            let (c, b) = (
                read_journal_channels(dir, rec).ok(),
                read_journal_channels(dir, base).ok(),
            );
            let mut said: [Option<(usize, f64)>; 6] = [None; 6];
            let (Some(c), Some(b)) = (c, b) else {
                return Row {
                    id: rec.plan.id,
                    truth: rec.plan.severity as usize,
                    kb1: rec.plan.kb1_ratio,
                    family: rec.plan.family.clone().unwrap_or_default(),
                    said,
                };
            };
            let params = |frame: Option<ProbeFrame>| DiagnoseParams {
                rpm: Some(rec.plan.rpm),
                probe_frame: frame,
                ..Default::default()
            };
            let sig = |ch: &[Vec<f64>], rpm: f64| -> Option<Signal> {
                yz_signal(ch, rec.fs_hz, rpm).ok()
            };
            let read = |s: Option<Signal>, ctx: Option<Context>| -> Option<(usize, f64)> {
                match diagnoser.diagnose(&s?, &ctx?) {
                    Ok(r) => Some((r.severity as usize, r.loose_probability)),
                    Err(e) => {
                        eprintln!("record {}: {e}", rec.plan.id);
                        None
                    }
                }
            };
            said[0] = read(sig(&c, rec.plan.rpm), Context::new(params(None)).ok());
            if c.len() == 2 {
                let p = as_probes(&c, ProbeFrame::API_670);
                said[1] = read(
                    sig(&p, rec.plan.rpm),
                    Context::new(params(Some(ProbeFrame::API_670))).ok(),
                );
                said[2] = read(sig(&p, rec.plan.rpm), Context::new(params(None)).ok());
            }
            let with_base = |bch: &[Vec<f64>], rpm: Option<f64>| {
                let bs = yz_signal(bch, base.fs_hz, base.plan.rpm).ok()?;
                let bs = if rpm.is_none() {
                    bs.without_speed()
                } else {
                    bs
                };
                Context::new(params(None)).ok()?.with_baseline(bs, rpm).ok()
            };
            said[3] = read(sig(&c, rec.plan.rpm), with_base(&b, Some(base.plan.rpm)));
            said[4] = read(sig(&c, rec.plan.rpm), with_base(&b, None));
            said[5] = read(
                sig(&mirrored(&c), rec.plan.rpm),
                with_base(&mirrored(&b), Some(base.plan.rpm)),
            );
            Row {
                id: rec.plan.id,
                truth: rec.plan.severity as usize,
                kb1: rec.plan.kb1_ratio,
                family: rec.plan.family.clone().unwrap_or_default(),
                said,
            }
        })
        .collect();
    if let Some(f) = dump.as_mut() {
        writeln!(
            f,
            "id,family,truth,kb1_ratio,{}",
            MODES.map(|m| format!("class {m},p_loose {m}")).join(",")
        )?;
        for r in &rows {
            let cells: Vec<String> = r
                .said
                .iter()
                .map(|s| s.map_or(",".into(), |(c, p)| format!("{c},{p:.4}")))
                .collect();
            writeln!(
                f,
                "{},{},{},{},{}",
                r.id,
                r.family,
                r.truth,
                r.kb1,
                cells.join(",")
            )?;
        }
    }
    println!(
        "{}: {} later runs of {} machines",
        dir.display(),
        rows.len(),
        first.len()
    );
    println!(
        "{:<20} {:>5} {:>8} {:>8} {:>12} {:>8} {:>8}",
        "mode", "read", "4-class", "det.bal", "FA (n)", "loose", "severe"
    );
    for (m, name) in MODES.iter().enumerate() {
        let mut conf = [[0usize; 4]; 4];
        let (mut healthy, mut fa, mut loose, mut hit, mut sev, mut sev_hit, mut n) =
            (0, 0, 0, 0, 0, 0, 0);
        for r in &rows {
            let Some((c, _)) = r.said[m] else { continue };
            n += 1;
            conf[r.truth][c] += 1;
            if r.kb1 == 1.0 {
                healthy += 1;
                fa += usize::from(c != 0);
            }
            if r.kb1 < 0.5 {
                loose += 1;
                hit += usize::from(c != 0);
            }
            if r.kb1 < 0.01 {
                sev += 1;
                sev_hit += usize::from(c != 0);
            }
        }
        let recall: Vec<f64> = (0..4)
            .filter(|&k| conf[k].iter().sum::<usize>() > 0)
            .map(|k| conf[k][k] as f64 / conf[k].iter().sum::<usize>() as f64)
            .collect();
        let bal = recall.iter().sum::<f64>() / recall.len().max(1) as f64;
        let q = |a: usize, b: usize| a as f64 / b.max(1) as f64;
        println!(
            "{:<20} {:>5} {:>8.3} {:>8.3} {:>6.1} % ({}) {:>6.1} % {:>6.1} %",
            name,
            n,
            bal,
            0.5 * (1.0 - q(fa, healthy) + q(hit, loose)),
            100.0 * q(fa, healthy),
            healthy,
            100.0 * q(hit, loose),
            100.0 * q(sev_hit, sev)
        );
    }
    for (m, name) in [(1usize, "±45° given"), (2, "±45° unknown")] {
        let (mut both, mut same_class, mut same_loose) = (0, 0, 0);
        for r in &rows {
            if let (Some(a), Some(b)) = (r.said[0], r.said[m]) {
                both += 1;
                same_class += usize::from(a.0 == b.0);
                same_loose += usize::from((a.0 != 0) == (b.0 != 0));
            }
        }
        println!(
            "{name} against one record: class unchanged {:.1} %, loose-or-not unchanged {:.1} % ({both} records)",
            100.0 * same_class as f64 / both.max(1) as f64,
            100.0 * same_loose as f64 / both.max(1) as f64
        );
    }
    Ok(())
}
