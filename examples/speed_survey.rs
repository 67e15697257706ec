//! Speed-estimation survey on stored datasets: `signal::estimate_speed` (no `--rpm`, no
//! tacho) against each record's simulated speed.
//!
//! `cargo run --release --example speed_survey -- DATASET [DATASET …]`
//!
//! Prints, per dataset, the share of records read within 0.1 % and within 1 % of the true
//! speed, and how the misses are read (the ratio f̂/f and the record's motion form).
use rotordx::dataset::{parse_npy, SignalRecord};
use rotordx::signal::{estimate_speed, SpectrumPlanner, SpeedSearch};
use std::collections::BTreeMap;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dirs: Vec<String> = std::env::args().skip(1).collect();
    if dirs.is_empty() {
        return Err("usage: speed_survey DATASET [DATASET …]".into());
    }
    let mut planner = SpectrumPlanner::new();
    for dir in &dirs {
        let mut records: Vec<_> = std::fs::read_dir(Path::new(dir).join("records"))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        records.sort();
        let (mut n, mut fine, mut close, mut failed) = (0usize, 0usize, 0usize, 0usize);
        let mut misses: BTreeMap<String, usize> = BTreeMap::new();
        let mut examples: Vec<String> = Vec::new();
        for rp in &records {
            let rec: SignalRecord = serde_json::from_str(&std::fs::read_to_string(rp)?)?;
            let sp = rp
                .parent()
                .and_then(Path::parent)
                .map(|d| d.join(format!("signals/{:06}.npy", rec.plan.id)))
                .ok_or("bad path")?;
            let chans = parse_npy(&std::fs::read(&sp)?)?;
            let xs: Vec<&[f64]> = chans.iter().map(Vec::as_slice).collect();
            let truth = rec.plan.rpm / 60.0;
            n += 1;
            match estimate_speed(&mut planner, &xs, rec.fs_hz, &SpeedSearch::default()) {
                Ok(e) => {
                    let r = e.speed_hz / truth;
                    if (r - 1.0).abs() <= 1e-3 {
                        fine += 1;
                    }
                    if (r - 1.0).abs() <= 1e-2 {
                        close += 1;
                    } else {
                        *misses
                            .entry(format!("{:.3} {}", r, rec.motion_form))
                            .or_default() += 1;
                        if examples.len() < 12 {
                            examples.push(format!(
                                "  id {} {} ch {} rpm {:.0} k_b1/k_b {:.3e} read {:.3}× conf {:.2}",
                                rec.plan.id,
                                rec.motion_form,
                                chans.len(),
                                rec.plan.rpm,
                                rec.plan.kb1_ratio,
                                r,
                                e.confidence
                            ));
                        }
                    }
                }
                Err(_) => failed += 1,
            }
        }
        println!(
            "{dir}: {n} records, within 0.1 % {:.1} %, within 1 % {:.1} %, no estimate {failed}",
            100.0 * fine as f64 / n.max(1) as f64,
            100.0 * close as f64 / n.max(1) as f64
        );
        for (k, v) in &misses {
            println!("  miss ratio/form {k}: {v}");
        }
        for e in &examples {
            println!("{e}");
        }
    }
    Ok(())
}
