//! What the simulator knows of the loose link and a measurement cannot: time in each
//! stiffness regime and the link's effective (describing-function) stiffness over the record.
//!
//! Accumulated per integration step (uniform in time) over the whole revolutions of the
//! recorded window, from the pedestal displacement y and the link force F the step used:
//!
//! ```text
//! soft_fraction    = #{0 ≤ y ≤ δ1} / N            (held by the non-loosened bolts, k_b1)
//! contact_fraction = #{y > δ1} / N                (against the bolt head)
//! ỹ = y − ⟨y⟩,   k_eq = ⟨F·ỹ⟩ / ⟨ỹ²⟩             (least-squares / first-harmonic stiffness)
//! ```
//! k_eq is the slope of the best straight line through the (y, F) cloud: a link that stays in
//! one linear regime gives that regime's stiffness exactly (k_b when tight, k_b1 when it never
//! leaves the clearance); for a sinusoidal y it is the describing-function stiffness of the
//! piecewise law. The sums run on y − y_first (the first y of the window) so that a static
//! offset does not cancel digits.
//!
//! # References
//! Gelb & Vander Velde (1968), *Multiple-input describing functions*, ch. 2 (the
//! least-squares equivalent gain); Ma et al. (2011) Eq. (1) for the regimes.

use super::{LoosePedestal, Regime};
use serde::Serialize;

/// Loose-link statistics of one run (see the module docs for the formulas).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinkStats {
    /// Integration steps in the window (N).
    pub steps: usize,
    /// Fraction of time with 0 ≤ y ≤ δ1.
    pub soft_fraction: f64,
    /// Fraction of time with y > δ1.
    pub contact_fraction: f64,
    /// Mean pedestal displacement ⟨y⟩ (m).
    pub mean_y_m: f64,
    /// RMS of the dynamic displacement √⟨ỹ²⟩ (m).
    pub rms_y_m: f64,
    /// Effective stiffness k_eq = ⟨F·ỹ⟩/⟨ỹ²⟩ (N/m); NaN when ỹ ≡ 0.
    pub keq_n_m: f64,
}

/// Running sums of [`LinkStats`] over a window of integration steps `[first, end)`.
#[derive(Debug, Clone)]
pub(crate) struct LinkAccumulator {
    first: usize,
    end: usize,
    y_ref: f64,
    n: usize,
    sy: f64,
    syy: f64,
    sf: f64,
    sfy: f64,
    soft: usize,
    contact: usize,
}

impl LinkAccumulator {
    /// Window: from the first step at or after `settle_s`, the largest whole number of
    /// revolutions (`steps_per_rev` steps each) that fits in `span_s`; all of `span_s` when it
    /// is shorter than a revolution.
    pub fn new(dt: f64, settle_s: f64, span_s: f64, steps_per_rev: usize) -> Self {
        let first = (settle_s / dt - 1e-9).ceil().max(0.0) as usize;
        let span = (span_s / dt + 1e-9).floor().max(1.0) as usize;
        let revs = span / steps_per_rev.max(1);
        let len = if revs > 0 { revs * steps_per_rev } else { span };
        Self {
            first,
            end: first + len,
            y_ref: 0.0,
            n: 0,
            sy: 0.0,
            syy: 0.0,
            sf: 0.0,
            sfy: 0.0,
            soft: 0,
            contact: 0,
        }
    }

    /// Whether step n lies in the window.
    #[inline]
    pub fn wants(&self, n: usize) -> bool {
        n >= self.first && n < self.end
    }

    /// Add step n's displacement y (m) and link force f (N).
    #[inline]
    pub fn push(&mut self, law: &LoosePedestal, y: f64, f: f64) {
        if self.n == 0 {
            self.y_ref = y;
        }
        let d = y - self.y_ref;
        self.n += 1;
        self.sy += d;
        self.syy += d * d;
        self.sf += f;
        self.sfy += f * d;
        match law.regime(y) {
            Regime::Soft => self.soft += 1,
            Regime::Above => self.contact += 1,
            Regime::Below => {}
        }
    }

    /// The statistics (None when no step fell in the window).
    pub fn finish(&self) -> Option<LinkStats> {
        if self.n == 0 {
            return None;
        }
        let n = self.n as f64;
        let my = self.sy / n;
        let var = (self.syy / n - my * my).max(0.0);
        let cov = self.sfy / n - (self.sf / n) * my;
        Some(LinkStats {
            steps: self.n,
            soft_fraction: self.soft as f64 / n,
            contact_fraction: self.contact as f64 / n,
            mean_y_m: self.y_ref + my,
            rms_y_m: var.sqrt(),
            keq_n_m: if var > 0.0 { cov / var } else { f64::NAN },
        })
    }
}
