//! Cells as numbers: the fast decimal path, the full parser (decimal comma with `;`), and
//! the `# speed_hz =` comment.

use super::*;

/// `speed_hz = <v> ...` in a comment → `Some(Ok(v))`; other comments → `None`.
pub(super) fn parse_speed_comment(comment: &str) -> Option<Result<f64, String>> {
    let rest = comment.trim().strip_prefix("speed_hz")?;
    let rest = rest.trim_start().strip_prefix('=')?;
    let token = rest.split_whitespace().next().unwrap_or("");
    Some(match token.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{token}` is not a positive speed in Hz")),
    })
}

/// Exact powers of ten 10⁰ … 10²² (the largest exactly representable in f64).
pub(super) const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Fast path of [`parse_number`] for plain decimals `[+-]d*[.d*][(e|E)[+-]d+]` (`,` as the
/// point when `decimal_comma`), ASCII blanks around. Clinger's exact case: with the
/// significant digits as an integer `w ≤ 2⁵³` and `|e| ≤ 22`, `w·10^e` (or `w/10^−e`) is one
/// correctly rounded IEEE operation on exact operands, i.e. the same bits as `str::parse`.
/// Anything else (more digits, large exponents, `inf`, junk) returns `None` for the
/// general parser.
pub(super) fn fast_decimal(cell: &[u8], decimal_comma: bool) -> Option<f64> {
    let s = cell.trim_ascii();
    let (neg, body) = match s.split_first() {
        Some((b'-', r)) => (true, r),
        Some((b'+', r)) => (false, r),
        _ => (false, s),
    };
    let (mut w, mut sig, mut exp, mut any, mut point) = (0u64, 0u32, 0i32, false, false);
    let mut rest = body;
    while let Some((&c, r)) = rest.split_first() {
        match c {
            b'0'..=b'9' => {
                if w != 0 || c != b'0' {
                    sig += 1;
                    if sig > 19 {
                        return None;
                    }
                }
                w = w * 10 + u64::from(c - b'0');
                if point {
                    exp -= 1;
                }
                any = true;
            }
            b'.' if !point => point = true,
            b',' if decimal_comma && !point => point = true,
            b'e' | b'E' => break,
            _ => return None,
        }
        rest = r;
    }
    if !any {
        return None;
    }
    if let Some((_, r)) = rest.split_first() {
        let (eneg, digits) = match r.split_first() {
            Some((b'-', d)) => (true, d),
            Some((b'+', d)) => (false, d),
            _ => (false, r),
        };
        if digits.is_empty() || digits.len() > 4 || !digits.iter().all(u8::is_ascii_digit) {
            return None;
        }
        let e = digits
            .iter()
            .fold(0i32, |acc, &d| acc * 10 + i32::from(d - b'0'));
        exp += if eneg { -e } else { e };
    }
    let v = if w == 0 {
        0.0
    } else if w <= 1 << 53 {
        let p = POW10.get(exp.unsigned_abs() as usize)?;
        if exp >= 0 {
            w as f64 * p
        } else {
            w as f64 / p
        }
    } else {
        return None;
    };
    Some(if neg { -v } else { v })
}

pub(super) fn parse_number(cell: &[u8], decimal_comma: bool) -> Result<f64, CsvProblem> {
    if let Some(v) = fast_decimal(cell, decimal_comma) {
        return Ok(v);
    }
    let text = String::from_utf8_lossy(cell);
    let text = text.trim();
    let owned;
    let s = if decimal_comma && text.contains(',') {
        owned = text.replace(',', ".");
        owned.as_str()
    } else {
        text
    };
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(CsvProblem::NonFinite(text.to_string())),
        Err(_) => Err(CsvProblem::NotANumber(text.to_string())),
    }
}
