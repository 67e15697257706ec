//! `ReadOptions::fs_hz`, the streaming reader and the windowed trend. References: the same
//! data with an explicit time column read in memory (`read_csv`); the in-memory windowed
//! path (`trend_of_signal`, the old CLI loop moved into the library); windows written as
//! their own files; synthetic signals whose content changes at a known time.

use crate::common::{bin, tmp_file, Rng};
use rotordx::dataset::Severity;
use rotordx::diagnose::{default_model, default_ranges, DiagnoseParams, Diagnoser};
use rotordx::signal::{read_csv, CsvProblem, CsvStream, ReadOptions, Signal, SpeedSource};
use rotordx::trend::{trend_of_signal, trend_stream, TrendError, TrendParams};
use std::f64::consts::TAU;
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    tmp_file("trend", name)
}

/// A 2-channel record in µm at `fs`, 4000 rev/min: 1X (+ small 2X) with noise, and from
/// row `change` on the X/3 family of a P-3 loose pedestal and truncated troughs. Rows are
/// `(t, y, z)`, `t = k/fs` (printed with 10 decimals).
fn rows(n: usize, fs: f64, change: usize, seed: u64) -> Vec<(f64, f64, f64)> {
    let f = 4000.0 / 60.0;
    let mut rng = Rng::from_seed(seed);
    (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            let th = TAU * f * t;
            let mut y = 10.0 * th.cos() + 0.3 * (2.0 * th).cos();
            let mut z = 8.0 * th.sin();
            if k >= change {
                y += 6.0 * (th / 3.0).cos() + 2.0 * (2.0 * th / 3.0).sin() + 1.0 * (3.0 * th).cos();
                y = y.max(-9.0);
                z += 1.5 * (th / 3.0).sin();
            }
            y += 0.2 * rng.normal();
            z += 0.2 * rng.normal();
            (t, y, z)
        })
        .collect()
}

/// CSV text of `rows`: `style` 0 = `,`, 1 = `;` with decimal commas, 2 = tab, with or
/// without the time column; `extra` lines (comments) go before the header.
fn csv(rows: &[(f64, f64, f64)], style: u8, time: bool, extra: &str) -> String {
    let d = match style {
        1 => ";",
        2 => "\t",
        _ => ",",
    };
    let num = |v: f64, digits: usize| {
        let s = format!("{v:.digits$}");
        if style == 1 {
            s.replace('.', ",")
        } else {
            s
        }
    };
    let mut s = String::from(extra);
    if time {
        s.push_str(&format!("t_s{d}y_um{d}z_um\n"));
    } else {
        s.push_str(&format!("y_um{d}z_um\n"));
    }
    for &(t, y, z) in rows {
        if time {
            s.push_str(&num(t, 10));
            s.push_str(d);
        }
        s.push_str(&format!("{}{d}{}\n", num(y, 6), num(z, 6)));
    }
    s
}

/// Signal equality, bit for bit, reported briefly.
fn same(a: &Signal, b: &Signal, what: &str) {
    assert_eq!(
        a.fs_hz().to_bits(),
        b.fs_hz().to_bits(),
        "{what}: fs {} vs {}",
        a.fs_hz(),
        b.fs_hz()
    );
    assert_eq!(
        a.t0_s().to_bits(),
        b.t0_s().to_bits(),
        "{what}: t0 {} vs {}",
        a.t0_s(),
        b.t0_s()
    );
    assert_eq!(a.speed(), b.speed(), "{what}: speed");
    assert_eq!(a.channels().len(), b.channels().len(), "{what}: channels");
    for (x, y) in a.channels().iter().zip(b.channels()) {
        assert_eq!((&x.name, x.unit), (&y.name, y.unit), "{what}");
        assert_eq!(x.samples_m.len(), y.samples_m.len(), "{what}: length");
        let k = x
            .samples_m
            .iter()
            .zip(&y.samples_m)
            .position(|(p, q)| p.to_bits() != q.to_bits());
        assert!(
            k.is_none(),
            "{what}: channel {} differs at sample {k:?}",
            x.name
        );
    }
}

#[test]
fn fs_option_equals_an_explicit_time_column_for_every_delimiter() {
    // fs = 1024 Hz: k/fs is exact in binary and in 7 decimals, so the reader's dt from the
    // time column is exactly 1/fs and both readings must be the same signal.
    let fs = 1024.0;
    let data = rows(3000, fs, 1500, 1);
    for style in [0u8, 1, 2] {
        let with_t = read_csv(
            csv(&data, style, true, "# a comment\n").as_bytes(),
            "t.csv",
            &ReadOptions::default(),
        )
        .unwrap();
        let opts = ReadOptions {
            fs_hz: Some(fs),
            ..ReadOptions::default()
        };
        let no_t = csv(&data, style, false, "# a comment\n\n");
        let synth = read_csv(no_t.as_bytes(), "f.csv", &opts).unwrap();
        same(&synth, &with_t, &format!("style {style}"));
        // BOM and CRLF as on the normal path.
        let crlf = format!("\u{feff}{}", no_t.replace('\n', "\r\n"));
        same(
            &read_csv(crlf.as_bytes(), "f.csv", &opts).unwrap(),
            &with_t,
            &format!("style {style} CRLF"),
        );
    }
    // A rate that is not a power of two: t_k = k/fs exactly, fs kept as given.
    let opts = ReadOptions {
        fs_hz: Some(5120.0),
        ..ReadOptions::default()
    };
    let s = read_csv(b"y_um\n1\n2\n3\n", "f.csv", &opts).unwrap();
    assert_eq!(s.fs_hz(), 5120.0);
    assert_eq!(s.t0_s(), 0.0);
    assert_eq!(s.channels()[0].samples_m, vec![1e-6, 2e-6, 3e-6]);
}

#[test]
fn fs_option_refuses_bad_rates_and_files_with_a_time_column() {
    for fs in [0.0, -5.0, f64::NAN, f64::INFINITY] {
        let opts = ReadOptions {
            fs_hz: Some(fs),
            ..ReadOptions::default()
        };
        let e = read_csv(b"y_um\n1\n2\n", "f.csv", &opts).unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("f.csv") && m.contains("the sampling rate must be > 0 Hz"),
            "{m}"
        );
        assert_eq!(
            rotordx::Error::from(e).param_error().map(|p| p.param),
            Some("fs_hz"),
            "the parameter is named by its field: {m}"
        );
    }
    let opts = ReadOptions {
        fs_hz: Some(100.0),
        ..ReadOptions::default()
    };
    for text in ["# c\nt_s,y_um\n0,1\n0.01,2\n", "y_um;time_s\n1;0\n2;0,01\n"] {
        let e = read_csv(text.as_bytes(), "f.csv", &opts).unwrap_err();
        assert!(e.to_string().contains("already has a time column"), "{e}");
        let at = e.location().unwrap();
        assert_eq!(at.line, if text.starts_with('#') { 2 } else { 1 }, "{e}");
    }
    // The CLI passes --fs through and exits 2 with the same message.
    let f = tmp("fs_time.csv");
    std::fs::write(&f, "t_s,y_um\n0,1\n0.01,2\n").unwrap();
    let out = bin()
        .args(["features", f.to_str().unwrap(), "--fs", "100"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--fs given but the file already has a time column"),
        "{err}"
    );
    // The CLI names its option where the library names the parameter in words.
    let out = bin()
        .args(["features", f.to_str().unwrap(), "--fs", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--fs must be > 0 Hz, got 0"), "{err}");
    let f = tmp("fs_angle.csv");
    std::fs::write(&f, "angle,y_um\n0,1\n1,2\n").unwrap();
    let out = bin()
        .args(["features", f.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("give the sampling rate (`--fs <Hz>`) for a file without a time column"),
        "{err}"
    );
}

/// All windows of a stream of `path`.
fn stream_windows(path: &std::path::Path, opts: &ReadOptions, n: usize) -> Vec<Signal> {
    let mut s = CsvStream::open(path, opts).unwrap();
    let mut out = Vec::new();
    while let Some(w) = s.next_window(n).unwrap() {
        out.push(w);
    }
    assert!(s.next_window(n).unwrap().is_none());
    out
}

/// The in-memory windows: `read_csv` then cut (the old CLI loop).
fn memory_windows(sig: &Signal, n: usize) -> Vec<Signal> {
    (0..=sig.len() - n)
        .step_by(n)
        .map(|start| {
            let ch = sig
                .channels()
                .iter()
                .map(|c| {
                    rotordx::signal::Channel::from_metres(
                        c.name.clone(),
                        c.unit,
                        c.samples_m[start..start + n].to_vec(),
                    )
                })
                .collect();
            let w = Signal::new(sig.fs_hz(), sig.t0_s() + start as f64 / sig.fs_hz(), ch).unwrap();
            match sig.speed() {
                Some(sp) => w.with_speed(*sp).unwrap(),
                None => w,
            }
        })
        .collect()
}

#[test]
fn streamed_windows_equal_the_in_memory_cut_bit_for_bit() {
    // 3 kHz: dt from (t_last − t0)/(N − 1) of the printed stamps is not 1/fs exactly, so
    // equality also checks that the stream derives the same rate as the in-memory reader.
    let data = rows(10_007, 3000.0, 5000, 2);
    let cases: Vec<(String, ReadOptions)> = vec![
        (
            csv(&data, 0, true, "# speed_hz = 66.66666666666667\n"),
            ReadOptions::default(),
        ),
        (
            format!(
                "\u{feff}{}",
                csv(&data, 1, true, "# logger\n").replace('\n', "\r\n")
            ),
            ReadOptions::default(),
        ),
        (csv(&data, 2, true, ""), ReadOptions::default()),
        (
            csv(&data, 0, false, ""),
            ReadOptions {
                fs_hz: Some(25_600.0),
                ..ReadOptions::default()
            },
        ),
    ];
    for (i, (text, opts)) in cases.iter().enumerate() {
        // Blank lines and comments among the data are skipped by both readers.
        let text = text.replacen("\n", "\n\n# mid-file comment\n", 1);
        let path = tmp(&format!("eq{i}.csv"));
        std::fs::write(&path, &text).unwrap();
        let mem = read_csv(text.as_bytes(), &path.display().to_string(), opts).unwrap();
        for n in [64, 1000, 2048, 10_007] {
            let a = stream_windows(&path, opts, n);
            let b = memory_windows(&mem, n);
            assert_eq!(a.len(), 10_007 / n, "case {i} n {n}");
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                same(x, y, &format!("case {i} n {n} window {k}"));
            }
        }
        let s = CsvStream::open(&path, opts).unwrap();
        assert_eq!(s.rows(), 10_007);
        assert_eq!(s.fs_hz().to_bits(), mem.fs_hz().to_bits(), "case {i}");
    }
}

#[test]
fn streamed_trend_equals_the_in_memory_trend_and_finds_the_change() {
    let fs = 5120.0;
    let n_rows = 5120 * 8 + 777;
    let change = 5120 * 4 + 100;
    let data = rows(n_rows, fs, change, 3);
    let text = csv(&data, 0, true, "");
    let path = tmp("trend.csv");
    std::fs::write(&path, &text).unwrap();
    let diagnoser = Diagnoser::new(default_model().unwrap(), default_ranges().unwrap()).unwrap();
    let origin = path.display().to_string();
    for rpm in [None, Some(4000.0)] {
        let params = TrendParams {
            window_s: 1.0,
            diagnose: DiagnoseParams {
                rpm,
                ..DiagnoseParams::default()
            },
        };
        let mem = read_csv(text.as_bytes(), &origin, &ReadOptions::default()).unwrap();
        let want = trend_of_signal(&mem, &origin, &diagnoser, &params).unwrap();
        let mut calls = Vec::new();
        let stream = CsvStream::open(&path, &ReadOptions::default()).unwrap();
        let got = trend_stream(stream, &diagnoser, &params, &mut |p| calls.push(*p)).unwrap();
        assert_eq!(got, want, "rpm {rpm:?}");
        // Same windows, same numbers, bit for bit (PartialEq on f64 would let −0 = 0 pass).
        assert_eq!(
            serde_json::to_string(&got).unwrap(),
            serde_json::to_string(&want).unwrap()
        );
        assert_eq!(got.windows.len(), 8);
        assert_eq!(got.rows_unused, 777);
        assert_eq!(calls.len(), 8);
        assert_eq!(calls.last().unwrap().windows_done, 8);
        assert_eq!(calls.last().unwrap().rows_read, 8 * 5120);
        // Linear first half, P-3 lines from t ≈ 4.02 s: windows 0–3 tight, 5–7 loose
        // with line evidence; the 1X stays 10 µm throughout.
        for w in &got.windows {
            let loose = w.index >= 5;
            if w.index < 4 {
                assert_eq!(w.severity, Severity::Tight, "{w:?}");
                assert!(!w.robust_evidence, "{w:?}");
            }
            if loose {
                assert!(w.robust_evidence && w.loose_probability > 0.5, "{w:?}");
            }
            // The 1X: 10 µm while linear, less once the troughs are truncated.
            let a = w.amp_1x_um.unwrap();
            if w.index < 4 {
                assert!((a - 10.0).abs() < 0.2, "{a}");
            } else if loose {
                assert!(a > 8.0 && a < 9.8, "{a}");
            }
            let want_src = if rpm.is_some() { "given" } else { "estimated" };
            assert_eq!(
                matches!(w.rpm_source, SpeedSource::Given),
                want_src == "given"
            );
            assert!((w.rpm - 4000.0).abs() < 4.0, "{}", w.rpm);
        }
        let f = got.summary.first_flagged.unwrap();
        assert!(f == 4 || f == 5, "{f}");
        assert!(got.summary.worst.unwrap() >= 4);
        let shares: f64 = got.summary.class_share.values().sum();
        assert!((shares - 1.0).abs() < 1e-12);
        assert_eq!(got.summary.class_share[&Severity::Tight], 0.5);
    }
}

#[test]
fn a_tacho_column_gives_each_streamed_window_the_speed_of_its_own_pulses() {
    // fs = 4096 Hz with exact stamps: a window written as its own file has exactly the
    // stream's rate, so the reference is `read_csv` of that file.
    let fs = 4096.0;
    let n_rows = 4096 * 3;
    let mut text = String::from("t_s,y_um,tacho_V\n");
    let mut lines = Vec::new();
    for k in 0..n_rows {
        let t = k as f64 / fs;
        // The speed drifts from 60 to 66 Hz: each window has its own mean speed.
        let phase = TAU * (60.0 * t + 1.0 * t * t);
        let pulse = if phase.rem_euclid(TAU) < 0.3 {
            5.0
        } else {
            0.0
        };
        lines.push(format!("{t},{:.6},{pulse}\n", 10.0 * phase.cos()));
    }
    text.extend(lines.iter().cloned());
    let path = tmp("tacho.csv");
    std::fs::write(&path, &text).unwrap();
    let got = stream_windows(&path, &ReadOptions::default(), 4096);
    assert_eq!(got.len(), 3);
    let mut speeds = Vec::new();
    for (i, w) in got.iter().enumerate() {
        let own = format!(
            "t_s,y_um,tacho_V\n{}",
            lines[i * 4096..(i + 1) * 4096].concat()
        );
        let want = read_csv(own.as_bytes(), "w.csv", &ReadOptions::default()).unwrap();
        same(w, &want, &format!("window {i}"));
        assert_eq!(w.speed().unwrap().source, SpeedSource::Tacho);
        speeds.push(w.speed().unwrap().speed_hz);
    }
    assert!(speeds[0] < speeds[1] && speeds[1] < speeds[2], "{speeds:?}");
    // Windows too short for two pulses: an error naming the window.
    let mut s = CsvStream::open(&path, &ReadOptions::default()).unwrap();
    let e = s.next_window(64).unwrap_err();
    assert!(
        matches!(e.csv_problem(), Some(CsvProblem::WindowTachoPulses { .. })),
        "{e}"
    );
}

#[test]
fn stream_errors_name_the_file_line_and_column() {
    let data = rows(500, 1000.0, 500, 4);
    let good = csv(&data, 0, true, "# c\n");
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    let cases: Vec<(usize, String, u64, usize, &str)> = vec![
        // (line index to replace, new content, line, column, message part)
        (300, "0.298,1.0,abc".into(), 301, 3, "not a number"),
        (301, "0.299,1.0".into(), 302, 3, "expected 3 cells"),
        (400, "0.3970000,1,1".into(), 401, 1, "duplicate timestamp"),
        (200, "0.1985000,1,1".into(), 201, 1, "non-uniform"),
    ];
    for (i, (idx, content, line, col, msg)) in cases.into_iter().enumerate() {
        let saved = lines[idx].clone();
        lines[idx] = content;
        let text = lines.join("\n") + "\n";
        lines[idx] = saved;
        let path = tmp(&format!("bad{i}.csv"));
        std::fs::write(&path, &text).unwrap();
        let mut s = CsvStream::open(&path, &ReadOptions::default()).unwrap();
        let e = loop {
            match s.next_window(100) {
                Ok(Some(_)) => continue,
                Ok(None) => panic!("case {i}: no error"),
                Err(e) => break e,
            }
        };
        let at = e.location().unwrap();
        assert_eq!((at.line, at.column), (line, col), "case {i}: {e}");
        assert!(at.file.ends_with(&format!("bad{i}.csv")));
        assert!(e.to_string().contains(msg), "case {i}: {e}");
        // The in-memory reader refuses the same file at the same place.
        let m = read_csv(text.as_bytes(), "m", &ReadOptions::default()).unwrap_err();
        assert_eq!(m.location().unwrap().line, line, "case {i}: {m}");
    }
    // A bad row right after a comment line: both readers name the row's line, not the
    // comment's (the parser's record position points at the skipped comment).
    let text = "# head\nt_s,y_um\n0,1\n# mid\n# mid 2\n0.001,x\n0.002,1\n";
    let path = tmp("comment_row.csv");
    std::fs::write(&path, text).unwrap();
    let e = CsvStream::open(&path, &ReadOptions::default())
        .unwrap()
        .next_window(2)
        .unwrap_err();
    assert_eq!(
        (e.location().unwrap().line, e.location().unwrap().column),
        (6, 2),
        "{e}"
    );
    let m = read_csv(text.as_bytes(), "m", &ReadOptions::default()).unwrap_err();
    assert_eq!(
        (m.location().unwrap().line, m.location().unwrap().column),
        (6, 2),
        "{m}"
    );
    // Limits and header problems at open.
    let path = tmp("few.csv");
    std::fs::write(&path, "t_s,y_um\n0,1\n").unwrap();
    let e = CsvStream::open(&path, &ReadOptions::default()).unwrap_err();
    assert_eq!(e.csv_problem(), Some(&CsvProblem::TooFewRows));
    std::fs::write(&path, "t_s,y_um\n0,1\n1,2\n2,3\n").unwrap();
    let small = ReadOptions {
        max_rows: 2,
        ..ReadOptions::default()
    };
    let e = CsvStream::open(&path, &small).unwrap_err();
    assert_eq!(e.location().unwrap().line, 4, "{e}");
    let e = CsvStream::open(&tmp("missing.csv"), &ReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("missing.csv"), "{e}");
}

#[test]
fn trend_parameters_are_checked() {
    let path = tmp("params.csv");
    std::fs::write(&path, csv(&rows(2000, 1000.0, 2000, 5), 0, true, "")).unwrap();
    let diagnoser = Diagnoser::new(default_model().unwrap(), default_ranges().unwrap()).unwrap();
    for w in [0.0, -1.0, f64::NAN, 0.01, 3.0] {
        let s = CsvStream::open(&path, &ReadOptions::default()).unwrap();
        let params = TrendParams {
            window_s: w,
            diagnose: DiagnoseParams::default(),
        };
        let e = trend_stream(s, &diagnoser, &params, &mut |_| {}).unwrap_err();
        assert!(
            matches!(e, TrendError::Params(_)) && e.is_input(),
            "{w}: {e}"
        );
    }
}

#[test]
fn cli_windows_streams_a_trend_with_progress_json_and_figure() {
    let path = tmp("cli.csv");
    std::fs::write(
        &path,
        csv(&rows(5120 * 4, 5120.0, 5120 * 2, 6), 1, true, ""),
    )
    .unwrap();
    let svg = tmp("cli_trend.svg");
    let _ = std::fs::remove_file(&svg);
    let out = bin()
        .args([
            "diagnose",
            path.to_str().unwrap(),
            "--windows",
            "1",
            "--json",
            "--plot",
        ])
        .arg(&svg)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("4/4 windows") && err.contains("rows/s"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["windows"].as_array().unwrap().len(), 4);
    assert_eq!(v["summary"]["class_share"].as_object().unwrap().len(), 4);
    assert!(v["windows"][0]["amp_1x_um"].as_f64().unwrap() > 9.0);
    let fig = std::fs::read_to_string(&svg).unwrap();
    assert!(fig.contains("<svg") && fig.contains("P(loose)"));
    // Text table.
    let out = bin()
        .args(["diagnose", path.to_str().unwrap(), "--windows", "1"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("speed (rev/min)") && text.contains("1X (µm)"),
        "{text}"
    );
    // Bad window length: exit 2 naming the option.
    let out = bin()
        .args(["diagnose", path.to_str().unwrap(), "--windows", "100"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--windows"));
}
