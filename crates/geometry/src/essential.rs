//! Two-view geometry between views whose third frame coincides with the second (appendix A):
//! the tensor of eq. (12)–(13) is T(j) = [x_j]× (eq. 61), each point pair gives the single
//! equation (65), Σ_j m₁(j) m₃ᵀ x_j = m₃ᵀ E m₁ = 0 with E = [x₁ x₂ x₃] the essential matrix, and
//! E = [t]× R is decomposed into the rotation and the unit (scaled) translation (Algorithm 1,
//! step 2) with a cheirality test.

use crate::estimate::check_pairs;
use crate::linalg::null_vector;
use crate::normalize::HartleyNormalization;
use crate::{GeometryError, Mat3, Vec3};
use nalgebra::Rotation3;

/// The essential matrix E (‖t‖ = 1, singular values (1, 1, 0)) from ≥ 8 pairs with
/// m₃ᵀ E m₁ = 0 (eq. 65), and the conditioning of the linear system: the ratio of its second
/// smallest to its largest eigenvalue (near 0 when the pairs do not fix E, as in a pure rotation).
///
/// ```
/// use geometry::{decompose_essential, estimate_essential, Pose, Vec3};
///
/// let points: Vec<Vec3> = (0..10)
///     .map(|k| Vec3::new(0.1 * (k % 4) as f64 - 0.15, 0.12 * (k / 4) as f64 - 0.1, 1.0 + 0.08 * (k % 3) as f64))
///     .collect();
/// let third_from_first = Pose::from_thetau(Vec3::new(0.3, -0.1, 0.05), Vec3::new(0.05, 0.2, -0.1));
/// let first: Vec<Vec3> = points.iter().map(|x| x / x.z).collect();
/// let third: Vec<Vec3> = points
///     .iter()
///     .map(|x| { let c = third_from_first.transform(x); c / c.z })
///     .collect();
/// let (e, _conditioning) = estimate_essential(&first, &third).unwrap();
/// let d = decompose_essential(&e, &first, &third).unwrap();
/// let unit_t = third_from_first.translation.normalize();
/// assert!((d.translation - unit_t).norm() < 1e-8);
/// assert_eq!(d.points_in_front, 10);
/// ```
pub fn estimate_essential(first: &[Vec3], third: &[Vec3]) -> Result<(Mat3, f64), GeometryError> {
    const MIN: usize = 8;
    check_pairs(first.len(), third.len(), "points in the third view", MIN)?;
    let h1 = HartleyNormalization::from_points(first);
    let h3 = HartleyNormalization::from_points(third);
    let mut a = nalgebra::DMatrix::<f64>::zeros(first.len(), 9);
    for (row, (p, q)) in first.iter().zip(third).enumerate() {
        let (p, q) = (h1.apply(p), h3.apply(q));
        // Unknown X(k, j) at index 3j + k: the coefficient is m₁(j) m₃(k).
        for i in 0..9 {
            a[(row, i)] = p[i / 3] * q[i % 3];
        }
    }
    let (x, sv) = null_vector(&a).ok_or(GeometryError::NonFinite {
        what: "SVD of eq. (65)",
    })?;
    // Eigenvalues of AᵀA are the squared singular values.
    let conditioning = (sv[1] / sv[8].max(1e-300)).powi(2);
    let xhat = Mat3::from_fn(|k, j| x[3 * j + k]);
    let e = h3.matrix().transpose() * xhat * h1.matrix();
    if !e.iter().all(|v| v.is_finite()) {
        return Err(GeometryError::NonFinite {
            what: "essential matrix",
        });
    }
    // Project onto the essential manifold: singular values (1, 1, 0).
    let svd = e.svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let e = u * Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 0.0)) * vt;
    Ok((e, conditioning))
}

/// The depths (Z₁, Z₃) of a point seen at m₁ and m₃ in two views with X₃ = R X₁ + t, by least
/// squares on Z₃ m₃ = Z₁ R m₁ + t (the midpoint-free linear triangulation).
pub fn triangulate_depths(r: &Mat3, t: &Vec3, m1: &Vec3, m3: &Vec3) -> Option<(f64, f64)> {
    let a = r * m1;
    let b = -m3;
    // Normal equations of [a b] [Z₁; Z₃] = −t.
    let (aa, ab, bb) = (a.dot(&a), a.dot(&b), b.dot(&b));
    let det = aa * bb - ab * ab;
    if det.abs() < 1e-14 * aa * bb {
        return None;
    }
    let (ra, rb) = (-a.dot(t), -b.dot(t));
    Some(((bb * ra - ab * rb) / det, (aa * rb - ab * ra) / det))
}

/// A decomposition of E = \[t\]× R: `third_from_first` rotation and unit translation direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EssentialDecomposition {
    /// R of X₃ = R X₁ + t.
    pub rotation: Rotation3<f64>,
    /// The direction of t (unit norm).
    pub translation: Vec3,
    /// How many points lie in front of both cameras with this solution.
    pub points_in_front: usize,
}

/// The four solutions (R, ±t) of E = \[t\]× R, and the one that puts most points in front of both
/// cameras (cheirality; Hartley and Zisserman 2003, §9.6.3).
pub fn decompose_essential(
    e: &Mat3,
    first: &[Vec3],
    third: &[Vec3],
) -> Result<EssentialDecomposition, GeometryError> {
    let svd = e.svd(true, true);
    let (mut u, mut vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    if u.determinant() < 0.0 {
        u = -u;
    }
    if vt.determinant() < 0.0 {
        vt = -vt;
    }
    let w = Mat3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    let t = u.column(2).into_owned();
    let mut best: Option<EssentialDecomposition> = None;
    for r in [u * w * vt, u * w.transpose() * vt] {
        for tt in [t, -t] {
            let count = first
                .iter()
                .zip(third)
                .filter(|(a, b)| matches!(triangulate_depths(&r, &tt, a, b), Some((z1, z3)) if z1 > 0.0 && z3 > 0.0))
                .count();
            if best.is_none_or(|b| count > b.points_in_front) {
                best = Some(EssentialDecomposition {
                    rotation: Rotation3::from_matrix_unchecked(r),
                    translation: tt,
                    points_in_front: count,
                });
            }
        }
    }
    let best = best.expect("four candidates");
    if best.points_in_front == 0 {
        return Err(GeometryError::Degenerate {
            reason: "no decomposition of the essential matrix puts points in front".into(),
        });
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::skew;
    use crate::testing::*;
    use crate::TrifocalTensor;
    use proptest::prelude::*;

    proptest! {
        /// Eq. (65) + decomposition recover dRi and the direction of dti on exact data.
        #[test]
        fn essential_recovers_pose(seed in any::<u64>(), n in 8usize..21) {
            let mut g = Gen(seed);
            let d_from_i = g.pose(0.5, 0.8);
            prop_assume!(d_from_i.translation.norm() > 0.05);
            let pts = scene(&mut g, n); // in Fd
            let i_from_d = d_from_i.inverse();
            prop_assume!(pts.iter().all(|x| i_from_d.transform(x).z > 0.2));
            let mi: Vec<Vec3> = pts.iter().map(|x| project(&i_from_d, x)).collect();
            let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
            let (e, cond) = estimate_essential(&mi, &md).unwrap();
            prop_assert!(cond > 1e-14, "conditioning {cond}");
            let dec = decompose_essential(&e, &mi, &md).unwrap();
            prop_assert_eq!(dec.points_in_front, n);
            let dr = crate::pose::thetau_of(&(dec.rotation.inverse() * d_from_i.rotation)).norm();
            prop_assert!(dr < 1e-7, "rotation error {}", dr);
            let tdir = d_from_i.translation.normalize();
            prop_assert!((dec.translation - tdir).norm() < 1e-7);
            // Eq. (13) = eq. (61) with E = [dti]× dRi: the estimated Ti equals the true one up to scale.
            let ti = TrifocalTensor::from_poses(&d_from_i, &d_from_i);
            prop_assert!(TrifocalTensor::from_essential(&e).distance_up_to_scale(&ti) < 1e-7);
            let e_true = skew(&tdir) * d_from_i.rotation.matrix();
            prop_assert!((e - e_true).norm().min((e + e_true).norm()) < 1e-7);
        }
    }

    #[test]
    fn pure_rotation_is_ill_conditioned() {
        let mut g = Gen(7);
        let d_from_i = crate::Pose::from_thetau(Vec3::zeros(), Vec3::new(0.1, -0.2, 0.3));
        let pts = scene(&mut g, 9);
        let i_from_d = d_from_i.inverse();
        let mi: Vec<Vec3> = pts.iter().map(|x| project(&i_from_d, x)).collect();
        let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
        let (_, cond) = estimate_essential(&mi, &md).unwrap();
        assert!(cond < 1e-12, "{cond}");
    }
}
