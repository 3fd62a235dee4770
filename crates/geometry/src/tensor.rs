//! The trifocal tensor (§2.2): its construction from poses (eq. 1, 13, 15, 61), the incidence
//! relation of point triplets (eq. 3, 12, 16) and point transfer (eq. 16). Its estimation from
//! image points is in [`crate::TensorEstimator`] (eq. 3) and
//! [`crate::ConstrainedTensorEstimator`].
//!
//! Views are named *first* (the canonical view, `[I | 0]`), *second* and *third*. In the paper's
//! online tensor T(t) they are F*, Fc and Fd; in T* (eq. 15) they are F*, Fi and Fd; in Ti
//! (eq. 12–13) they are Fi, Fd and Fd.

use crate::{skew, Mat3, Pose, Vec3};
use nalgebra::SVector;

/// A trifocal tensor as three 3×3 matrices T(1), T(2), T(3) (§2.1): `t[j]` is T(j+1), and
/// `t[j][(k, l)]` is the element T(jkl) on row k, column l.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrifocalTensor {
    /// T(1), T(2), T(3): `t[j][(k, l)]` is T(jkl).
    pub t: [Mat3; 3],
}

impl TrifocalTensor {
    /// The zero tensor.
    pub fn zeros() -> Self {
        TrifocalTensor {
            t: [Mat3::zeros(); 3],
        }
    }

    /// Eq. (1): T(j) = A(j) b₄ᵀ − a₄ B(j)ᵀ for the cameras [A | a₄] = second_from_first and
    /// [B | b₄] = third_from_first, with A(j), B(j) the j-th columns (so in the paper's notation
    /// T(j) = cR*(j) dt*ᵀ − ct* dR*ᵀ(j), where dR*ᵀ(j) is the transpose of the j-th column of dR*).
    ///
    /// ```
    /// use geometry::{Pose, TrifocalTensor, Vec3};
    ///
    /// // F* at the origin, Fc and Fd elsewhere: the tensor of eq. (1) among (F*, Fc, Fd).
    /// let c_from_star = Pose::from_thetau(Vec3::new(0.1, -0.2, 0.05), Vec3::new(0.1, 0.2, -0.1));
    /// let d_from_star = Pose::from_thetau(Vec3::new(-0.3, 0.1, 0.2), Vec3::new(-0.2, 0.1, 0.3));
    /// let t = TrifocalTensor::from_poses(&c_from_star, &d_from_star);
    /// // Eq. (3) vanishes on the images of any point.
    /// let x = Vec3::new(0.2, -0.1, 1.5);
    /// let image = |p: &Pose| {
    ///     let c = p.transform(&x);
    ///     c / c.z
    /// };
    /// let residual = t.incidence(&(x / x.z), &image(&c_from_star), &image(&d_from_star));
    /// assert!(residual.norm() < 1e-12);
    /// ```
    pub fn from_poses(second_from_first: &Pose, third_from_first: &Pose) -> Self {
        let a = second_from_first.rotation.matrix();
        let a4 = second_from_first.translation;
        let b = third_from_first.rotation.matrix();
        let b4 = third_from_first.translation;
        let mk = |j: usize| a.column(j) * b4.transpose() - a4 * b.column(j).transpose();
        TrifocalTensor {
            t: [mk(0), mk(1), mk(2)],
        }
    }

    /// Eq. (61): the tensor of views whose second and third frames coincide,
    /// T(j) = \[x_j\]×, where x_j is the j-th column of the essential matrix E = \[t\]× R between
    /// the first and the coincident view (eq. 62: x_j = t × R(j)).
    pub fn from_essential(e: &Mat3) -> Self {
        TrifocalTensor {
            t: [
                skew(&e.column(0).into_owned()),
                skew(&e.column(1).into_owned()),
                skew(&e.column(2).into_owned()),
            ],
        }
    }

    /// The inverse of [`from_essential`](Self::from_essential): E(j) = vex of the skew part of T(j).
    pub fn essential_of_coincident(&self) -> Mat3 {
        let vex = |m: &Mat3| {
            Vec3::new(
                m[(2, 1)] - m[(1, 2)],
                m[(0, 2)] - m[(2, 0)],
                m[(1, 0)] - m[(0, 1)],
            ) * 0.5
        };
        Mat3::from_columns(&[vex(&self.t[0]), vex(&self.t[1]), vex(&self.t[2])])
    }

    /// Σ_j m(j) T(j), the contraction with a point of the first view.
    #[inline]
    pub fn contract(&self, m_first: &Vec3) -> Mat3 {
        self.t[0] * m_first.x + self.t[1] * m_first.y + self.t[2] * m_first.z
    }

    /// Eq. (3): \[m₂\]× (Σ_j m₁(j) T(j)) \[m₃\]×, which vanishes for a true point triplet.
    pub fn incidence(&self, m_first: &Vec3, m_second: &Vec3, m_third: &Vec3) -> Mat3 {
        skew(m_second) * self.contract(m_first) * skew(m_third)
    }

    /// The tensor times `s` (the tensor is defined up to scale, eq. 11).
    pub fn scaled(&self, s: f64) -> Self {
        TrifocalTensor {
            t: [self.t[0] * s, self.t[1] * s, self.t[2] * s],
        }
    }

    /// The squared Frobenius norm Σ T(jkl)².
    pub fn norm_squared(&self) -> f64 {
        self.t.iter().map(|m| m.norm_squared()).sum()
    }

    /// The Frobenius inner product Σ T(jkl) U(jkl).
    pub fn dot(&self, other: &Self) -> f64 {
        (0..3).map(|j| self.t[j].dot(&other.t[j])).sum()
    }

    /// Whether every element is finite.
    pub fn is_finite(&self) -> bool {
        self.t.iter().all(|m| m.iter().all(|x| x.is_finite()))
    }

    /// Eq. (4): s = [T(11); T(12); T(13); …; T(33)], the columns T(jl) stacked (27 elements).
    pub fn to_vector(&self) -> SVector<f64, 27> {
        let mut s = SVector::<f64, 27>::zeros();
        for j in 0..3 {
            for l in 0..3 {
                for k in 0..3 {
                    s[9 * j + 3 * l + k] = self.t[j][(k, l)];
                }
            }
        }
        s
    }

    /// The distance between two tensors up to scale and sign: both are scaled to unit norm and
    /// the smaller of ‖a − b‖ and ‖a + b‖ is returned.
    pub fn distance_up_to_scale(&self, other: &Self) -> f64 {
        let a = self.scaled(1.0 / self.norm_squared().sqrt());
        let b = other.scaled(1.0 / other.norm_squared().sqrt());
        // Componentwise differences: 1 − a·b would lose half the digits to cancellation.
        let (mut d, mut s) = (0.0, 0.0);
        for j in 0..3 {
            d += (a.t[j] - b.t[j]).norm_squared();
            s += (a.t[j] + b.t[j]).norm_squared();
        }
        d.min(s).sqrt()
    }

    /// Changes of image coordinates x̂₁ = H₁ x₁, x̂₂ = H₂ x₂, x̂₃ = H₃ x₃ act on the tensor as
    /// T(i) = H₂⁻¹ (Σ_r H₁(r,i) T̂(r)) H₃⁻ᵀ (Hartley and Zisserman 2003, §15.1.3); this maps a
    /// tensor T̂ estimated in hatted coordinates back to the original ones.
    pub fn from_hatted(hat: &Self, h1: &Mat3, h2_inv: &Mat3, h3_inv_t: &Mat3) -> Self {
        let mk = |i: usize| {
            let m = hat.t[0] * h1[(0, i)] + hat.t[1] * h1[(1, i)] + hat.t[2] * h1[(2, i)];
            h2_inv * m * h3_inv_t
        };
        TrifocalTensor {
            t: [mk(0), mk(1), mk(2)],
        }
    }
}

/// Eq. (16): point transfer. Given the tensor of views (first, second, third) and a point seen in
/// the second and third views, the least-squares point m of the first view that satisfies
/// \[m₂\]× (Σ_j m(j) T(j)) \[m₃\]× = 0, returned with unit third coordinate. None when the system is
/// degenerate (no parallax between the second and third views, or a point at infinity).
///
/// ```
/// use geometry::{transfer_point, Pose, TrifocalTensor, Vec3};
///
/// let second = Pose::from_thetau(Vec3::new(0.2, 0.0, 0.1), Vec3::new(0.0, 0.2, 0.0));
/// let third = Pose::from_thetau(Vec3::new(-0.2, 0.1, 0.0), Vec3::new(0.1, 0.0, -0.2));
/// let t = TrifocalTensor::from_poses(&second, &third);
/// let x = Vec3::new(0.1, 0.2, 1.2);
/// let image = |p: &Pose| {
///     let c = p.transform(&x);
///     c / c.z
/// };
/// // The point of the first view, from its images in the second and third.
/// let m = transfer_point(&t, &image(&second), &image(&third)).unwrap();
/// assert!((m - x / x.z).norm() < 1e-9);
/// ```
pub fn transfer_point(tensor: &TrifocalTensor, m_second: &Vec3, m_third: &Vec3) -> Option<Vec3> {
    let s2 = skew(m_second);
    let s3 = skew(m_third);
    let g = [
        s2 * tensor.t[0] * s3,
        s2 * tensor.t[1] * s3,
        s2 * tensor.t[2] * s3,
    ];
    let mut ata = Mat3::zeros();
    for a in 0..3 {
        for b in a..3 {
            let v = g[a].dot(&g[b]);
            ata[(a, b)] = v;
            ata[(b, a)] = v;
        }
    }
    let eig = ata.symmetric_eigen();
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    // A unique solution needs a one-dimensional null space: λ₁ ≪ λ₂.
    if !(eig.eigenvalues[idx[1]] > 1e-12 * eig.eigenvalues[idx[2]].max(1e-300)) {
        return None;
    }
    let m = eig.eigenvectors.column(idx[0]).into_owned();
    if m.z.abs() < 1e-9 * m.norm() {
        return None;
    }
    Some(m / m.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::*;
    use proptest::prelude::*;

    proptest! {
        /// Eq. (3) holds on the tensor of eq. (1) for true point triplets.
        #[test]
        fn incidence_holds_on_true_points(seed in any::<u64>()) {
            let Some((f3, s3, pts)) = setup(seed, 10) else { return Ok(()) };
            let t = tensor_of(&f3, &s3);
            for x in &pts {
                let r = t.incidence(&project(&f3, x), &project(&s3, x), &(x / x.z));
                prop_assert!(r.norm() < 1e-12, "residual {}", r.norm());
            }
        }


        /// Eq. (61): when the second and third frames coincide, eq. (1) is T(j) = [x_j]× with
        /// x_j the columns of the essential matrix [t]× R (eq. 62).
        #[test]
        fn coincident_views_give_skew_tensor(seed in any::<u64>()) {
            let mut g = Gen(seed);
            let p = g.pose(0.5, 1.0);
            let t = TrifocalTensor::from_poses(&p, &p);
            let e = skew(&p.translation) * p.rotation.matrix();
            let t61 = TrifocalTensor::from_essential(&e);
            for j in 0..3 {
                prop_assert!((t.t[j] - t61.t[j]).norm() < 1e-12, "T({}) = {} vs {}", j, t.t[j], t61.t[j]);
            }
            prop_assert!((t.essential_of_coincident() - e).norm() < 1e-12);
        }

        /// Eq. (16): transfer recovers the projection in the first view.
        #[test]
        fn transfer_recovers_first_view_point(seed in any::<u64>()) {
            let Some((f3, s3, pts)) = setup(seed, 6) else { return Ok(()) };
            let t = tensor_of(&f3, &s3);
            prop_assume!(s3.translation.norm() > 0.05);
            for x in &pts {
                let m = transfer_point(&t, &project(&s3, x), &(x / x.z)).unwrap();
                prop_assert!((m - project(&f3, x)).norm() < 1e-8);
            }
        }
    }
}
