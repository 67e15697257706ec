//! The [`Limits`] of one reading: what a single record can and cannot exclude (a pedestal
//! floating in its clearance) and what would settle it.

use super::*;

/// What one reading can and cannot tell. A pedestal floating in its clearance moves
/// linearly, like a healthy machine on a softer support: one record without confounder-proof
/// lines cannot exclude it, a baseline of the same machine can.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Limits {
    /// Whether a pedestal floating in its clearance is excluded (or already evident): the
    /// record shows confounder-proof lines, or a baseline was compared.
    pub floating_pedestal_excluded: bool,
    /// Why, in one sentence.
    pub reason: String,
    /// What would settle it, most telling first (empty when nothing is open).
    pub would_settle: Vec<String>,
}

impl Limits {
    /// The limits of a reading of class `severity`, with or without confounder-proof lines
    /// and a baseline.
    /// `baselines` is the number of baseline records compared (0: a one-record reading).
    pub fn of(severity: Severity, lines: bool, baselines: usize) -> Self {
        if baselines > 0 {
            return Limits {
                floating_pedestal_excluded: true,
                reason: format!(
                    "read against {} baseline record(s) of this machine: a floating pedestal changes the 1X response against its baseline",
                    baselines
                ),
                would_settle: Vec::new(),
            };
        }
        if lines {
            return Limits {
                floating_pedestal_excluded: true,
                reason: "the record shows confounder-proof lines (fractional or 3X–6X): the support is nonlinear".into(),
                would_settle: Vec::new(),
            };
        }
        Limits {
            floating_pedestal_excluded: false,
            reason: format!(
                "one linear record (no fractional or 3X–6X line){}: a pedestal floating in its clearance responds linearly too, like a healthy machine on a softer support",
                if severity == Severity::Tight { "" } else { " read as loose on its 1X, 2X and orbit shape" }
            ),
            would_settle: vec![
                "a baseline record of this machine when it was tight (--baseline)".into(),
                "a second record at another speed, where the pedestal may touch".into(),
                "a pedestal-to-foundation displacement or a casing sensor on the pedestal".into(),
            ],
        }
    }
}
