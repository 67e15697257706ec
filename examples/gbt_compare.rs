//! Second-crate check of the severity learner (issue 16): the shipped gradient boosting
//! (forust-ml, histogram splits) against the `gbdt` crate (exact splits), both as
//! ordinal K − 1 cumulative boosters with the same rounds, depth and shrinkage, on
//! the same inputs and the same grouped hold-out; then both on a dataset of a family
//! neither saw.
//!
//! ```text
//! cargo run --release --features gbt-compare --example gbt_compare -- TRAIN_DIR HELDOUT_DIR
//! ```
//! Temperature calibration is left out for both, so the comparison is of the learners.

use rotordx::classify::{
    grouped_holdout, loose_vs_tight, Dataset, GbtKind, GbtModel, GbtParams, Metrics,
};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [train_dir, heldout_dir] = args.as_slice() else {
        return Err("usage: gbt_compare TRAIN_DIR HELDOUT_DIR".into());
    };
    let inputs = rotordx::features::Feature::model_inputs();
    let data = Dataset::load(train_dir.as_ref())?.select_features(&inputs)?;
    let heldout = Dataset::load(heldout_dir.as_ref())?.select_features(&inputs)?;
    let k = data.n_classes();
    let fold = grouped_holdout(&data.label_indices(), &data.groups, k, 0.2, 42)?;
    let (train, test) = (data.subset(&fold.train), data.subset(&fold.test));
    let params = GbtParams::default();
    println!(
        "train {} rows, grouped hold-out {} rows, held-out family {} rows, {} inputs; \
         {} rounds, depth {}, η {}",
        train.len(),
        test.len(),
        heldout.len(),
        inputs.len(),
        params.iterations,
        params.max_depth,
        params.learning_rate
    );

    let t0 = Instant::now();
    let forust = GbtModel::fit(
        GbtKind::Ordinal,
        train.features.view(),
        &train.label_indices(),
        k,
        &params,
        42,
    )?;
    let forust_s = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let exact = ExactOrdinal::fit(&train, k, &params);
    let exact_s = t0.elapsed().as_secs_f64();

    println!("learner                 fit s   hold-out 4-class  loose/tight   held-out 4-class  loose/tight");
    for (name, secs, proba) in [
        (
            "forust-ml (shipped)",
            forust_s,
            Box::new(|r: &[f64]| forust.probabilities(r)) as Box<dyn Fn(&[f64]) -> Vec<f64>>,
        ),
        (
            "gbdt 0.1 (exact)",
            exact_s,
            Box::new(|r: &[f64]| exact.probabilities(r)),
        ),
    ] {
        let (a, b) = (scores(&test, &proba), scores(&heldout, &proba));
        println!(
            "{name:<22} {secs:>6.1}   {:>16.3}  {:>11.3}   {:>16.3}  {:>11.3}",
            a.balanced_accuracy,
            loose_vs_tight(&a).0,
            b.balanced_accuracy,
            loose_vs_tight(&b).0,
        );
    }
    Ok(())
}

/// The library's metrics (arg-max class; "loose/tight" = the tight class against the
/// three loose classes, balanced) of a learner's probabilities on a dataset.
fn scores(d: &Dataset, proba: &dyn Fn(&[f64]) -> Vec<f64>) -> Metrics {
    let k = d.n_classes();
    let mut p = ndarray::Array2::<f64>::zeros((d.len(), k));
    for (mut out, row) in p.rows_mut().into_iter().zip(d.features.rows()) {
        out.assign(&ndarray::Array1::from(proba(&row.to_vec())));
    }
    Metrics::compute(
        &d.label_indices(),
        p.view(),
        &d.label_names(),
        &d.snr_db,
        &d.rpm,
    )
}

/// K − 1 cumulative boosters P(class > k) fitted by the `gbdt` crate (log-likelihood
/// loss, labels ±1, F = ½ log-odds), combined as the shipped ordinal model combines them.
struct ExactOrdinal {
    boosters: Vec<gbdt::gradient_boost::GBDT>,
}

impl ExactOrdinal {
    fn fit(d: &Dataset, k: usize, p: &GbtParams) -> Self {
        let boosters = (0..k - 1)
            .map(|level| {
                let mut cfg = gbdt::config::Config::new();
                cfg.set_feature_size(d.features.ncols());
                cfg.set_max_depth(p.max_depth as u32);
                cfg.set_iterations(p.iterations);
                cfg.set_shrinkage(p.learning_rate);
                // forust's minimum hessian 8 is about 32 rows at p ≈ 0.5 (h = p(1 − p)).
                cfg.set_min_leaf_size(32);
                cfg.set_loss("LogLikelyhood");
                cfg.set_training_optimization_level(2);
                let mut rows: gbdt::decision_tree::DataVec = d
                    .features
                    .rows()
                    .into_iter()
                    .zip(&d.label_indices())
                    .map(|(r, &c)| {
                        let label = if c > level { 1.0 } else { -1.0 };
                        gbdt::decision_tree::Data::new_training_data(
                            to_gbdt(&r.to_vec()),
                            1.0,
                            label,
                            None,
                        )
                    })
                    .collect();
                let mut b = gbdt::gradient_boost::GBDT::new(&cfg);
                b.fit(&mut rows);
                b
            })
            .collect();
        ExactOrdinal { boosters }
    }

    fn probabilities(&self, row: &[f64]) -> Vec<f64> {
        let x = vec![gbdt::decision_tree::Data::new_test_data(to_gbdt(row), None)];
        let k = self.boosters.len() + 1;
        let mut p = vec![0.0; k];
        let mut prev = 1.0f64;
        for (i, b) in self.boosters.iter().enumerate() {
            let q = f64::from(b.predict(&x)[0]).min(prev);
            p[i] = prev - q;
            prev = q;
        }
        p[k - 1] = prev;
        p
    }
}

/// `gbdt` features are `f32` with its own missing-value marker in place of NaN.
fn to_gbdt(row: &[f64]) -> Vec<f32> {
    row.iter()
        .map(|&v| {
            if v.is_finite() {
                v as f32
            } else {
                gbdt::decision_tree::VALUE_TYPE_UNKNOWN
            }
        })
        .collect()
}
