//! Dataset generation: determinism across thread counts, shards + merge = single run,
//! resume after damage, verification (reference: byte equality of independent runs).

use rotordx::dataset::*;
use std::path::{Path, PathBuf};

fn tiny() -> (GenerationSpec, String) {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/datasets/specs/tiny.toml"
    ))
    .unwrap();
    let mut spec = GenerationSpec::from_toml_str(&text, "tiny.toml").unwrap();
    spec.signals = 12;
    (spec, text)
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotordx-ds-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn opts(out: &Path, text: &str, shard: (usize, usize), threads: Option<usize>) -> GenerateOptions {
    GenerateOptions {
        out: out.to_path_buf(),
        signals: SignalFormat::Npy,
        shard,
        threads,
        spec_dir: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("datasets/specs"),
        spec_text: text.to_string(),
    }
}

fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for sub in ["", "records", "signals"] {
        let d = dir.join(sub);
        let mut names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.path().is_file())
            .collect();
        names.sort_by_key(|e| e.file_name());
        for e in names {
            out.push((
                format!("{sub}/{}", e.file_name().to_string_lossy()),
                std::fs::read(e.path()).unwrap(),
            ));
        }
    }
    out
}

#[test]
fn same_bytes_with_one_and_two_threads_and_after_sharding() {
    let (spec, text) = tiny();
    let a = tmpdir("t1");
    let b = tmpdir("t2");
    let s = generate(&spec, &opts(&a, &text, (0, 1), Some(1)), &|_, _| {}).unwrap();
    assert_eq!(s.generated, 12);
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
    let (spec, text) = tiny();
    let a = tmpdir("resume");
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
    // The 12 classic columns first (readers check them in order), then the physics labels.
    assert!(
        header.starts_with("id,group,severity,contact,motion_form,kb1_ratio,kb_n_m,delta1_m,cbl_ns_m,rpm,snr_db,y_only,soft_fraction,"),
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
    }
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
