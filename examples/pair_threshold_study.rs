//! How the baseline model's loose call should be made: the arg-max of the four classes, or
//! P(loose) = 1 − P(tight) ≥ τ. Chosen on the training families only, leave one family out
//! (each family's pairs predicted by a model fitted on the other four), never on the
//! held-out families of `pairs_heldout.toml`.
//!
//! `cargo run --release --example pair_threshold_study -- DATASET`  (a `pairs_train.toml` dataset)
use rotordx::classify::{
    decide_at, fit_artifact, Algorithm, BaselineParams, Dataset, DetectionScore,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .ok_or("usage: pair_threshold_study DATASET")?;
    let data = Dataset::load(std::path::Path::new(&dir))?;
    let pairs = rotordx::monitor::pair_dataset(&data, 0.5, 42)?;
    let families = pairs.family_names();
    let n = pairs.len();
    let mut proba = vec![Vec::new(); n];
    let mut tight = 0;
    for fam in &families {
        let (test, train): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&i| &pairs.families[i] == fam);
        let art = fit_artifact(
            Algorithm::Gbt,
            &pairs.subset(&train),
            42,
            &BaselineParams::default(),
            None,
        )?;
        tight = art.tight_index();
        let p = art.predict_dataset(&pairs.subset(&test))?;
        for (k, &i) in test.iter().enumerate() {
            proba[i] = p.row(k).to_vec();
        }
        eprintln!("{fam}: {} pairs predicted", test.len());
    }
    println!("{}", DetectionScore::header());
    let argmax: Vec<bool> = proba
        .iter()
        .map(|r| rotordx::classify::argmax(r.iter()) != tight)
        .collect();
    println!(
        "{}",
        DetectionScore::compute("arg-max", &argmax, &pairs.kb1_ratio, &pairs.confounded).row()
    );
    for tau in [0.5, 0.4, 0.35, 0.3, 0.25, 0.2, 0.15] {
        let called: Vec<bool> = proba
            .iter()
            .map(|r| decide_at(r, Some(tight), tau) != tight)
            .collect();
        let name = format!("P(loose) ≥ {tau}");
        println!(
            "{}",
            DetectionScore::compute(&name, &called, &pairs.kb1_ratio, &pairs.confounded).row()
        );
    }
    Ok(())
}
