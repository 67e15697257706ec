//! Derivative-free minimisation: the Nelder–Mead simplex in two dimensions, as stage 2 of
//! [`crate::identify`] uses it on simulations (each evaluation costs a simulation, so the
//! caller decides when to stop).

/// Options of [`nelder_mead_2d`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NelderMeadOptions {
    /// Offset of the two further vertices of the start simplex from `x0`, along each axis.
    pub step: f64,
    /// Stop when the worst and the best vertex differ by less than `rel_tol · |f_best|`
    /// (with |f_best| floored at 1e-9).
    pub rel_tol: f64,
}

impl Default for NelderMeadOptions {
    fn default() -> Self {
        Self {
            step: 0.3,
            rel_tol: 1e-4,
        }
    }
}

/// The best vertex found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Minimum {
    /// Where.
    pub x: [f64; 2],
    /// The objective there.
    pub f: f64,
}

/// Minimise `objective` by Nelder–Mead (reflection 1, expansion 2, contraction 0.5,
/// shrink 0.5) from the simplex `x0`, `x0 + step·e₁`, `x0 + step·e₂`. `f0` is the objective
/// at `x0` when the caller already has it. Before each iteration `keep_going()` is asked
/// (a time or evaluation budget); the search also stops at the tolerance. A non-finite
/// objective value counts as worse than every finite one.
pub fn nelder_mead_2d(
    objective: &mut dyn FnMut([f64; 2]) -> f64,
    x0: [f64; 2],
    f0: Option<f64>,
    options: &NelderMeadOptions,
    keep_going: &dyn Fn() -> bool,
) -> Minimum {
    let f0 = f0.unwrap_or_else(|| objective(x0));
    let s = options.step;
    let mut simplex = [x0, [x0[0] + s, x0[1]], [x0[0], x0[1] + s]];
    let mut f = [f0, objective(simplex[1]), objective(simplex[2])];
    while keep_going() {
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&a, &b| f[a].total_cmp(&f[b]));
        let [b, m, w] = idx;
        if (f[w] - f[b]).abs() < options.rel_tol * f[b].abs().max(1e-9) {
            break;
        }
        let c = [
            (simplex[b][0] + simplex[m][0]) / 2.0,
            (simplex[b][1] + simplex[m][1]) / 2.0,
        ];
        let at =
            |t: f64, worst: [f64; 2]| [c[0] + t * (worst[0] - c[0]), c[1] + t * (worst[1] - c[1])];
        let xr = at(-1.0, simplex[w]);
        let fr = objective(xr);
        if fr < f[b] {
            let xe = at(-2.0, simplex[w]);
            let fe = objective(xe);
            if fe < fr {
                simplex[w] = xe;
                f[w] = fe;
            } else {
                simplex[w] = xr;
                f[w] = fr;
            }
        } else if fr < f[m] {
            simplex[w] = xr;
            f[w] = fr;
        } else {
            let xc = at(0.5, simplex[w]);
            let fc = objective(xc);
            if fc < f[w] {
                simplex[w] = xc;
                f[w] = fc;
            } else {
                for i in [m, w] {
                    simplex[i] = [
                        (simplex[i][0] + simplex[b][0]) / 2.0,
                        (simplex[i][1] + simplex[b][1]) / 2.0,
                    ];
                    f[i] = objective(simplex[i]);
                }
            }
        }
    }
    let best = (0..3).min_by(|&a, &b| f[a].total_cmp(&f[b])).unwrap_or(0);
    Minimum {
        x: simplex[best],
        f: f[best],
    }
}
