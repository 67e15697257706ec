//! Study (issue 28): the linear stability of every machine a twin would simulate.
//!
//! `cargo run --release --example twin_stability_scan -- ROTOR.toml LO HI [SIGNALS]`
//! prints the drawn signals whose machine ([`twin::drawn_machine_margin`]: tight and soft,
//! at its own speed, below 20 orders of the top speed) has a mode with ζ < −10⁻⁴, then the
//! count and the least ζ. `twin` itself checks 32 of them ([`twin::check_drawn_machines`]).
use rotordx::dataset::Family;
use rotordx::twin::{self, TwinDraws};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().collect();
    let [_, file, lo, hi, rest @ ..] = a.as_slice() else {
        return Err("usage: twin_stability_scan ROTOR.toml LO HI [SIGNALS]".into());
    };
    let rotor = twin::load_rotor(std::path::Path::new(file))?;
    let (lo, hi): (f64, f64) = (lo.parse()?, hi.parse()?);
    let n: usize = rest.first().map_or(Ok(2000), |s| s.parse())?;
    let spec = twin::twin_spec(&rotor, &TwinDraws::design(&rotor, lo, hi), n, 42)?;
    let families = vec![Family::single("twin", rotor.spec.clone())];
    let f_max = 20.0 * hi / 60.0;
    let mut worst: Option<twin::StabilityMargin> = None;
    let mut unstable = 0;
    for id in 0..n {
        let m = twin::drawn_machine_margin(&rotor, &spec, &families, id, f_max)?;
        if m.zeta < -1e-4 {
            unstable += 1;
            println!(
                "signal {id}: {:.0} rev/min, {:.1} Hz, zeta {:.4}",
                m.rpm, m.freq_hz, m.zeta
            );
        }
        if worst.is_none_or(|w| m.zeta < w.zeta) {
            worst = Some(m);
        }
    }
    if let Some(w) = worst {
        println!(
            "{unstable} of {n} drawn signals unstable; least damping ratio {:.4} (signal {})",
            w.zeta, w.id
        );
    }
    Ok(())
}
