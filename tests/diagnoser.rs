//! What a Rust caller of the library gets without the CLI (issue 30, item 1): the unit rule
//! of an unlabelled file, the vertical-channel guard, `Channel::new` in the unit it is
//! given, and `trend` through the [`Diagnoser`]. References: the labelled `_um` example
//! file and the unit definitions.

use crate::common::{bin, example, tmp_file};
use rotordx::diagnose::{Context, DiagnoseError, DiagnoseParams, Diagnoser};
use rotordx::signal::{
    read_csv, read_csv_any_unit, Channel, CsvStream, LengthUnit, ReadOptions, Signal, SignalError,
};
use rotordx::trend::{trend_of_signal, TrendError, TrendParams};

/// The example `severe.csv` (`t_s,n6y_um,n6z_um`) rewritten with its displacement columns in
/// `factor` × µm and no unit suffix.
fn unlabelled(factor: f64) -> String {
    let text = std::fs::read_to_string(example("severe.csv")).unwrap();
    let mut out = String::from("time,y,z\n");
    for l in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("t_s"))
    {
        let v: Vec<f64> = l.split(',').map(|c| c.parse().unwrap()).collect();
        out += &format!("{},{:.9e},{:.9e}\n", v[0], v[1] * factor, v[2] * factor);
    }
    out
}

/// An unlabelled file in mm is read in mm by the library (the unit returned), in memory and
/// streamed, and gives the labelled file's samples.
#[test]
fn the_library_reads_an_unlabelled_file_in_the_unit_its_magnitude_gives() {
    let labelled = std::fs::read(example("severe.csv")).unwrap();
    let want = read_csv(&labelled, "severe.csv", &ReadOptions::default()).unwrap();
    let text = unlabelled(1e-3);
    let opts = ReadOptions::default();
    assert!(read_csv(text.as_bytes(), "mm.csv", &opts).is_err());
    let (got, unit) = read_csv_any_unit(text.as_bytes(), "mm.csv", &opts).unwrap();
    assert_eq!(unit, Some(LengthUnit::Mm));
    let (a, b) = (&want.channels()[0], &got.channels()[0]);
    for (x, y) in a.samples_m.iter().zip(&b.samples_m) {
        assert!((x - y).abs() <= 1e-8 * a.peak_to_peak_m(), "{x} vs {y}");
    }
    // A labelled file: no unit chosen.
    let (_, unit) = read_csv_any_unit(&labelled, "severe.csv", &opts).unwrap();
    assert_eq!(unit, None);
    // Streamed: the same unit from the first rows.
    let path = tmp_file("diagnoser", "mm.csv");
    std::fs::write(&path, &text).unwrap();
    let (_, unit) = CsvStream::open_any_unit(&path, &opts).unwrap();
    assert_eq!(unit, Some(LengthUnit::Mm));
}

/// `Channel::new` takes samples in the unit it is given: the same record built in mm and in
/// µm has the same samples in metres, the same p-p and the same vibration zone.
#[test]
fn channel_new_converts_from_its_unit() {
    let c = Channel::new("y", LengthUnit::Mm, vec![0.01, -0.01]);
    assert_eq!(c.samples_m, vec![1e-5, -1e-5]);
    assert_eq!(c.unit, LengthUnit::Mm);
    assert_eq!(
        Channel::from_metres("y", LengthUnit::Mm, vec![1e-5]).samples_m,
        vec![1e-5]
    );
    let fs = 5120.0;
    let wave = |amp: f64| -> Vec<f64> {
        (0..4 * 5120)
            .map(|k| amp * (std::f64::consts::TAU * 50.0 * k as f64 / fs).cos())
            .collect()
    };
    let d = Diagnoser::embedded().unwrap();
    let context = Context::new(DiagnoseParams {
        rpm: Some(3000.0),
        ..Default::default()
    })
    .unwrap();
    let in_um = Signal::new(fs, 0.0, vec![Channel::new("y", LengthUnit::Um, wave(60.0))]).unwrap();
    let in_mm = Signal::new(fs, 0.0, vec![Channel::new("y", LengthUnit::Mm, wave(0.06))]).unwrap();
    let (a, b) = (
        d.diagnose(&in_um, &context).unwrap(),
        d.diagnose(&in_mm, &context).unwrap(),
    );
    assert!((a.pp_um - 120.0).abs() < 0.5, "{}", a.pp_um);
    assert!((a.pp_um - b.pp_um).abs() < 1e-9 * a.pp_um);
    assert_eq!(a.zone.zone, b.zone.zone);
}

/// Without a named vertical channel, a record whose default vertical channel is horizontal
/// is refused by the library (input error), and by the CLI with the `--y` hint.
#[test]
fn the_diagnoser_refuses_a_horizontal_channel_as_vertical() {
    let fs = 5120.0;
    let z: Vec<f64> = (0..4 * 5120)
        .map(|k| 10.0 * (std::f64::consts::TAU * 50.0 * k as f64 / fs).cos())
        .collect();
    let only_z = Signal::new(fs, 0.0, vec![Channel::new("n6z", LengthUnit::Um, z)]).unwrap();
    let d = Diagnoser::embedded().unwrap();
    let rpm = DiagnoseParams {
        rpm: Some(3000.0),
        ..Default::default()
    };
    let e = d
        .diagnose(&only_z, &Context::new(rpm.clone()).unwrap())
        .unwrap_err();
    assert!(
        matches!(e, DiagnoseError::Signal(SignalError::NoVertical { .. })) && e.is_input(),
        "{e}"
    );
    assert!(e.to_string().contains("`n6z` is horizontal"), "{e}");
    assert!(!e.to_string().contains("--y"), "{e}");
    // Named, the channel is taken as given.
    let named = Context::new(DiagnoseParams {
        y: Some("n6z".into()),
        ..rpm.clone()
    })
    .unwrap();
    assert!(d.diagnose(&only_z, &named).is_ok());
    // trend goes through the Diagnoser: the same guard.
    let params = TrendParams {
        window_s: 1.0,
        diagnose: rpm,
    };
    let e = trend_of_signal(&only_z, "z.csv", &d, &params).unwrap_err();
    assert!(
        matches!(&e, TrendError::Window { error, .. } if matches!(**error, DiagnoseError::Signal(SignalError::NoVertical { .. }))),
        "{e}"
    );
    // The CLI: exit 2, the file, the columns and the hint.
    let path = tmp_file("diagnoser", "only_z.csv");
    let mut text = String::from("t_s,n6z_um\n");
    for (k, v) in only_z.channels()[0].samples_m.iter().enumerate() {
        text += &format!("{},{}\n", k as f64 / fs, v * 1e6);
    }
    std::fs::write(&path, text).unwrap();
    let out = bin()
        .arg("diagnose")
        .arg(&path)
        .args(["--rpm", "3000"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no vertical displacement column (found n6z_um; `n6z` is horizontal)")
            && err.contains("--y <name>"),
        "{err}"
    );
}

/// A one-record model given as the baseline model is refused: the library says what to
/// train in words, the CLI names its command (issue 30 item 6).
#[test]
fn a_one_record_model_is_no_baseline_model_and_the_cli_names_train_pairs() {
    let one = rotordx::diagnose::default_model().unwrap();
    let e = rotordx::diagnose::check_pair_model(&one)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not a baseline model")
            && e.contains(rotordx::diagnose::PAIR_MODEL_HINT)
            && !e.contains("--"),
        "{e}"
    );
    let model = crate::common::repo("models/classifiers/default.rdxm");
    let out = bin()
        .arg("diagnose")
        .arg(example("tight.csv"))
        .arg("--baseline")
        .arg(example("tight.csv"))
        .arg("--baseline-model")
        .arg(&model)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not a baseline model")
            && err.contains("(train one with `rotordx train --pairs`)"),
        "{err}"
    );
}
