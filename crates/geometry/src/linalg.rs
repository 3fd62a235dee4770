//! Small dense linear algebra used by the estimators: the unit vector minimizing a positive
//! semi-definite quadratic form xᵀ N x (the homogeneous least-squares solution of the linear
//! estimators), by a full symmetric eigen-decomposition or by warm-started inverse iteration.

use nalgebra::{Const, DimMin, SMatrix, SVector};

/// The unit eigenvector of the smallest eigenvalue of a symmetric matrix, and that eigenvalue.
pub fn smallest_eigenvector<const N: usize>(m: &SMatrix<f64, N, N>) -> (SVector<f64, N>, f64)
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
    Const<N>: nalgebra::DimSub<nalgebra::U1>,
    nalgebra::DefaultAllocator:
        nalgebra::allocator::Allocator<<Const<N> as nalgebra::DimSub<nalgebra::U1>>::Output>,
{
    let eig = m.symmetric_eigen();
    let (mut imin, mut vmin) = (0, f64::INFINITY);
    for (i, &v) in eig.eigenvalues.iter().enumerate() {
        if v < vmin {
            vmin = v;
            imin = i;
        }
    }
    (eig.eigenvectors.column(imin).into_owned(), vmin)
}

/// Inverse iteration on `N + μ I` (μ a tiny positive shift that keeps the Cholesky factorization
/// defined when N is singular, as it is on exact data) from the warm start `x0`. Converges to the
/// eigenvector of the smallest eigenvalue at the rate (λ₁+μ)/(λ₂+μ) per iteration. Returns None
/// when the factorization fails or the iteration has not settled in `max_iter` steps; the caller
/// then falls back to [`smallest_eigenvector`].
pub fn inverse_iteration<const N: usize>(
    m: &SMatrix<f64, N, N>,
    x0: &SVector<f64, N>,
    max_iter: usize,
    tol: f64,
) -> Option<SVector<f64, N>> {
    let trace: f64 = (0..N).map(|i| m[(i, i)]).sum();
    if !(trace.is_finite() && trace > 0.0) {
        return None;
    }
    let mu = trace * 1e-13;
    let mut shifted = *m;
    for i in 0..N {
        shifted[(i, i)] += mu;
    }
    let chol = shifted.cholesky()?;
    let mut x = x0.normalize();
    for _ in 0..max_iter {
        let mut y = chol.solve(&x);
        let n = y.norm();
        if !(n.is_finite() && n > 0.0) {
            return None;
        }
        y /= n;
        if y.dot(&x) < 0.0 {
            y = -y;
        }
        let change = (y - x).norm();
        x = y;
        if change < tol {
            return Some(x);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, SVector};

    #[test]
    fn inverse_iteration_agrees_with_eigen() {
        // A PSD matrix with a clear smallest eigenvalue.
        let mut a = SMatrix::<f64, 12, 9>::zeros();
        for i in 0..12 {
            for j in 0..9 {
                a[(i, j)] =
                    ((i * 7 + j * 3) % 11) as f64 - 5.0 + 0.1 * (i as f64) * (j as f64).sin();
            }
        }
        let m = a.transpose() * a;
        let (e, _) = smallest_eigenvector(&m);
        let start = (e + SVector::<f64, 9>::repeat(0.05)).normalize();
        let x = inverse_iteration(&m, &start, 50, 1e-14).expect("converges");
        assert!((x - e).norm().min((x + e).norm()) < 1e-9);
    }
}
