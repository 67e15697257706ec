//! The renderings of a [`DiagnosisReport`]: plain text, the waveform/spectrum figure and the
//! self-contained HTML page.

use super::*;

/// A value as the evidence shows it: whole above 100 or when whole, else 2 decimals.
pub(super) fn fmt_value(v: f64) -> String {
    if v.abs() >= 100.0 || v == v.round() {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

impl DiagnosisReport {
    /// Plain text (µm, rev/min).
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "severity: {}", self.severity.name().to_uppercase());
        let probs: Vec<String> = self
            .probabilities
            .iter()
            .map(|(c, p)| format!("{c} {:.0} %", p * 100.0))
            .collect();
        let _ = writeln!(s, "probabilities: {}", probs.join(", "));
        let _ = writeln!(
            s,
            "loose: {:.0} %; action: {}",
            self.loose_probability * 100.0,
            self.action
        );
        let nl = &self.nonlinearity;
        let _ = writeln!(
            s,
            "nonlinearity test (training-free): {} — non-1X lines {:.3} of 1X (harmonics {:.3}, sub-harmonics {:.3}), −log10 p = {:.1}{}",
            if nl.significant {
                "SIGNIFICANT"
            } else if nl.below_dynamic_range {
                "not significant (lines detectable only below −60 dB of 1X, the floor of a noise-free record)"
            } else {
                "not significant"
            },
            nl.nl_ratio,
            nl.harmonic_ratio,
            nl.fractional_ratio,
            nl.score,
            nl.score_z.map_or(String::new(), |z| format!(" (z: {z:.1})"))
        );
        let _ = writeln!(
            s,
            "confounder-proof lines (fractional k/n; 3X–6X): {} — −log10 p = {:.1}; {:.1} (evidence at ≥ {:.0})",
            if nl.robust.present { "EVIDENCE" } else { "none" },
            nl.robust.fractional_score,
            nl.robust.upper_harmonic_score,
            ROBUST_EVIDENCE_SCORE
        );
        if let Some(m) = &self.baseline_model {
            let each: Vec<String> = m
                .baseline_rpm
                .iter()
                .zip(&m.loose_probability_each)
                .map(|(r, p)| format!("{:.0} % against the baseline at {r:.0} rev/min", p * 100.0))
                .collect();
            let rule = if m.pooled_with_model {
                "pooled with the machine's own model, the most probable class".to_string()
            } else {
                format!("loose at ≥ {:.0} %", PAIR_LOOSE_THRESHOLD * 100.0)
            };
            let _ = writeln!(
                s,
                "baseline model: P(loose) {:.0} % ({}; {rule})",
                self.loose_probability * 100.0,
                each.join(", "),
            );
            if let Some(what) = &m.stored {
                let _ = writeln!(s, "baseline: {what}");
            }
        }
        if let Some(b) = &self.baseline {
            let _ = writeln!(
                s,
                "what changed since the baseline: {}",
                if b.findings.is_empty() {
                    "no 1X amplitude, y/z ratio or orbit change beyond the monitor's thresholds (×1.3, 15°, 0.15), no new lines".to_string()
                } else {
                    b.findings.join("; ")
                }
            );
        }
        if !self.limits.floating_pedestal_excluded {
            let _ = writeln!(
                s,
                "not excluded: a pedestal floating in its clearance (one linear record cannot tell it); would settle it: {}",
                self.limits.would_settle.join("; ")
            );
        }
        // A healthy rotor in steady state moves period-1; an aperiodic form on a record that
        // reads tight most often comes from a transient or a speed change inside it (a
        // start-up left in the record reads "chaos" or "QP" at 1500 and 6000 rev/min).
        let aperiodic = matches!(
            self.motion_form,
            MotionForm::QuasiPeriodic | MotionForm::Chaotic
        );
        let hint = if aperiodic && self.severity == Severity::Tight {
            " (on a record that reads tight: most often a transient or a speed change in the record, not looseness; analyse its steady part, e.g. --last-revs 60 with the speed given)"
        } else {
            ""
        };
        let _ = writeln!(s, "motion form: {}{hint}", self.motion_form);
        let src = match self.rpm_confidence {
            Some(c) => format!("estimated from the spectrum, confidence {c:.2}"),
            None => self.rpm_source.kind().to_string(),
        };
        let _ = writeln!(
            s,
            "speed: {:.0} rev/min ({src}); {} revolutions analysed",
            self.rpm, self.revolutions
        );
        let _ = writeln!(
            s,
            "vibration: {:.1} µm p-p, zone {} (ISO 7919-3 limits at this speed: A/B {:.0}, B/C {:.0}, C/D {:.0} µm)",
            self.pp_um, self.zone.zone, self.zone.limits_um[0], self.zone.limits_um[1], self.zone.limits_um[2]
        );
        let _ = writeln!(
            s,
            "evidence (healthy range = 5–95 % of tight machines in the training data):"
        );
        for e in &self.evidence {
            let _ = writeln!(
                s,
                "  - {}  [healthy {} … {}]{}",
                e.message,
                fmt_value(e.healthy_range.0),
                fmt_value(e.healthy_range.1),
                if e.score > 0.0 { "  ← outside" } else { "" }
            );
        }
        for w in &self.warnings {
            let _ = writeln!(s, "warning: {w}");
        }
        let _ = writeln!(s, "model: {}", self.model);
        s
    }
}

/// The figure of a diagnosed signal (paper layout; spectrum lines at k·X/n of the dominant
/// subharmonic order marked).
pub fn figure(
    signal: &Signal,
    report: &DiagnosisReport,
) -> Result<crate::plot::ResponseFigure, DiagnoseError> {
    let y = signal
        .channels()
        .iter()
        .find(|c| Some(&c.name) == report.channels.first())
        .ok_or_else(|| DiagnoseError::Input("vertical channel not found".into()))?;
    let z = report
        .channels
        .get(1)
        .and_then(|n| signal.channels().iter().find(|c| &c.name == n));
    let fs = signal.fs_hz();
    let f_rot = report.rpm / 60.0;
    // Show the last ~20 revolutions of the waveform and orbit.
    let keep = ((20.0 / f_rot.max(1e-9)) * fs).ceil() as usize;
    let start = y.samples_m.len().saturating_sub(keep.max(16));
    let n_sub = report
        .feature(Feature::DominantSub)
        .unwrap_or(1.0)
        .round()
        .max(1.0) as usize;
    let marks = (1..=5 * n_sub).map(|k| k as f64 / n_sub as f64).collect();
    Ok(crate::plot::ResponseFigure {
        title: format!(
            "{} — {} ({:.0} %), {}",
            report.channels.join(", "),
            report.severity,
            report
                .probabilities
                .get(&report.severity)
                .copied()
                .unwrap_or(0.0)
                * 100.0,
            report.motion_form
        ),
        t: (start..y.samples_m.len())
            .map(|j| signal.t0_s() + j as f64 / fs)
            .collect(),
        y_um: y.samples_m[start..].iter().map(|v| v * 1e6).collect(),
        z_um: z.map(|z| z.samples_m[start..].iter().map(|v| v * 1e6).collect()),
        spectrum: crate::signal::spectrum::line_spectrum(&y.samples_m, fs, f_rot)
            .into_iter()
            .map(|(f, a)| (f, a * 1e6))
            .collect(),
        rpm: report.rpm,
        marks,
    })
}

pub(super) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A self-contained HTML page (inline SVG) an engineer can mail to a colleague.
pub fn html_report(
    signal: &Signal,
    report: &DiagnosisReport,
    source: &str,
) -> Result<String, DiagnoseError> {
    use std::fmt::Write;
    let fig = figure(signal, report)?;
    let svg = crate::plot::to_svg_string(&fig, (900, 1000))?;
    let mut bars = String::from(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="420" height="130" font-family="sans-serif" font-size="13">"#,
    );
    for (i, s) in Severity::ALL.into_iter().enumerate() {
        let c = s.name();
        let p = report.probabilities.get(&s).copied().unwrap_or(0.0);
        let y = 8 + i as i32 * 30;
        let color = ["#2e7d32", "#f9a825", "#ef6c00", "#c62828"][i];
        let _ = write!(
            bars,
            r#"<text x="0" y="{}">{c}</text><rect x="80" y="{y}" width="{:.1}" height="20" fill="{color}"/><text x="{:.1}" y="{}">{:.0} %</text>"#,
            y + 15,
            300.0 * p,
            86.0 + 300.0 * p,
            y + 15,
            p * 100.0
        );
    }
    bars.push_str("</svg>");
    let mut h = String::new();
    let _ = write!(
        h,
        r#"<!DOCTYPE html><html><head><meta charset="utf-8"><title>rotordx diagnosis — {src}</title>
<style>body{{font-family:sans-serif;max-width:960px;margin:2em auto;color:#222}}td,th{{padding:2px 10px;text-align:left}}.warn{{color:#b71c1c}}</style></head><body>
<h1>Pedestal looseness diagnosis</h1><p>Signal: <code>{src}</code> — rotordx {ver}</p>
<h2>Severity: {sev}</h2>{bars}
<p>Motion form: <b>{form}</b>. Speed: {rpm:.0} rev/min ({rs}). Vertical vibration {pp:.1} µm p-p, zone {zone} (ISO 7919-3 limits A/B {a:.0}, B/C {b:.0}, C/D {c:.0} µm).</p>
<h2>Evidence</h2><table><tr><th>evidence</th><th>healthy range (5–95 % of tight machines)</th></tr>"#,
        src = esc(source),
        ver = env!("CARGO_PKG_VERSION"),
        sev = esc(report.severity.name()),
        form = esc(&report.motion_form.to_string()),
        rpm = report.rpm,
        rs = esc(report.rpm_source.kind()),
        pp = report.pp_um,
        zone = report.zone.zone,
        a = report.zone.limits_um[0],
        b = report.zone.limits_um[1],
        c = report.zone.limits_um[2],
    );
    for e in &report.evidence {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{} … {}</td></tr>",
            esc(&e.message),
            fmt_value(e.healthy_range.0),
            fmt_value(e.healthy_range.1)
        );
    }
    h.push_str("</table>");
    let nl = &report.nonlinearity;
    let _ = write!(
        h,
        "<h2>Looseness</h2><p>P(loose) {:.0} % (model alone {:.0} %). Action: {}.</p>\
<p>Line test (training-free): {} (−log<sub>10</sub> p = {:.1}); confounder-proof lines \
(fractional; 3X–6X): {} (−log<sub>10</sub> p = {:.1}; {:.1}).</p>",
        report.loose_probability * 100.0,
        report.model_loose_probability * 100.0,
        esc(&report.action),
        if nl.significant {
            "significant"
        } else if nl.below_dynamic_range {
            "not significant (lines only below −60 dB of 1X)"
        } else {
            "not significant"
        },
        nl.score,
        if nl.robust.present {
            "evidence"
        } else {
            "none"
        },
        nl.robust.fractional_score,
        nl.robust.upper_harmonic_score
    );
    if let Some(b) = &report.baseline {
        let _ = write!(
            h,
            "<p>Baseline comparison: <b>{}</b>{}</p>",
            if b.changed { "changed" } else { "unchanged" },
            esc(&if b.findings.is_empty() {
                String::new()
            } else {
                format!(" — {}", b.findings.join("; "))
            })
        );
    }
    for w in &report.warnings {
        let _ = write!(h, "<p class=\"warn\">Warning: {}</p>", esc(w));
    }
    let _ = write!(
        h,
        "<h2>Waveform, spectrum, orbit</h2>{svg}<p>Model: {}</p></body></html>",
        esc(&report.model)
    );
    Ok(h)
}
