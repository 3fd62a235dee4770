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

/// The unit vector x minimizing ‖A x‖ (the right singular vector of the smallest singular value)
/// and the singular values in increasing order. Accurate to rounding even when A is nearly rank
/// deficient, unlike the normal equations, which square the condition number.
pub(crate) fn null_vector(
    a: &nalgebra::DMatrix<f64>,
) -> Option<(nalgebra::DVector<f64>, Vec<f64>)> {
    let a = if a.nrows() < a.ncols() {
        // Pad with zero rows so that the SVD returns a full set of right singular vectors.
        let mut p = nalgebra::DMatrix::<f64>::zeros(a.ncols(), a.ncols());
        p.view_mut((0, 0), (a.nrows(), a.ncols())).copy_from(a);
        p
    } else {
        a.clone()
    };
    let svd = a.svd(false, true);
    let vt = svd.v_t?;
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]));
    let x = vt.row(order[0]).transpose();
    Some((x, order.iter().map(|&i| svd.singular_values[i]).collect()))
}

/// A dense symmetric N×N matrix in row-major arrays, with an in-place Cholesky factorization
/// and triangular solves written for the estimator's hot path: contiguous inner loops that the
/// compiler vectorizes, no allocation, no zero-initialised temporaries.
#[derive(Debug, Clone)]
pub(crate) struct SymmetricArray<const N: usize> {
    pub a: [[f64; N]; N],
    /// 1 / L(i, i) after a factorization (multiplications instead of divisions on the
    /// dependency chains of the factorization and the solves).
    inv_diag: [f64; N],
}

impl<const N: usize> SymmetricArray<N> {
    pub fn zeros() -> Self {
        SymmetricArray {
            a: [[0.0; N]; N],
            inv_diag: [0.0; N],
        }
    }

    pub fn to_matrix(&self) -> SMatrix<f64, N, N> {
        SMatrix::<f64, N, N>::from_fn(|i, j| self.a[i][j])
    }

    /// Overwrites the lower triangle with L (A = L Lᵀ), after adding `shift` to the diagonal.
    /// Returns false if a pivot is not positive (A + shift·I not positive definite).
    #[inline(always)]
    pub fn cholesky_in_place(&mut self, shift: f64) -> bool {
        // Row-by-row (Cholesky–Banachiewicz) form: L(i, j) = (A(i, j) − L(i, :j)·L(j, :j)) / L(j, j),
        // each a dot product of two contiguous row prefixes with four accumulators.
        for i in 0..N {
            for j in 0..i {
                let (upper, lower) = self.a.split_at_mut(i);
                let (li, lj) = (&mut lower[0], &upper[j]);
                let s = li[j] - dot(&li[..j], &lj[..j]);
                li[j] = s * self.inv_diag[j];
            }
            let row = &mut self.a[i];
            let d = row[i] + shift - dot(&row[..i], &row[..i]);
            if !(d > 0.0 && d.is_finite()) {
                return false;
            }
            let l = d.sqrt();
            row[i] = l;
            self.inv_diag[i] = 1.0 / l;
        }
        true
    }

    /// Solves L Lᵀ x = b in place (after [`cholesky_in_place`](Self::cholesky_in_place)).
    #[inline(always)]
    pub fn cholesky_solve(&self, b: &mut [f64; N]) {
        for i in 0..N {
            let row = &self.a[i];
            b[i] = (b[i] - dot(&row[..i], &b[..i])) * self.inv_diag[i];
        }
        for i in (0..N).rev() {
            let row = &self.a[i];
            let xi = b[i] * self.inv_diag[i];
            b[i] = xi;
            for (bk, rk) in b[..i].iter_mut().zip(&row[..i]) {
                *bk -= rk * xi;
            }
        }
    }
}

/// A dot product with four independent accumulators, so that it vectorizes.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    if a.len() < 8 {
        // Short prefixes (the first rows of a factor): a plain loop beats the set-up of four lanes.
        return a.iter().zip(b).map(|(x, y)| x * y).sum();
    }
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

thread_local! {
    /// Inverse iterations run on this thread (a diagnostic for tests and profiling).
    static ITERATIONS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// How many steps of inverse iteration the estimators have run on this thread so far (a
/// diagnostic for tests and profiling: the warm start should need one or two per estimate).
pub fn inverse_iterations() -> u64 {
    ITERATIONS.with(|c| c.get())
}

/// A step of inverse iteration this small (unit vectors) is rounding: the iteration is done.
const ROUNDING_FLOOR: f64 = 1e-14;

/// Inverse iteration on `M + μ I` (μ a tiny positive shift that keeps the Cholesky factorization
/// defined when M is singular, as it is on exact data) from the warm start `x0`. Converges to the
/// eigenvector of the smallest eigenvalue at the rate (λ₁+μ)/(λ₂+μ) per iteration. Returns None
/// when the factorization fails or the iteration has not settled in `max_iter` steps; the caller
/// then falls back to [`smallest_eigenvector`]. `m` (lower triangle) is factorized in place.
#[inline(always)]
pub(crate) fn inverse_iteration_array<const N: usize>(
    m: &mut SymmetricArray<N>,
    x0: &[f64; N],
    max_iter: usize,
    tol: f64,
) -> Option<[f64; N]> {
    let trace: f64 = (0..N).map(|i| m.a[i][i]).sum();
    if !(trace.is_finite() && trace > 0.0) || !m.cholesky_in_place(trace * 1e-13) {
        return None;
    }
    let norm = |v: &[f64; N]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut x = *x0;
    let n0 = norm(&x);
    if !(n0 > 0.0 && n0.is_finite()) {
        return None;
    }
    x.iter_mut().for_each(|v| *v /= n0);
    let mut previous_change = f64::INFINITY;
    for _ in 0..max_iter {
        ITERATIONS.with(|c| c.set(c.get() + 1));
        let mut y = x;
        m.cholesky_solve(&mut y);
        let n = norm(&y);
        if !(n.is_finite() && n > 0.0) {
            return None;
        }
        let dot: f64 = y.iter().zip(&x).map(|(a, b)| a * b).sum();
        let s = if dot < 0.0 { -1.0 / n } else { 1.0 / n };
        let mut change = 0.0;
        for (yi, xi) in y.iter_mut().zip(&x) {
            *yi *= s;
            change += (*yi - xi) * (*yi - xi);
        }
        x = y;
        // Inverse iteration converges linearly with ratio ρ = λ₁/λ₂; the remaining error is
        // about change·ρ/(1 − ρ), with ρ estimated from two successive changes. A small change
        // alone is not enough: with nearly equal λ₁, λ₂ every step is small but far from done.
        // A change at the rounding floor is done whatever ρ (which is noise there).
        let change = change.sqrt();
        let rho = change / previous_change;
        let settled = previous_change.is_finite() && rho < 0.5 && change * rho / (1.0 - rho) < tol;
        if settled || change < ROUNDING_FLOOR {
            return Some(x);
        }
        previous_change = change;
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
        let mut arr = SymmetricArray::<9>::zeros();
        for i in 0..9 {
            for j in 0..9 {
                arr.a[i][j] = m[(i, j)];
            }
        }
        let mut s0 = [0.0; 9];
        s0.copy_from_slice(start.as_slice());
        let y = inverse_iteration_array(&mut arr, &s0, 50, 1e-14).expect("converges");
        let y = SVector::<f64, 9>::from_column_slice(&y);
        assert!((y - e).norm().min((y + e).norm()) < 1e-9);
    }

    #[test]
    fn cholesky_solve_solves() {
        let mut a = SMatrix::<f64, 6, 6>::from_fn(|i, j| {
            ((i + 2 * j) % 5) as f64 + if i == j { 6.0 } else { 0.0 }
        });
        a = a * a.transpose();
        let b = SVector::<f64, 6>::from_fn(|i, _| i as f64 - 2.0);
        let mut arr = SymmetricArray::<6>::zeros();
        for i in 0..6 {
            for j in 0..6 {
                arr.a[i][j] = a[(i, j)];
            }
        }
        assert!(arr.cholesky_in_place(0.0));
        let mut x = [0.0; 6];
        x.copy_from_slice(b.as_slice());
        arr.cholesky_solve(&mut x);
        let x = SVector::<f64, 6>::from_column_slice(&x);
        assert!((a * x - b).norm() < 1e-10);
    }
}
