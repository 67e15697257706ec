//! The loose pedestal as a force with a tangent (never a mutation of K).
//!
//! The vertical link force F(y) of the loose pedestal (y = pedestal displacement, up positive)
//! is piecewise linear in three regimes, each `F = k_r·y + f0_r`:
//!
//! ```text
//! regime      range          continuous law                 secant law (paper Eq. 1)
//! Below       y < 0          k_b·y                          k_b·y
//! Soft        0 ≤ y ≤ δ1     k_b1·y                         k_b1·y
//! Above       y > δ1         k_b1·δ1 + k_b·(y − δ1)         k_b·y   (jumps by (k_b−k_b1)·δ1 at δ1)
//! ```
//!
//! # References
//! Ma et al. (2011) Eq. (1); Goldman & Muszynska (1991) for the bilinear model.

use crate::model::LooseLaw;

/// Stiffness regime of the loose link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Regime {
    /// y < 0: the pedestal presses on the foundation (k_b).
    Below = 0,
    /// 0 ≤ y ≤ δ1: held by the non-loosened bolts only (k_b1).
    Soft = 1,
    /// y > δ1: against the bolt head (k_b).
    Above = 2,
}

impl Regime {
    /// All regimes in order.
    pub const ALL: [Regime; 3] = [Regime::Below, Regime::Soft, Regime::Above];
}

/// The piecewise-linear law of one loose link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoosePedestal {
    /// k_b (N/m).
    pub kb: f64,
    /// k_b1 (N/m).
    pub kb1: f64,
    /// δ1 (m).
    pub delta1: f64,
    /// Law.
    pub law: LooseLaw,
}

impl LoosePedestal {
    /// The regime that contains y.
    pub fn regime(&self, y: f64) -> Regime {
        if y < 0.0 {
            Regime::Below
        } else if y <= self.delta1 {
            Regime::Soft
        } else {
            Regime::Above
        }
    }

    /// `(k_r, f0_r)` of a regime: F = k_r·y + f0_r there.
    pub fn branch(&self, r: Regime) -> (f64, f64) {
        match (r, self.law) {
            (Regime::Below, _) => (self.kb, 0.0),
            (Regime::Soft, _) => (self.kb1, 0.0),
            (Regime::Above, LooseLaw::Continuous) => (self.kb, (self.kb1 - self.kb) * self.delta1),
            (Regime::Above, LooseLaw::Secant) => (self.kb, 0.0),
        }
    }

    /// Link force F(y) (N), positive pulling the pedestal down (restoring).
    pub fn force(&self, y: f64) -> f64 {
        let (k, f0) = self.branch(self.regime(y));
        k * y + f0
    }

    /// Tangent dF/dy (N/m) away from the kinks.
    pub fn tangent(&self, y: f64) -> f64 {
        self.branch(self.regime(y)).0
    }

    /// The boundary between two adjacent regimes (0 or δ1).
    pub fn boundary(&self, a: Regime, b: Regime) -> Option<f64> {
        match (a.min(b), a.max(b)) {
            (Regime::Below, Regime::Soft) => Some(0.0),
            (Regime::Soft, Regime::Above) => Some(self.delta1),
            _ => None,
        }
    }
}

/// Outcome of the exact scalar regime solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScalarSolution {
    /// Displacement y.
    pub y: f64,
    /// Regime used.
    pub regime: Regime,
    /// Remainder force g (N) on the right-hand side.
    pub g: f64,
    /// Regime iterations taken.
    pub iterations: u32,
    /// True when no regime was self-consistent and y was held on the boundary
    /// (the set-valued force of the secant law's jump).
    pub on_boundary: bool,
}

/// Solve `y = a + b·g(y)` exactly, with `g(y) = −(F(y) − k_ref·y)` the nonlinear remainder
/// force moved to the right-hand side, iterating on the regime from `start`.
///
/// In regime r, `y = (a − b·f0_r) / (1 + b·(k_r − k_ref))`. The iteration stops at the first
/// self-consistent regime; if it cycles, the solution sits on the boundary between the two
/// regimes visited last (y = boundary, g from the linear relation).
pub fn solve_scalar(
    law: &LoosePedestal,
    k_ref: f64,
    a: f64,
    b: f64,
    start: Regime,
) -> ScalarSolution {
    let mut r = start;
    let mut visited = [false; 3];
    let mut iterations = 0;
    loop {
        iterations += 1;
        visited[r as usize] = true;
        let (k, f0) = law.branch(r);
        let y = (a - b * f0) / (1.0 + b * (k - k_ref));
        let r_new = law.regime(y);
        if r_new == r {
            return ScalarSolution {
                y,
                g: -((k - k_ref) * y + f0),
                regime: r,
                iterations,
                on_boundary: false,
            };
        }
        if visited[r_new as usize] || iterations >= 4 {
            let (y, g) = match law.boundary(r, r_new) {
                Some(yb) if b != 0.0 => (yb, (yb - a) / b),
                _ => (y, -((k - k_ref) * y + f0)),
            };
            return ScalarSolution {
                y,
                g,
                regime: r,
                iterations,
                on_boundary: true,
            };
        }
        r = r_new;
    }
}
