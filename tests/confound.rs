//! Confounders and physics labels of `generate`. References: (a) least-squares fits and
//! periodograms of the difference between a signal generated with and without one confounder
//! (same machine, same draws on streams 1–4, so the difference is that confounder alone);
//! (a) the link law (k_eq = k_b exactly when k_b1 = k_b); byte equality of independent runs
//! (options off, threads, shards + merge).

use crate::common::{dataset_tree, fresh_path, gen_opts};
use nalgebra::{DMatrix, DVector};
use rotordx::dataset::*;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// A tight machine at 4000 rev/min, measurement errors off (200 dB SNR, no gain/bias/drift).
const BASE: &str = r#"
schema_version = 1
name = "conf-test"
signals = 4
seed = 5
[rotor]
preset = "ma2011"
[fault]
kb1_ratio_min = 1e-4
kb_n_m = 4e7
delta1_m = 1e-4
cbl_ns_m = 2e3
[fault.severity_weights]
tight = 1.0
slight = 0.0
moderate = 0.0
severe = 0.0
[operation]
rpm = 4000.0
unbalance_scale = 1.0
unbalance_phase_rad = { uniform = [0.0, 6.283185307] }
[variation]
disc_mass = 0.10
bearing_stiffness = 0.20
bearing_damping = 0.20
pedestal_mass = 0.10
runs_per_machine = 2
[measurement]
fs_hz = 5120.0
record_s = 1.0
settle_revs = 100.0
steps_per_rev = 256
snr_db = 200.0
gain_error = 0.0
dc_bias_um = 0.0
runout_um = 0.0
y_only_fraction = 0.0
"#;

fn spec(confounders: &str) -> ValidGenerationSpec {
    let text = format!("{BASE}\n[confounders]\n{confounders}\n");
    GenerationSpec::from_toml_str(&text, "test").unwrap()
}

/// Signal `id` with and without the confounders: (plan, channels on, channels off).
fn pair(confounders: &str, id: usize) -> (SignalRecord, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let on = spec(confounders);
    let off = spec("");
    let base = families(&on, Path::new(".")).unwrap();
    let mut ex = dataset_extractor().unwrap();
    let (rec, a) = generate_one(&on, &base, id, &mut ex).unwrap();
    let (_, b) = generate_one(&off, &base, id, &mut ex).unwrap();
    (rec, a, b)
}

fn diff(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

/// Least-squares amplitudes and phases of x = c + Σ A_k cos(2π f_k t + φ_k).
fn fit(x: &[f64], fs: f64, freqs: &[f64]) -> Vec<(f64, f64)> {
    let n = x.len();
    let m = 1 + 2 * freqs.len();
    let a = DMatrix::from_fn(n, m, |j, c| {
        let t = j as f64 / fs;
        if c == 0 {
            1.0
        } else {
            let w = 2.0 * PI * freqs[(c - 1) / 2] * t;
            if c % 2 == 1 {
                w.cos()
            } else {
                -w.sin()
            }
        }
    });
    let b = DVector::from_column_slice(x);
    let sol = (a.transpose() * &a)
        .lu()
        .solve(&(a.transpose() * b))
        .unwrap();
    (0..freqs.len())
        .map(|k| {
            let (c, s) = (sol[1 + 2 * k], sol[2 + 2 * k]);
            ((c * c + s * s).sqrt(), s.atan2(c))
        })
        .collect()
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

fn rms(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt()
}

/// One-sided periodogram |X_k|² (k = 0..=N/2) by a real FFT.
fn periodogram(x: &[f64]) -> Vec<f64> {
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(x.len());
    let mut input = x.to_vec();
    let mut out = fft.make_output_vec();
    fft.process(&mut input, &mut out).unwrap();
    out.iter().map(|z| z.norm_sqr()).collect()
}

/// Slow roll at 1X (2 µm) and 2X (1 µm): the difference has exactly these lines; the z probe,
/// a quarter turn on, sees the 1X 90° and the 2X 180° later.
#[test]
fn slow_roll_adds_its_1x_and_2x_vector_on_both_probes() {
    let (rec, on, off) = pair("slow_roll_1x_um = 2.0\nslow_roll_2x_um = 1.0", 0);
    let f = rec.plan.rpm / 60.0;
    let y = fit(&diff(&on[0], &off[0]), rec.fs_hz, &[f, 2.0 * f]);
    let z = fit(&diff(&on[1], &off[1]), rec.fs_hz, &[f, 2.0 * f]);
    for (got, want) in [
        (y[0].0, 2e-6),
        (y[1].0, 1e-6),
        (z[0].0, 2e-6),
        (z[1].0, 1e-6),
    ] {
        assert!(
            (got - want).abs() < 1e-9 * 1e-6 + 1e-6 * want,
            "{got:e} vs {want:e}"
        );
    }
    assert!(wrap(y[0].1 - z[0].1 - PI / 2.0).abs() < 1e-6);
    assert!(wrap(y[1].1 - z[1].1 - PI).abs() < 1e-6);
}

/// A glitch of 2 µm: never above its height, and once per revolution near it.
#[test]
fn glitch_is_a_once_per_rev_spike_of_its_height() {
    let (rec, on, off) = pair("glitch_um = 2.0\nglitch_width_deg = 10.0", 1);
    let d = diff(&on[0], &off[0]);
    let max = d.iter().copied().fold(f64::MIN, f64::max);
    assert!(max <= 2e-6 * (1.0 + 1e-9) && max > 1.8e-6, "{max:e}");
    // Rising crossings of half height: one per revolution.
    let crossings = d.windows(2).filter(|w| w[0] < 1e-6 && w[1] >= 1e-6).count() as f64;
    let revs = rec.plan.rpm / 60.0 * rec.samples as f64 / rec.fs_hz;
    assert!((crossings - revs).abs() <= 1.0, "{crossings} vs {revs}");
}

/// Mains pickup at 60 Hz with 2 harmonics: A at 60 Hz, A/2 at 120 Hz, on both channels.
#[test]
fn line_pickup_has_the_mains_lines() {
    let (rec, on, off) = pair(
        "line_pickup_um = 0.5\nline_hz = [60.0]\nline_harmonics = 2",
        0,
    );
    for c in 0..2 {
        let l = fit(&diff(&on[c], &off[c]), rec.fs_hz, &[60.0, 120.0]);
        assert!((l[0].0 - 0.5e-6).abs() < 1e-12, "{:e}", l[0].0);
        assert!((l[1].0 - 0.25e-6).abs() < 1e-12, "{:e}", l[1].0);
    }
}

/// An ADC step of 0.1 µm: every sample is a multiple of it.
#[test]
fn quantisation_rounds_to_the_adc_step() {
    let (_, on, off) = pair("quantisation_um = 0.1", 0);
    for v in on[0].iter().chain(&on[1]) {
        let k = v / 1e-7;
        assert!((k - k.round()).abs() < 1e-6, "{v:e}");
    }
    let worst = on[0]
        .iter()
        .zip(&off[0])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 0.5e-7 * (1.0 + 1e-9), "{worst:e}");
}

/// 1/f noise at 20 dB SNR: RMS = AC RMS(clean)/10, and the octave-band power density falls
/// with slope −1 in log-log (white would be 0, brown −2).
#[test]
fn pink_noise_has_the_snr_and_a_one_over_f_spectrum() {
    let (rec, on, off) = pair("pink_snr_db = 20.0", 0);
    let d = diff(&on[0], &off[0]);
    let e = (rms(&d) / (rms(&off[0]) / 10.0) - 1.0).abs();
    assert!(e < 1e-6, "{e:e}");
    let p = periodogram(&d);
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    let mut k = 4;
    while 2 * k < p.len() {
        let band: f64 = p[k..2 * k].iter().sum::<f64>() / k as f64;
        xs.push(((1.5 * k as f64) * rec.fs_hz / d.len() as f64).log10());
        ys.push(band.log10());
        k *= 2;
    }
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let slope = xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<f64>()
        / xs.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
    assert!((slope + 1.0).abs() < 0.2, "slope {slope}");
}

/// Band-limited noise on [400, 1500] Hz: all its power lies in the band.
#[test]
fn band_noise_stays_in_its_band() {
    let (rec, on, off) = pair("band_snr_db = 20.0\nband_hz = [400.0, 1500.0]", 0);
    let d = diff(&on[1], &off[1]);
    assert!((rms(&d) / (rms(&off[1]) / 10.0) - 1.0).abs() < 1e-6);
    let p = periodogram(&d);
    let df = rec.fs_hz / d.len() as f64;
    let (mut inside, mut outside) = (0.0, 0.0);
    for (k, v) in p.iter().enumerate() {
        if (400.0..=1500.0).contains(&(k as f64 * df)) {
            inside += v;
        } else {
            outside += v;
        }
    }
    assert!(outside < 1e-12 * inside, "{outside:e} / {inside:e}");
}

/// Speed wander ±0.5 % at 1 Hz with a keyphasor: the 1X phase of the vibration measured from
/// each keyphasor pulse stays put (the pulses follow the wandering shaft angle), while against
/// a constant-speed clock it swings by about 2·f_rot·ε/f_w rad; the CSV reader takes the
/// `keyphasor_V` column as the tacho.
#[test]
fn speed_wander_is_tracked_by_the_keyphasor() {
    let (rec, on, _) = pair(
        "speed_wander = 0.005\nspeed_wander_hz = 1.0\nkeyphasor = true",
        0,
    );
    assert_eq!(on.len(), 3, "y, z, keyphasor");
    let kp = &on[2];
    assert!(kp.iter().all(|v| *v == 0.0 || *v == 5.0));
    let fs = rec.fs_hz;
    let pulses: Vec<usize> = (1..kp.len())
        .filter(|&j| kp[j - 1] < 2.5 && kp[j] >= 2.5)
        .collect();
    let f0 = rec.plan.rpm / 60.0;
    let y = &on[0];
    let (mut key_phase, mut clock_phase) = (Vec::new(), Vec::new());
    for w in pulses.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (mut c, mut s, mut c0, mut s0) = (0.0, 0.0, 0.0, 0.0);
        for j in a..b {
            let th = 2.0 * PI * (j - a) as f64 / (b - a) as f64;
            let th0 = 2.0 * PI * f0 * j as f64 / fs;
            c += y[j] * th.cos();
            s += y[j] * th.sin();
            c0 += y[j] * th0.cos();
            s0 += y[j] * th0.sin();
        }
        key_phase.push(s.atan2(c));
        clock_phase.push(s0.atan2(c0));
    }
    let spread = |v: &[f64]| {
        let r = v[0];
        let d: Vec<f64> = v.iter().map(|x| wrap(x - r)).collect();
        d.iter().copied().fold(f64::MIN, f64::max) - d.iter().copied().fold(f64::MAX, f64::min)
    };
    let eps = rec.plan.confounders.as_ref().unwrap().speed_wander[0];
    assert_eq!(eps, 0.005);
    let (ks, cs) = (spread(&key_phase), spread(&clock_phase));
    eprintln!("1X phase spread: keyphasor {ks:.3} rad, clock {cs:.3} rad");
    // One sample of pulse timing is 2π f0/fs ≈ 0.08 rad; the swing is ≈ 0.67 rad.
    assert!(ks < 0.25, "{ks}");
    assert!(cs > 0.4, "{cs}");
    // The stored CSV: the signal reader measures the speed from `keyphasor_V`.
    let dir = tmpdir("kp");
    let s = spec("speed_wander = 0.005\nspeed_wander_hz = 1.0\nkeyphasor = true");
    let mut o = opts(&dir, "", (0, 1), Some(1));
    o.signals = SignalFormat::Csv;
    generate(&s, &o, &|_, _| {}).unwrap();
    let text = std::fs::read_to_string(dir.join("signals/000000.csv")).unwrap();
    assert!(text.starts_with("t_s,y_um,z_um,keyphasor_V\n"));
    let sig = rotordx::signal::read_csv(
        text.as_bytes(),
        "000000.csv",
        &rotordx::signal::ReadOptions::default(),
    )
    .unwrap();
    let sp = sig.speed().unwrap();
    assert_eq!(sp.source, rotordx::signal::SpeedSource::Tacho);
    let rpm = sp.speed_hz * 60.0;
    assert!((rpm / rec.plan.rpm - 1.0).abs() < 0.01, "{rpm}");
}

fn tmpdir(name: &str) -> PathBuf {
    fresh_path("conf", name)
}

fn opts(out: &Path, text: &str, shard: (usize, usize), threads: Option<usize>) -> GenerateOptions {
    gen_opts(out, text, shard, threads, SignalFormat::Csv)
}

fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    dataset_tree(dir)
}

fn shipped(name: &str, signals: usize) -> ValidGenerationSpec {
    let path = format!("{}/datasets/specs/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let s = GenerationSpec::from_toml_str(&text, &path).unwrap();
    GenerationSpec {
        signals,
        ..s.into_inner()
    }
    .validate()
    .unwrap()
}

/// A `[confounders]` table that spells out every default equals no table, byte for byte
/// (spec, records, signals, CSVs, manifest). With `ROTORDX_REFERENCE_BIN` set to a main-branch
/// build, its output for tiny.toml must also match on everything that existed there.
#[test]
fn confounders_off_reproduce_the_bytes() {
    let plain = shipped("tiny.toml", 4);
    let explicit = GenerationSpec::from_toml_str(
        &format!(
            "{}\n[confounders]\nmisalignment_2x = 0.0\ncoupling_node = 1\nbow_um = 0.0\nbow_node = 0\nslow_roll_1x_um = 0.0\nslow_roll_2x_um = 0.0\nglitch_um = 0.0\nglitch_width_deg = 3.0\nspeed_wander = 0.0\nspeed_wander_hz = {{ uniform = [0.2, 1.0] }}\nkeyphasor = false\nband_hz = [500.0, 2000.0]\nline_pickup_um = 0.0\nline_hz = [50.0, 60.0]\nline_harmonics = 3\nquantisation_um = 0.0\n",
            std::fs::read_to_string(format!(
                "{}/datasets/specs/tiny.toml",
                env!("CARGO_MANIFEST_DIR")
            ))
            .unwrap()
        ),
        "explicit",
    )
    .map(|s| {
        GenerationSpec {
            signals: 4,
            ..s.into_inner()
        }
        .validate()
        .unwrap()
    })
    .unwrap();
    assert!(explicit.confounders.is_off());
    let (a, b) = (tmpdir("off-a"), tmpdir("off-b"));
    generate(&plain, &opts(&a, "", (0, 1), Some(1)), &|_, _| {}).unwrap();
    generate(&explicit, &opts(&b, "", (0, 1), Some(1)), &|_, _| {}).unwrap();
    assert_eq!(tree(&a), tree(&b));
    assert!(!std::fs::read_to_string(a.join("spec.toml"))
        .unwrap()
        .contains("confounders"));
    let Ok(bin) = std::env::var("ROTORDX_REFERENCE_BIN") else {
        return;
    };
    let r = tmpdir("off-ref");
    let st = std::process::Command::new(bin)
        .args([
            "generate",
            "--count",
            "4",
            "--signals",
            "csv",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&r)
        .arg(format!(
            "{}/datasets/specs/tiny.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .status()
        .unwrap();
    assert!(st.success());
    for f in ["spec.toml", "params.csv", "features.csv"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(r.join(f)).unwrap(),
            "{f}"
        );
    }
    for id in 0..4 {
        let s = format!("signals/{id:06}.csv");
        assert_eq!(
            std::fs::read(a.join(&s)).unwrap(),
            std::fs::read(r.join(&s)).unwrap()
        );
        // Records: identical apart from the appended `physics` key.
        let new = std::fs::read_to_string(a.join(format!("records/{id:06}.json"))).unwrap();
        let old = std::fs::read_to_string(r.join(format!("records/{id:06}.json"))).unwrap();
        let cut = new.rfind(",\"physics\":").unwrap();
        assert_eq!(format!("{}}}", &new[..cut]), old);
    }
    let (la, lr) = (
        std::fs::read_to_string(a.join("labels.csv")).unwrap(),
        std::fs::read_to_string(r.join("labels.csv")).unwrap(),
    );
    for (x, y) in la.lines().zip(lr.lines()) {
        assert!(x.starts_with(&format!("{y},")), "labels.csv: {x} vs {y}");
    }
}

/// The confounders spec: same bytes with 1 and 2 threads and after 2 shards + merge; every
/// drawn value is in params.csv; the summary and physics columns are in labels.csv.
#[test]
fn confounders_spec_is_deterministic_shardable_and_labelled() {
    let spec = shipped("confounders.toml", 4);
    let (a, b) = (tmpdir("cs-a"), tmpdir("cs-b"));
    generate(&spec, &opts(&a, "", (0, 1), Some(1)), &|_, _| {}).unwrap();
    generate(&spec, &opts(&b, "", (0, 1), Some(2)), &|_, _| {}).unwrap();
    assert_eq!(tree(&a), tree(&b), "thread count changed the bytes");
    let shards: Vec<PathBuf> = (0..2).map(|i| tmpdir(&format!("cs-sh{i}"))).collect();
    for (i, d) in shards.iter().enumerate() {
        generate(&spec, &opts(d, "", (i, 2), Some(1)), &|_, _| {}).unwrap();
    }
    let m = tmpdir("cs-merged");
    merge(&m, &shards).unwrap();
    assert_eq!(
        tree(&a),
        tree(&m),
        "shards + merge differ from a single run"
    );
    let params = std::fs::read_to_string(a.join("params.csv")).unwrap();
    let header: Vec<&str> = params.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rec: SignalRecord =
        serde_json::from_str(&std::fs::read_to_string(a.join("records/000003.json")).unwrap())
            .unwrap();
    let c = rec.plan.confounders.unwrap();
    let row: Vec<&str> = params.lines().nth(4).unwrap().split(',').collect();
    assert_eq!(
        row[col("misalignment_2x")].parse::<f64>().unwrap(),
        c.misalignment_2x
    );
    assert_eq!(row[col("bow_um")].parse::<f64>().unwrap(), c.bow_m * 1e6);
    assert_eq!(
        row[col("speed_wander")].parse::<f64>().unwrap(),
        c.speed_wander[0]
    );
    assert!(c.misalignment_2x <= 0.5 && c.speed_wander[0] <= 0.005);
    let labels = std::fs::read_to_string(a.join("labels.csv")).unwrap();
    let lh: Vec<&str> = labels.lines().next().unwrap().split(',').collect();
    for n in [
        "soft_fraction",
        "kb_eq_ratio",
        "misalignment_2x",
        "probe_runout_um",
    ] {
        assert!(lh.contains(&n), "{n}");
    }
}

/// In tiny.toml half the tight machines have k_b1 = k_b exactly: their link is linear, so the
/// label k_eq/k_b is 1 (1 %); fractions are fractions and stiffness_loss = 1 − k_eq/k_b.
#[test]
fn physics_labels_in_labels_csv_follow_the_link_law() {
    let spec = shipped("tiny.toml", 12);
    let a = tmpdir("phys");
    let mut o = opts(&a, "", (0, 1), None);
    o.signals = SignalFormat::None;
    generate(&spec, &o, &|_, _| {}).unwrap();
    let labels = std::fs::read_to_string(a.join("labels.csv")).unwrap();
    let header: Vec<&str> = labels.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let mut linear = 0;
    for line in labels.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let v = |n: &str| f[col(n)].parse::<f64>().unwrap();
        let (soft, contact) = (v("soft_fraction"), v("contact_fraction"));
        assert!((0.0..=1.0).contains(&soft) && (0.0..=1.0).contains(&contact));
        assert!(soft + contact <= 1.0 + 1e-12);
        assert!((v("stiffness_loss") - (1.0 - v("kb_eq_ratio"))).abs() < 1e-12);
        assert!((v("kb_eq_n_m") / v("kb_n_m") - v("kb_eq_ratio")).abs() < 1e-9);
        if v("kb1_ratio") == 1.0 {
            linear += 1;
            assert!((v("kb_eq_ratio") - 1.0).abs() < 0.01, "{line}");
        }
        // A link softer than k_b somewhere never looks stiffer than k_b.
        assert!(v("kb_eq_ratio") <= 1.0 + 1e-6, "{line}");
    }
    assert!(linear > 0, "tiny.toml should hold k_b1 = k_b machines");
}

/// Bad confounder values are refused with the key.
#[test]
fn bad_confounders_are_rejected_with_the_key() {
    let bad = |c: &str| {
        GenerationSpec::from_toml_str(&format!("{BASE}\n[confounders]\n{c}\n"), "t.toml")
            .unwrap_err()
            .to_string()
    };
    assert!(bad("band_snr_db = 20.0\nband_hz = [2000.0, 100.0]").contains("confounders.band_hz"));
    // Off options are not checked against fs: a default band above fs/2 is fine.
    assert!(GenerationSpec::from_toml_str(
        &BASE
            .replace("fs_hz = 5120.0", "fs_hz = 1000.0")
            .replace("rpm = 4000.0", "rpm = 200.0")
            .replace("steps_per_rev = 256", "steps_per_rev = 1024"),
        "t"
    )
    .is_ok());
    assert!(bad("misalignment_2x = -1.0").contains("confounders.misalignment_2x"));
    assert!(bad("speed_wander = 0.5").contains("confounders.speed_wander"));
    assert!(bad("line_pickup_um = 0.1\nline_hz = [5000.0]").contains("confounders.line_hz"));
    assert!(bad("coupling_node = 0").contains("confounders.coupling_node"));
    assert!(bad("wobble = 1.0").contains("wobble"));
}

/// Static limit of the bow: at 150 rev/min (dynamic amplification ≈ (Ω/ω₁)² ≈ 0.3 % of the first
/// critical near 3000 rev/min) with no unbalance,
/// the bow force k_s·b at the probe node (6) deflects it by b, so the 1X amplitude of the
/// noise-free response there is b vertically and F_b·(K⁻¹)_zz horizontally (1 %) (a machine
/// with k_b1 = k_b).
#[test]
fn bow_at_slow_roll_deflects_its_node_by_the_bow() {
    let text = BASE
        .replace("rpm = 4000.0", "rpm = 150.0")
        .replace("unbalance_scale = 1.0", "unbalance_scale = 0.0")
        .replace("steps_per_rev = 256", "steps_per_rev = 4096")
        .replace("fs_hz = 5120.0", "fs_hz = 1000.0")
        .replace("record_s = 1.0", "record_s = 6.0");
    let s = GenerationSpec::from_toml_str(
        &format!("{text}\n[confounders]\nbow_um = 5.0\nbow_node = 6\n"),
        "bow",
    )
    .unwrap();
    let base = families(&s, Path::new(".")).unwrap();
    let mut ex = dataset_extractor().unwrap();
    // A machine with k_b1 = k_b: k_s is defined on the tight (linear) system.
    let id = (0..40)
        .find(|&i| plan(&s, &base, i).unwrap().kb1_ratio == 1.0)
        .unwrap();
    let (rec, ch) = generate_one(&s, &base, id, &mut ex).unwrap();
    let c = rec.plan.confounders.as_ref().unwrap();
    assert!(c.forces_n[1] > 0.0 && c.forces_n[0] == 0.0);
    // z follows the support anisotropy: F_b·(K⁻¹)_zz from a dense inverse of the tight K.
    let model = plan_rotor(&base[0].rotor, &rec.plan)
        .unwrap()
        .validate()
        .unwrap();
    let sys = rotordx::fe::assemble(&model, rotordx::fe::LinkStiffness::Tight);
    let kinv = sys.k.clone().try_inverse().unwrap();
    let (y6, z6) = sys.shaft_yz[5];
    let want = [5e-6, c.forces_n[1] * kinv[(z6, z6)]];
    assert!((c.forces_n[1] * kinv[(y6, y6)] / 5e-6 - 1.0).abs() < 1e-9);
    for (k, x) in ch.iter().enumerate() {
        let a = fit(x, rec.fs_hz, &[150.0 / 60.0])[0].0;
        let e = (a / want[k] - 1.0).abs();
        eprintln!(
            "bow probe {k}: 1X {a:e} m vs static {:e}, error {e:.2e}",
            want[k]
        );
        assert!(e < 0.01, "probe {k}: {a:e}");
    }
}
