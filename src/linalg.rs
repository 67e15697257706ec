//! Small dense linear-algebra helpers that nalgebra does not provide directly:
//! eigenvectors of a general real matrix (via the real Schur form).

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// Failure of a dense decomposition.
#[derive(Debug, thiserror::Error)]
pub enum LinalgError {
    /// The QR iteration of the Schur decomposition did not converge.
    #[error("Schur decomposition did not converge for a {0}×{0} matrix")]
    SchurNoConvergence(usize),
    /// A matrix was singular.
    #[error("{0} is singular")]
    Singular(&'static str),
}

impl LinalgError {
    /// A decomposition failure is an internal (numerical) failure.
    pub fn is_input(&self) -> bool {
        false
    }
}

/// Eigen-decomposition `A V = V Λ` of a real square matrix.
#[derive(Debug, Clone)]
pub struct Eigen {
    /// Eigenvalues λ_k.
    pub values: Vec<Complex64>,
    /// Eigenvectors as columns (unit 2-norm).
    pub vectors: DMatrix<Complex64>,
}

/// All eigenvalues and right eigenvectors of a real square matrix.
///
/// Real arithmetic: nalgebra's real Schur form `A = Q T Qᵀ`, T quasi-upper-triangular with
/// 1×1 blocks (real λ) and 2×2 blocks (a conjugate pair, or two real λ). For the block of
/// λ at rows `b..b+s` the eigenvector of `T` has `x = 0` below the block, `x_b…` a null
/// vector of `T_bb − λI` (2×2: `(t₁₂, λ − t₁₁)` or `(λ − t₂₂, t₂₁)`, the larger), and rows
/// above by block back-substitution
/// ```text
/// (T_ii − λ I) x_i = − Σ_{j > i} T_ij x_j        (1×1 or 2×2 complex solves)
/// ```
/// with near-zero pivots replaced by `ε‖T‖` (as LAPACK's `trevc`); `v = Q x`, unit 2-norm.
/// The vector of λ̄ is the conjugate of that of λ, so pairs are exact conjugates.
/// About 7× faster than a complex Schur form of the same matrix (benches/README.md).
pub fn eig(a: &DMatrix<f64>) -> Result<Eigen, LinalgError> {
    let n = a.nrows();
    let schur = nalgebra::linalg::Schur::try_new(a.clone(), f64::EPSILON, 100 * n.max(10))
        .ok_or(LinalgError::SchurNoConvergence(n))?;
    let (q, t) = schur.unpack();
    let norm = t
        .iter()
        .map(|z| z.abs())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let small = f64::EPSILON * norm;
    let zero = Complex64::new(0.0, 0.0);
    // Blocks: (start, size).
    let mut blocks = Vec::new();
    let mut i = 0;
    while i < n {
        let s = if i + 1 < n && t[(i + 1, i)] != 0.0 {
            2
        } else {
            1
        };
        blocks.push((i, s));
        i += s;
    }
    let mut values = vec![zero; n];
    for &(b, s) in &blocks {
        if s == 1 {
            values[b] = Complex64::new(t[(b, b)], 0.0);
        } else {
            let (p, r) = (t[(b, b)], t[(b + 1, b + 1)]);
            let half = 0.5 * (p + r);
            let disc = 0.25 * (p - r) * (p - r) + t[(b, b + 1)] * t[(b + 1, b)];
            let root = Complex64::new(disc, 0.0).sqrt();
            // Positive imaginary part first; real pairs larger first.
            values[b] = Complex64::new(half, 0.0) + root;
            values[b + 1] = Complex64::new(half, 0.0) - root;
        }
    }
    let guard = |d: Complex64| {
        if d.norm() < small {
            Complex64::new(small, 0.0)
        } else {
            d
        }
    };
    let mut xr = DMatrix::<f64>::zeros(n, n);
    let mut xi = DMatrix::<f64>::zeros(n, n);
    let mut x = DVector::<Complex64>::zeros(n);
    for (bi, &(b, s)) in blocks.iter().enumerate() {
        for k in b..b + s {
            let lambda = values[k];
            if k == b + 1 && values[b].im > 0.0 && (values[b].conj() - lambda).norm() <= small {
                // λ̄ of the pair: the conjugate vector.
                for r in 0..n {
                    xr[(r, k)] = xr[(r, b)];
                    xi[(r, k)] = -xi[(r, b)];
                }
                continue;
            }
            x.fill(zero);
            if s == 1 {
                x[b] = Complex64::new(1.0, 0.0);
            } else {
                let (t11, t12, t21, t22) =
                    (t[(b, b)], t[(b, b + 1)], t[(b + 1, b)], t[(b + 1, b + 1)]);
                let u = (Complex64::new(t12, 0.0), lambda - t11);
                let w = (lambda - t22, Complex64::new(t21, 0.0));
                let (p0, p1) = if u.0.norm() + u.1.norm() >= w.0.norm() + w.1.norm() {
                    u
                } else {
                    w
                };
                if p0.norm() + p1.norm() == 0.0 {
                    x[b + (k - b)] = Complex64::new(1.0, 0.0);
                } else {
                    x[b] = p0;
                    x[b + 1] = p1;
                }
            }
            for &(c, cs) in blocks[..bi].iter().rev() {
                let rhs = |row: usize, x: &DVector<Complex64>| -> Complex64 {
                    let mut acc = zero;
                    for j in c + cs..b + s {
                        acc += x[j] * t[(row, j)];
                    }
                    -acc
                };
                if cs == 1 {
                    let r = rhs(c, &x);
                    x[c] = r / guard(Complex64::new(t[(c, c)], 0.0) - lambda);
                } else {
                    let (r0, r1) = (rhs(c, &x), rhs(c + 1, &x));
                    let a11 = Complex64::new(t[(c, c)], 0.0) - lambda;
                    let a12 = Complex64::new(t[(c, c + 1)], 0.0);
                    let a21 = Complex64::new(t[(c + 1, c)], 0.0);
                    let a22 = Complex64::new(t[(c + 1, c + 1)], 0.0) - lambda;
                    let det = guard(a11 * a22 - a12 * a21);
                    x[c] = (r0 * a22 - a12 * r1) / det;
                    x[c + 1] = (a11 * r1 - a21 * r0) / det;
                }
            }
            for r in 0..n {
                xr[(r, k)] = x[r].re;
                xi[(r, k)] = x[r].im;
            }
        }
    }
    let (vr, vi) = (&q * xr, &q * xi);
    let mut vectors = DMatrix::from_fn(n, n, |r, c| Complex64::new(vr[(r, c)], vi[(r, c)]));
    for k in 0..n {
        let nrm = vectors.column(k).norm();
        if nrm > 0.0 {
            let mut col = vectors.column_mut(k);
            col /= Complex64::new(nrm, 0.0);
        }
    }
    Ok(Eigen { values, vectors })
}
