//! Writing a signal CSV (the format the readers take).

use super::*;

/// Write a signal as CSV to `path` (see [`write_csv`]).
pub fn save_csv(signal: &Signal, path: &Path, unit: Option<LengthUnit>) -> Result<(), SignalError> {
    let file = path.display().to_string();
    let f = std::fs::File::create(path).map_err(|source| SignalError::Write {
        file: file.clone(),
        source,
    })?;
    let mut w = std::io::BufWriter::new(f);
    write_csv(signal, &mut w, unit)?;
    w.flush()
        .map_err(|source| SignalError::Write { file, source })
}

/// Write a signal as CSV: a comment line with fs, a `# speed_hz =` line when the speed is
/// known, the header `t_s,<name>_<unit>,...` and one row per sample. `unit` overrides each
/// channel's own unit. Numbers are written in shortest round-trip form.
pub fn write_csv<W: Write>(
    signal: &Signal,
    w: &mut W,
    unit: Option<LengthUnit>,
) -> Result<(), SignalError> {
    let err = |source| SignalError::Write {
        file: "<writer>".into(),
        source,
    };
    writeln!(
        w,
        "# rotordx signal: fs_hz = {}, samples = {}",
        signal.fs_hz(),
        signal.len()
    )
    .map_err(err)?;
    if let Some(s) = signal.speed() {
        writeln!(w, "# speed_hz = {} ({})", s.speed_hz, s.source).map_err(err)?;
    }
    let units: Vec<LengthUnit> = signal
        .channels()
        .iter()
        .map(|c| unit.unwrap_or(c.unit))
        .collect();
    let mut line = String::from("t_s");
    for (c, u) in signal.channels().iter().zip(&units) {
        line.push(',');
        line.push_str(&c.name);
        line.push('_');
        line.push_str(u.suffix());
    }
    writeln!(w, "{line}").map_err(err)?;
    let dt = signal.dt_s();
    for k in 0..signal.len() {
        line.clear();
        line.push_str(&format!("{}", signal.t0_s() + k as f64 * dt));
        for (c, u) in signal.channels().iter().zip(&units) {
            let v = c.samples_m.get(k).copied().unwrap_or(f64::NAN);
            line.push_str(&format!(",{}", v / u.to_metres()));
        }
        writeln!(w, "{line}").map_err(err)?;
    }
    Ok(())
}
