//! Dataset-generation benchmark: one signal of `datasets/specs/train.toml`, simulated,
//! measured and extracted as `rotordx generate` does (`dataset::generate_one`), for a
//! machine whose record has a speed wander (read at warped times) and one whose record
//! has none. The measurement chain was half of a twin's signal before session 16
//! (`reports/twin/README.md`, section 6).
//!
//! Called from `benches/main.rs` (`mod generate; … generate::benches(c)`).

use criterion::Criterion;
use rotordx::dataset::{dataset_extractor, generate_one, load_spec, plan};
use std::hint::black_box;
use std::path::Path;

pub fn benches(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("datasets/specs/train.toml");
    let (spec, fams) = load_spec(&path).expect("train.toml loads");
    // The first signal with a speed wander and the first without.
    let find = |wander: bool| {
        (0..spec.signals)
            .find(|&id| {
                let p = plan(&spec, &fams, id).expect("a plan");
                let w = p
                    .confounders
                    .as_ref()
                    .is_some_and(|c| c.speed_wander[0] > 0.0);
                w == wander
            })
            .expect("train.toml draws both")
    };
    let mut g = c.benchmark_group("generate one train.toml signal");
    g.sample_size(10);
    for (name, id) in [
        ("confounded (speed wander)", find(true)),
        ("no speed wander", find(false)),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut ex = dataset_extractor().expect("dataset extractor");
                generate_one(black_box(&spec), &fams, id, &mut ex).expect("signal")
            })
        });
    }
    g.finish();
}
