//! The one reader of `labels.csv`: every stage that needs a dataset's labels (the
//! classifier table, the identification targets) reads them here, joined by `id`.
//!
//! The first [`REQUIRED_LABEL_COLUMNS`] columns are required in order; `family`,
//! `stiffness_loss` and the confounder summary columns are optional and found by name
//! (datasets of older rotordx versions lack them). Errors name the file, line and column.

// File data reach this module: no panicking shortcuts (RELIABILITY.md).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use super::Severity;
use std::collections::BTreeMap;
use std::path::Path;

/// The columns every `labels.csv` starts with, in order (datasets of older rotordx
/// versions stop here).
pub const REQUIRED_LABEL_COLUMNS: [&str; 12] = [
    "id",
    "group",
    "severity",
    "contact",
    "motion_form",
    "kb1_ratio",
    "kb_n_m",
    "delta1_m",
    "cbl_ns_m",
    "rpm",
    "snr_db",
    "y_only",
];

/// The physics labels of the loose link (from the simulator's link statistics).
pub const PHYSICS_LABEL_COLUMNS: [&str; 5] = [
    "soft_fraction",
    "contact_fraction",
    "kb_eq_n_m",
    "kb_eq_ratio",
    "stiffness_loss",
];

/// The confounder summary columns (0 when off); a row whose value in any of them is > 0
/// carries a drawn confounder.
pub const CONFOUNDER_LABEL_COLUMNS: [&str; 4] = [
    "misalignment_2x",
    "bow_um",
    "probe_runout_um",
    "speed_wander",
];

/// Every column of `labels.csv` as `rotordx generate` writes it, in order: the
/// [`REQUIRED_LABEL_COLUMNS`], `family`, the [`PHYSICS_LABEL_COLUMNS`], then the
/// [`CONFOUNDER_LABEL_COLUMNS`]. The writer's header is this list joined by commas.
pub const LABEL_COLUMNS: [&str; 22] = concat(&[
    &REQUIRED_LABEL_COLUMNS,
    &["family"],
    &PHYSICS_LABEL_COLUMNS,
    &CONFOUNDER_LABEL_COLUMNS,
]);

/// The parts in order as one array; a length other than `N` fails to compile.
#[allow(clippy::indexing_slicing)] // const evaluation: out of range is a compile error
const fn concat<const N: usize>(parts: &[&[&'static str]]) -> [&'static str; N] {
    let mut out = [""; N];
    let (mut k, mut p) = (0, 0);
    while p < parts.len() {
        let mut i = 0;
        while i < parts[p].len() {
            out[k] = parts[p][i];
            k += 1;
            i += 1;
        }
        p += 1;
    }
    assert!(
        k == N,
        "LABEL_COLUMNS: the parts do not add up to its length"
    );
    out
}

/// A malformed `labels.csv` (or one that cannot be read), at a known place.
#[derive(Debug, thiserror::Error)]
pub enum LabelsError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// File path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// The content is malformed.
    #[error("{path}:{line}:{column}: {}", crate::error::with_cause(.message, .cause.as_ref()))]
    Parse {
        /// File path.
        path: String,
        /// 1-based line number.
        line: u64,
        /// 1-based column number (field index).
        column: u64,
        /// What is wrong.
        message: String,
        /// The CSV parser's error, when there is one.
        #[source]
        cause: Option<crate::error::Cause>,
    },
    /// A signal has no row.
    #[error("{path}: no row for signal `{id}`")]
    Missing {
        /// File path.
        path: String,
        /// The signal id looked for.
        id: String,
    },
}

impl LabelsError {
    /// A labels table that cannot be read or is malformed is input.
    pub fn is_input(&self) -> bool {
        true
    }
}

/// One row of `labels.csv`. Numbers that are empty or `NaN` in the file are `NaN`.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelRow {
    /// 1-based line of the row in the file.
    pub line: u64,
    /// Simulated machine (splits never share a group).
    pub group: u64,
    /// Severity class.
    pub severity: Severity,
    /// k_b1/k_b of the loose link.
    pub kb1_ratio: f64,
    /// Pedestal bolt stiffness k_b (N/m).
    pub kb_n_m: f64,
    /// Clearance δ1 (m).
    pub delta1_m: f64,
    /// Damping of the loose link c_bl (N·s/m).
    pub cbl_ns_m: f64,
    /// Shaft speed (rev/min).
    pub rpm: f64,
    /// Signal-to-noise ratio (dB; `inf` = noise-free).
    pub snr_db: f64,
    /// Rotor family (empty when the column is absent).
    pub family: String,
    /// Effective stiffness loss 1 − k_eq/k_b (NaN when the column is absent).
    pub stiffness_loss: f64,
    /// Whether any confounder summary column is > 0 (false when they are absent).
    pub confounded: bool,
}

/// The rows of a `labels.csv`, by id.
#[derive(Debug, Clone)]
pub struct LabelsTable {
    /// The file the rows were read from (for error messages).
    pub path: String,
    /// The rows, by signal id.
    pub rows: BTreeMap<String, LabelRow>,
}

impl LabelsTable {
    /// Read and parse a `labels.csv` file.
    pub fn read(path: &Path) -> Result<Self, LabelsError> {
        let p = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| LabelsError::Read {
            path: p.clone(),
            source,
        })?;
        Self::parse(&bytes, &p)
    }

    /// Parse the bytes of a `labels.csv`; `path` names it in errors.
    pub fn parse(bytes: &[u8], path: &str) -> Result<Self, LabelsError> {
        parse(bytes, path).map(|rows| LabelsTable {
            path: path.to_string(),
            rows,
        })
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The row of signal `id`, or an error naming the file and the id.
    pub fn get(&self, id: &str) -> Result<&LabelRow, LabelsError> {
        self.rows.get(id).ok_or_else(|| LabelsError::Missing {
            path: self.path.clone(),
            id: id.to_string(),
        })
    }
}

/// Parse a number; `NaN`/`nan`/empty are absent (NaN), `inf`/`-inf` are accepted.
pub(crate) fn parse_f64(s: &str) -> Option<f64> {
    if s.is_empty() || s.eq_ignore_ascii_case("nan") {
        return Some(f64::NAN);
    }
    s.parse::<f64>().ok()
}

fn csv_error(path: &str, e: csv::Error) -> LabelsError {
    let line = e.position().map(|p| p.line()).unwrap_or(0);
    let column = match e.kind() {
        csv::ErrorKind::UnequalLengths { len, .. } => *len + 1,
        _ => 1,
    };
    LabelsError::Parse {
        path: path.to_string(),
        line,
        column,
        message: String::new(),
        cause: Some(Box::new(e)),
    }
}

fn parse(bytes: &[u8], path: &str) -> Result<BTreeMap<String, LabelRow>, LabelsError> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(bytes);
    let header = rdr.headers().map_err(|e| csv_error(path, e))?.clone();
    let perr = |line: u64, column: u64, message: String| LabelsError::Parse {
        cause: None,
        path: path.to_string(),
        line,
        column,
        message,
    };
    for (j, want) in REQUIRED_LABEL_COLUMNS.iter().enumerate() {
        if header.get(j) != Some(*want) {
            return Err(perr(
                1,
                j as u64 + 1,
                format!(
                    "expected column `{want}`, found `{}` (header must be {})",
                    header.get(j).unwrap_or(""),
                    REQUIRED_LABEL_COLUMNS.join(",")
                ),
            ));
        }
    }
    let col = |name: &str| header.iter().position(|h| h == name);
    let family_col = col("family");
    let loss_col = col("stiffness_loss");
    let confounder_cols: Vec<usize> = CONFOUNDER_LABEL_COLUMNS
        .iter()
        .filter_map(|c| col(c))
        .collect();
    let mut out = BTreeMap::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| csv_error(path, e))?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        let field = |j: usize| rec.get(j).unwrap_or("");
        let id = field(0).to_string();
        if id.is_empty() {
            return Err(perr(line, 1, "empty id".into()));
        }
        let group = field(1).parse::<u64>().map_err(|_| {
            perr(
                line,
                2,
                format!("group `{}` is not a non-negative integer", field(1)),
            )
        })?;
        let severity = Severity::from_name(field(2)).ok_or_else(|| {
            perr(
                line,
                3,
                format!(
                    "severity `{}` is not one of {}",
                    field(2),
                    Severity::NAMES.join(", ")
                ),
            )
        })?;
        let num = |j: usize| {
            parse_f64(field(j)).ok_or_else(|| {
                perr(
                    line,
                    j as u64 + 1,
                    format!(
                        "{} `{}` is not a number",
                        REQUIRED_LABEL_COLUMNS.get(j).copied().unwrap_or("column"),
                        field(j)
                    ),
                )
            })
        };
        let row = LabelRow {
            line,
            group,
            severity,
            kb1_ratio: num(5)?,
            kb_n_m: num(6)?,
            delta1_m: num(7)?,
            cbl_ns_m: num(8)?,
            rpm: num(9)?,
            snr_db: num(10)?,
            family: family_col.map(|j| field(j).to_string()).unwrap_or_default(),
            stiffness_loss: loss_col
                .and_then(|j| parse_f64(field(j)))
                .unwrap_or(f64::NAN),
            confounded: confounder_cols
                .iter()
                .any(|&j| parse_f64(field(j)).is_some_and(|v| v > 0.0)),
        };
        if let Some(prev) = out.insert(id.clone(), row) {
            return Err(perr(
                line,
                1,
                format!("duplicate id `{id}` (first on line {})", prev.line),
            ));
        }
    }
    Ok(out)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    const HEADER: &str =
        "id,group,severity,contact,motion_form,kb1_ratio,kb_n_m,delta1_m,cbl_ns_m,rpm,snr_db,y_only";

    /// The severity names are the serde names of [`Severity`], in label-index order.
    #[test]
    fn severity_names_follow_the_enum() {
        for (i, s) in Severity::ALL.iter().enumerate() {
            assert_eq!(s.index(), i);
            assert_eq!(Severity::from_name(Severity::NAMES[i]), Some(*s));
            assert_eq!(
                serde_json::to_string(s).unwrap(),
                format!("\"{}\"", s.name())
            );
        }
        assert_eq!(Severity::from_name("Tight"), None);
    }

    #[test]
    fn rows_are_read_by_id_with_optional_columns() {
        let text = format!(
            "{HEADER},family,bow_um\nb,1,severe,true,P-1,0.002,2e7,1e-5,100,3000,30,false,jeffcott,0.5\na,0,tight,false,P-1,1,2e7,,100,1500,inf,true,,0\n"
        );
        let t = LabelsTable::parse(text.as_bytes(), "l.csv").unwrap();
        let a = t.get("a").unwrap();
        assert_eq!((a.line, a.group, a.severity), (3, 0, Severity::Tight));
        assert!(a.delta1_m.is_nan() && a.snr_db.is_infinite() && !a.confounded);
        let b = t.get("b").unwrap();
        assert_eq!(
            (b.line, b.severity, b.family.as_str()),
            (2, Severity::Severe, "jeffcott")
        );
        assert_eq!((b.kb1_ratio, b.delta1_m, b.cbl_ns_m), (0.002, 1e-5, 100.0));
        assert!(b.confounded && b.stiffness_loss.is_nan());
        let e = t.get("c").unwrap_err().to_string();
        assert!(e.contains("l.csv") && e.contains("`c`"), "{e}");
    }

    #[test]
    fn errors_name_the_file_line_and_column() {
        let bad = |row: &str| {
            LabelsTable::parse(format!("{HEADER}\n{row}\n").as_bytes(), "l.csv")
                .unwrap_err()
                .to_string()
        };
        let e = bad("a,0,loose,false,P-1,1,2e7,1e-5,100,1500,inf,true");
        assert!(e.starts_with("l.csv:2:3:") && e.contains("loose"), "{e}");
        let e = bad("a,0,tight,false,P-1,1,2e7,x,100,1500,inf,true");
        assert!(e.starts_with("l.csv:2:8:") && e.contains("delta1_m"), "{e}");
        let e = bad("a,-1,tight,false,P-1,1,2e7,1e-5,100,1500,inf,true");
        assert!(e.starts_with("l.csv:2:2:"), "{e}");
        let e = LabelsTable::parse(b"id,group\n", "l.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("l.csv:1:3:") && e.contains("`severity`"),
            "{e}"
        );
        let row = "a,0,tight,false,P-1,1,2e7,1e-5,100,1500,inf,true";
        let e = LabelsTable::parse(format!("{HEADER}\n{row}\n{row}\n").as_bytes(), "l.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("l.csv:3:1:") && e.contains("first on line 2"),
            "{e}"
        );
    }
}
