//! The assembly of a dataset from its per-signal records: the labels, features and
//! machine CSVs, the columnar tables and the manifest ([`finalize`]).

use super::*;

pub(super) fn fmt_f(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else {
        format!("{v}")
    }
}

/// Write labels.csv, params.csv, features.csv, their columnar forms ([`crate::dataset::columnar`]:
/// dataset.parquet, and signals.arrow for npy signals) and (last) manifest.json from the
/// records.
pub fn finalize(
    dir: &Path,
    spec: &GenerationSpec,
    signals: SignalFormat,
) -> Result<Manifest, DatasetError> {
    use std::fmt::Write;
    let names: Vec<String> = crate::features::definitions()
        .iter()
        .map(|d| d.name.to_string())
        .collect();
    let mut records = Vec::with_capacity(spec.signals);
    for id in 0..spec.signals {
        let rec = read_trusted(dir, id, signals).ok_or_else(|| {
            DatasetError::Corrupt(format!(
                "signal {id} is missing or fails its checksum in {} (run generate again to complete it)",
                dir.display()
            ))
        })?;
        records.push(rec);
    }
    let machine_cols = MachineColumns::of(spec, &records);
    let confounded = !spec.confounders.is_off();
    let mut labels = crate::dataset::LABEL_COLUMNS.join(",");
    labels.push('\n');
    let mut params = String::from(
        "id,fs_hz,samples,unbalance_scale,unbalance_phase_rad,gain_y,gain_z,dc_bias_y_um,dc_bias_z_um,runout_um,runout_hz,disc_mass_factor,bearing_k_factor,bearing_c_factor,pedestal_mass_factor,pp_um,max_yb_um",
    );
    if let Some(mc) = &machine_cols {
        params.push_str(&mc.header());
    }
    if confounded {
        params.push(',');
        params.push_str(crate::dataset::confound::PARAMS_COLUMNS);
    }
    params.push('\n');
    let mut features = String::from("id");
    for n in &names {
        features.push(',');
        features.push_str(n);
    }
    features.push('\n');
    let mut counts: BTreeMap<String, usize> = Severity::ALL
        .iter()
        .map(|s| (s.name().to_string(), 0))
        .collect();
    let mut checksums = BTreeMap::new();
    for (id, rec) in records.iter().enumerate() {
        let p = &rec.plan;
        *counts.entry(p.severity.name().to_string()).or_default() += 1;
        let _ = writeln!(
            labels,
            "{id},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            p.group,
            p.severity.name(),
            rec.contact,
            rec.motion_form,
            fmt_f(p.kb1_ratio),
            fmt_f(p.kb_n_m),
            fmt_f(p.delta1_m),
            fmt_f(p.cbl_ns_m),
            fmt_f(p.rpm),
            fmt_f(p.snr_db),
            p.y_only,
            family_label(spec, p),
            crate::dataset::confound::labels_row(&rec.physics, p.confounders.as_ref(), fmt_f)
        );
        let _ = write!(
            params,
            "{id},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            fmt_f(rec.fs_hz),
            rec.samples,
            fmt_f(p.unbalance_scale),
            fmt_f(p.unbalance_phase_rad),
            fmt_f(p.gain[0]),
            fmt_f(p.gain[1]),
            fmt_f(p.dc_bias_m[0] * 1e6),
            fmt_f(p.dc_bias_m[1] * 1e6),
            fmt_f(p.runout[0] * 1e6),
            fmt_f(p.runout[1]),
            fmt_f(p.variation[0]),
            fmt_f(p.variation[1]),
            fmt_f(p.variation[2]),
            fmt_f(p.variation[3]),
            fmt_f(rec.pp_um),
            fmt_f(rec.max_yb_um)
        );
        if let Some(mc) = &machine_cols {
            params.push_str(&mc.row(p));
        }
        if confounded {
            params.push(',');
            match &p.confounders {
                Some(c) => params.push_str(&crate::dataset::confound::params_row(c, fmt_f)),
                None => params.push_str(
                    &vec!["NaN"; crate::dataset::confound::PARAMS_COLUMNS.split(',').count()]
                        .join(","),
                ),
            }
        }
        params.push('\n');
        let _ = write!(features, "{id}");
        for v in &rec.features {
            features.push(',');
            features.push_str(&fmt_f(*v));
        }
        features.push('\n');
        if let Some(name) = signal_name(id, signals) {
            checksums.insert(name, rec.signal_sha256.clone());
        }
        let rp = format!("records/{id:06}.json");
        let bytes = std::fs::read(dir.join(&rp)).map_err(|e| io_err(&dir.join(&rp), e))?;
        checksums.insert(rp, sha256_hex(&bytes));
    }
    for (name, text) in [
        ("labels.csv", &labels),
        ("params.csv", &params),
        ("features.csv", &features),
    ] {
        write_atomic(&dir.join(name), text.as_bytes())?;
        checksums.insert(name.to_string(), sha256_hex(text.as_bytes()));
    }
    // The same table for ML pipelines, and the signals in one columnar file.
    let table = crate::dataset::columnar::write_table(dir, &labels, &params, &features)?;
    checksums.insert(crate::dataset::DATASET_PARQUET.to_string(), table);
    if signals == SignalFormat::Npy {
        let sum = crate::dataset::columnar::write_signals(dir, &records)?;
        checksums.insert(crate::dataset::SIGNALS_ARROW.to_string(), sum);
    }
    let spec_bytes =
        std::fs::read(dir.join("spec.toml")).map_err(|e| io_err(&dir.join("spec.toml"), e))?;
    checksums.insert("spec.toml".into(), sha256_hex(&spec_bytes));
    let manifest = Manifest {
        name: spec.name.clone(),
        spec: Some(spec.clone()),
        seed: spec.seed,
        rotordx_version: env!("CARGO_PKG_VERSION").to_string(),
        feature_set_version: crate::features::FEATURE_SET_VERSION,
        feature_names: names,
        signals_format: Some(signals),
        counts,
        checksums,
    };
    let json = serde_json::to_string_pretty(&manifest)
        .map_err(|e| DatasetError::json(&dir.join("manifest.json"), e))?;
    write_atomic(&dir.join("manifest.json"), json.as_bytes())?;
    Ok(manifest)
}

/// The machine columns of `params.csv`, present when the spec draws machines per item or
/// from several families (or moves the unbalance): one column per item up to the largest
/// count over the dataset's families; a family with fewer items leaves the cell empty.
pub(super) struct MachineColumns {
    discs: usize,
    segments: usize,
    bearings: usize,
    pedestals: usize,
    unbalance_node: bool,
}

impl MachineColumns {
    fn of(spec: &GenerationSpec, records: &[SignalRecord]) -> Option<Self> {
        let unbalance_node = spec.operation.unbalance_location == UnbalanceLocation::Disc;
        let machines: Vec<_> = records
            .iter()
            .filter_map(|r| r.plan.machine.as_ref())
            .collect();
        if machines.is_empty() && !unbalance_node {
            return None;
        }
        let max = |f: &dyn Fn(&crate::dataset::MachineDraw) -> usize| {
            machines.iter().map(|m| f(m)).max().unwrap_or(0)
        };
        Some(Self {
            discs: max(&|m| m.disc_mass_kg.len()),
            segments: max(&|m| m.shaft_diameter_factor.len()),
            bearings: max(&|m| m.bearing_k_n_m.len()),
            pedestals: max(&|m| m.pedestal_mass_kg.len()),
            unbalance_node,
        })
    }

    fn header(&self) -> String {
        let mut h = String::new();
        if self.unbalance_node {
            h.push_str(",unbalance_node");
        }
        h.push_str(",gravity_m_s2");
        for i in 1..=self.discs {
            h.push_str(&format!(
                ",disc{i}_mass_kg,disc{i}_ip_kg_m2,disc{i}_id_kg_m2"
            ));
        }
        for i in 1..=self.segments {
            h.push_str(&format!(",shaft{i}_diameter_factor"));
        }
        for i in 1..=self.bearings {
            h.push_str(&format!(
                ",bearing{i}_kyy_n_m,bearing{i}_kzz_n_m,bearing{i}_cyy_ns_m,bearing{i}_czz_ns_m"
            ));
        }
        for i in 1..=self.pedestals {
            h.push_str(&format!(
                ",pedestal{i}_mass_kg,pedestal{i}_ky_n_m,pedestal{i}_kz_n_m"
            ));
        }
        h
    }

    fn row(&self, p: &crate::dataset::SignalPlan) -> String {
        fn cells(out: &mut String, n: usize, v: &[f64], width: usize) {
            for i in 0..n * width {
                out.push(',');
                if let Some(x) = v.get(i) {
                    out.push_str(&fmt_f(*x));
                }
            }
        }
        let mut s = String::new();
        if self.unbalance_node {
            s.push(',');
            if let Some(n) = p.unbalance_node {
                s.push_str(&n.to_string());
            }
        }
        let Some(m) = &p.machine else {
            // Unbalance moved but no machine draw: the machine columns stay empty.
            let width = 1 + 3 * self.discs + self.segments + 4 * self.bearings + 3 * self.pedestals;
            s.push_str(&",".repeat(width));
            return s;
        };
        s.push(',');
        s.push_str(&fmt_f(m.gravity_m_s2));
        let discs: Vec<f64> = (0..m.disc_mass_kg.len())
            .flat_map(|i| {
                [&m.disc_mass_kg, &m.disc_ip_kg_m2, &m.disc_id_kg_m2]
                    .map(|v| v.get(i).copied().unwrap_or(f64::NAN))
            })
            .collect();
        cells(&mut s, self.discs, &discs, 3);
        cells(&mut s, self.segments, &m.shaft_diameter_factor, 1);
        let bearings: Vec<f64> = m
            .bearing_k_n_m
            .iter()
            .zip(&m.bearing_c_ns_m)
            .flat_map(|(k, c)| [k[0], k[1], c[0], c[1]])
            .collect();
        cells(&mut s, self.bearings, &bearings, 4);
        let pedestals: Vec<f64> = m
            .pedestal_mass_kg
            .iter()
            .zip(&m.foundation_k_n_m)
            .flat_map(|(mass, k)| [*mass, k[0], k[1]])
            .collect();
        cells(&mut s, self.pedestals, &pedestals, 3);
        s
    }
}
