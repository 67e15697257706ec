//! What the user knows about the machine (issue 27): the probe frame, the spin sense, the
//! baselines. References: geometry (a rotation and its inverse), the simulator's labels of
//! the shipped examples (one machine, one speed, k_b1/k_b 1 and 0.0055), and the CLI's
//! contract for bad input (exit 2, a message naming the option).

use crate::common::{bin, example, fresh_path, stdout_of};
use rotordx::signal::ProbeFrame;
use std::path::Path;

fn diagnose_json(args: &[&str]) -> serde_json::Value {
    let out = stdout_of(bin().arg("diagnose").args(args).arg("--json"));
    serde_json::from_slice(&out).unwrap()
}

/// `diagnose` that must fail with exit code 2; returns stderr.
fn refused(args: &[&str]) -> String {
    let out = bin().arg("diagnose").args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    stderr
}

/// The example CSV `src` (`t_s,y,z` in µm) as the two readings of probes at `frame`, into
/// `dst` with columns `p1_um,p2_um` (names that say nothing of a direction).
fn write_as_probes(src: &Path, dst: &Path, frame: ProbeFrame) {
    let text = std::fs::read_to_string(src).unwrap();
    let mut out = String::new();
    for l in text.lines() {
        let f: Vec<&str> = l.split(',').collect();
        match f.as_slice() {
            [t, y, z] if y.parse::<f64>().is_ok() => {
                let (u1, u2) = frame.to_probes(y.parse().unwrap(), z.parse().unwrap());
                out.push_str(&format!("{t},{u1:.6},{u2:.6}\n"));
            }
            [_, _, _] if !l.starts_with('#') => out.push_str("t_s,p1_um,p2_um\n"),
            _ => out.push_str(&format!("{l}\n")),
        }
    }
    std::fs::write(dst, out).unwrap();
}

/// A record re-expressed as API 670 probes at ±45° and read with `--probe-angles 45,-45`
/// is the original record to the CSV's 6 decimals: the class and P(loose) are unchanged
/// (fails when the rotation's signs or its inverse are wrong: the orbit then turns or
/// mirrors and the orbit features move).
#[test]
fn probes_at_45_degrees_read_as_the_vertical_horizontal_record() {
    for name in ["tight.csv", "severe.csv", "moderate.csv"] {
        let src = example(name);
        let dst = fresh_path("context", &format!("api670_{name}"));
        write_as_probes(Path::new(&src), &dst, ProbeFrame::API_670);
        let d = dst.to_str().unwrap();
        let original = diagnose_json(&[&src, "--rpm", "4000"]);
        let rotated = diagnose_json(&[
            d,
            "--y",
            "p1",
            "--z",
            "p2",
            "--rpm",
            "4000",
            "--probe-angles",
            "45,-45",
        ]);
        assert_eq!(rotated["severity"], original["severity"], "{name}");
        let (p, q) = (
            rotated["loose_probability"].as_f64().unwrap(),
            original["loose_probability"].as_f64().unwrap(),
        );
        assert!((p - q).abs() < 0.02, "{name}: P(loose) {p} against {q}");
        let incl = |v: &serde_json::Value| v["features"]["orbit_inclination_rad"].as_f64().unwrap();
        let di = (incl(&rotated) - incl(&original)).abs();
        assert!(
            di.min(std::f64::consts::PI - di) < 1e-3,
            "{name}: orbit turned {di} rad"
        );
    }
}

/// Angles that do not span the plane, the wrong count, and a frame for a one-probe record
/// are refused with exit 2 and a message naming the option.
#[test]
fn probe_angles_that_do_not_span_the_plane_are_refused() {
    let src = example("tight.csv");
    for angles in ["10,10", "0,180", "0,15"] {
        let e = refused(&[&src, "--probe-angles", angles]);
        assert!(
            e.contains("--probe-angles") && e.contains("span"),
            "{angles}: {e}"
        );
    }
    let e = refused(&[&src, "--probe-angles", "45"]);
    assert!(e.contains("probe-angles"), "{e}");
    let y_only = example("severe_y_only.csv");
    let e = refused(&[&y_only, "--probe-angles", "45,-45"]);
    assert!(e.contains("two probe channels"), "{e}");
    // The vertical/horizontal frame is the identity: the same report as without it.
    let a = diagnose_json(&[&src, "--rpm", "4000"]);
    let b = diagnose_json(&[&src, "--rpm", "4000", "--probe-angles", "0,90"]);
    assert_eq!(a["probabilities"], b["probabilities"]);
}

/// Negating z conjugates the orbit: the features of a mirrored record are
/// `monitor::mirrored_value` of the original's (reference: extracting the mirrored record
/// itself), which is what lets the baseline model learn both spin senses from one dataset.
#[test]
fn mirrored_features_are_the_features_of_the_mirrored_record() {
    use rotordx::signal::{Channel, LengthUnit, ReadOptions, Signal};
    let s = rotordx::signal::load_csv(Path::new(&example("severe.csv")), &ReadOptions::default())
        .unwrap();
    let m = Signal::new(
        s.fs_hz(),
        s.t0_s(),
        s.channels()
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let sign = if i == 1 { -1.0 } else { 1.0 };
                Channel::from_metres(
                    c.name.clone(),
                    LengthUnit::Um,
                    c.samples_m.iter().map(|v| sign * v).collect(),
                )
            })
            .collect(),
    )
    .unwrap();
    let cfg = rotordx::features::FeatureConfig {
        speed_hz: Some(4000.0 / 60.0),
        ..Default::default()
    };
    let (a, b) = (
        rotordx::features::extract(&s, &cfg).unwrap(),
        rotordx::features::extract(&m, &cfg).unwrap(),
    );
    let mut checked = 0;
    for ((name, va), (_, vb)) in a.iter().zip(b.iter()) {
        let (Some(va), Some(vb)) = (va, vb) else {
            continue;
        };
        if name == "phase_1x_rad" {
            continue; // y's phase: unchanged, but the wrap at ±π makes it no test
        }
        let feature = rotordx::features::Feature::from_name(name).unwrap();
        if rotordx::monitor::MIRROR_APPROXIMATED.contains(&feature) {
            // Documented as not derivable: it must really differ (else the list is stale).
            assert!((va - vb).abs() > 1e-9, "{name} is unchanged by the mirror");
            continue;
        }
        let want = rotordx::monitor::mirrored_value(feature, va);
        let scale = want.abs().max(vb.abs()).max(1e-300);
        let close = (want - vb).abs() <= 1e-6 * scale.max(1e-12)
            || (name == "orbit_inclination_rad" && (want - vb).abs() > std::f64::consts::PI - 1e-6);
        assert!(close, "{name}: mirrored {want}, extracted {vb}");
        checked += 1;
    }
    assert!(checked > 50, "{checked} features compared");
    assert!(a.by_name("orbit_precession").flatten().unwrap() != 0.0);
}

/// The baseline model on the shipped examples (one machine at one speed): the tight
/// record against itself reads tight; the severe record against the tight one reads loose,
/// and the floating-pedestal limit is settled in both; the tight record alone says that one
/// record cannot exclude a floating pedestal and what would settle it.
#[test]
fn baseline_model_reads_the_same_machine_tight_and_loose() {
    let (tight, severe) = (example("tight.csv"), example("severe.csv"));
    let (t, s) = (tight.as_str(), severe.as_str());
    let same = diagnose_json(&[t, "--baseline", t, "--rpm", "4000"]);
    assert_eq!(same["severity"], "tight", "{}", same["probabilities"]);
    assert_eq!(same["limits"]["floating_pedestal_excluded"], true);
    assert_eq!(same["baseline_model"]["baselines"], 1);
    let loose = diagnose_json(&[s, "--baseline", t, "--rpm", "4000"]);
    assert_ne!(loose["severity"], "tight", "{}", loose["probabilities"]);
    assert!(loose["loose_probability"].as_f64().unwrap() > 0.9);
    let alone = diagnose_json(&[t, "--rpm", "4000"]);
    assert_eq!(alone["limits"]["floating_pedestal_excluded"], false);
    assert!(alone["limits"]["would_settle"].as_array().unwrap().len() >= 2);
    assert!(alone["baseline_model"].is_null());
    // Two baselines: the history is used, each baseline read.
    let two = diagnose_json(&[s, "--baseline", t, "--baseline", t, "--rpm", "4000"]);
    assert_eq!(two["baseline_model"]["baselines"], 2);
    assert_eq!(
        two["baseline_model"]["loose_probability_each"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
}

/// Bad context is refused with exit 2: a baseline at another speed (another machine or
/// operating point), a baseline that itself reads loose, a baseline from other probes,
/// and speeds that do not match the baselines' count.
#[test]
fn bad_baselines_are_refused() {
    let (tight, severe) = (example("tight.csv"), example("severe.csv"));
    let (t, s) = (tight.as_str(), severe.as_str());
    let e = refused(&[
        t,
        "--baseline",
        t,
        "--rpm",
        "4000",
        "--baseline-rpm",
        "4500",
    ]);
    assert!(e.contains("4500") && e.contains("baseline"), "{e}");
    let e = refused(&[t, "--baseline", s, "--rpm", "4000"]);
    assert!(e.contains("reads") && e.contains("sub-harmonic"), "{e}");
    let e = refused(&[
        t,
        "--baseline",
        t,
        "--baseline",
        t,
        "--baseline-rpm",
        "4000",
    ]);
    assert!(e.contains("--baseline-rpm"), "{e}");
    let other = fresh_path("context", "other_columns.csv");
    let text = std::fs::read_to_string(&tight)
        .unwrap()
        .replace("n6y_um,n6z_um", "a_um,b_um");
    std::fs::write(&other, text).unwrap();
    let e = refused(&[t, "--baseline", other.to_str().unwrap(), "--rpm", "4000"]);
    assert!(e.contains("channel"), "{e}");
}
