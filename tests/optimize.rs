//! The Nelder–Mead minimiser against functions with known minima.

use rotordx::optimize::{nelder_mead_2d, NelderMeadOptions};
use std::cell::Cell;

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Minimise with an evaluation cap; returns the minimum and the evaluations used.
fn minimise(f: impl Fn([f64; 2]) -> f64, x0: [f64; 2], cap: usize) -> ([f64; 2], f64, usize) {
    let n = Cell::new(0usize);
    let mut objective = |x: [f64; 2]| {
        n.set(n.get() + 1);
        f(x)
    };
    let keep_going = || n.get() < cap;
    let m = nelder_mead_2d(
        &mut objective,
        x0,
        None,
        &NelderMeadOptions::default(),
        &keep_going,
    );
    (m.x, m.f, n.get())
}

#[test]
fn finds_the_minimum_of_a_shifted_anisotropic_quadratic() {
    let truth = [1.5, -2.0];
    let f = |x: [f64; 2]| (x[0] - truth[0]).powi(2) + 3.0 * (x[1] - truth[1]).powi(2) + 0.25;
    let (x, fx, n) = minimise(f, [0.0, 0.0], 1000);
    assert!(dist(x, truth) < 1e-2, "x = {x:?} after {n} evaluations");
    assert!((fx - 0.25).abs() < 1e-4, "f = {fx}");
    assert!(n < 1000, "stopped at the tolerance, not the cap ({n})");
}

#[test]
fn finds_the_rosenbrock_minimum_from_the_classic_start() {
    let f = |x: [f64; 2]| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
    let (x, fx, n) = minimise(f, [-1.2, 1.0], 5000);
    assert!(
        dist(x, [1.0, 1.0]) < 1e-2,
        "x = {x:?}, f = {fx} after {n} evaluations"
    );
}

#[test]
fn the_budget_stops_the_search_and_infinite_values_are_avoided() {
    // Infinite outside the unit disc around (0.5, 0.5): the minimum inside is still found.
    let f = |x: [f64; 2]| {
        let r2 = (x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2);
        if r2 > 1.0 {
            f64::INFINITY
        } else {
            (x[0] - 0.7).powi(2) + (x[1] - 0.2).powi(2)
        }
    };
    let (x, _, _) = minimise(f, [0.4, 0.4], 2000);
    assert!(dist(x, [0.7, 0.2]) < 1e-2, "x = {x:?}");
    // Three evaluations build the simplex; one iteration takes at most four more.
    let (_, _, n) = minimise(f, [0.4, 0.4], 5);
    assert!(n < 5 + 4, "{n} evaluations");
}
