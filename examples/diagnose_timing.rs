//! Wall time of one `diagnose` call in Rust, the reference for the Python binding's
//! overhead (python/README.md): the record is a `.npy` file [samples, 2] (y, z in metres)
//! written by the Python side, so both time the same samples.
//!
//! ```text
//! cargo run --release --example diagnose_timing -- rec.npy 10240 4000 [reps]
//! ```
//! prints the median and the best of `reps` calls (default 20), in ms, then five rounds of 400 calls
//! in one thread against the same 400 shared by two threads: the machine's own scaling, which the
//! binding's two-thread figure is measured against. Like the binding, each call goes
//! through the embedded [`Diagnoser`] (built once) and builds the `Signal` from the
//! samples (one copy).

use rotordx::diagnose::{Context, DiagnoseParams, Diagnoser};
use rotordx::signal::{Channel, LengthUnit, Signal};

/// One diagnosis of the samples, as the binding makes it; returns the severity.
fn call(
    d: &Diagnoser,
    context: &Context,
    channels: &[Vec<f64>],
    fs: f64,
) -> Result<String, Box<dyn std::error::Error + Send + Sync>> {
    let chans = ["y", "z"]
        .iter()
        .zip(channels)
        .map(|(n, c)| Channel::from_metres(*n, LengthUnit::M, c.clone()))
        .collect();
    let signal = Signal::new(fs, 0.0, chans)?;
    Ok(d.diagnose(&signal, context)?.severity.to_string())
}

/// The process's CPU time (s), NaN where unknown.
fn cpu_s() -> f64 {
    rotordx::twin::process_cpu_s().unwrap_or(f64::NAN)
}

/// The CPU time the hypervisor gave to other guests (s, all CPUs: `/proc/stat`, at
/// 100 ticks/s), NaN where unknown.
fn steal_s() -> f64 {
    std::fs::read_to_string("/proc/stat")
        .ok()
        .and_then(|t| {
            t.lines()
                .next()?
                .split_whitespace()
                .nth(8)?
                .parse::<f64>()
                .ok()
        })
        .map_or(f64::NAN, |ticks| ticks / 100.0)
}

/// Rounds of the two-thread measurement, and the calls of each thread in a round.
const ROUNDS: usize = 5;
const PER_THREAD: usize = 200;

fn main() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [path, fs, rpm, rest @ ..] = args.as_slice() else {
        return Err("usage: diagnose_timing REC.npy FS_HZ RPM [REPS]".into());
    };
    let (fs, rpm): (f64, f64) = (fs.parse()?, rpm.parse()?);
    let reps: usize = rest.first().map_or(Ok(20), |r| r.parse())?.max(1);
    let channels = rotordx::dataset::parse_npy(&std::fs::read(path)?)?;
    let d = Diagnoser::embedded()?;
    let context = Context::new(DiagnoseParams {
        rpm: Some(rpm),
        ..DiagnoseParams::default()
    })?;
    let mut times = Vec::with_capacity(reps);
    let mut severity = String::new();
    for _ in 0..reps {
        let t = std::time::Instant::now();
        severity = call(&d, &context, &channels, fs)?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{} samples: median {:.2} ms, best {:.2} ms over {reps} calls (severity {severity})",
        channels.first().map_or(0, Vec::len),
        times[reps / 2],
        times[0]
    );
    let work = |n: usize| -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        for _ in 0..n {
            call(&d, &context, &channels, fs)?;
        }
        Ok(())
    };
    // Five rounds of 400 calls in one thread against the same 400 shared by two threads
    // (about 1 s each): one short run is at the mercy of the VM's neighbours.
    let mut ratios = Vec::with_capacity(ROUNDS);
    let (mut busy, mut stolen) = (Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        let t = std::time::Instant::now();
        work(2 * PER_THREAD)?;
        let one = t.elapsed().as_secs_f64();
        let (t, cpu, st) = (std::time::Instant::now(), cpu_s(), steal_s());
        std::thread::scope(|s| {
            let a = s.spawn(|| work(PER_THREAD));
            let b = s.spawn(|| work(PER_THREAD));
            [a.join(), b.join()]
                .into_iter()
                .try_for_each(|r| r.map_err(|_| "a timing thread panicked")?)
        })?;
        let wall = t.elapsed().as_secs_f64();
        ratios.push(one / wall);
        busy.push(format!("{:.2}", (cpu_s() - cpu) / wall));
        stolen.push(format!("{:.2}", (steal_s() - st) / wall));
    }
    let text: Vec<String> = ratios.iter().map(|r| format!("{r:.2}")).collect();
    ratios.sort_by(f64::total_cmp);
    println!(
        "{} calls, two threads against one, {ROUNDS} rounds: {}x; median {:.2}x",
        2 * PER_THREAD,
        text.join(" "),
        ratios[ROUNDS / 2]
    );
    println!(
        "two-thread phase: CPU busy {} of 2 cores; stolen by the hypervisor {} cores",
        busy.join(" "),
        stolen.join(" ")
    );
    Ok(())
}
