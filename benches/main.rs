//! The single bench binary: `cargo bench`. Hot paths of each stage.

use criterion::{criterion_group, criterion_main, Criterion};
use rotordx::dynamics::{simulate, LooseOverrides, SimParams, Solver};
use rotordx::fe::{assemble, LinkStiffness};
use rotordx::model::presets;
use std::hint::black_box;

fn foundation(c: &mut Criterion) {
    let model = presets::ma2011();
    c.bench_function("assemble ma2011", |b| {
        b.iter(|| assemble(black_box(&model), LinkStiffness::Tight))
    });
    let sys = assemble(&model, LinkStiffness::Tight);
    c.bench_function(
        "modes ma2011 at 4000 rpm (state-space eigen + vectors)",
        |b| b.iter(|| rotordx::modal::modes(black_box(&sys), 4000.0 * std::f64::consts::PI / 30.0)),
    );
}

/// The case: 4000 rev/min, k_b1 = 2.2e5, 2 s at 512 steps/rev (68,267 steps), node 6.
fn loose_case() -> (rotordx::model::Model, SimParams) {
    let mut spec = presets::spec("ma2011").expect("preset");
    LooseOverrides {
        kb1: Some(2.2e5),
        ..Default::default()
    }
    .apply(&mut spec)
    .expect("override");
    let model = spec.validate().expect("valid");
    let params = SimParams {
        settle_s: 0.0,
        duration_s: 2.0,
        probes: vec!["n6y".into()],
        ..SimParams::default()
    };
    (model, params)
}

fn integration(c: &mut Criterion) {
    let (model, params) = loose_case();
    let mut g = c.benchmark_group("simulate 2 s loose ma2011");
    g.sample_size(10);
    g.bench_function("modal map (total, incl. setup)", |b| {
        let p = SimParams {
            solver: Solver::Modal,
            ..params.clone()
        };
        b.iter(|| simulate(black_box(&model), &p).expect("sim"))
    });
    let sys = assemble(&model, LinkStiffness::Tight);
    let probes = rotordx::dynamics::resolve_probes(&model, &params.probes).expect("probe");
    let p = SimParams {
        solver: Solver::Modal,
        ..params.clone()
    };
    let map = rotordx::dynamics::ModalMap::new(&sys, &p).expect("map");
    g.bench_function("modal map (time loop only)", |b| {
        b.iter(|| map.run(black_box(&probes), &p).expect("run"))
    });
    g.bench_function("modal map (setup only)", |b| {
        b.iter(|| rotordx::dynamics::ModalMap::new(black_box(&sys), &p).expect("map"))
    });
    g.bench_function("reference LU path", |b| {
        let p = SimParams {
            solver: Solver::Reference,
            ..params.clone()
        };
        b.iter(|| simulate(black_box(&model), &p).expect("sim"))
    });
    g.finish();
}

criterion_group!(benches, foundation, integration);
criterion_main!(benches);
