//! Planar homographies m₂ ∝ H m₁ by the normalized DLT (Hartley and Zisserman 2003, §4.1). Used
//! to recognise a start in pure rotation (§6.2.2: then H is the rotation dRi itself) and by the
//! homography-based baselines.

use crate::estimate::check_pairs;
use crate::linalg::null_vector;
use crate::normalize::HartleyNormalization;
use crate::pose::nearest_rotation;
use crate::{GeometryError, Mat3, Vec3};
use nalgebra::Rotation3;

/// H with m₂ ∝ H m₁ from ≥ 4 correspondences, scaled to det H = 1 when possible.
pub fn estimate_homography(first: &[Vec3], second: &[Vec3]) -> Result<Mat3, GeometryError> {
    check_pairs(first.len(), second.len(), "points in the second view", 4)?;
    let h1 = HartleyNormalization::from_points(first);
    let h2 = HartleyNormalization::from_points(second);
    let mut a = nalgebra::DMatrix::<f64>::zeros(2 * first.len(), 9);
    for (k, (p, q)) in first.iter().zip(second).enumerate() {
        let (p, q) = (h1.apply(p), h2.apply(q));
        // Rows of q × (H p) = 0, unknowns H row-major.
        for i in 0..3 {
            a[(2 * k, 3 + i)] = -q.z * p[i];
            a[(2 * k, 6 + i)] = q.y * p[i];
            a[(2 * k + 1, i)] = q.z * p[i];
            a[(2 * k + 1, 6 + i)] = -q.x * p[i];
        }
    }
    let (x, _) = null_vector(&a).ok_or(GeometryError::NonFinite {
        what: "SVD of the homography DLT",
    })?;
    let hhat = Mat3::from_fn(|i, j| x[3 * i + j]);
    let mut h = h2.inverse_matrix() * hhat * h1.matrix();
    let det = h.determinant();
    if det.abs() > 1e-300 {
        h /= det.cbrt();
    }
    if !h.iter().all(|v| v.is_finite()) {
        return Err(GeometryError::NonFinite { what: "homography" });
    }
    Ok(h)
}

/// The root-mean-square transfer error ‖m₂ − H m₁‖ (normalized coordinates).
pub fn homography_rms_error(h: &Mat3, first: &[Vec3], second: &[Vec3]) -> f64 {
    let s: f64 = first
        .iter()
        .zip(second)
        .map(|(a, b)| {
            let p = h * a;
            let p = p / p.z;
            (p.x - b.x / b.z).powi(2) + (p.y - b.y / b.z).powi(2)
        })
        .sum();
    (s / first.len().max(1) as f64).sqrt()
}

/// §6.2.2: under a pure rotation m_d ∝ dRi m_i, so the homography (det 1) is the rotation.
/// Returns the nearest rotation and how far H is from orthogonal (‖HᵀH − I‖_F).
pub fn rotation_from_homography(h: &Mat3) -> (Rotation3<f64>, f64) {
    let r = nearest_rotation(h);
    (r, (h.transpose() * h - Mat3::identity()).norm())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::*;
    use crate::Pose;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn pure_rotation_homography_is_the_rotation(seed in any::<u64>()) {
            let mut g = Gen(seed);
            let d_from_i = Pose::from_thetau(Vec3::zeros(), g.vec3(0.5));
            let pts = scene(&mut g, 9);
            let i_from_d = d_from_i.inverse();
            let mi: Vec<Vec3> = pts.iter().map(|x| project(&i_from_d, x)).collect();
            let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
            let h = estimate_homography(&mi, &md).unwrap();
            prop_assert!(homography_rms_error(&h, &mi, &md) < 1e-10);
            let (r, orth) = rotation_from_homography(&h);
            prop_assert!(orth < 1e-8);
            prop_assert!(crate::pose::thetau_of(&(r.inverse() * d_from_i.rotation)).norm() < 1e-8);
        }

        #[test]
        fn planar_homography_maps_points(seed in any::<u64>()) {
            let mut g = Gen(seed);
            let d_from_i = g.pose(0.3, 0.5);
            let pts: Vec<Vec3> = (0..8).map(|_| Vec3::new(g.uniform(-0.3, 0.3), g.uniform(-0.3, 0.3), 1.0)).collect();
            let i_from_d = d_from_i.inverse();
            prop_assume!(pts.iter().all(|x| i_from_d.transform(x).z > 0.2));
            let mi: Vec<Vec3> = pts.iter().map(|x| project(&i_from_d, x)).collect();
            let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
            let h = estimate_homography(&mi, &md).unwrap();
            prop_assert!(homography_rms_error(&h, &mi, &md) < 1e-9);
        }
    }
}
