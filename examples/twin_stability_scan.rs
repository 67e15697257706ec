//! Study (issue 28): the linear stability of every machine a twin would simulate.
//!
//! `cargo run --release --example twin_stability_scan -- ROTOR.toml LO HI [SIGNALS]`
//! prints, per drawn signal, the least damping ratio of the tight and the soft (k_b1)
//! linear systems at the signal's speed, below 20 orders of the top speed.
use rotordx::dataset::{self, Family};
use rotordx::fe::{assemble, LinkStiffness};
use rotordx::twin::{self, TwinDraws};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().collect();
    let rotor = twin::load_rotor(std::path::Path::new(&a[1]))?;
    let (lo, hi): (f64, f64) = (a[2].parse()?, a[3].parse()?);
    let n: usize = a.get(4).map_or(Ok(2000), |s| s.parse())?;
    let spec = twin::twin_spec(&rotor, &TwinDraws::design(&rotor, lo, hi), n, 42)?;
    let families = vec![Family::single("twin", rotor.spec.clone())];
    let f_max = 20.0 * hi / 60.0;
    let mut worst = (f64::INFINITY, 0usize);
    let mut unstable = 0;
    for id in 0..n {
        let p = dataset::plan(&spec, &families, id)?;
        let model = dataset::plan_rotor(&rotor.spec, &p)?.validate()?;
        let w = rotordx::modal::rpm_to_rad_s(p.rpm);
        let mut z = [0.0; 2];
        for (k, link) in [LinkStiffness::Tight, LinkStiffness::Soft]
            .into_iter()
            .enumerate()
        {
            let modes = rotordx::modal::modes(&assemble(&model, link), w)?;
            z[k] = modes
                .iter()
                .filter(|m| m.freq_hz() <= f_max)
                .map(|m| m.damping_ratio)
                .fold(f64::INFINITY, f64::min);
        }
        if z[0].min(z[1]) < -1e-4 {
            unstable += 1;
            println!(
                "signal {id}: rpm {:.0} kb1/kb {:.2e} zeta tight {:.4} soft {:.4}",
                p.rpm, p.kb1_ratio, z[0], z[1]
            );
        }
        if z[0].min(z[1]) < worst.0 {
            worst = (z[0].min(z[1]), id);
        }
    }
    println!(
        "{unstable} of {n} drawn signals unstable; least damping ratio {:.4} (signal {})",
        worst.0, worst.1
    );
    Ok(())
}
