//! Wall time of one `diagnose` call in Rust, the reference for the Python binding's
//! overhead (python/README.md): the record is a `.npy` file [samples, 2] (y, z in metres)
//! written by the Python side, so both time the same samples.
//!
//! ```text
//! cargo run --release --example diagnose_timing -- rec.npy 10240 4000 [reps]
//! ```
//! prints the median and the best of `reps` calls (default 20), in ms. Like the binding,
//! each call builds the `Signal` from the samples (one copy) and the model is loaded once.

use rotordx::diagnose::{default_model, default_ranges, diagnose, DiagnoseParams};
use rotordx::signal::{Channel, LengthUnit, Signal};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [path, fs, rpm, rest @ ..] = args.as_slice() else {
        return Err("usage: diagnose_timing REC.npy FS_HZ RPM [REPS]".into());
    };
    let (fs, rpm): (f64, f64) = (fs.parse()?, rpm.parse()?);
    let reps: usize = rest.first().map_or(Ok(20), |r| r.parse())?.max(1);
    let channels = rotordx::dataset::parse_npy(&std::fs::read(path)?)?;
    let (model, ranges) = (default_model()?, default_ranges()?);
    let params = DiagnoseParams {
        rpm: Some(rpm),
        ..DiagnoseParams::default()
    }
    .validate()?;
    let mut times = Vec::with_capacity(reps);
    let mut severity = String::new();
    for _ in 0..reps {
        let t = std::time::Instant::now();
        let chans = ["y", "z"]
            .iter()
            .zip(&channels)
            .map(|(n, c)| Channel::from_metres(*n, LengthUnit::M, c.clone()))
            .collect();
        let signal = Signal::new(fs, 0.0, chans)?;
        let report = diagnose(&signal, &model, &ranges, &params)?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
        severity = report.severity.to_string();
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{} samples: median {:.2} ms, best {:.2} ms over {reps} calls (severity {severity})",
        channels.first().map_or(0, Vec::len),
        times[reps / 2],
        times[0]
    );
    Ok(())
}
