//! Dense eigen-decomposition (`rotordx::linalg::eig`).
//!
//! References: (a) the defining identity `A V = V Λ` with the backward-stable tolerance
//! `C·ε·n·‖A‖` (C = 10, Frobenius norms, unit eigenvectors), on seeded random matrices;
//! (b) closed form: eigenvalues of `S D S⁻¹` with D block-diagonal of known 2×2 rotations
//! `[[σ, ω], [−ω, σ]]` (λ = σ ± jω) and real entries.

use nalgebra::DMatrix;
use num_complex::Complex64;
use rotordx::linalg::eig;

fn random(n: usize, seed: u64) -> DMatrix<f64> {
    let mut rng = crate::common::Rng::from_seed(seed);
    DMatrix::from_fn(n, n, |_, _| {
        (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    })
}

fn residual(a: &DMatrix<f64>) -> (f64, f64) {
    let n = a.nrows();
    let e = eig(a).unwrap();
    let ac = a.map(|v| Complex64::new(v, 0.0));
    let av = &ac * &e.vectors;
    let mut r = 0.0;
    for k in 0..n {
        for i in 0..n {
            r += (av[(i, k)] - e.vectors[(i, k)] * e.values[k]).norm_sqr();
        }
        let c = e.vectors.column(k).norm();
        assert!((c - 1.0).abs() < 1e-12, "column {k} norm {c}");
    }
    (r.sqrt(), f64::EPSILON * n as f64 * a.norm())
}

#[test]
fn eig_satisfies_av_equals_v_lambda_on_random_matrices() {
    for (n, seed) in [(1, 1), (2, 2), (5, 3), (20, 4), (80, 5), (160, 6), (161, 7)] {
        let a = random(n, seed);
        let (r, bound) = residual(&a);
        assert!(
            r <= 10.0 * bound,
            "n = {n}: ‖AV − VΛ‖ = {r:.2e} > 10·ε·n·‖A‖ = {:.2e}",
            10.0 * bound
        );
    }
}

#[test]
fn eig_finds_known_eigenvalues_and_exact_conjugate_pairs() {
    let n = 12;
    let pairs = [(-0.1, 3.0), (-2.0, 0.5), (0.0, 1.0), (-0.01, 40.0)];
    let reals = [-5.0, 2.0, 0.3, -0.7];
    let mut d = DMatrix::<f64>::zeros(n, n);
    let mut want: Vec<Complex64> = Vec::new();
    for (p, &(s, w)) in pairs.iter().enumerate() {
        let i = 2 * p;
        d[(i, i)] = s;
        d[(i + 1, i + 1)] = s;
        d[(i, i + 1)] = w;
        d[(i + 1, i)] = -w;
        want.push(Complex64::new(s, w));
        want.push(Complex64::new(s, -w));
    }
    for (r, &l) in reals.iter().enumerate() {
        d[(8 + r, 8 + r)] = l;
        want.push(Complex64::new(l, 0.0));
    }
    let s = random(n, 99) + DMatrix::identity(n, n) * 2.0;
    let a = &s * d * s.clone().try_inverse().unwrap();
    let e = eig(&a).unwrap();
    let key =
        |z: &Complex64| (z.re * 1e6).round() as i64 * 1_000_000_007 + (z.im * 1e6).round() as i64;
    let mut got = e.values.clone();
    got.sort_by_key(key);
    want.sort_by_key(key);
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).norm() <= 1e-9 * a.norm(), "{g} vs {w}");
    }
    // Conjugate pairs are exact conjugates, vectors too.
    for (k, l) in e.values.iter().enumerate() {
        if l.im > 0.0 {
            let j = e
                .values
                .iter()
                .position(|m| *m == l.conj())
                .unwrap_or_else(|| panic!("no exact conjugate of {l}"));
            for i in 0..n {
                assert_eq!(e.vectors[(i, j)], e.vectors[(i, k)].conj());
            }
        }
    }
}
