//! Estimation of the online tensor T(t) among F*, Fc and Fd when the pose of Fd relative to F*
//! is known, as it is in the trifocal law: F* is placed by Algorithm 1, so dR* and dt* are
//! constants of the task and only the current camera moves.
//!
//! Eq. (1) with the second camera unknown is linear in X = [cR* | ct*] (3×4):
//!
//! T(j) = X(:, j) dt*ᵀ − X(:, 4) dR*ᵀ(j),
//!
//! so the incidence relation of eq. (3), [m_c]× (Σ_j m*_j T(j)) [m_d]× = 0₃ₓ₃, reads for every
//! f ⊥ m_d
//!
//! [m_c]× X w_f = 0,   w_f = [(dt*ᵀ f) m*; −(dR* m*)ᵀ f]   (eq. 3 restricted to eq. 1),
//!
//! i.e. X w_f ∥ m_c. Summed over an orthonormal basis of m_d⊥ (projector P_d = I − m̂_d m̂_dᵀ)
//! and measured with the projector Π_c = I − m̂_c m̂_cᵀ (angular residuals, the same weight for
//! every point), the least-squares problem is min xᵀ N x over ‖x‖ = 1 with x = vec(X) row-major
//! and
//!
//! N = Σ_p Π_c,p ⊗ W_p,   W_p = Σ_f w_f w_fᵀ (4×4, fixed: it depends on m* and m_d only).
//!
//! This is the DLT of the current camera from the points reconstructed in F* (W_p has rank one
//! on exact data: w_f ∝ [Z*_p m*_p; 1]). It has 12 unknowns instead of the 27 of eq. (3), needs
//! 6 points instead of 7, is exact on exact data, and each step costs a 12×12 instead of a
//! 27×27 system. The estimate is a tensor of the form of eq. (1) by construction.

use crate::linalg::{inverse_iteration_array, null_vector, SymmetricArray};
use crate::pose::Pose;
use crate::tensor::TrifocalTensor;
use crate::{GeometryError, Mat3, Vec3};

/// The estimator of T(t) for a fixed first (F*) and third (Fd) view, with known third-from-first
/// pose (dR*, dt*, in any scale).
#[derive(Debug, Clone)]
pub struct ConstrainedTensorEstimator {
    /// W_p of every point, unit trace.
    w: Vec<[[f64; 4]; 4]>,
    /// w_f of every point for the two f of an orthonormal basis of m_d⊥ (W_p = Σ_f w_f w_fᵀ),
    /// for the accurate cold start.
    wf: Vec<[[f64; 4]; 2]>,
    dr_star: Mat3,
    /// dt*/‖dt*‖: the unknown ct* is solved for in units of ‖dt*‖, which balances the columns
    /// of the system whatever the scale of Algorithm 1.
    dt_unit: Vec3,
    dt_norm: f64,
    warm: Option<[f64; 12]>,
    /// Warm-start the estimate with the previous step's (inverse iteration), else a full
    /// eigen-decomposition every step.
    pub warm_start: bool,
}

impl ConstrainedTensorEstimator {
    /// Two equations per point for 11 degrees of freedom.
    pub const MIN_POINTS: usize = 6;

    /// From the points of the first (canonical) and third views, by index, and the pose of the
    /// third view relative to the first (X_3 = R X_1 + t).
    pub fn new(
        first: &[Vec3],
        third: &[Vec3],
        third_from_first: &Pose,
    ) -> Result<Self, GeometryError> {
        if first.len() != third.len() {
            return Err(GeometryError::Degenerate(
                "point lists of different lengths".into(),
            ));
        }
        if first.len() < Self::MIN_POINTS {
            return Err(GeometryError::TooFewPoints {
                needed: Self::MIN_POINTS,
                got: first.len(),
            });
        }
        let dr_star = third_from_first.rotation_matrix();
        let dt_star = third_from_first.translation;
        if !(dt_star.iter().chain(dr_star.iter()).all(|x| x.is_finite()))
            || first
                .iter()
                .chain(third)
                .any(|p| !p.iter().all(|x| x.is_finite()))
        {
            return Err(GeometryError::NonFinite("constrained estimator inputs"));
        }
        if dt_star.norm() < 1e-12 {
            return Err(GeometryError::Degenerate(
                "the first and third views share their centre: no depth, no tensor".into(),
            ));
        }
        let dt_norm = dt_star.norm();
        let dt_star = dt_star / dt_norm;
        let mut w = Vec::with_capacity(first.len());
        let mut wf = Vec::with_capacity(first.len());
        for (k, (ms, md)) in first.iter().zip(third).enumerate() {
            let Some((f1, f2)) = perpendicular_basis(md) else {
                return Err(GeometryError::Degenerate(format!("point {k}: zero vector")));
            };
            let g = dr_star * ms;
            // w_f = [(dt*ᵀ f) m*; −gᵀ f], g = dR* m*.
            let wvec = |f: &Vec3| {
                let a = dt_star.dot(f);
                [a * ms.x, a * ms.y, a * ms.z, -g.dot(f)]
            };
            let mut pair = [wvec(&f1), wvec(&f2)];
            let trace: f64 = pair.iter().flatten().map(|x| x * x).sum();
            if !(trace.is_finite() && trace > 1e-300) {
                return Err(GeometryError::Degenerate(format!(
                    "point {k} has no parallax between the first and third views"
                )));
            }
            let s = trace.sqrt().recip();
            pair.iter_mut().flatten().for_each(|x| *x *= s);
            let mut wp = [[0.0; 4]; 4];
            for (i, row) in wp.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = pair[0][i] * pair[0][j] + pair[1][i] * pair[1][j];
                }
            }
            w.push(wp);
            wf.push(pair);
        }
        Ok(ConstrainedTensorEstimator {
            w,
            wf,
            dr_star,
            dt_unit: dt_star,
            dt_norm,
            warm: None,
            warm_start: true,
        })
    }

    pub fn len(&self) -> usize {
        self.w.len()
    }

    pub fn is_empty(&self) -> bool {
        self.w.is_empty()
    }

    /// Forget the previous solution (the next step runs the full eigen-solver).
    pub fn reset(&mut self) {
        self.warm = None;
    }

    /// A guess of the next second-from-first pose (e.g. the initial one before the first step),
    /// used as the warm start of the next estimate.
    pub fn set_prior(&mut self, second_from_first: &Pose) {
        let r = second_from_first.rotation_matrix();
        let t = second_from_first.translation;
        let mut x = [0.0; 12];
        for k in 0..3 {
            for c in 0..3 {
                x[4 * k + c] = r[(k, c)];
            }
            x[4 * k + 3] = t[k] / self.dt_norm;
        }
        self.warm = Some(x);
    }

    /// Eq. (1) for X = [cR* | ct*/‖dt*‖] given as x = vec(X), row-major (the tensor of eq. 1
    /// divided by ‖dt*‖).
    pub fn tensor_of(&self, x: &[f64; 12]) -> TrifocalTensor {
        let mut t = TrifocalTensor::zeros();
        for j in 0..3 {
            for k in 0..3 {
                for l in 0..3 {
                    t.t[j][(k, l)] =
                        x[4 * k + j] * self.dt_unit[l] - x[4 * k + 3] * self.dr_star[(l, j)];
                }
            }
        }
        t
    }

    /// One estimate from the points of the second view, by index (None = not measured).
    pub fn estimate(&mut self, second: &[Option<Vec3>]) -> Result<TrifocalTensor, GeometryError> {
        if second.len() != self.w.len() {
            return Err(GeometryError::Degenerate(format!(
                "{} measured points for {} reference points",
                second.len(),
                self.w.len()
            )));
        }
        // The six blocks (k, k') of Σ_p Π_p ⊗ W_p with k ≥ k', each a 4×4 row-major array: every
        // update is a contiguous 16-wide axpy (vectorized).
        let mut blocks = [[0.0f64; 16]; 6];
        let mut count = 0;
        for (m, wp) in second.iter().zip(&self.w) {
            let Some(m) = m else { continue };
            let n2 = m.norm_squared();
            if !(n2.is_finite() && n2 > 0.0) {
                return Err(GeometryError::NonFinite("measured points"));
            }
            count += 1;
            let s = 1.0 / n2;
            // Π = I − m mᵀ/‖m‖², in the order of BLOCKS.
            let p = [
                1.0 - m.x * m.x * s,
                -m.y * m.x * s,
                1.0 - m.y * m.y * s,
                -m.z * m.x * s,
                -m.z * m.y * s,
                1.0 - m.z * m.z * s,
            ];
            let w: &[f64; 16] = wp.as_flattened().try_into().expect("4×4");
            for (block, pk) in blocks.iter_mut().zip(p) {
                for (b, wi) in block.iter_mut().zip(w) {
                    *b += pk * wi;
                }
            }
        }
        let mut nm = SymmetricArray::<12>::zeros();
        for ((k, kk), block) in BLOCKS.iter().zip(&blocks) {
            for c in 0..4 {
                nm.a[4 * k + c][4 * kk..4 * kk + 4].copy_from_slice(&block[4 * c..4 * c + 4]);
            }
        }
        if count < Self::MIN_POINTS {
            return Err(GeometryError::TooFewPoints {
                needed: Self::MIN_POINTS,
                got: count,
            });
        }
        let solved = match (self.warm_start, self.warm) {
            (true, Some(start)) => inverse_iteration_array(&mut nm, &start, 8, 1e-12),
            _ => None,
        };
        let x = match solved {
            Some(x) => x,
            None => self.cold(second)?,
        };
        if !x.iter().all(|v| v.is_finite()) {
            return Err(GeometryError::NonFinite("tensor estimate"));
        }
        self.warm = Some(x);
        Ok(self.tensor_of(&x))
    }

    /// The cold start: the SVD of the design matrix (rows (e ⊗ w_f)ᵀ for e in a basis of m_c⊥),
    /// accurate to rounding (the normal matrix squares the condition number).
    fn cold(&self, second: &[Option<Vec3>]) -> Result<[f64; 12], GeometryError> {
        let rows: Vec<[f64; 12]> = second
            .iter()
            .zip(&self.wf)
            .filter_map(|(m, pair)| Some((perpendicular_basis(m.as_ref()?)?, pair)))
            .flat_map(|((e1, e2), pair)| {
                [e1, e2].into_iter().flat_map(move |e| {
                    pair.iter().map(move |wv| {
                        let mut r = [0.0; 12];
                        for k in 0..3 {
                            for c in 0..4 {
                                r[4 * k + c] = e[k] * wv[c];
                            }
                        }
                        r
                    })
                })
            })
            .collect();
        let a = nalgebra::DMatrix::from_fn(rows.len(), 12, |i, j| rows[i][j]);
        let (v, _) = null_vector(&a)
            .ok_or_else(|| GeometryError::Degenerate("SVD of the constrained system".into()))?;
        let mut x = [0.0; 12];
        x.copy_from_slice(v.as_slice());
        Ok(x)
    }
}

/// The lower-triangle blocks (k, k') of the 12×12 normal matrix, in the order of the six
/// distinct entries of Π.
const BLOCKS: [(usize, usize); 6] = [(0, 0), (1, 0), (1, 1), (2, 0), (2, 1), (2, 2)];

/// An orthonormal basis of the plane perpendicular to `m`, or None for a zero vector.
fn perpendicular_basis(m: &Vec3) -> Option<(Vec3, Vec3)> {
    let n = m.norm();
    if !(n.is_finite() && n > 0.0) {
        return None;
    }
    let u = m / n;
    // The axis least aligned with u gives a well-conditioned cross product.
    let axis = if u.x.abs() <= u.y.abs() && u.x.abs() <= u.z.abs() {
        Vec3::x()
    } else if u.y.abs() <= u.z.abs() {
        Vec3::y()
    } else {
        Vec3::z()
    };
    let e1 = u.cross(&axis).normalize();
    Some((e1, u.cross(&e1)))
}

#[cfg(test)]
mod tests {
    use super::*;
    // setup(): F* and Fc relative to Fd (the world), every point in front of all three.
    use crate::tensor::testutil::{project, setup};
    use proptest::prelude::*;

    proptest! {
        /// On exact data the estimate is eq. (1) up to scale (1e-9 cold, 1e-8 warm), with
        /// the dt* given in another scale (the scale of Algorithm 1 is arbitrary).
        #[test]
        fn estimate_equals_eq1_up_to_scale(seed in any::<u64>(), n in 7usize..20, scale in 0.1..10.0f64) {
            let Some((star_from_d, c_from_d, pts)) = setup(seed, n) else { return Ok(()) };
            let ms: Vec<Vec3> = pts.iter().map(|x| project(&star_from_d, x)).collect();
            let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
            let mc: Vec<Option<Vec3>> = pts.iter().map(|x| Some(project(&c_from_d, x))).collect();
            let d_from_star = star_from_d.inverse();
            let c_from_star = c_from_d.compose(&d_from_star);
            let truth = TrifocalTensor::from_poses(&c_from_star, &d_from_star);
            let scaled = Pose::new(d_from_star.rotation, d_from_star.translation * scale);
            let mut est = ConstrainedTensorEstimator::new(&ms, &md, &scaled).unwrap();
            let cold = est.estimate(&mc).unwrap();
            prop_assert!(cold.distance_up_to_scale(&truth) < 1e-9, "cold {}", cold.distance_up_to_scale(&truth));
            let warm = est.estimate(&mc).unwrap();
            // The warm path iterates on the normal matrix, whose conditioning is squared.
            prop_assert!(warm.distance_up_to_scale(&truth) < 1e-8, "warm {}", warm.distance_up_to_scale(&truth));
            // Eq. (3) holds for the estimate.
            for (k, m) in mc.iter().enumerate() {
                let r = warm.incidence(&ms[k], m.as_ref().unwrap(), &md[k]);
                prop_assert!(r.norm() < 1e-9 * warm.norm_squared().sqrt(), "incidence {}", r.norm());
            }
        }

        /// Missing points are skipped; six are enough.
        #[test]
        fn missing_points_are_skipped(seed in any::<u64>()) {
            let Some((star_from_d, c_from_d, pts)) = setup(seed, 10) else { return Ok(()) };
            let ms: Vec<Vec3> = pts.iter().map(|x| project(&star_from_d, x)).collect();
            let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
            let mut mc: Vec<Option<Vec3>> = pts.iter().map(|x| Some(project(&c_from_d, x))).collect();
            for m in mc.iter_mut().take(4) {
                *m = None;
            }
            let d_from_star = star_from_d.inverse();
            let truth = TrifocalTensor::from_poses(&c_from_d.compose(&d_from_star), &d_from_star);
            let mut est = ConstrainedTensorEstimator::new(&ms, &md, &d_from_star).unwrap();
            let t = est.estimate(&mc).unwrap();
            prop_assert!(t.distance_up_to_scale(&truth) < 1e-9, "{}", t.distance_up_to_scale(&truth));
            mc[4] = None;
            prop_assert!(
                matches!(est.estimate(&mc), Err(GeometryError::TooFewPoints { needed: 6, got: 5 })),
                "five points were accepted"
            );
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        let p = vec![Vec3::new(0.0, 0.0, 1.0); 6];
        let same_centre = Pose::identity();
        assert!(ConstrainedTensorEstimator::new(&p, &p, &same_centre).is_err());
        let pose = Pose::new(nalgebra::Rotation3::identity(), Vec3::new(0.1, 0.0, 0.0));
        assert!(ConstrainedTensorEstimator::new(&p[..5], &p[..5], &pose).is_err());
        let mut est = ConstrainedTensorEstimator::new(&p, &p, &pose).unwrap();
        let mut m: Vec<Option<Vec3>> = p.iter().copied().map(Some).collect();
        m[0] = Some(Vec3::new(f64::NAN, 0.0, 1.0));
        assert!(est.estimate(&m).is_err());
        assert!(est.estimate(&m[..3]).is_err());
    }
}
