//! The paper's linear estimate of the trifocal tensor from point triplets (eq. 3): 27 unknowns,
//! Hartley normalization in each view, either by the SVD of the design matrix
//! ([`TrifocalTensor::estimate`], accurate to rounding) or, in the servo loop where two of the
//! three views are fixed, by the normal equations and warm-started inverse iteration
//! ([`TensorEstimator`], no allocation per step, with an AVX2 kernel chosen at run time).

use crate::estimate::{check_finite, check_pairs, check_third_view};
use crate::linalg::{inverse_iteration_array, smallest_eigenvector, SymmetricArray};
use crate::{
    skew, CheckedPoints, GeometryError, HartleyNormalization, Mat3, TrifocalTensor, Vec3,
    WeightedTensorEstimator,
};

impl TrifocalTensor {
    /// Linear estimation from ≥ 7 point triplets (eq. 3) with Hartley normalization in each view,
    /// by the SVD of the 9n × 27 design matrix (accurate to rounding even for 7 points). The
    /// result has an arbitrary scale and sign (eq. 11). The servo loop uses the faster
    /// [`TensorEstimator`] instead.
    ///
    /// ```
    /// use geometry::{Pose, TrifocalTensor, Vec3};
    ///
    /// // Ten points seen from three cameras (the first is the canonical view).
    /// let points: Vec<Vec3> = (0..10)
    ///     .map(|k| Vec3::new(0.1 * (k % 4) as f64 - 0.15, 0.1 * (k / 4) as f64 - 0.1, 1.0 + 0.07 * (k % 3) as f64))
    ///     .collect();
    /// let second = Pose::from_thetau(Vec3::new(0.2, -0.1, 0.05), Vec3::new(0.05, 0.1, 0.0));
    /// let third = Pose::from_thetau(Vec3::new(-0.15, 0.05, 0.1), Vec3::new(0.0, -0.1, 0.08));
    /// let image = |p: &Pose| -> Vec<Vec3> {
    ///     points.iter().map(|x| { let c = p.transform(x); c / c.z }).collect()
    /// };
    /// let estimate = TrifocalTensor::estimate(&image(&Pose::identity()), &image(&second), &image(&third)).unwrap();
    /// // Eq. (1) of the true poses, up to scale and sign (eq. 11).
    /// let truth = TrifocalTensor::from_poses(&second, &third);
    /// assert!(estimate.distance_up_to_scale(&truth) < 1e-9);
    /// ```
    pub fn estimate(
        first: &[Vec3],
        second: &[Vec3],
        third: &[Vec3],
    ) -> Result<Self, GeometryError> {
        let n = first.len();
        check_pairs(
            n,
            second.len(),
            "points in the second view",
            TensorEstimator::MIN_POINTS,
        )?;
        check_pairs(
            n,
            third.len(),
            "points in the third view",
            TensorEstimator::MIN_POINTS,
        )?;
        for view in [first, second, third] {
            check_finite(view, "tensor estimation input")?;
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
        let vt = svd.v_t.ok_or(GeometryError::NonFinite { what: "SVD" })?;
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
            return Err(GeometryError::NonFinite {
                what: "tensor estimate",
            });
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
/// triplet have the normal matrix \[m_c\]×ᵀ\[m_c\]× ⊗ m* m*ᵀ ⊗ \[m_d\]×\[m_d\]×ᵀ, so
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
    /// Fewest point triplets of eq. (3): 26 equations for the 27 unknowns up to scale need 7.
    pub const MIN_POINTS: usize = 7;

    /// The estimator for the fixed first and third views' points (by index; ≥ 7, finite).
    ///
    /// Then one estimate per image of the moving view ([`WeightedTensorEstimator::estimate`]):
    ///
    /// ```
    /// use geometry::{Pose, TensorEstimator, TrifocalTensor, Vec3, WeightedTensorEstimator};
    ///
    /// let points: Vec<Vec3> = (0..9)
    ///     .map(|k| Vec3::new(0.15 * (k % 3) as f64 - 0.15, 0.15 * (k / 3) as f64 - 0.15, 0.9 + 0.1 * (k % 2) as f64))
    ///     .collect();
    /// let image = |p: &Pose| -> Vec<Vec3> {
    ///     points.iter().map(|x| { let c = p.transform(x); c / c.z }).collect()
    /// };
    /// let d_from_star = Pose::from_thetau(Vec3::new(-0.3, 0.1, 0.1), Vec3::new(0.0, 0.2, 0.1));
    /// // F* and Fd are fixed: built once, then one estimate per image of the moving camera.
    /// let mut estimator = TensorEstimator::new(&image(&Pose::identity()), &image(&d_from_star)).unwrap();
    /// let c_from_star = Pose::from_thetau(Vec3::new(0.1, 0.05, -0.1), Vec3::new(0.1, -0.1, 0.0));
    /// let mut current: Vec<Option<Vec3>> = image(&c_from_star).into_iter().map(Some).collect();
    /// current[4] = None; // a point the tracker lost
    /// let t = estimator.estimate(&current).unwrap();
    /// assert!(t.distance_up_to_scale(&TrifocalTensor::from_poses(&c_from_star, &d_from_star)) < 1e-7);
    /// ```
    pub fn new(first: &[Vec3], third: &[Vec3]) -> Result<Self, GeometryError> {
        check_third_view(first, third, Self::MIN_POINTS)?;
        check_finite(first, "tensor estimator input")?;
        check_finite(third, "tensor estimator input")?;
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

    /// How many points the estimator was built with.
    pub fn len(&self) -> usize {
        self.c_blocks.len()
    }

    /// Whether it was built with no point.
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

/// What one estimate's hot path reads: the constant blocks C_k, the points of the moving view
/// and their weights, its Hartley normalization, and the warm start.
#[derive(Clone, Copy)]
struct NormalInputs<'a> {
    c_blocks: &'a [[f64; 81]],
    second: &'a [Option<Vec3>],
    weights: Option<&'a [f64]>,
    h2: &'a HartleyNormalization,
    start: Option<&'a [f64; 27]>,
}

/// The hot path of one estimate: the lower blocks of N = Σ_k P(m̂_c,k) ⊗ C_k written into `nm`,
/// then warm-started inverse iteration (`nm` is kept for the fallback). Written as fixed-length
/// loops that the compiler vectorizes; it is compiled twice, for the baseline target and for AVX2+FMA (chosen at run time), since the
/// default x86-64 target has only 2-wide SSE2 vectors.
#[inline(always)]
fn normal_and_solve(inputs: &NormalInputs, nm: &mut SymmetricArray<27>) -> Option<[f64; 27]> {
    let NormalInputs {
        c_blocks,
        second,
        weights,
        h2,
        start,
    } = *inputs;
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
fn normal_and_solve_avx2(inputs: &NormalInputs, nm: &mut SymmetricArray<27>) -> Option<[f64; 27]> {
    normal_and_solve(inputs, nm)
}

fn normal_and_solve_dispatch(
    inputs: &NormalInputs,
    nm: &mut SymmetricArray<27>,
) -> Option<[f64; 27]> {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU supports the features the function was compiled for.
        return unsafe { normal_and_solve_avx2(inputs, nm) };
    }
    normal_and_solve(inputs, nm)
}

impl WeightedTensorEstimator for TensorEstimator {
    fn estimate_checked(&mut self, points: CheckedPoints) -> Result<TrifocalTensor, GeometryError> {
        let (second, weights) = (points.second(), points.weights());
        // Hartley's normalization of every measured point, weighted or not.
        let present = second.iter().flatten();
        let h2 = HartleyNormalization::from_points(present);
        let start = match (self.warm_start, self.warm, self.prior.take()) {
            (true, Some(w), _) => Some(w),
            (true, None, Some(t)) => Some(self.to_hatted(&t, &h2)),
            _ => None,
        };
        let mut nm = SymmetricArray::<27>::zeros();
        let inputs = NormalInputs {
            c_blocks: &self.c_blocks,
            second,
            weights,
            h2: &h2,
            start: start.as_ref(),
        };
        let solved = normal_and_solve_dispatch(&inputs, &mut nm);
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
            return Err(GeometryError::NonFinite {
                what: "tensor estimate",
            });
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
    const MIN_POINTS: usize = TensorEstimator::MIN_POINTS;
    const IN_FRONT: bool = false;
    fn len(&self) -> usize {
        self.c_blocks.len()
    }
    fn reset(&mut self) {
        TensorEstimator::reset(self)
    }
    // inverse iteration converges to the smallest eigenvector whatever the start
    type Start = ();
    fn start(&self) {}
    fn set_start(&mut self, _: ()) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::*;
    use crate::Pose;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn estimate_equals_eq1_up_to_scale(seed in any::<u64>(), n in 7usize..21) {
            let Some((f3, s3, pts)) = setup(seed, n) else { return Ok(()) };
            let [m1, m2, m3] = images(&f3, &s3, &pts);
            let est = TrifocalTensor::estimate(&m1, &m2, &m3).unwrap();
            let d = est.distance_up_to_scale(&tensor_of(&f3, &s3));
            prop_assert!(d < 1e-9, "distance {d}");
        }

        /// The servo's estimator (normal equations) equals eq. (1) up to scale on exact data; the
        /// normal matrix squares the condition number, hence 1e-8 rather than 1e-9.
        #[test]
        fn fast_estimator_equals_eq1_up_to_scale(seed in any::<u64>(), n in 8usize..21) {
            let Some((f3, s3, pts)) = setup(seed, n) else { return Ok(()) };
            let [m1, m2, m3] = images(&f3, &s3, &pts);
            let m2: Vec<Option<Vec3>> = m2.into_iter().map(Some).collect();
            let est = TensorEstimator::new(&m1, &m3).unwrap().estimate(&m2).unwrap();
            let d = est.distance_up_to_scale(&tensor_of(&f3, &s3));
            prop_assert!(d < 1e-8, "distance {d}");
        }

        /// The warm-started estimator agrees with the full eigen-solver along a motion, and
        /// both are as accurate as the SVD of eq. (3)'s design matrix (the accurate reference):
        /// their distance to the true tensor is the SVD's, within 5 % (+1e-8), on noisy data.
        #[test]
        fn warm_start_is_as_accurate_as_the_svd(seed in any::<u64>()) {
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
                let m2: Vec<Vec3> = pts.iter().map(|x| {
                    project(&pose, x) + Vec3::new(g.uniform(-1e-3, 1e-3), g.uniform(-1e-3, 1e-3), 0.0)
                }).collect();
                let measured: Vec<Option<Vec3>> = m2.iter().copied().map(Some).collect();
                let a = warm.estimate(&measured).unwrap();
                let b = cold.estimate(&measured).unwrap();
                prop_assert!(a.distance_up_to_scale(&b) < 1e-8, "warm vs cold {}", a.distance_up_to_scale(&b));
                let truth = tensor_of(&f3, &pose);
                let svd = TrifocalTensor::estimate(&m1, &m2, &m3).unwrap();
                let reference = svd.distance_up_to_scale(&truth);
                for (name, t) in [("warm", &a), ("cold", &b)] {
                    let d = t.distance_up_to_scale(&truth);
                    prop_assert!(
                        d <= 1.05 * reference + 1e-8,
                        "{} estimate {:.3e} from the truth, the SVD {:.3e}", name, d, reference
                    );
                }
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
