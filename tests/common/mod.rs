//! Shared helpers for the integration tests: the test RNG, the binary, repository paths,
//! scratch directories, generation options, synthetic signals and spec builders.
// Each test module uses its own subset.
#![allow(dead_code)]

pub mod synth;

use rotordx::dataset::{GenerateOptions, SignalFormat};
use rotordx::model::*;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The one seeded generator of the tests: the crate's SplitMix64 (`Rng::from_seed` gives
/// the plain SplitMix64 sequence, so a seed names the same numbers in every module).
pub use rotordx::rng::Rng;

/// The `rotordx` binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotordx"))
}

/// Run `cmd` and return its stdout, failing the test with its stderr when it fails.
pub fn stdout_of(cmd: &mut Command) -> Vec<u8> {
    output_of(cmd).0
}

/// Run `cmd` and return its stdout and stderr (the notes), failing the test with its stderr
/// when it fails.
pub fn output_of(cmd: &mut Command) -> (Vec<u8>, String) {
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{cmd:?}: {stderr}");
    (out.stdout, stderr)
}

/// `rotordx simulate` of the default (`ma2011`) rotor, node 6 y and z after 1 s of settling,
/// into the CSV `out`.
pub fn simulate_node6(out: &Path, rpm: &str, kb1_ratio: &str) {
    stdout_of(
        bin()
            .args([
                "simulate",
                "--rpm",
                rpm,
                "--kb1-ratio",
                kb1_ratio,
                "--settle",
                "1",
            ])
            .args(["--probes", "n6y,n6z", "--out"])
            .arg(out),
    );
}

/// The CSV `src` (`t_s,y,z` rows) with z negated into `dst`: the mirror image of the orbit,
/// as a rotor spinning the other way gives it. Comment and header lines are kept.
pub fn write_z_mirrored(src: &Path, dst: &Path) {
    let text = std::fs::read_to_string(src).unwrap();
    let mirrored: String = text
        .lines()
        .map(|l| match l.split(',').collect::<Vec<_>>().as_slice() {
            [t, y, z] if z.parse::<f64>().is_ok() => {
                format!("{t},{y},{}\n", -z.parse::<f64>().unwrap())
            }
            _ => format!("{l}\n"),
        })
        .collect();
    std::fs::write(dst, mirrored).unwrap();
}

/// A path inside the repository.
pub fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A shipped example signal, `datasets/examples/<name>`, as a string argument.
pub fn example(name: &str) -> String {
    repo("datasets/examples")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

/// Where the tests write: Cargo's scratch directory for integration tests (inside `target/`,
/// removed by `cargo clean`), so a test run leaves nothing in the system's temp directory.
pub fn scratch_root() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
}

/// `<tmp>/rotordx-<tag>-<pid>-<name>`, removed if it exists and not created (for outputs
/// that must not exist yet).
pub fn fresh_path(tag: &str, name: &str) -> PathBuf {
    let d = scratch_root().join(format!("rotordx-{tag}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A fresh, empty directory `<tmp>/rotordx-<tag>-<pid>-<name>`.
pub fn scratch(tag: &str, name: &str) -> PathBuf {
    let d = fresh_path(tag, name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A file path `name` in the per-process directory `<tmp>/rotordx-<tag>-<pid>` (created).
pub fn tmp_file(tag: &str, name: &str) -> PathBuf {
    let dir = scratch_root().join(format!("rotordx-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Generation options writing to `out`, with the shipped spec directory.
pub fn gen_opts(
    out: &Path,
    text: &str,
    shard: (usize, usize),
    threads: Option<usize>,
    signals: SignalFormat,
) -> GenerateOptions {
    GenerateOptions {
        out: out.to_path_buf(),
        signals,
        shard,
        threads,
        spec_dir: repo("datasets/specs"),
        spec_text: text.to_string(),
    }
}

/// The files of a dataset directory (top level, `records/`, `signals/`) with their bytes,
/// in name order.
pub fn dataset_tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for sub in ["", "records", "signals"] {
        let mut names: Vec<_> = std::fs::read_dir(dir.join(sub))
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

pub const STEEL_E: f64 = 2.07e11;
pub const STEEL_NU: f64 = 0.3;
pub const STEEL_RHO: f64 = 7850.0;

/// A uniform shaft of `n_el` elements on two grounded, zero-stiffness bearings at the ends
/// (the tests then constrain DOFs explicitly).
pub fn uniform_shaft(
    length: f64,
    diameter: f64,
    n_el: usize,
    rho: f64,
    kappa: Option<f64>,
) -> RotorSpec {
    let x: Vec<f64> = (0..=n_el)
        .map(|i| length * i as f64 / n_el as f64)
        .collect();
    let bearing = |node: usize| BearingSpec {
        name: None,
        node,
        pedestal: None,
        kyy_n_m: 0.0,
        kzz_n_m: 0.0,
        kyz_n_m: 0.0,
        kzy_n_m: 0.0,
        cyy_ns_m: 0.0,
        czz_ns_m: 0.0,
        cyz_ns_m: 0.0,
        czy_ns_m: 0.0,
    };
    RotorSpec {
        schema_version: 1,
        name: "test shaft".into(),
        description: None,
        materials: vec![MaterialSpec {
            name: "steel".into(),
            youngs_modulus_pa: STEEL_E,
            poisson_ratio: STEEL_NU,
            density_kg_m3: rho,
        }],
        nodes: NodesSpec {
            x_m: x,
            labels: Default::default(),
        },
        shaft: vec![ShaftSegmentSpec {
            from_node: 1,
            to_node: n_el + 1,
            outer_diameter_m: diameter,
            inner_diameter_m: 0.0,
            material: "steel".into(),
            shear_coefficient: kappa,
        }],
        discs: vec![],
        pedestals: vec![],
        bearings: vec![bearing(1), bearing(n_el + 1)],
        unbalances: vec![],
        probes: vec![],
        gravity_m_s2: None,
    }
}

/// Relative difference.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Write `data` in the generator's on-disk format.
pub fn write_dataset(dir: &Path, data: &rotordx::classify::Dataset) {
    let mut f = format!("id,{}\n", data.feature_names.join(","));
    let mut l = rotordx::dataset::REQUIRED_LABEL_COLUMNS.join(",") + "\n";
    for i in 0..data.len() {
        let vals: Vec<String> = data
            .features
            .row(i)
            .iter()
            .map(|v| format!("{v}"))
            .collect();
        f.push_str(&format!("{},{}\n", data.ids[i], vals.join(",")));
        l.push_str(&format!(
            "{},{},{},{},P-1,0.01,2e7,1e-5,100,{},{},false\n",
            data.ids[i],
            data.groups[i],
            data.labels[i],
            data.labels[i].index() > 1,
            data.rpm[i],
            data.snr_db[i]
        ));
    }
    std::fs::write(dir.join("features.csv"), f).unwrap();
    std::fs::write(dir.join("labels.csv"), l).unwrap();
    let manifest = serde_json::json!({
        "feature_set_version": data.feature_set_version,
        "feature_names": data.feature_names,
        "checksums": {},
    });
    std::fs::write(dir.join("manifest.json"), manifest.to_string()).unwrap();
}

/// [`rotordx::dynamics::simulate`] of unchecked parameters: validate, then simulate (the
/// tests build parameters field by field; a bad one fails here with the library's error).
pub fn simulate(
    model: &rotordx::model::Model,
    p: &rotordx::dynamics::SimParams,
) -> Result<rotordx::dynamics::Response, rotordx::dynamics::DynamicsError> {
    rotordx::dynamics::simulate(model, &p.clone().validate()?)
}

/// [`rotordx::dynamics::simulate_system`] of unchecked parameters.
pub fn simulate_system(
    sys: &rotordx::fe::System,
    probes: &[(String, usize)],
    p: &rotordx::dynamics::SimParams,
) -> Result<rotordx::dynamics::Response, rotordx::dynamics::DynamicsError> {
    rotordx::dynamics::simulate_system(sys, probes, &p.clone().validate()?)
}
