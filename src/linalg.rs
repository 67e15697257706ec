//! Small dense linear-algebra helpers that nalgebra does not provide directly:
//! eigenvectors of a general real matrix (via the complex Schur form).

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
/// The complex Schur form `A = Q T Qᴴ` (T upper triangular) is computed by nalgebra; the
/// eigenvector of `T` for λ_k = T_kk solves the triangular system
/// `(T[..k,..k] − λ_k I) x = −T[..k, k]`, `x_k = 1`, and `v = Q x`.
/// Near-equal eigenvalues are guarded by a tiny shift (`ε‖T‖`), as LAPACK's `trevc` does.
pub fn eig(a: &DMatrix<f64>) -> Result<Eigen, LinalgError> {
    let n = a.nrows();
    let ac: DMatrix<Complex64> = a.map(|v| Complex64::new(v, 0.0));
    let schur = nalgebra::linalg::Schur::try_new(ac, f64::EPSILON, 100 * n.max(10))
        .ok_or(LinalgError::SchurNoConvergence(n))?;
    let (q, t) = schur.unpack();
    let norm = t
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let small = f64::EPSILON * norm;
    let values: Vec<Complex64> = (0..n).map(|k| t[(k, k)]).collect();
    let mut x_t = DMatrix::<Complex64>::zeros(n, n);
    let mut x = DVector::<Complex64>::zeros(n);
    for k in 0..n {
        let lambda = values[k];
        x.fill(Complex64::new(0.0, 0.0));
        x[k] = Complex64::new(1.0, 0.0);
        for i in (0..k).rev() {
            let mut s = t[(i, k)];
            for j in i + 1..k {
                s += t[(i, j)] * x[j];
            }
            let mut d = t[(i, i)] - lambda;
            if d.norm() < small {
                d = Complex64::new(small, 0.0);
            }
            x[i] = -s / d;
        }
        x_t.set_column(k, &x);
    }
    let mut vectors = q * x_t;
    for k in 0..n {
        let nrm = vectors.column(k).norm();
        if nrm > 0.0 {
            let mut col = vectors.column_mut(k);
            col /= Complex64::new(nrm, 0.0);
        }
    }
    Ok(Eigen { values, vectors })
}
