//! The header: time column, displacement columns and their units (suffix, brackets or
//! the unit option), tacho columns, and the refusal of velocity and acceleration columns.

use super::*;

/// Resolve the header record once: what each column holds, with the duplicate-channel,
/// no-displacement and one-tacho checks. With [`ReadOptions::fs_hz`] there is no time
/// column and a `t_s`/`time_s` cell is an error.
pub(super) fn resolve_header(
    rec: &::csv::ByteRecord,
    header_line: u64,
    opts: &ReadOptions,
    at: &impl Fn(u64, usize, CsvProblem) -> SignalError,
) -> Result<Vec<Column>, SignalError> {
    let mut columns = Vec::new();
    for (j, cell) in rec.iter().enumerate() {
        let cell = String::from_utf8_lossy(cell.trim_ascii()).to_string();
        let col = if opts.fs_hz.is_some() {
            let lower = bracketed_unit_as_suffix(&cell).to_lowercase();
            if is_time_header(&lower) || time_in_other_unit(&lower).is_some() {
                return Err(at(
                    header_line,
                    j + 1,
                    CsvProblem::Header(format!(
                        "{} but the file already has a time column",
                        crate::signal::FS_GIVEN
                    )),
                ));
            }
            if j == 0 && cell.parse::<f64>().is_ok() {
                return Err(at(
                    header_line,
                    1,
                    CsvProblem::Header(format!(
                        "missing header: the first record `{cell},...` is numeric; expected `<name>_<unit>,...`"
                    )),
                ));
            }
            // Index ≥ 1: no column is taken for the time.
            classify_header(&cell, j + 1, opts.unit)
        } else {
            classify_header(&cell, j, opts.unit)
        };
        columns.push(col.map_err(|p| at(header_line, j + 1, p))?);
    }
    let mut names: Vec<&str> = Vec::new();
    for (j, c) in columns.iter().enumerate() {
        if let Column::Displacement { name, .. } = c {
            if names.contains(&name.as_str()) {
                return Err(at(
                    header_line,
                    j + 1,
                    CsvProblem::Header(format!("duplicate channel `{name}`")),
                ));
            }
            names.push(name);
        }
    }
    if names.is_empty() {
        let expected = if opts.fs_hz.is_some() {
            "no displacement column (expected `<name>_<unit>,...`)"
        } else {
            "no displacement column (expected `t_s,<name>_<unit>,...`)"
        };
        return Err(at(
            header_line,
            columns.len() + 1,
            CsvProblem::Header(expected.into()),
        ));
    }
    if columns
        .iter()
        .filter(|c| matches!(c, Column::Tacho))
        .count()
        > 1
    {
        return Err(at(
            header_line,
            1,
            CsvProblem::Header("more than one tacho column".into()),
        ));
    }
    Ok(columns)
}

/// A header cell with its unit in brackets, `y [um]` or `time (s)`, as `y_um` / `time_s`;
/// any other cell unchanged.
pub(super) fn bracketed_unit_as_suffix(cell: &str) -> std::borrow::Cow<'_, str> {
    let cell = cell.trim();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let Some(inner) = cell.strip_suffix(close) {
            if let Some(p) = inner.rfind(open) {
                let (name, unit) = (inner[..p].trim(), inner[p + 1..].trim());
                if !name.is_empty() && !unit.is_empty() {
                    return format!("{name}_{unit}").into();
                }
            }
        }
    }
    cell.into()
}

/// Header names taken for a time column in seconds (lower case, brackets as suffix).
pub(super) const TIME_HEADERS: [&str; 7] =
    ["t_s", "time_s", "t", "time", "t_sec", "time_sec", "seconds"];

/// Whether a (lower-case) header names a time column in seconds.
pub(super) fn is_time_header(lower: &str) -> bool {
    TIME_HEADERS.contains(&lower)
}

/// A time column in another unit (`t_ms`, `time [us]`): its unit, so the error can say so.
pub(super) fn time_in_other_unit(lower: &str) -> Option<&str> {
    let (name, unit) = lower.rsplit_once('_')?;
    (matches!(name, "t" | "time") && matches!(unit, "ms" | "us" | "µs" | "μs" | "ns" | "min"))
        .then_some(unit)
}

pub(super) fn classify_header(
    cell: &str,
    index: usize,
    unit_override: Option<LengthUnit>,
) -> Result<Column, CsvProblem> {
    let cell = &*bracketed_unit_as_suffix(cell);
    let lower = cell.to_lowercase();
    if index == 0 {
        return if is_time_header(&lower) {
            Ok(Column::Time)
        } else if let Some(unit) = time_in_other_unit(&lower) {
            Err(CsvProblem::Header(format!(
                "the time column `{cell}` is in {unit}; give the time in seconds (`t_s`), or drop the column and {}",
                crate::signal::FS_HINT
            )))
        } else if cell.parse::<f64>().is_ok() {
            Err(CsvProblem::Header(format!(
                "missing header: the first record `{cell},...` is numeric; expected `t_s,<name>_<unit>,...`"
            )))
        } else {
            Err(CsvProblem::Header(format!(
                "first column must be `t_s` (time in seconds), got `{cell}`; rename it `t_s` if it is a time in seconds, or {} for a file without a time column",
                crate::signal::FS_HINT
            )))
        };
    }
    if cell.is_empty() {
        return Err(CsvProblem::Header("empty column name".into()));
    }
    let first = lower.split('_').next().unwrap_or("");
    if matches!(first, "tacho" | "key" | "keyphasor") {
        return Ok(Column::Tacho);
    }
    if let Some((quantity, unit)) = motion_quantity(&lower) {
        return Err(CsvProblem::NotDisplacement {
            column: cell.to_string(),
            quantity,
            unit,
        });
    }
    let split = cell.rfind('_').map(|p| (&cell[..p], &cell[p + 1..]));
    match (split, unit_override) {
        (Some((name, suffix)), ov)
            if !name.is_empty() && LengthUnit::from_suffix(suffix).is_some() =>
        {
            let file_unit = LengthUnit::from_suffix(suffix).unwrap_or(LengthUnit::M);
            let unit = ov.unwrap_or(file_unit);
            Ok(Column::Displacement {
                name: name.to_string(),
                factor: unit.to_metres(),
                unit,
            })
        }
        (_, Some(unit)) => Ok(Column::Displacement {
            name: cell.to_string(),
            factor: unit.to_metres(),
            unit,
        }),
        // `disp_y`: the last word is the axis, not a unit, so the name carries no unit.
        (Some((name, suffix)), None) if !name.is_empty() && !is_axis_word(suffix) => {
            Err(CsvProblem::UnknownUnit {
                column: cell.to_string(),
                unit: suffix.to_string(),
            })
        }
        _ => Err(CsvProblem::UnknownUnit {
            column: cell.to_string(),
            unit: String::new(),
        }),
    }
}

/// Whether a header word names an axis rather than a unit: `x`, `y` or `z`, alone or with
/// digits (`y1`, `z6`), case-insensitive. (`v` and `h` are not taken: `_V` is volts.)
pub(super) fn is_axis_word(word: &str) -> bool {
    let lower = word.to_ascii_lowercase();
    ['x', 'y', 'z']
        .iter()
        .any(|&a| crate::signal::is_axis_token(&lower, a))
}

/// Detect velocity / acceleration headers: `Some((quantity, unit))`.
pub(super) fn motion_quantity(lower: &str) -> Option<(&'static str, String)> {
    let tokens: Vec<&str> = lower.split('_').collect();
    let last = *tokens.last()?;
    if tokens.len() < 2 {
        return None;
    }
    let prev = *tokens.get(tokens.len() - 2)?;
    let is_len = |s: &str| matches!(s, "m" | "mm" | "um" | "µm" | "μm" | "in" | "mil" | "mils");
    let unit = |n: usize| {
        tokens
            .get(tokens.len().saturating_sub(n)..)
            .unwrap_or_default()
            .join("_")
    };
    if last == "g" || last == "gs" {
        return Some(("acceleration", unit(1)));
    }
    if matches!(last, "s2" | "s^2" | "ss") && tokens.len() >= 3 && is_len(prev) {
        return Some(("acceleration", unit(2)));
    }
    if last == "s" && tokens.len() >= 3 && is_len(prev) {
        return Some(("velocity", unit(2)));
    }
    if last == "ips" {
        return Some(("velocity", unit(1)));
    }
    if let Some((l, r)) = last.split_once('/') {
        if is_len(l) {
            let q = if r.starts_with("s2") || r.starts_with("s^2") || r == "s²" {
                "acceleration"
            } else {
                "velocity"
            };
            return Some((q, last.to_string()));
        }
    }
    None
}
