//! Dataset generation: determinism across thread counts, shards + merge = single run,
//! resume after damage, verification (reference: byte equality of independent runs).

use crate::common::{dataset_tree, fresh_path, gen_opts};
use rotordx::dataset::*;
use std::path::{Path, PathBuf};

fn tiny() -> (ValidGenerationSpec, String) {
    spec_file("tiny.toml")
}

/// Every rotor family, per-item variation, unbalance on a random disc.
fn tiny_families() -> (ValidGenerationSpec, String) {
    spec_file("tiny_families.toml")
}

fn spec_file(name: &str) -> (ValidGenerationSpec, String) {
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("datasets/specs")
            .join(name),
    )
    .unwrap();
    let spec = GenerationSpec::from_toml_str(&text, name).unwrap();
    let spec = GenerationSpec {
        signals: 12,
        ..spec.into_inner()
    }
    .validate()
    .unwrap();
    (spec, text)
}

fn tmpdir(name: &str) -> PathBuf {
    fresh_path("ds", name)
}

fn opts(out: &Path, text: &str, shard: (usize, usize), threads: Option<usize>) -> GenerateOptions {
    gen_opts(out, text, shard, threads, SignalFormat::Npy)
}

fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    dataset_tree(dir)
}

#[test]
fn same_bytes_with_one_and_two_threads_and_after_sharding() {
    threads_and_shards(tiny(), "single");
}

#[test]
fn multi_family_same_bytes_with_one_and_two_threads_and_after_sharding() {
    let (spec, text) = tiny_families();
    assert!(spec.rotor.family.len() >= 5);
    threads_and_shards((spec, text), "families");
}

fn threads_and_shards((spec, text): (ValidGenerationSpec, String), tag: &str) {
    let tmpdir = |name: &str| tmpdir(&format!("{tag}-{name}"));
    let a = tmpdir("t1");
    let b = tmpdir("t2");
    let s = generate(&spec, &opts(&a, &text, (0, 1), Some(1)), &|_, _| {}).unwrap();
    assert_eq!(s.generated, 12);
    // The per-stage split is a split of the per-signal time (single thread: no overlap).
    let parts = s.simulate_s + s.measure_features_s + s.write_s;
    assert!(s.simulate_s > 0.0 && s.measure_features_s > 0.0 && s.write_s > 0.0);
    assert!(
        parts <= s.signal_s * (1.0 + 1e-9),
        "{parts} > {}",
        s.signal_s
    );
    generate(&spec, &opts(&b, &text, (0, 1), Some(2)), &|_, _| {}).unwrap();
    assert_eq!(tree(&a), tree(&b), "thread count changed the bytes");
    let shards: Vec<PathBuf> = (0..3).map(|i| tmpdir(&format!("sh{i}"))).collect();
    for (i, d) in shards.iter().enumerate() {
        let s = generate(&spec, &opts(d, &text, (i, 3), Some(1)), &|_, _| {}).unwrap();
        assert_eq!(s.planned, 4);
        assert!(!s.finalized);
    }
    let m = tmpdir("merged");
    merge(&m, &shards).unwrap();
    assert_eq!(
        tree(&a),
        tree(&m),
        "shards + merge differ from a single run"
    );
    assert!(verify(&m).unwrap() > 12);
}

#[test]
fn resume_regenerates_only_what_is_missing_or_damaged_and_verify_catches_tampering() {
    resume(tiny(), "resume");
}

#[test]
fn multi_family_resume_regenerates_only_what_is_missing_or_damaged() {
    resume(tiny_families(), "resume-families");
}

fn resume((spec, text): (ValidGenerationSpec, String), tag: &str) {
    let a = tmpdir(tag);
    generate(&spec, &opts(&a, &text, (0, 1), None), &|_, _| {}).unwrap();
    let before = tree(&a);
    // A truncated signal (as a kill mid-write would leave without the rename) and a lost record.
    let sig = a.join("signals/000003.npy");
    let bytes = std::fs::read(&sig).unwrap();
    std::fs::write(&sig, &bytes[..bytes.len() / 2]).unwrap();
    std::fs::remove_file(a.join("records/000007.json")).unwrap();
    let s = generate(&spec, &opts(&a, &text, (0, 1), None), &|_, _| {}).unwrap();
    assert_eq!((s.generated, s.reused), (2, 10));
    assert_eq!(
        tree(&a),
        before,
        "resumed dataset differs from the uninterrupted one"
    );
    // Tampering after the fact is caught by verify.
    std::fs::write(a.join("labels.csv"), "id\n").unwrap();
    assert!(verify(&a).unwrap_err().to_string().contains("labels.csv"));
}

#[test]
fn labels_and_npy_are_readable_without_rotordx() {
    let (spec, text) = tiny();
    let a = tmpdir("read");
    generate(&spec, &opts(&a, &text, (0, 1), None), &|_, _| {}).unwrap();
    let labels = std::fs::read_to_string(a.join("labels.csv")).unwrap();
    let header = labels.lines().next().unwrap();
    // The 13 classic columns first (readers check them in order), then the physics labels.
    assert!(
        header.starts_with("id,group,severity,contact,motion_form,kb1_ratio,kb_n_m,delta1_m,cbl_ns_m,rpm,snr_db,y_only,family,soft_fraction,"),
        "{header}"
    );
    for line in labels.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let ratio: f64 = f[5].parse().unwrap();
        assert_eq!(
            f[2],
            Severity::from_ratio(ratio).name(),
            "severity label follows k_b1/k_b"
        );
        let group: usize = f[1].parse().unwrap();
        let id: usize = f[0].parse().unwrap();
        assert_eq!(group, id / spec.variation.runs_per_machine);
        assert_eq!(
            f[12], "ma2011",
            "a single-preset spec's family is the preset"
        );
    }
    // Old specs keep their record format: no family or machine keys.
    let rec = std::fs::read_to_string(a.join("records/000000.json")).unwrap();
    assert!(
        !rec.contains("\"family\"") && !rec.contains("\"machine\""),
        "{rec}"
    );
    // NPY format 1.0: magic, header length, 64-byte aligned data, shape (rows, cols).
    let npy = std::fs::read(a.join("signals/000000.npy")).unwrap();
    assert_eq!(&npy[..8], b"\x93NUMPY\x01\x00");
    let hl = u16::from_le_bytes([npy[8], npy[9]]) as usize;
    assert_eq!((10 + hl) % 64, 0);
    let header = std::str::from_utf8(&npy[10..10 + hl]).unwrap();
    assert!(
        header.contains("'descr': '<f8'") && header.contains("'shape': (5120, "),
        "{header}"
    );
    let m = read_manifest(&a).unwrap();
    assert_eq!(
        m.feature_names.len(),
        rotordx::features::definitions().len()
    );
}

#[test]
fn bad_specs_are_rejected_with_the_key() {
    let (_, text) = tiny();
    let e =
        GenerationSpec::from_toml_str(&text.replace("fs_hz = 5120.0", "fs_hz = 500.0"), "x.toml")
            .unwrap_err();
    assert!(e.to_string().contains("measurement.fs_hz"), "{e}");
    // 10240 Hz at 1500 rev/min needs 410 steps per revolution; the spec has 256 (6400 Hz).
    let e =
        GenerationSpec::from_toml_str(&text.replace("fs_hz = 5120.0", "fs_hz = 10240.0"), "x.toml")
            .unwrap_err();
    assert!(
        e.to_string().contains("integration rate") && e.to_string().contains("at least 410"),
        "{e}"
    );
    let ok = text
        .replace("fs_hz = 5120.0", "fs_hz = 10240.0")
        .replace("steps_per_rev = 256", "steps_per_rev = 410");
    GenerationSpec::from_toml_str(&ok, "x.toml").unwrap();
    let e = GenerationSpec::from_toml_str(&text.replace("signals = 24", "signals = 0"), "x.toml")
        .unwrap_err();
    assert!(e.to_string().contains("signals must be"), "{e}");
    let e = GenerationSpec::from_toml_str(&text.replace("[rotor]", "[rotor]\nfoo = 1"), "x.toml")
        .unwrap_err();
    assert!(
        e.to_string().contains("x.toml") && e.to_string().contains("foo"),
        "{e}"
    );
}

/// The drawn machine is what gets simulated and what params.csv reports; the draws are
/// independent per item and coefficient, follow the family's k_b range, and stay in their
/// ± ranges (reference: the rotor files and the spec's ranges).
#[test]
fn multi_family_plans_record_the_machine_and_the_simulated_rotor_uses_it() {
    use rotordx::model::presets;
    let mut spec = tiny_families().0.into_inner();
    spec.signals = 240;
    // Gravity for one family only.
    spec.rotor.family[5].gravity_m_s2 = Some(9.81);
    let fams = families(&spec, Path::new(".")).unwrap();
    let each = spec.variation.each.unwrap();
    let within = |x: f64, file: f64, h: f64| x >= file * (1.0 - h) && x <= file * (1.0 + h);
    let mut seen = std::collections::BTreeSet::new();
    let (mut k_pairs, mut k_equal) = (0, 0);
    for id in 0..spec.signals {
        let p = plan(&spec, &fams, id).unwrap();
        let m = p.machine.clone().unwrap();
        let fam = &fams[m.family_index];
        assert_eq!(p.family.as_deref(), Some(fam.label.as_str()));
        seen.insert(fam.label.clone());
        // A machine is the same in all its runs, but for the loose link's k_b (per run).
        if id % 2 == 1 {
            let mut prev = plan(&spec, &fams, id - 1).unwrap().machine.unwrap();
            assert_ne!(prev.foundation_k_n_m[0][0], m.foundation_k_n_m[0][0]);
            prev.foundation_k_n_m[0][0] = m.foundation_k_n_m[0][0];
            assert_eq!(prev, m);
        }
        let file = presets::spec(&fam.label).unwrap();
        let (kb_lo, kb_hi) = fam.kb_n_m.unwrap_or(spec.fault.kb_n_m).bounds();
        assert!(p.kb_n_m >= kb_lo && p.kb_n_m <= kb_hi, "{}: k_b", fam.label);
        for (i, d) in file.discs.iter().enumerate() {
            assert!(within(m.disc_mass_kg[i], d.mass_kg, each.disc_mass));
            let hi = (1.0 + each.disc_mass) * (1.0 + each.disc_inertia);
            let r = m.disc_ip_kg_m2[i] / d.polar_inertia_kg_m2;
            assert!(r >= (1.0 - each.disc_mass) * (1.0 - each.disc_inertia) && r <= hi);
        }
        for (i, b) in file.bearings.iter().enumerate() {
            let [ky, kz] = m.bearing_k_n_m[i];
            assert!(within(ky, b.kyy_n_m, each.bearing_stiffness));
            assert!(within(kz, b.kzz_n_m, each.bearing_stiffness));
            if b.kyy_n_m > 0.0 {
                k_pairs += 1;
                k_equal += usize::from((ky / b.kyy_n_m - kz / b.kzz_n_m).abs() < 1e-12);
            }
        }
        assert_eq!(
            m.foundation_k_n_m[0][0], p.kb_n_m,
            "loose pedestal: k_y = k_b"
        );
        assert!(within(
            m.foundation_k_n_m[1][1],
            file.pedestals[1].kz_n_m,
            each.foundation_stiffness
        ));
        let node = p.unbalance_node.unwrap();
        assert!(
            file.discs.iter().any(|d| d.node == node),
            "unbalance on a disc"
        );
        assert_eq!(
            m.gravity_m_s2,
            if fam.label == "soft_foundation" {
                9.81
            } else {
                0.0
            }
        );
        // The simulated rotor carries exactly these values.
        let r = plan_rotor(&fam.rotor, &p).unwrap();
        for (i, d) in r.discs.iter().enumerate() {
            assert_eq!(d.mass_kg, m.disc_mass_kg[i]);
            assert_eq!(d.diametral_inertia_kg_m2, m.disc_id_kg_m2[i]);
        }
        for (i, b) in r.bearings.iter().enumerate() {
            assert_eq!([b.kyy_n_m, b.kzz_n_m], m.bearing_k_n_m[i]);
            assert_eq!([b.cyy_ns_m, b.czz_ns_m], m.bearing_c_ns_m[i]);
        }
        for (i, s) in r.shaft.iter().enumerate() {
            let f = m.shaft_diameter_factor[i];
            assert!((1.0 - each.shaft_diameter..=1.0 + each.shaft_diameter).contains(&f));
            assert_eq!(s.outer_diameter_m, file.shaft[i].outer_diameter_m * f);
        }
        assert_eq!(r.pedestals[0].ky_n_m, p.kb_n_m);
        assert_eq!(r.pedestals[1].mass_kg, m.pedestal_mass_kg[1]);
        assert_eq!(r.unbalances.len(), 1);
        assert_eq!(r.unbalances[0].node, node);
        let total: f64 = file.unbalances.iter().map(|u| u.mr_kg_m).sum();
        assert!((r.unbalances[0].mr_kg_m - total * p.unbalance_scale).abs() < 1e-12 * total);
        assert_eq!(r.gravity_m_s2.unwrap_or(0.0), m.gravity_m_s2);
    }
    assert_eq!(
        seen.len(),
        fams.len(),
        "every family drawn in 120 machines: {seen:?}"
    );
    assert_eq!(
        k_equal, 0,
        "k_yy and k_zz drawn independently ({k_pairs} pairs)"
    );
}

/// labels.csv names the family of every signal; params.csv holds the machine columns.
#[test]
fn multi_family_csvs_carry_family_and_machine_columns() {
    let (spec, text) = tiny_families();
    let a = tmpdir("families-csv");
    generate(&spec, &opts(&a, &text, (0, 1), Some(2)), &|_, _| {}).unwrap();
    let labels = std::fs::read_to_string(a.join("labels.csv")).unwrap();
    let params = std::fs::read_to_string(a.join("params.csv")).unwrap();
    let ph: Vec<&str> = params.lines().next().unwrap().split(',').collect();
    let col = |n: &str| ph.iter().position(|c| *c == n).unwrap();
    let fams = families(&spec, Path::new(".")).unwrap();
    for (l, pr) in labels.lines().skip(1).zip(params.lines().skip(1)) {
        let l: Vec<&str> = l.split(',').collect();
        let pr: Vec<&str> = pr.split(',').collect();
        assert_eq!(pr.len(), ph.len());
        let id: usize = l[0].parse().unwrap();
        let fam = fams.iter().find(|f| f.label == l[12]).unwrap();
        let rec: SignalRecord = serde_json::from_str(
            &std::fs::read_to_string(a.join(format!("records/{id:06}.json"))).unwrap(),
        )
        .unwrap();
        let m = rec.plan.machine.unwrap();
        assert_eq!(fams[m.family_index].label, fam.label);
        assert_eq!(
            pr[col("pedestal1_ky_n_m")],
            l[6],
            "loose pedestal k_y is k_b"
        );
        assert_eq!(
            pr[col("bearing2_kzz_n_m")],
            format!("{}", m.bearing_k_n_m[1][1])
        );
        // A family with fewer discs leaves the extra cells empty.
        let n = fam.rotor.discs.len();
        assert!(!pr[col(&format!("disc{n}_mass_kg"))].is_empty());
        if let Some(c) = ph
            .iter()
            .position(|c| *c == format!("disc{}_mass_kg", n + 1))
        {
            assert!(pr[c].is_empty());
        }
    }
}

#[test]
fn bad_family_specs_are_rejected_with_the_key() {
    let (_, text) = tiny_families();
    let bad = |from: &str, to: &str| {
        assert!(text.contains(from), "{from}");
        GenerationSpec::from_toml_str(&text.replacen(from, to, 1), "f.toml")
            .unwrap_err()
            .to_string()
    };
    let e = bad("[fault]", "[rotor]\npreset = \"ma2011\"\n\n[fault]");
    assert!(e.contains("f.toml") && e.contains("exactly one of"), "{e}");
    let e = bad("preset = \"flexible_long\"", "preset = \"ma2011\"");
    assert!(e.contains("rotor.family[1]") && e.contains("twice"), "{e}");
    let e = bad("weight = 1.0", "weight = 0.0");
    assert!(e.contains("rotor.family[0].weight"), "{e}");
    let e = bad("disc_inertia = 0.10", "disc_inertia = 1.5");
    assert!(e.contains("variation.each.disc_inertia"), "{e}");
    let e = bad("disc_inertia = 0.10", "disc_inertia = 0.10\nradius = 0.1");
    assert!(e.contains("radius"), "{e}");
    let e = bad(
        "unbalance_location = \"disc\"",
        "unbalance_location = \"shaft\"",
    );
    assert!(
        e.contains("unbalance_location") || e.contains("shaft"),
        "{e}"
    );
    // A family rotor that breaks the diagnosis convention is refused when resolved.
    let dir = tmpdir("bad-family");
    std::fs::create_dir_all(&dir).unwrap();
    let rotor = rotordx::model::presets::text("two_disc")
        .unwrap()
        .replace("name = \"n6y\"", "name = \"left_y\"");
    std::fs::write(dir.join("no_probe.toml"), rotor).unwrap();
    let spec = GenerationSpec::from_toml_str(
        &text.replacen("preset = \"two_disc\"", "model = \"no_probe.toml\"", 1),
        "f.toml",
    )
    .unwrap();
    let e = families(&spec, &dir).unwrap_err().to_string();
    assert!(e.contains("rotor.family[4]") && e.contains("n6y"), "{e}");
}

#[test]
fn npy_round_trips_and_damage_is_refused() {
    let ch = vec![
        vec![1.5e-6, -2.0e-6, 3.25e-6],
        vec![0.0, f64::MIN_POSITIVE, -7.0],
    ];
    let bytes = npy_bytes(&ch);
    assert_eq!(parse_npy(&bytes).unwrap(), ch);
    assert!(parse_npy(&bytes[..bytes.len() - 3]).is_err());
    assert!(parse_npy(&bytes[..9]).is_err());
    assert!(parse_npy(b"not numpy at all").is_err());
}

/// Refeaturing from the stored signals reproduces the generator's own feature table (the
/// features were computed from the same samples when the signals were written).
#[test]
fn refeature_reproduces_the_generated_features() {
    let (spec, text) = tiny();
    let a = tmpdir("refeature");
    generate(&spec, &opts(&a, &text, (0, 1), Some(1)), &|_, _| {}).unwrap();
    let before = std::fs::read(a.join("features.csv")).unwrap();
    let n = refeature(&a, &RefeatureOptions::default()).unwrap();
    assert_eq!(n, spec.signals);
    assert_eq!(std::fs::read(a.join("features.csv")).unwrap(), before);
    verify(&a).unwrap();
    let bad = RefeatureOptions {
        threads: Some(0),
        ..Default::default()
    };
    let e = refeature(&a, &bad).unwrap_err().to_string();
    assert!(
        e.contains("the thread count must be in 1..=1024, got 0"),
        "{e}"
    );
}

/// Baseline pairs: the runs of a machine share everything a condition monitor keeps equal
/// (speed, unbalance, k_b, δ1, c_bl, SNR, probes) and differ in k_b1 only; the first run
/// of each machine is healthy (k_b1 = k_b exactly).
#[test]
fn baseline_pairs_share_the_operation_and_start_healthy() {
    let mut spec = spec_file("baseline_pairs.toml").0.into_inner();
    spec.signals = 40;
    let fams = families(&spec, Path::new(".")).unwrap();
    let runs = spec.variation.runs_per_machine;
    let mut kb1_differs = 0;
    for id in 0..spec.signals {
        let p = plan(&spec, &fams, id).unwrap();
        let b = plan(&spec, &fams, id - id % runs).unwrap();
        if id % runs == 0 {
            assert_eq!(p.kb1_ratio, 1.0, "signal {id} is a baseline");
            continue;
        }
        assert_eq!(p.group, b.group);
        assert_eq!(
            (
                p.kb_n_m,
                p.delta1_m,
                p.cbl_ns_m,
                p.rpm,
                p.unbalance_scale,
                p.unbalance_phase_rad
            ),
            (
                b.kb_n_m,
                b.delta1_m,
                b.cbl_ns_m,
                b.rpm,
                b.unbalance_scale,
                b.unbalance_phase_rad
            )
        );
        assert_eq!(
            (p.snr_db, p.gain, p.runout, p.y_only),
            (b.snr_db, b.gain, b.runout, b.y_only)
        );
        assert_eq!(p.unbalance_node, b.unbalance_node);
        assert_eq!(p.machine, b.machine);
        kb1_differs += usize::from(p.kb1_ratio != 1.0);
    }
    assert!(
        kb1_differs >= 20,
        "most non-baseline runs are loose: {kb1_differs}"
    );
    // Without the option the runs draw their own operation.
    spec.variation.baseline_pairs = false;
    let (a, b) = (
        plan(&spec, &fams, 1).unwrap(),
        plan(&spec, &fams, 2).unwrap(),
    );
    assert_ne!(a.rpm, b.rpm);
}

/// Reference: the FIPS 180-2 test vector SHA-256("abc"). One hash, two on-disk spellings:
/// bare hex in dataset manifests and records, `sha256:`-tagged in model artifacts.
#[test]
fn sha256_formats_are_the_bare_and_the_tagged_digest() {
    const ABC: &str = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";
    assert_eq!(sha256_hex(b"abc"), ABC);
    assert_eq!(rotordx::classify::sha256_hex(b"abc"), ABC);
    assert_eq!(
        rotordx::classify::sha256_tagged(b"abc"),
        format!("sha256:{ABC}")
    );
}

/// Extra probes read more of the same response: the journal record, its features and its
/// measured channels are those of `generate_from_plan`, bit for bit, and the extra
/// channels (the loose pedestal, the noise-free journal) span the record, also through
/// the speed-wander time warp and with a keyphasor column. A probe the rotor does not
/// define is an error.
#[test]
fn extra_probes_leave_the_journal_record_unchanged() {
    let mut spec = tiny_families().0.into_inner();
    spec.confounders.speed_wander = Dist::Fixed(0.004);
    spec.confounders.keyphasor = true;
    let fams = families(&spec, Path::new(".")).unwrap();
    let mut ex = dataset_extractor().unwrap();
    for id in [0, 5] {
        let p = plan(&spec, &fams, id).unwrap();
        let base = &fams[p.machine.as_ref().map_or(0, |m| m.family_index)].rotor;
        let (rec, measured) = generate_from_plan(&spec, base, p.clone(), &mut ex).unwrap();
        let g =
            generate_with_probes(&spec, base, p.clone(), &mut ex, &["ped_left_y", "n6y"]).unwrap();
        assert_eq!(g.measured, measured, "signal {id}");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&g.record.features), bits(&rec.features), "signal {id}");
        assert_eq!(g.extra.len(), 2);
        assert!(g.extra.iter().all(|c| c.len() == rec.samples));
        assert!(
            p.confounders.is_some(),
            "signal {id} carries the speed wander"
        );
        let journal = if p.y_only { 1 } else { 2 };
        assert_eq!(
            measured.len(),
            journal + 1,
            "journal channels, then the keyphasor"
        );
        // The noise-free journal differs from the measured one by the measurement only.
        assert_ne!(g.extra[1], measured[0]);
        assert!(
            generate_with_probes(&spec, base, p, &mut ex, &["no_such_probe"]).is_err(),
            "an unknown probe is refused"
        );
    }
}

/// `load_spec` reads a committed spec with its families resolved beside it, and a file
/// that is not there is an error naming it.
#[test]
fn load_spec_resolves_the_families_and_names_a_missing_file() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("datasets/specs");
    let (spec, fams) = load_spec(&dir.join("heldout.toml")).unwrap();
    assert_eq!(spec.name, "heldout");
    let names: Vec<&str> = fams.iter().map(|f| f.rotor.name.as_str()).collect();
    assert_eq!(names, ["overhung_fan", "ma2011"]);
    let missing = dir.join("no_such_spec.toml");
    let e = load_spec(&missing).unwrap_err().to_string();
    assert!(e.contains("no_such_spec.toml"), "{e}");
}

/// Service drift between a baseline and its later runs (`[variation.pair_drift]`, the
/// baseline model's training pairs): every later run moves speed, unbalance, bearing
/// stiffness and probe gains within the spec's half-ranges (reference: the spec's numbers),
/// keeps the fault's support (k_b, δ1, c_bl) and the machine otherwise; the baseline run
/// itself draws no drift.
#[test]
fn pair_drift_moves_later_runs_within_the_spec_and_keeps_the_machine() {
    let mut spec = spec_file("pairs_train.toml").0.into_inner();
    spec.signals = 80;
    let d = spec
        .variation
        .pair_drift
        .expect("pairs_train.toml has a drift");
    let fams = families(&spec, Path::new(".")).unwrap();
    let runs = spec.variation.runs_per_machine;
    let mut moved = 0;
    let mut tight_later = 0;
    for id in 0..spec.signals {
        let p = plan(&spec, &fams, id).unwrap();
        let b = plan(&spec, &fams, id - id % runs).unwrap();
        if id % runs == 0 {
            assert_eq!(p.kb1_ratio, 1.0, "signal {id} is a baseline");
            continue;
        }
        assert_eq!(
            (p.kb_n_m, p.delta1_m, p.cbl_ns_m),
            (b.kb_n_m, b.delta1_m, b.cbl_ns_m)
        );
        let r = p.rpm / b.rpm - 1.0;
        assert!(r.abs() <= d.rpm + 1e-12 && r != 0.0, "speed moved by {r}");
        let u = p.unbalance_scale / b.unbalance_scale - 1.0;
        assert!(u.abs() <= d.unbalance_scale + 1e-12, "unbalance × {u}");
        let ph = (p.unbalance_phase_rad - b.unbalance_phase_rad).to_degrees();
        assert!(ph.abs() <= d.unbalance_phase_deg + 1e-9, "phase {ph}°");
        for c in 0..2 {
            let g = p.gain[c] / b.gain[c] - 1.0;
            assert!(g.abs() <= d.gain + 1e-12, "gain {c} × {g}");
        }
        let (pm, bm) = (p.machine.as_ref().unwrap(), b.machine.as_ref().unwrap());
        let fk: Vec<f64> = pm
            .bearing_k_n_m
            .iter()
            .flatten()
            .zip(bm.bearing_k_n_m.iter().flatten())
            .filter(|(_, b)| **b > 0.0)
            .map(|(a, b)| a / b)
            .collect();
        assert!(
            fk.iter().all(|f| (f - fk[0]).abs() < 1e-12),
            "one factor: {fk:?}"
        );
        assert!((fk[0] - 1.0).abs() <= d.bearing_stiffness + 1e-12);
        assert_eq!(
            (&pm.disc_mass_kg, &pm.pedestal_mass_kg, &pm.foundation_k_n_m),
            (&bm.disc_mass_kg, &bm.pedestal_mass_kg, &bm.foundation_k_n_m)
        );
        moved += 1;
        tight_later += usize::from(p.kb1_ratio >= 0.5);
    }
    assert_eq!(moved, 60);
    // Tight weight 3 against 1 per loose class: about half the later runs are healthy.
    assert!(
        (18..=42).contains(&tight_later),
        "{tight_later} of 60 later runs tight"
    );
    // Drift without baseline pairs is refused.
    spec.variation.baseline_pairs = false;
    assert!(spec
        .validate()
        .unwrap_err()
        .to_string()
        .contains("pair_drift"));
}

/// `dataset.parquet` read back with the parquet crate's reader holds the values of the three
/// CSVs (reference: the CSV writer), joined by id (not by row order): every column of
/// labels.csv, params.csv and features.csv, floats bit for bit, an empty or NaN cell null;
/// and `signals.arrow` holds every `.npy` signal (y, z, keyphasor trace) by id. Run on the
/// tiny spec and on the confounder spec (keyphasor traces, y-only signals, and the columns
/// that labels.csv and params.csv share).
#[test]
fn parquet_and_arrow_files_hold_the_csv_and_npy_values_by_id() {
    let (tiny_spec, tiny_text) = tiny();
    let a = tmpdir("parquet-tiny");
    generate(&tiny_spec, &opts(&a, &tiny_text, (0, 1), None), &|_, _| {}).unwrap();
    check_columnar(&a, 12);
    let (spec, text) = spec_file("confounders.toml");
    let spec = GenerationSpec {
        signals: 8,
        ..spec.into_inner()
    }
    .validate()
    .unwrap();
    let b = tmpdir("parquet-confounders");
    generate(&spec, &opts(&b, &text, (0, 1), None), &|_, _| {}).unwrap();
    check_columnar(&b, 8);
    let header = std::fs::read_to_string(b.join("params.csv")).unwrap();
    assert!(header.lines().next().unwrap().contains(",keyphasor,"));
    // verify covers the columnar files.
    let m = read_manifest(&b).unwrap();
    assert!(m.checksums.contains_key(DATASET_PARQUET) && m.checksums.contains_key(SIGNALS_ARROW));
    std::fs::write(b.join(DATASET_PARQUET), b"PAR1").unwrap();
    assert!(verify(&b)
        .unwrap_err()
        .to_string()
        .contains(DATASET_PARQUET));
}

fn check_columnar(dir: &Path, n: usize) {
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float64Type, Int64Type};
    use arrow_array::Array;
    use std::collections::HashMap;
    let file = std::fs::File::open(dir.join(DATASET_PARQUET)).unwrap();
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .unwrap()
        .build()
        .unwrap();
    let batches: Vec<_> = reader.map(|b| b.unwrap()).collect();
    let rows: usize = batches.iter().map(|b| b.num_rows()).sum();
    assert_eq!(rows, n);
    // The CSVs, each row keyed by its id.
    let csv = |name: &str| -> (Vec<String>, HashMap<String, Vec<String>>) {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let mut lines = text.lines();
        let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| {
                let f: Vec<String> = l.split(',').map(String::from).collect();
                (f[0].clone(), f)
            })
            .collect();
        (header, rows)
    };
    let labels = csv("labels.csv");
    let params = csv("params.csv");
    let features = csv("features.csv");
    let mut checked = 0;
    for batch in &batches {
        let schema = batch.schema();
        let ids = batch
            .column_by_name("id")
            .unwrap()
            .as_primitive::<Int64Type>();
        for r in 0..batch.num_rows() {
            let id = ids.value(r).to_string();
            for (table, (header, by_id)) in [
                ("labels", &labels),
                ("params", &params),
                ("features", &features),
            ] {
                let row = &by_id[&id];
                for (j, col) in header.iter().enumerate().skip(1) {
                    // A name an earlier table has takes the table's prefix.
                    let earlier = table != "labels" && labels.0.contains(col)
                        || table == "features" && params.0.contains(col);
                    let name = if earlier {
                        format!("{table}_{col}")
                    } else {
                        col.clone()
                    };
                    let c = batch
                        .column_by_name(&name)
                        .unwrap_or_else(|| panic!("no column {name} in {:?}", schema));
                    let cell = row[j].as_str();
                    if cell.is_empty() || cell == "NaN" {
                        assert!(c.is_null(r), "{name} of {id}: `{cell}` should be null");
                        continue;
                    }
                    assert!(!c.is_null(r), "{name} of {id} is null, CSV `{cell}`");
                    match c.data_type() {
                        arrow_schema::DataType::Float64 => {
                            let v = c.as_primitive::<Float64Type>().value(r);
                            let want: f64 = cell.parse().unwrap();
                            assert_eq!(v.to_bits(), want.to_bits(), "{name} of {id}");
                        }
                        arrow_schema::DataType::Int64 => {
                            let v = c.as_primitive::<Int64Type>().value(r);
                            assert_eq!(v.to_string(), cell, "{name} of {id}");
                        }
                        arrow_schema::DataType::Boolean => {
                            let v = c.as_boolean().value(r);
                            assert_eq!(v.to_string(), cell, "{name} of {id}");
                        }
                        arrow_schema::DataType::Utf8 => {
                            assert_eq!(c.as_string::<i32>().value(r), cell, "{name} of {id}");
                        }
                        t => panic!("{name}: unexpected type {t}"),
                    }
                    checked += 1;
                }
            }
        }
        // Every column comes from one of the CSVs (id once).
        let width = labels.0.len() + params.0.len() - 1 + features.0.len() - 1;
        assert_eq!(batch.num_columns(), width);
    }
    assert!(checked > n * 40, "{checked} cells compared");
    // signals.arrow: each signal's samples equal its .npy columns.
    let file = std::fs::File::open(dir.join(SIGNALS_ARROW)).unwrap();
    let reader = arrow_ipc::reader::FileReader::try_new(file, None).unwrap();
    let mut seen = 0;
    for batch in reader {
        let batch = batch.unwrap();
        let ids = batch.column(0).as_primitive::<Int64Type>();
        for r in 0..batch.num_rows() {
            let id = ids.value(r);
            let npy = std::fs::read(dir.join(format!("signals/{id:06}.npy"))).unwrap();
            let mut channels = parse_npy(&npy).unwrap().into_iter();
            let list = |k: usize| {
                let c = batch.column(k).as_list::<i32>();
                (!c.is_null(r)).then(|| c.value(r).as_primitive::<Float64Type>().values().to_vec())
            };
            let y_only = labels.1[&id.to_string()][11] == "true";
            assert_eq!(list(2), channels.next(), "y of {id}");
            assert_eq!(
                list(3),
                if y_only { None } else { channels.next() },
                "z of {id}"
            );
            assert_eq!(list(4), channels.next(), "keyphasor of {id}");
            seen += 1;
        }
    }
    assert_eq!(seen, n);
}
