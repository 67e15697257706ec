//! End-to-end survey of `diagnose` on stored datasets, the way a user runs it on a record:
//! the embedded model, the gate, and the speed given or (with `--estimate-speed`)
//! estimated from the signal.
//!
//! `cargo run --release --example diagnose_survey -- [--estimate-speed] [--y-only] DATASET [DATASET …]`
//!
//! Per dataset: the 4-class balanced accuracy, loose (k_b1/k_b < 0.5) vs healthy
//! (k_b1 = k_b) balanced accuracy, false alarms, loose and severe recall, and how many
//! speeds were misread by more than 1 %.
use rotordx::dataset::{parse_npy, Severity, SignalRecord};
use rotordx::diagnose::{default_model, default_ranges, diagnose, DiagnoseParams};
use rotordx::dynamics::signal_out::yz_signal;
use rotordx::signal::{estimate_speed, SpectrumPlanner, SpeedSearch};
use std::io::Write;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let estimate = args.iter().any(|a| a == "--estimate-speed");
    args.retain(|a| a != "--estimate-speed");
    // --rule RULE[:MIN]: diagnose at the estimate and at its alternative (when its score
    // ratio ≥ MIN) and keep one: min / max P(loose), or the oracle (the truer speed).
    let mut rule: Option<String> = None;
    let mut alt_min = 0.5;
    if let Some(i) = args.iter().position(|a| a == "--rule") {
        let v = args.remove(i + 1);
        args.remove(i);
        let mut it = v.split(':');
        rule = it.next().map(str::to_string);
        if let Some(m) = it.next() {
            alt_min = m.parse()?;
        }
    }
    if args.is_empty() {
        return Err("usage: diagnose_survey [--estimate-speed] DATASET [DATASET …]".into());
    }
    // --every K: every K-th record only.
    let mut every = 1usize;
    if let Some(i) = args.iter().position(|a| a == "--every") {
        every = args.remove(i + 1).parse()?;
        args.remove(i);
    }
    // --negate y|yz: flip the sign of the vertical (and horizontal) channel, as a probe
    // mounted the other way round reads it.
    let mut negate = 0usize;
    if let Some(i) = args.iter().position(|a| a == "--negate") {
        negate = match args.remove(i + 1).as_str() {
            "y" => 1,
            "yz" => 2,
            other => return Err(format!("--negate y|yz, got {other}").into()),
        };
        args.remove(i);
    }
    // --y-only: the vertical channel alone (a single-probe installation).
    let y_only = args.iter().any(|a| a == "--y-only");
    args.retain(|a| a != "--y-only");
    // --dump FILE: one CSV row per record (truth, verdict, physics labels).
    let mut dump: Option<std::fs::File> = None;
    if let Some(i) = args.iter().position(|a| a == "--dump") {
        let path = args.remove(i + 1);
        args.remove(i);
        let mut f = std::fs::File::create(path)?;
        writeln!(f, "dataset,id,family,truth,kb1_ratio,said,p_loose,p_model,rpm,rpm_read,snr_db,channels,motion_form,soft_fraction,contact_fraction,stiffness_loss,delta1_um,max_yb_um,p_tight,p_slight,p_moderate,p_severe,evidence")?;
        dump = Some(f);
    }
    let model = default_model()?;
    let ranges = default_ranges()?;
    let params = DiagnoseParams::default().validate()?;
    for dir in &args {
        let mut records: Vec<_> = std::fs::read_dir(Path::new(dir).join("records"))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        records.sort();
        let records: Vec<_> = records.into_iter().step_by(every.max(1)).collect();
        let mut conf = [[0usize; 4]; 4];
        let (mut healthy, mut fa, mut loose, mut hit, mut severe, mut sev_hit) = (0, 0, 0, 0, 0, 0);
        let (mut misread, mut failed) = (0, 0);
        for rp in &records {
            let rec: SignalRecord = serde_json::from_str(&std::fs::read_to_string(rp)?)?;
            let sp = Path::new(dir).join(format!("signals/{:06}.npy", rec.plan.id));
            let mut chans = parse_npy(&std::fs::read(&sp)?)?;
            // The journal channels only: a stored keyphasor trace (V) is no displacement.
            chans.truncate(if y_only {
                1
            } else {
                rec.plan.journal_channels()
            });
            for c in chans.iter_mut().take(negate) {
                c.iter_mut().for_each(|v| *v = -*v);
            }
            let mut sig = yz_signal(&chans, rec.fs_hz, rec.plan.rpm)?;
            if estimate {
                sig = sig.without_speed();
            }
            let r = if let Some(rule) = rule.as_deref() {
                let mut planner = SpectrumPlanner::new();
                let xs: Vec<&[f64]> = chans.iter().map(Vec::as_slice).collect();
                let Ok(e) = estimate_speed(&mut planner, &xs, rec.fs_hz, &SpeedSearch::default())
                else {
                    failed += 1;
                    continue;
                };
                let at = |hz: f64| -> Result<_, String> {
                    let s = yz_signal(&chans, rec.fs_hz, hz * 60.0).map_err(|e| e.to_string())?;
                    diagnose(&s, &model, &ranges, &params).map_err(|e| e.to_string())
                };
                let first = at(e.speed_hz);
                let alt = e.alternative.filter(|a| a.1 >= alt_min).map(|a| at(a.0));
                match (first, alt) {
                    (Ok(a), Some(Ok(b))) => {
                        let pick_b = match rule {
                            "min" => b.loose_probability < a.loose_probability,
                            "tight" => {
                                b.loose_probability < a.loose_probability
                                    && b.severity as usize == 0
                            }
                            "max" => b.loose_probability > a.loose_probability,
                            "oracle" => {
                                (b.rpm / rec.plan.rpm - 1.0).abs()
                                    < (a.rpm / rec.plan.rpm - 1.0).abs()
                            }
                            _ => false,
                        };
                        Ok(if pick_b { b } else { a })
                    }
                    (Ok(a), _) => Ok(a),
                    (Err(e), _) => Err(e),
                }
            } else {
                diagnose(&sig, &model, &ranges, &params).map_err(|e| e.to_string())
            };
            let r = match r {
                Ok(r) => r,
                Err(_) => {
                    failed += 1;
                    continue;
                }
            };
            if (r.rpm / rec.plan.rpm - 1.0).abs() > 0.01 {
                misread += 1;
            }
            if let Some(f) = dump.as_mut() {
                writeln!(
                    f,
                    "{dir},{},{},{},{},{},{:.4},{:.4},{:.1},{:.1},{:.1},{},{},{:.4},{:.4},{:.4},{:.2},{:.2},{:.5},{:.5},{:.5},{:.5},{}",
                    rec.plan.id,
                    rec.plan.family.as_deref().unwrap_or("-"),
                    rec.plan.severity,
                    rec.plan.kb1_ratio,
                    r.severity,
                    r.loose_probability,
                    r.model_loose_probability,
                    rec.plan.rpm,
                    r.rpm,
                    rec.plan.snr_db,
                    chans.len(),
                    rec.motion_form,
                    rec.physics.soft_fraction,
                    rec.physics.contact_fraction,
                    rec.physics.stiffness_loss,
                    rec.plan.delta1_m * 1e6,
                    rec.max_yb_um,
                    r.probabilities.get(&Severity::Tight).copied().unwrap_or(f64::NAN),
                    r.probabilities.get(&Severity::Slight).copied().unwrap_or(f64::NAN),
                    r.probabilities.get(&Severity::Moderate).copied().unwrap_or(f64::NAN),
                    r.probabilities.get(&Severity::Severe).copied().unwrap_or(f64::NAN),
                    r.nonlinearity.robust.present
                )?;
            }
            let truth = rec.plan.severity as usize;
            let said = r.severity as usize;
            conf[truth][said] += 1;
            let called_loose = said != 0;
            if rec.plan.kb1_ratio >= 1.0 {
                healthy += 1;
                fa += called_loose as usize;
            } else if rec.plan.kb1_ratio < 0.5 {
                loose += 1;
                hit += called_loose as usize;
                if rec.plan.kb1_ratio < 0.01 {
                    severe += 1;
                    sev_hit += called_loose as usize;
                }
            }
        }
        let recall = |k: usize| conf[k][k] as f64 / conf[k].iter().sum::<usize>().max(1) as f64;
        let bal4 = (0..4).map(recall).sum::<f64>() / 4.0;
        let pct = |a: usize, b: usize| 100.0 * a as f64 / b.max(1) as f64;
        let det =
            0.5 * (1.0 - fa as f64 / healthy.max(1) as f64 + hit as f64 / loose.max(1) as f64);
        println!(
            "{dir} (speed {}): 4-class {bal4:.3}; loose/healthy {det:.3}, FA {:.1} % of {healthy}, loose {:.1} %, severe {:.1} %; speed misread {misread}, failed {failed}",
            if let Some(r) = &rule { format!("rule {r} ≥ {alt_min}") } else if estimate { "estimated".into() } else { "given".into() },
            pct(fa, healthy),
            pct(hit, loose),
            pct(sev_hit, severe)
        );
    }
    Ok(())
}
