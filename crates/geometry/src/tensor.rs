//! The trifocal tensor (§2.2): its construction from poses (eq. 1, 13, 15, 61), the incidence
//! relation of point triplets (eq. 3, 12, 16), its linear estimation from ≥ 7 triplets with
//! Hartley normalization in each view, and point transfer (eq. 16).
//!
//! Views are named *first* (the canonical view, `[I | 0]`), *second* and *third*. In the paper's
//! online tensor T(t) they are F*, Fc and Fd; in T* (eq. 15) they are F*, Fi and Fd; in Ti
//! (eq. 12–13) they are Fi, Fd and Fd.

use crate::linalg::{inverse_iteration_array, smallest_eigenvector, SymmetricArray};
use crate::normalize::HartleyNormalization;
use crate::pose::{skew, Pose};
use crate::{GeometryError, Mat3, Vec3};
use nalgebra::SVector;

/// A trifocal tensor as three 3×3 matrices T(1), T(2), T(3) (§2.1): `t[j]` is T(j+1), and
/// `t[j][(k, l)]` is the element T(jkl) on row k, column l.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrifocalTensor {
    pub t: [Mat3; 3],
}

impl TrifocalTensor {
    pub fn zeros() -> Self {
        TrifocalTensor {
            t: [Mat3::zeros(); 3],
        }
    }

    /// Eq. (1): T(j) = A(j) b₄ᵀ − a₄ B(j)ᵀ for the cameras [A | a₄] = second_from_first and
    /// [B | b₄] = third_from_first, with A(j), B(j) the j-th columns (so in the paper's notation
    /// T(j) = cR*(j) dt*ᵀ − ct* dR*ᵀ(j), where dR*ᵀ(j) is the transpose of the j-th column of dR*).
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
    /// T(j) = [x_j]×, where x_j is the j-th column of the essential matrix E = [t]× R between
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

    /// Eq. (3): [m₂]× (Σ_j m₁(j) T(j)) [m₃]×, which vanishes for a true point triplet.
    pub fn incidence(&self, m_first: &Vec3, m_second: &Vec3, m_third: &Vec3) -> Mat3 {
        skew(m_second) * self.contract(m_first) * skew(m_third)
    }

    pub fn scaled(&self, s: f64) -> Self {
        TrifocalTensor {
            t: [self.t[0] * s, self.t[1] * s, self.t[2] * s],
        }
    }

    pub fn norm_squared(&self) -> f64 {
        self.t.iter().map(|m| m.norm_squared()).sum()
    }

    pub fn dot(&self, other: &Self) -> f64 {
        (0..3).map(|j| self.t[j].dot(&other.t[j])).sum()
    }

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

    /// Linear estimation from ≥ 7 point triplets (eq. 3) with Hartley normalization in each view,
    /// by the SVD of the 9n × 27 design matrix (accurate to rounding even for 7 points). The
    /// result has an arbitrary scale and sign (eq. 11). The servo loop uses the faster
    /// [`TensorEstimator`] instead.
    pub fn estimate(
        first: &[Vec3],
        second: &[Vec3],
        third: &[Vec3],
    ) -> Result<Self, GeometryError> {
        let n = first.len();
        if second.len() != n || third.len() != n {
            return Err(GeometryError::Degenerate(
                "point lists of different lengths".into(),
            ));
        }
        if n < TensorEstimator::MIN_POINTS {
            return Err(GeometryError::TooFewPoints {
                needed: TensorEstimator::MIN_POINTS,
                got: n,
            });
        }
        if first
            .iter()
            .chain(second)
            .chain(third)
            .any(|p| !(p.iter().all(|x| x.is_finite()) && p.z != 0.0))
        {
            return Err(GeometryError::NonFinite("tensor estimation input"));
        }
        let (h1, h2, h3) = (
            HartleyNormalization::from_points(first),
            HartleyNormalization::from_points(second),
            HartleyNormalization::from_points(third),
        );
        // Row (k, s, t): Σ_{q,j,r} [m₂]×(s,q) m₁(j) [m₃]×(r,t) T(j)(q,r) = 0, unknown index 9q + 3j + r.
        let mut a = nalgebra::DMatrix::<f64>::zeros(9 * n.max(3), 27);
        for k in 0..n {
            let (m1, s2, s3) = (
                h1.apply(&first[k]),
                skew(&h2.apply(&second[k])),
                skew(&h3.apply(&third[k])),
            );
            for s in 0..3 {
                for t in 0..3 {
                    let row = 9 * k + 3 * s + t;
                    for q in 0..3 {
                        for j in 0..3 {
                            for r in 0..3 {
                                a[(row, 9 * q + 3 * j + r)] = s2[(s, q)] * m1[j] * s3[(r, t)];
                            }
                        }
                    }
                }
            }
        }
        let svd = a.svd(false, true);
        let vt = svd.v_t.ok_or(GeometryError::NonFinite("SVD"))?;
        let imin = (0..svd.singular_values.len())
            .min_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]))
            .unwrap_or(0);
        let x = vt.row(imin);
        let mut hat = TrifocalTensor::zeros();
        for q in 0..3 {
            for j in 0..3 {
                for r in 0..3 {
                    hat.t[j][(q, r)] = x[9 * q + 3 * j + r];
                }
            }
        }
        let t = TrifocalTensor::from_hatted(
            &hat,
            &h1.matrix(),
            &h2.inverse_matrix(),
            &h3.inverse_matrix().transpose(),
        );
        if !t.is_finite() {
            return Err(GeometryError::NonFinite("tensor estimate"));
        }
        Ok(t)
    }
}

/// `‖m‖² I − m mᵀ = [m]×ᵀ [m]×`, the Gram matrix of the rows of [m]×.
#[inline]
fn cross_gram(m: &Vec3) -> Mat3 {
    Mat3::identity() * m.norm_squared() - m * m.transpose()
}

/// Estimator of the tensor of eq. (3) when the first and third views are fixed (F* and Fd in the
/// servo loop) and only the second one (Fc) changes. Everything that depends on the fixed views
/// is computed once; a step only builds the 27×27 normal matrix from the current points and
/// finds its smallest eigenvector, by inverse iteration warm-started at the previous solution.
/// No allocation per step.
///
/// With the unknowns ordered τ[9q + 3j + r] = T(j)(q, r), the nine equations of eq. (3) for one
/// triplet have the normal matrix [m_c]×ᵀ[m_c]× ⊗ m* m*ᵀ ⊗ [m_d]×[m_d]×ᵀ, so
/// N = Σ_k P(m_c,k) ⊗ C_k with the constant C_k = m*_k m*_kᵀ ⊗ P(m_d,k).
#[derive(Debug, Clone)]
pub struct TensorEstimator {
    h1: HartleyNormalization,
    h3: HartleyNormalization,
    /// C_k = m̂* m̂*ᵀ ⊗ P(m̂_d) as row-major 9×9 arrays, index 9(3j + r) + (3j' + r').
    c_blocks: Vec<[f64; 81]>,
    /// The previous solution in hatted coordinates, unknowns τ[9q + 3j + r].
    warm: Option<[f64; 27]>,
    prior: Option<TrifocalTensor>,
    /// Use the warm start (true by default); off, every step runs the full eigen-solver.
    pub warm_start: bool,
}

impl TensorEstimator {
    pub const MIN_POINTS: usize = 7;

    pub fn new(first: &[Vec3], third: &[Vec3]) -> Result<Self, GeometryError> {
        if first.len() != third.len() {
            return Err(GeometryError::Degenerate(format!(
                "{} points in the first view, {} in the third",
                first.len(),
                third.len()
            )));
        }
        if first.len() < Self::MIN_POINTS {
            return Err(GeometryError::TooFewPoints {
                needed: Self::MIN_POINTS,
                got: first.len(),
            });
        }
        if first
            .iter()
            .chain(third)
            .any(|p| !(p.iter().all(|x| x.is_finite()) && p.z != 0.0))
        {
            return Err(GeometryError::NonFinite("tensor estimator input"));
        }
        let h1 = HartleyNormalization::from_points(first);
        let h3 = HartleyNormalization::from_points(third);
        let c_blocks = first
            .iter()
            .zip(third)
            .map(|(m1, m3)| {
                let a = h1.apply(m1);
                let c = (a * a.transpose()).kronecker(&cross_gram(&h3.apply(m3)));
                let mut out = [0.0; 81];
                for (i, v) in out.iter_mut().enumerate() {
                    *v = c[(i / 9, i % 9)];
                }
                out
            })
            .collect();
        Ok(TensorEstimator {
            h1,
            h3,
            c_blocks,
            warm: None,
            prior: None,
            warm_start: true,
        })
    }

    pub fn len(&self) -> usize {
        self.c_blocks.len()
    }

    pub fn is_empty(&self) -> bool {
        self.c_blocks.is_empty()
    }

    /// Forget the previous solution (the next step runs the full eigen-solver).
    pub fn reset(&mut self) {
        self.warm = None;
        self.prior = None;
    }

    /// A prior guess of the next tensor (e.g. T* of eq. 15 before the first step, when the
    /// current view is the initial one): used as the warm start of the next estimate.
    pub fn set_prior(&mut self, tensor: &TrifocalTensor) {
        self.prior = Some(*tensor);
        self.warm = None;
    }

    /// One estimate from the points of the second view, by index (None = not measured).
    pub fn estimate(&mut self, second: &[Option<Vec3>]) -> Result<TrifocalTensor, GeometryError> {
        self.estimate_with(second, None)
    }

    /// A weighted estimate: the nine equations of eq. (3) of point k weigh `weights[k]` (≥ 0,
    /// finite) in the least squares, N = Σ_k w_k P(m̂_c,k) ⊗ C_k (the step of an M-estimator,
    /// see [`crate::robust`]). Points of zero weight count as not measured.
    pub fn estimate_weighted(
        &mut self,
        second: &[Option<Vec3>],
        weights: &[f64],
    ) -> Result<TrifocalTensor, GeometryError> {
        crate::robust::check_weights(weights, self.c_blocks.len())?;
        let used = second
            .iter()
            .zip(weights)
            .filter(|(m, w)| m.is_some() && **w > 0.0)
            .count();
        if used < Self::MIN_POINTS {
            return Err(GeometryError::TooFewPoints {
                needed: Self::MIN_POINTS,
                got: used,
            });
        }
        self.estimate_with(second, Some(weights))
    }

    fn estimate_with(
        &mut self,
        second: &[Option<Vec3>],
        weights: Option<&[f64]>,
    ) -> Result<TrifocalTensor, GeometryError> {
        if second.len() != self.c_blocks.len() {
            return Err(GeometryError::Degenerate(format!(
                "{} measured points for {} reference points",
                second.len(),
                self.c_blocks.len()
            )));
        }
        let present = second.iter().flatten();
        let n = present.clone().count();
        if n < Self::MIN_POINTS {
            return Err(GeometryError::TooFewPoints {
                needed: Self::MIN_POINTS,
                got: n,
            });
        }
        if present
            .clone()
            .any(|p| !(p.iter().all(|x| x.is_finite()) && p.z != 0.0))
        {
            return Err(GeometryError::NonFinite("measured points"));
        }
        let h2 = HartleyNormalization::from_points(present);
        let start = match (self.warm_start, self.warm, self.prior.take()) {
            (true, Some(w), _) => Some(w),
            (true, None, Some(t)) => Some(self.to_hatted(&t, &h2)),
            _ => None,
        };
        let mut nm = SymmetricArray::<27>::zeros();
        let solved = normal_and_solve_dispatch(
            &self.c_blocks,
            second,
            weights,
            &h2,
            start.as_ref(),
            &mut nm,
        );
        let x = match solved {
            Some(x) => x,
            None => {
                // Full eigen-solver on the (mirrored) normal matrix.
                for i in 0..27 {
                    for j in i + 1..27 {
                        nm.a[i][j] = nm.a[j][i];
                    }
                }
                let (v, _) = smallest_eigenvector(&nm.to_matrix());
                let mut x = [0.0; 27];
                x.copy_from_slice(v.as_slice());
                x
            }
        };
        if !x.iter().all(|v| v.is_finite()) {
            return Err(GeometryError::NonFinite("tensor estimate"));
        }
        self.warm = Some(x);
        let mut hat = TrifocalTensor::zeros();
        for q in 0..3 {
            for j in 0..3 {
                for r in 0..3 {
                    hat.t[j][(q, r)] = x[9 * q + 3 * j + r];
                }
            }
        }
        Ok(TrifocalTensor::from_hatted(
            &hat,
            &self.h1.matrix(),
            &h2.inverse_matrix(),
            &self.h3.inverse_matrix().transpose(),
        ))
    }

    /// T̂(r) = Σ_i H₁⁻¹(i, r) H₂ T(i) H₃ᵀ, the inverse of [`TrifocalTensor::from_hatted`], as the
    /// estimator's unknown vector.
    fn to_hatted(&self, t: &TrifocalTensor, h2: &HartleyNormalization) -> [f64; 27] {
        let h1i = self.h1.inverse_matrix();
        let (h2m, h3t) = (h2.matrix(), self.h3.matrix().transpose());
        let mut x = [0.0; 27];
        for r in 0..3 {
            let m = t.t[0] * h1i[(0, r)] + t.t[1] * h1i[(1, r)] + t.t[2] * h1i[(2, r)];
            let m = h2m * m * h3t;
            for q in 0..3 {
                for rr in 0..3 {
                    x[9 * q + 3 * r + rr] = m[(q, rr)];
                }
            }
        }
        x
    }
}

/// The (q, q') index pairs of the lower 9×9 blocks of the 27×27 normal matrix.
const BLOCKS: [(usize, usize); 6] = [(0, 0), (1, 0), (1, 1), (2, 0), (2, 1), (2, 2)];

/// The hot path of one estimate: the lower blocks of N = Σ_k P(m̂_c,k) ⊗ C_k written into `nm`,
/// then warm-started inverse iteration (`nm` is kept for the fallback). Written as fixed-length
/// loops that the compiler vectorizes; it is compiled twice, for the baseline target and for AVX2+FMA (chosen at run time), since the
/// default x86-64 target has only 2-wide SSE2 vectors.
#[inline(always)]
fn normal_and_solve(
    c_blocks: &[[f64; 81]],
    second: &[Option<Vec3>],
    weights: Option<&[f64]>,
    h2: &HartleyNormalization,
    start: Option<&[f64; 27]>,
    nm: &mut SymmetricArray<27>,
) -> Option<[f64; 27]> {
    // Accumulate the six 9×9 blocks contiguously (81-wide axpys vectorize well), then scatter.
    let mut blocks = [[0.0f64; 81]; 6];
    for (k, (m2, c)) in second.iter().zip(c_blocks).enumerate() {
        let Some(m2) = m2 else { continue };
        let weight = weights.map_or(1.0, |w| w[k]);
        if weight == 0.0 {
            continue;
        }
        let p = cross_gram(&h2.apply(m2)) * weight;
        for ((q, qq), block) in BLOCKS.iter().zip(blocks.iter_mut()) {
            let w = p[(*q, *qq)];
            for (b, ci) in block.iter_mut().zip(c) {
                *b += w * ci;
            }
        }
    }
    for ((q, qq), block) in BLOCKS.iter().zip(&blocks) {
        for a in 0..9 {
            nm.a[9 * q + a][9 * qq..9 * qq + 9].copy_from_slice(&block[9 * a..9 * a + 9]);
        }
    }
    let start = start?;
    let mut factor = nm.clone();
    inverse_iteration_array(&mut factor, start, 8, 1e-12)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn normal_and_solve_avx2(
    c_blocks: &[[f64; 81]],
    second: &[Option<Vec3>],
    weights: Option<&[f64]>,
    h2: &HartleyNormalization,
    start: Option<&[f64; 27]>,
    nm: &mut SymmetricArray<27>,
) -> Option<[f64; 27]> {
    normal_and_solve(c_blocks, second, weights, h2, start, nm)
}

fn normal_and_solve_dispatch(
    c_blocks: &[[f64; 81]],
    second: &[Option<Vec3>],
    weights: Option<&[f64]>,
    h2: &HartleyNormalization,
    start: Option<&[f64; 27]>,
    nm: &mut SymmetricArray<27>,
) -> Option<[f64; 27]> {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU supports the features the function was compiled for.
        return unsafe { normal_and_solve_avx2(c_blocks, second, weights, h2, start, nm) };
    }
    normal_and_solve(c_blocks, second, weights, h2, start, nm)
}

/// Eq. (16): point transfer. Given the tensor of views (first, second, third) and a point seen in
/// the second and third views, the least-squares point m of the first view that satisfies
/// [m₂]× (Σ_j m(j) T(j)) [m₃]× = 0, returned with unit third coordinate. None when the system is
/// degenerate (no parallax between the second and third views, or a point at infinity).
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
pub(crate) mod testutil {
    use super::*;

    /// A small deterministic generator for property tests (SplitMix64).
    pub struct Gen(pub u64);
    impl Gen {
        pub fn next_f64(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
        pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
            a + (b - a) * self.next_f64()
        }
        pub fn vec3(&mut self, r: f64) -> Vec3 {
            Vec3::new(
                self.uniform(-r, r),
                self.uniform(-r, r),
                self.uniform(-r, r),
            )
        }
        pub fn pose(&mut self, t: f64, angle: f64) -> Pose {
            let axis = self.vec3(1.0).normalize();
            Pose::from_thetau(self.vec3(t), axis * self.uniform(0.0, angle))
        }
    }

    /// A random non-planar scene in front of the world frame (world = third view).
    pub fn scene(g: &mut Gen, n: usize) -> Vec<Vec3> {
        (0..n)
            .map(|_| {
                Vec3::new(
                    g.uniform(-0.3, 0.3),
                    g.uniform(-0.3, 0.3),
                    g.uniform(0.7, 1.3),
                )
            })
            .collect()
    }

    pub fn project(p: &Pose, x: &Vec3) -> Vec3 {
        let c = p.transform(x);
        c / c.z
    }

    /// Poses of the first and second views relative to the third one (the world) and `n`
    /// points, None unless every point is in front of all three cameras.
    pub fn setup(seed: u64, n: usize) -> Option<(Pose, Pose, Vec<Vec3>)> {
        let mut g = Gen(seed);
        let first_from_third = g.pose(0.4, 0.6);
        let second_from_third = g.pose(0.4, 0.6);
        let pts = scene(&mut g, n);
        let ok = pts.iter().all(|x| {
            first_from_third.transform(x).z > 0.2 && second_from_third.transform(x).z > 0.2
        });
        ok.then_some((first_from_third, second_from_third, pts))
    }
}

#[cfg(test)]
mod tests {
    use super::testutil::*;
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Eq. (3) holds on the tensor of eq. (1) for true point triplets.
        #[test]
        fn incidence_holds_on_true_points(seed in any::<u64>()) {
            let Some((f3, s3, pts)) = setup(seed, 10) else { return Ok(()) };
            let third_from_first = f3.inverse();
            let second_from_first = s3.compose(&third_from_first);
            let t = TrifocalTensor::from_poses(&second_from_first, &third_from_first);
            for x in &pts {
                let r = t.incidence(&project(&f3, x), &project(&s3, x), &(x / x.z));
                prop_assert!(r.norm() < 1e-12, "residual {}", r.norm());
            }
        }

        /// The linear estimate equals eq. (1) up to scale on exact data, for 7 to 20 points.
        #[test]
        fn estimate_equals_eq1_up_to_scale(seed in any::<u64>(), n in 7usize..21) {
            let Some((f3, s3, pts)) = setup(seed, n) else { return Ok(()) };
            let third_from_first = f3.inverse();
            let truth = TrifocalTensor::from_poses(&s3.compose(&third_from_first), &third_from_first);
            let m1: Vec<Vec3> = pts.iter().map(|x| project(&f3, x)).collect();
            let m2: Vec<Vec3> = pts.iter().map(|x| project(&s3, x)).collect();
            let m3: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
            let est = TrifocalTensor::estimate(&m1, &m2, &m3).unwrap();
            let d = est.distance_up_to_scale(&truth);
            prop_assert!(d < 1e-9, "distance {d}");
        }

        /// The servo's estimator (normal equations) equals eq. (1) up to scale on exact data; the
        /// normal matrix squares the condition number, hence 1e-8 rather than 1e-9.
        #[test]
        fn fast_estimator_equals_eq1_up_to_scale(seed in any::<u64>(), n in 8usize..21) {
            let Some((f3, s3, pts)) = setup(seed, n) else { return Ok(()) };
            let third_from_first = f3.inverse();
            let truth = TrifocalTensor::from_poses(&s3.compose(&third_from_first), &third_from_first);
            let m1: Vec<Vec3> = pts.iter().map(|x| project(&f3, x)).collect();
            let m2: Vec<Option<Vec3>> = pts.iter().map(|x| Some(project(&s3, x))).collect();
            let m3: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
            let est = TensorEstimator::new(&m1, &m3).unwrap().estimate(&m2).unwrap();
            let d = est.distance_up_to_scale(&truth);
            prop_assert!(d < 1e-8, "distance {d}");
        }

        /// The warm-started estimator agrees with the full eigen-solver along a motion.
        #[test]
        fn warm_start_agrees_with_the_full_eigensolver(seed in any::<u64>()) {
            let Some((f3, s3, pts)) = setup(seed, 9) else { return Ok(()) };
            let m1: Vec<Vec3> = pts.iter().map(|x| project(&f3, x)).collect();
            let m3: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
            let mut warm = TensorEstimator::new(&m1, &m3).unwrap();
            let mut cold = warm.clone();
            cold.warm_start = false;
            let mut g = Gen(seed ^ 0xabc);
            let mut pose = s3;
            for _ in 0..5 {
                pose = Pose::exp(&crate::Twist::new(g.vec3(0.05), g.vec3(0.05)), 1.0).compose(&pose);
                let m2: Vec<Option<Vec3>> = pts.iter().map(|x| {
                    let p = project(&pose, x);
                    Some(p + Vec3::new(g.uniform(-1e-3, 1e-3), g.uniform(-1e-3, 1e-3), 0.0))
                }).collect();
                let a = warm.estimate(&m2).unwrap();
                let b = cold.estimate(&m2).unwrap();
                // Both solve the normal equations of eq. (3); against the SVD of the design
                // matrix (the accurate reference) they lose digits to the squared conditioning
                // on noisy 9-point data (usually < 1e-8, up to ~1e-4 in rare geometries), which
                // is one reason the default estimator is the constrained one.
                prop_assert!(a.distance_up_to_scale(&b) < 1e-8, "warm vs cold {}", a.distance_up_to_scale(&b));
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
            let third_from_first = f3.inverse();
            let t = TrifocalTensor::from_poses(&s3.compose(&third_from_first), &third_from_first);
            prop_assume!(s3.translation.norm() > 0.05);
            for x in &pts {
                let m = transfer_point(&t, &project(&s3, x), &(x / x.z)).unwrap();
                prop_assert!((m - project(&f3, x)).norm() < 1e-8);
            }
        }
    }

    #[test]
    fn too_few_points_is_an_error() {
        let p = vec![Vec3::new(0.0, 0.0, 1.0); 6];
        assert!(matches!(
            TensorEstimator::new(&p, &p),
            Err(GeometryError::TooFewPoints { .. })
        ));
    }
}
