//! What a second speed adds to one record: every machine of a generation spec is simulated
//! at its drawn speed and again at a second speed (×1.3, or ×0.75 when that would leave
//! the 1500–7000 rev/min range), same machine, fault, unbalance and measurement chain, and
//! `diagnose` reads each record with its speed given. Scored: the first record alone, and
//! "loose if either record reads loose" (what a user does with a run at another speed).
//!
//! `cargo run --release --example second_speed_study -- SPEC.toml [--every K]`
//!
//! Loose = k_b1/k_b < 0.5, healthy = k_b1/k_b = 1 (as `examples/diagnose_survey.rs`).
//! Output: one line per combination rule, and with `--dump FILE` one CSV row per machine.

use rayon::prelude::*;
use rotordx::classify::DetectionScore;
use rotordx::dataset::{dataset_extractor, generate_from_plan, load_spec, plan};
use rotordx::diagnose::{default_model, default_ranges, diagnose, DiagnoseParams};
use rotordx::dynamics::signal_out::yz_signal;
use std::io::Write;
use std::path::Path;

/// Range of the training speeds (rev/min): the second speed stays inside it.
const RPM_RANGE: (f64, f64) = (1500.0, 7000.0);

/// One machine: truth, and (class, evidence) at the first and the second speed.
struct Row {
    id: usize,
    kb1_ratio: f64,
    severity: usize,
    rpm: [f64; 2],
    said: [usize; 2],
    evidence: [bool; 2],
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut every = 1usize;
    if let Some(i) = args.iter().position(|a| a == "--every") {
        every = args.remove(i + 1).parse()?;
        args.remove(i);
    }
    let mut dump: Option<String> = None;
    if let Some(i) = args.iter().position(|a| a == "--dump") {
        dump = Some(args.remove(i + 1));
        args.remove(i);
    }
    let [path] = args.as_slice() else {
        return Err("usage: second_speed_study SPEC.toml [--every K] [--dump FILE]".into());
    };
    let (spec, fams) = load_spec(Path::new(path))?;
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
                let base = &fams
                    .get(p.machine.as_ref().map_or(0, |m| m.family_index))?
                    .rotor;
                let second = if p.rpm * 1.3 <= RPM_RANGE.1 {
                    p.rpm * 1.3
                } else {
                    (p.rpm * 0.75).max(RPM_RANGE.0)
                };
                let mut said = [0usize; 2];
                let mut evidence = [false; 2];
                for (k, rpm) in [p.rpm, second].into_iter().enumerate() {
                    let mut q = p.clone();
                    q.rpm = rpm;
                    let journal_channels = q.journal_channels();
                    let (rec, chans) = generate_from_plan(&spec, base, q, ex).ok()?;
                    // The journal channels only: a keyphasor trace (V) may follow them.
                    let journal = &chans[..journal_channels.min(chans.len())];
                    let sig = yz_signal(journal, rec.fs_hz, rpm).ok()?;
                    let r = diagnose(&sig, &model, &ranges, &params).ok()?;
                    said[k] = r.severity as usize;
                    evidence[k] = r.nonlinearity.robust.present;
                }
                Some(Row {
                    id,
                    kb1_ratio: p.kb1_ratio,
                    severity: p.severity as usize,
                    rpm: [p.rpm, second],
                    said,
                    evidence,
                })
            },
        )
        .filter_map(|r| r)
        .collect();
    if rows.len() < ids.len() {
        eprintln!(
            "{path}: {} of {} machines dropped (a simulation or a diagnosis failed)",
            ids.len() - rows.len(),
            ids.len()
        );
    }
    if let Some(f) = dump {
        let mut f = std::fs::File::create(f)?;
        writeln!(
            f,
            "id,kb1_ratio,truth,rpm1,rpm2,said1,said2,evidence1,evidence2"
        )?;
        for r in &rows {
            writeln!(
                f,
                "{},{:.5e},{},{:.1},{:.1},{},{},{},{}",
                r.id,
                r.kb1_ratio,
                r.severity,
                r.rpm[0],
                r.rpm[1],
                r.said[0],
                r.said[1],
                r.evidence[0],
                r.evidence[1]
            )?;
        }
    }
    type Rule = (&'static str, fn(&Row) -> usize);
    let rules: [Rule; 3] = [
        ("first record alone", |r| r.said[0]),
        ("second record alone", |r| r.said[1]),
        ("either record loose (the larger class)", |r| {
            r.said[0].max(r.said[1])
        }),
    ];
    println!("{path}: {} machines, each at two speeds", rows.len());
    let kb1: Vec<f64> = rows.iter().map(|r| r.kb1_ratio).collect();
    let unconfounded = vec![false; rows.len()];
    for (name, rule) in rules {
        let said: Vec<usize> = rows.iter().map(rule).collect();
        let called: Vec<bool> = said.iter().map(|&c| c != 0).collect();
        let d = DetectionScore::compute(name, &called, &kb1, &unconfounded);
        // Four-class balanced accuracy: the mean per-class recall.
        let recall = |k: usize| {
            let of_k: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].severity == k).collect();
            of_k.iter().filter(|&&i| said[i] == k).count() as f64 / of_k.len().max(1) as f64
        };
        let bal4 = (0..4).map(recall).sum::<f64>() / 4.0;
        println!(
            "  {name}: 4-class {bal4:.3}; loose/healthy {:.3}, FA {:.1} % of {}, loose {:.1} %, severe {:.1} %",
            d.balanced_accuracy,
            100.0 * d.false_alarms_clean,
            d.healthy.0,
            100.0 * d.recall_loose,
            100.0 * d.recall_severe
        );
    }
    Ok(())
}
