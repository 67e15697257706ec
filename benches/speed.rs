//! Benchmarks of the speed issue (#14): CSV reading (in memory and streamed), the dense eigen-decomposition and the
//! default Campbell diagram. Called from `benches/main.rs`; numbers in `benches/README.md`.

use criterion::Criterion;
use nalgebra::DMatrix;
use rotordx::signal::{load_csv, read_csv, CsvStream, ReadOptions};
use std::hint::black_box;
use std::time::Duration;

/// A 100,000-sample two-channel record at 25.6 kHz, 4000 rev/min, P-3-like, in µm with 7
/// significant digits: comma-separated, or `;` with decimal commas (a logger export).
pub fn csv_text(decimal_comma: bool) -> String {
    use std::fmt::Write;
    let (fs, f) = (25_600.0, 4000.0 / 60.0);
    let mut s = String::with_capacity(4_000_000);
    s.push_str(if decimal_comma {
        "t_s;y_um;z_um\n"
    } else {
        "t_s,y_um,z_um\n"
    });
    for i in 0..100_000 {
        let t = i as f64 / fs;
        let th = std::f64::consts::TAU * f * t;
        let y = 10.0 * th.cos() + 12.0 * (th / 3.0).cos() + 1.5 * (2.0 * th / 3.0).sin();
        let z = 4.0 * th.sin() + 0.1 * (th / 3.0).cos();
        let line = format!("{t:.7},{y:.7},{z:.7}\n");
        if decimal_comma {
            let _ = write!(s, "{}", line.replace(',', ";").replace('.', ","));
        } else {
            s.push_str(&line);
        }
    }
    s
}

/// Seeded random n×n matrix with entries in [−½, ½).
pub fn random_matrix(n: usize, seed: u64) -> DMatrix<f64> {
    let mut rng = rotordx::classify::SplitMix64::from_seed(seed);
    DMatrix::from_fn(n, n, |_, _| {
        (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    })
}

/// Registers the benchmarks.
pub fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("csv read 100k x 2ch");
    g.sample_size(20).measurement_time(Duration::from_secs(4));
    for dc in [false, true] {
        let text = csv_text(dc);
        let name = if dc { "decimal comma" } else { "comma" };
        g.bench_function(name, |b| {
            b.iter(|| {
                read_csv(
                    black_box(text.as_bytes()),
                    "bench.csv",
                    &ReadOptions::default(),
                )
                .expect("valid")
            })
        });
        g.bench_function(
            format!("{name}: std f64 parse of the cells only (reference)"),
            |b| {
                b.iter(|| {
                    let mut acc = 0.0;
                    for line in text.lines().skip(1) {
                        for cell in line.split(if dc { ';' } else { ',' }) {
                            let c = if dc {
                                cell.replace(',', ".")
                            } else {
                                cell.to_string()
                            };
                            acc += c.parse::<f64>().unwrap_or(0.0);
                        }
                    }
                    acc
                })
            },
        );
    }
    g.finish();

    // The streaming reader (window by window, bounded memory) next to the in-memory reader
    // on the same file: both read the file (page cache) and parse every row.
    let mut g = c.benchmark_group("csv stream 100k x 2ch");
    g.sample_size(20).measurement_time(Duration::from_secs(4));
    let path = std::env::temp_dir().join(format!("rotordx-bench-{}.csv", std::process::id()));
    std::fs::write(&path, csv_text(false)).expect("write the bench file");
    g.bench_function("load_csv in memory (reference)", |b| {
        b.iter(|| load_csv(black_box(&path), &ReadOptions::default()).expect("valid"))
    });
    for n in [25_600usize, 4096] {
        g.bench_function(format!("CsvStream windows of {n}"), |b| {
            b.iter(|| {
                let mut s =
                    CsvStream::open(black_box(&path), &ReadOptions::default()).expect("valid");
                let mut k = 0;
                while let Some(w) = s.next_window(n).expect("valid") {
                    k += w.len();
                }
                k
            })
        });
    }
    g.finish();
    let _ = std::fs::remove_file(&path);

    let mut g = c.benchmark_group("eigen 160x160");
    g.sample_size(10);
    let a = random_matrix(160, 3);
    g.bench_function("linalg::eig random", |b| {
        b.iter(|| rotordx::linalg::eig(black_box(&a)).expect("eig"))
    });
    g.bench_function("nalgebra complex Schur only (reference)", |b| {
        b.iter(|| {
            let ac = a.map(|v| num_complex::Complex64::new(v, 0.0));
            nalgebra::linalg::Schur::try_new(ac, f64::EPSILON, 16_000).expect("schur")
        })
    });
    g.finish();

    let model = rotordx::model::presets::ma2011();
    let mut g = c.benchmark_group("modal default Campbell (81 speeds)");
    g.sample_size(10);
    g.bench_function("analyse (reduced basis, the default)", |b| {
        b.iter(|| {
            rotordx::modal::analyse(
                black_box(&model),
                &rotordx::modal::ValidModalParams::default(),
            )
            .expect("modal")
        })
    });
    let full = rotordx::modal::ModalParams {
        method: rotordx::modal::ModalMethod::Full,
        ..Default::default()
    }
    .validate()
    .expect("valid");
    g.bench_function("analyse (full decomposition, reference)", |b| {
        b.iter(|| rotordx::modal::analyse(black_box(&model), &full).expect("modal"))
    });
    g.finish();
}
