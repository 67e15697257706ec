//! The example signals shipped in `datasets/examples/` (regenerate with
//! `rotordx dataset examples --out datasets/examples`). Each is a 1.5 s record of the
//! `ma2011` preset at a known fault state, with 30 dB noise, in a format a user would meet.

use super::{generate_from_plan, plan, DatasetError, GenerationSpec, Severity};
use crate::model::presets;

/// One example: file name, severity label, k_b1/k_b, y-only, format.
pub struct Example {
    /// File name.
    pub file: &'static str,
    /// Expected class.
    pub severity: Severity,
    /// k_b1/k_b.
    pub kb1_ratio: f64,
    /// Speed (rev/min).
    pub rpm: f64,
    /// Vertical channel only.
    pub y_only: bool,
    /// Output format.
    pub format: ExampleFormat,
}

/// How an example is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExampleFormat {
    /// `t_s,n6y_um,n6z_um` with a `# speed_hz` line.
    Plain,
    /// Like `Plain`, no speed line, with a once-per-revolution `tacho_V` column.
    Tacho,
    /// A data-logger export: UTF-8 BOM, `;` delimiter, decimal comma, mm, comments, CRLF, no speed.
    Logger,
}

/// The examples.
pub const EXAMPLES: &[Example] = &[
    Example {
        file: "tight.csv",
        severity: Severity::Tight,
        kb1_ratio: 1.0,
        rpm: 4000.0,
        y_only: false,
        format: ExampleFormat::Plain,
    },
    Example {
        file: "slight.csv",
        severity: Severity::Slight,
        kb1_ratio: 0.15,
        rpm: 4000.0,
        y_only: false,
        format: ExampleFormat::Plain,
    },
    Example {
        file: "moderate.csv",
        severity: Severity::Moderate,
        kb1_ratio: 0.025,
        rpm: 4000.0,
        y_only: false,
        format: ExampleFormat::Plain,
    },
    Example {
        file: "severe.csv",
        severity: Severity::Severe,
        kb1_ratio: 0.0055,
        rpm: 4000.0,
        y_only: false,
        format: ExampleFormat::Plain,
    },
    Example {
        file: "severe_y_only.csv",
        severity: Severity::Severe,
        kb1_ratio: 0.0025,
        rpm: 4000.0,
        y_only: true,
        format: ExampleFormat::Plain,
    },
    Example {
        file: "moderate_tacho.csv",
        severity: Severity::Moderate,
        kb1_ratio: 0.025,
        rpm: 3000.0,
        y_only: false,
        format: ExampleFormat::Tacho,
    },
    Example {
        file: "severe_logger.csv",
        severity: Severity::Severe,
        kb1_ratio: 0.004,
        rpm: 5000.0,
        y_only: false,
        format: ExampleFormat::Logger,
    },
];

const SPEC: &str = r#"
schema_version = 1
name = "examples"
signals = 1
seed = 424242
[rotor]
preset = "ma2011"
[fault]
kb1_ratio_min = 1e-4
kb_n_m = 4e7
delta1_m = 1e-3
cbl_ns_m = 2000.0
[fault.severity_weights]
tight = 1.0
slight = 1.0
moderate = 1.0
severe = 1.0
[operation]
rpm = 4000.0
unbalance_scale = 1.0
unbalance_phase_rad = 0.0
[variation]
disc_mass = 0.0
bearing_stiffness = 0.0
bearing_damping = 0.0
pedestal_mass = 0.0
runs_per_machine = 1
[measurement]
fs_hz = 5120.0
record_s = 1.5
settle_revs = 1000.0
steps_per_rev = 256
snr_db = 30.0
gain_error = 0.0
dc_bias_um = 0.0
runout_um = 0.0
y_only_fraction = 0.0
"#;

/// Write every example into `dir`.
pub fn write_examples(dir: &std::path::Path) -> Result<Vec<String>, DatasetError> {
    use std::fmt::Write;
    std::fs::create_dir_all(dir).map_err(|e| DatasetError::io(dir, e))?;
    let spec = GenerationSpec::from_toml_str(SPEC, "<examples spec>")?;
    let base = presets::spec("ma2011")?;
    let mut written = Vec::new();
    for (i, ex) in EXAMPLES.iter().enumerate() {
        let mut p = plan(&spec, &[super::Family::single("ma2011", base.clone())], 0)?;
        p.id = i;
        p.kb1_ratio = ex.kb1_ratio;
        p.severity = ex.severity;
        p.rpm = ex.rpm;
        p.y_only = ex.y_only;
        let mut extractor = super::dataset_extractor()?;
        let (rec, ch) = generate_from_plan(&spec, &base, p, &mut extractor)?;
        let fs = rec.fs_hz;
        let f_rot = ex.rpm / 60.0;
        let mut s = String::new();
        match ex.format {
            ExampleFormat::Plain | ExampleFormat::Tacho => {
                let _ = writeln!(s, "# rotordx example: ma2011 preset, node 6 (left bearing journal), k_b1/k_b = {}, {} rev/min, 30 dB SNR", ex.kb1_ratio, ex.rpm);
                let _ = writeln!(s, "# expected severity: {}", ex.severity.name());
                if ex.format == ExampleFormat::Plain {
                    let _ = writeln!(s, "# speed_hz = {f_rot}");
                }
                s.push_str(if ch.len() > 1 {
                    "t_s,n6y_um,n6z_um"
                } else {
                    "t_s,n6y_um"
                });
                s.push_str(if ex.format == ExampleFormat::Tacho {
                    ",tacho_V\n"
                } else {
                    "\n"
                });
                for j in 0..ch[0].len() {
                    let t = j as f64 / fs;
                    let _ = write!(s, "{t:.6}");
                    for c in &ch {
                        let _ = write!(s, ",{:.4}", c[j] * 1e6);
                    }
                    if ex.format == ExampleFormat::Tacho {
                        // 5 V pulse for the first 2 % of each revolution.
                        let frac = (t * f_rot).fract();
                        let _ = write!(s, ",{}", if frac < 0.02 { "5.0" } else { "0.0" });
                    }
                    s.push('\n');
                }
            }
            ExampleFormat::Logger => {
                s.push('\u{feff}');
                let _ = write!(
                    s,
                    "# Exported by DAQ logger, channel group 'Lagerbock links'\r\n# units: mm\r\n"
                );
                s.push_str("t_s;brg_l_y_mm;brg_l_z_mm\r\n");
                for (j, (y, z)) in ch[0].iter().zip(&ch[1]).enumerate() {
                    let row = format!("{:.6};{:.7};{:.7}", j as f64 / fs, y * 1e3, z * 1e3)
                        .replace('.', ",");
                    s.push_str(&row);
                    s.push_str("\r\n");
                }
            }
        }
        crate::io::write_atomic(&dir.join(ex.file), s.as_bytes())?;
        written.push(ex.file.to_string());
    }
    Ok(written)
}
