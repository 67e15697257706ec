//! The single bench binary: `cargo bench`. Hot paths of each stage.

mod features;
mod generate;
mod speed;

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
        }
        .validate()
        .expect("valid");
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
    // The same run with a 2X misalignment-like force at the coupling (0.3·m r Ω²): one more
    // exact discrete steady state, one sin/cos and a complex product per step and output.
    let mut sys2 = sys.clone();
    let (y, z) = sys2.shaft_yz[0];
    let omega = 4000.0 * std::f64::consts::PI / 30.0;
    let f_ub: f64 = sys2.unbalances.iter().map(|u| u.mr).sum::<f64>() * omega * omega;
    sys2.harmonic_loads.push(rotordx::fe::HarmonicLoad {
        y,
        z,
        order: 2,
        amplitude: 0.3 * f_ub,
        phase: 0.0,
    });
    let map2 = rotordx::dynamics::ModalMap::new(&sys2, &p).expect("map");
    g.bench_function("modal map with a 2X force (time loop only)", |b| {
        b.iter(|| map2.run(black_box(&probes), &p).expect("run"))
    });
    g.bench_function("modal map (setup only)", |b| {
        b.iter(|| rotordx::dynamics::ModalMap::new(black_box(&sys), &p).expect("map"))
    });
    g.bench_function("reference LU path", |b| {
        let p = SimParams {
            solver: Solver::Reference,
            ..params.clone()
        }
        .validate()
        .expect("valid");
        b.iter(|| simulate(black_box(&model), &p).expect("sim"))
    });
    // Issue #14: the reduced basis next to the full map above (same run, same case).
    let pr = SimParams {
        solver: Solver::Reduced,
        ..params.clone()
    }
    .validate()
    .expect("valid");
    g.bench_function("reduced map (total, incl. setup)", |b| {
        b.iter(|| simulate(black_box(&model), &pr).expect("sim"))
    });
    let red = rotordx::dynamics::Reduction::default();
    g.bench_function("reduced map (setup only)", |b| {
        b.iter(|| rotordx::dynamics::ModalMap::reduced(black_box(&sys), &pr, &red).expect("map"))
    });
    let rmap = rotordx::dynamics::ModalMap::reduced(&sys, &pr, &red).expect("map");
    g.bench_function("reduced map (time loop only)", |b| {
        b.iter(|| rmap.run(black_box(&probes), &pr).expect("run"))
    });
    g.finish();
}

/// A 2000 × 40 synthetic severity dataset (200 machines × 10 signals, overlapping classes).
fn classify_dataset() -> rotordx::classify::Dataset {
    let mut rng = rotordx::classify::SplitMix64::from_seed(7);
    let mut u = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let (n, m) = (2000, 40);
    let mut x = ndarray::Array2::zeros((n, m));
    let (mut y, mut g) = (Vec::new(), Vec::new());
    for i in 0..n {
        let group = (i / 10) as u64;
        let class = (group % 4) as usize;
        for j in 0..m {
            let noise = (u() + u() + u() - 1.5) * 2.0;
            x[(i, j)] =
                (j as f64 * class as f64).sin() + 0.3 * class as f64 * (j % 3) as f64 + noise;
        }
        y.push(class);
        g.push(group);
    }
    let names = (0..m).map(|j| format!("f{j}")).collect();
    let y = y
        .into_iter()
        .map(|c| rotordx::dataset::Severity::ALL[c])
        .collect();
    rotordx::classify::Dataset::new(x, names, y, g).expect("dataset")
}

fn classify(c: &mut Criterion) {
    use rotordx::classify::{fit_artifact, Algorithm, BaselineParams};
    let data = classify_dataset();
    let baseline = BaselineParams::default();
    let row: Vec<f64> = data.features.row(3).to_vec();
    let mut g = c.benchmark_group("classify predict one signal (2000x40 training set)");
    for algo in [
        Algorithm::Rf,
        Algorithm::Knn,
        Algorithm::Svm,
        Algorithm::Nb,
        Algorithm::Logistic,
    ] {
        let art = fit_artifact(algo, &data, 42, &baseline, None).expect("fit");
        g.bench_function(algo.name(), |b| {
            b.iter(|| art.predict(black_box(&row)).expect("predict"))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("classify fit 2000x40");
    g.sample_size(10);
    for algo in [Algorithm::Rf, Algorithm::Nb, Algorithm::Logistic] {
        g.bench_function(algo.name(), |b| {
            b.iter(|| fit_artifact(algo, black_box(&data), 42, &baseline, None).expect("fit"))
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    foundation,
    integration,
    classify,
    features::benches,
    generate::benches,
    speed::benches
);
criterion_main!(benches);
