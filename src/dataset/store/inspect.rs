//! What a finished dataset says about itself: [`verify`] (every checksum of the
//! manifest) and [`info`] (its size and make-up).

use super::*;

/// Verify every checksum of the manifest; returns the number of files checked.
pub fn verify(dir: &Path) -> Result<usize, DatasetError> {
    let m = read_manifest(dir)?;
    for (name, sum) in &m.checksums {
        let p = dir.join(name);
        let bytes = std::fs::read(&p).map_err(|e| io_err(&p, e))?;
        if &sha256_hex(&bytes) != sum {
            return Err(DatasetError::Corrupt(format!(
                "{}: checksum mismatch",
                p.display()
            )));
        }
    }
    Ok(m.checksums.len())
}

/// Summary of a dataset for `rotordx dataset info`.
#[derive(Debug, Clone, Serialize)]
pub struct DatasetInfo {
    /// Name.
    pub name: String,
    /// Signals.
    pub signals: usize,
    /// Per severity.
    pub counts: BTreeMap<String, usize>,
    /// Per motion form.
    pub motion_forms: BTreeMap<String, usize>,
    /// Signals with contact.
    pub contact: usize,
    /// Signals per rotor family.
    pub families: BTreeMap<String, usize>,
    /// Ranges of the parameters: name → (min, max).
    pub ranges: BTreeMap<String, (f64, f64)>,
}

/// Counts and ranges from the records.
pub fn info(dir: &Path) -> Result<DatasetInfo, DatasetError> {
    let m = read_manifest(dir)?;
    let (spec, signals_format) = m.generation(dir)?;
    let mut motion_forms = BTreeMap::new();
    let mut families = BTreeMap::new();
    let mut ranges: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    let mut contact = 0;
    for id in 0..spec.signals {
        let rec = read_trusted(dir, id, signals_format)
            .ok_or_else(|| DatasetError::Corrupt(format!("signal {id} missing or corrupt")))?;
        *motion_forms.entry(rec.motion_form.clone()).or_insert(0) += 1;
        *families.entry(family_label(spec, &rec.plan)).or_insert(0) += 1;
        contact += rec.contact as usize;
        let p = &rec.plan;
        for (k, v) in [
            ("kb1_ratio", p.kb1_ratio),
            ("kb_n_m", p.kb_n_m),
            ("delta1_m", p.delta1_m),
            ("cbl_ns_m", p.cbl_ns_m),
            ("rpm", p.rpm),
            ("snr_db", p.snr_db),
            ("pp_um", rec.pp_um),
            ("soft_fraction", rec.physics.soft_fraction),
            ("kb_eq_ratio", rec.physics.kb_eq_ratio),
        ] {
            let e = ranges
                .entry(k.to_string())
                .or_insert((f64::INFINITY, f64::NEG_INFINITY));
            e.0 = e.0.min(v);
            e.1 = e.1.max(v);
        }
    }
    Ok(DatasetInfo {
        signals: spec.signals,
        name: m.name,
        counts: m.counts,
        motion_forms,
        contact,
        families,
        ranges,
    })
}
