//! The camera pose from image points and a known 3-D model (the PBVS front end, like ViSP's
//! vpPose): a linear DLT of the 3×4 projection matrix (Hartley and Zisserman 2003, §7.1, with
//! the model centred and scaled), its nearest rotation, then Gauss–Newton on the reprojection
//! error in normalized coordinates (the "virtual visual servoing" of Marchand and Chaumette
//! 2002, which ViSP's VIRTUAL_VS is), warm-started from the previous pose.

use crate::StepError;
use geometry::linalg::smallest_eigenvector;
use geometry::pose::nearest_rotation;
use geometry::{skew, Mat3, Pose, Vec3};
use nalgebra::{Matrix6, Rotation3, SMatrix, SVector, Vector6};

/// Gauss–Newton stops when the update is below this (metres / radians) or after MAX_ITERATIONS.
const STEP_TOLERANCE: f64 = 1e-13;
const MAX_ITERATIONS: usize = 50;

/// The least-squares DLT estimate of `current_from_model` (X_c = R X + t) from ≥ 6 points not
/// all coplanar. `image` holds normalized coordinates, None for a point not measured.
pub fn dlt_pose(model: &[Vec3], image: &[Option<Vec3>]) -> Result<Pose, StepError> {
    let pairs = || {
        model
            .iter()
            .zip(image)
            .filter_map(|(x, m)| m.map(|m| (*x, m / m.z)))
    };
    let n = pairs().count();
    if n < 6 {
        return Err(StepError::TooFewPoints { needed: 6, got: n });
    }
    let centre = pairs().map(|(x, _)| x).sum::<Vec3>() / n as f64;
    let spread = pairs().map(|(x, _)| (x - centre).norm()).sum::<f64>() / n as f64;
    if spread <= 0.0 {
        return Err(StepError::Degenerate("the model points coincide".into()));
    }
    let scale = 3f64.sqrt() / spread;
    // Unknowns: P row-major (12). Rows of m × (P X̃) = 0 for the normalized model point X̃.
    let mut ata = SMatrix::<f64, 12, 12>::zeros();
    for (x, m) in pairs() {
        let xh = (x - centre) * scale;
        let xh = [xh.x, xh.y, xh.z, 1.0];
        let mut r1 = SVector::<f64, 12>::zeros();
        let mut r2 = SVector::<f64, 12>::zeros();
        for j in 0..4 {
            r1[j] = xh[j];
            r1[8 + j] = -m.x * xh[j];
            r2[4 + j] = xh[j];
            r2[8 + j] = -m.y * xh[j];
        }
        ata += r1 * r1.transpose() + r2 * r2.transpose();
    }
    let (p, _) = smallest_eigenvector(&ata);
    let mut m3 = Mat3::from_fn(|i, j| p[4 * i + j]);
    let mut p4 = Vec3::new(p[3], p[7], p[11]);
    // In front of the camera: the centroid's depth p4.z must be positive.
    if p4.z < 0.0 {
        m3 = -m3;
        p4 = -p4;
    }
    // x ∝ M X̃ + p4 = (M s) X + (p4 − M s c): undo the model normalization.
    let m_orig = m3 * scale;
    let p4_orig = p4 - m_orig * centre;
    let sv = m_orig.singular_values();
    let alpha = sv.mean();
    if !(alpha.is_finite() && alpha > 1e-12 * sv.max().max(1e-300)) || sv.min() < 1e-6 * sv.max() {
        return Err(StepError::Degenerate(
            "DLT pose: the model points are coplanar or the image is degenerate".into(),
        ));
    }
    let r = nearest_rotation(&m_orig);
    Ok(Pose::new(r, p4_orig / alpha))
}

/// Gauss–Newton on Σ‖m_i − π(R X_i + t)‖² from `start`, the pose perturbed on the left
/// (X_c ← exp([δω]×) X_c + δt, so ∂X_c/∂δ = [I, −[X_c]×]). Returns the refined pose and the
/// RMS residual (normalized coordinates).
pub fn refine_pose(
    model: &[Vec3],
    image: &[Option<Vec3>],
    start: &Pose,
) -> Result<(Pose, f64), StepError> {
    let mut pose = *start;
    let mut rms = f64::INFINITY;
    for _ in 0..MAX_ITERATIONS {
        let mut jtj = Matrix6::<f64>::zeros();
        let mut jtr = Vector6::<f64>::zeros();
        let (mut sum, mut count) = (0.0, 0usize);
        for (x, m) in model.iter().zip(image) {
            let Some(m) = m else { continue };
            let xc = pose.transform(x);
            if xc.z <= 0.0 {
                return Err(StepError::Degenerate(
                    "pose refinement put a model point behind the camera".into(),
                ));
            }
            let iz = 1.0 / xc.z;
            let (u, v) = (xc.x * iz, xc.y * iz);
            let r = [u - m.x / m.z, v - m.y / m.z];
            // ∂(u, v)/∂X_c, then ∂X_c/∂δ = [I, −[X_c]×].
            let dpx = nalgebra::Matrix2x3::new(iz, 0.0, -u * iz, 0.0, iz, -v * iz);
            let mut j = nalgebra::Matrix2x6::<f64>::zeros();
            j.fixed_view_mut::<2, 3>(0, 0).copy_from(&dpx);
            j.fixed_view_mut::<2, 3>(0, 3)
                .copy_from(&(dpx * -skew(&xc)));
            jtj += j.transpose() * j;
            jtr += j.transpose() * nalgebra::Vector2::new(r[0], r[1]);
            sum += r[0] * r[0] + r[1] * r[1];
            count += 1;
        }
        if count < 4 {
            return Err(StepError::TooFewPoints {
                needed: 4,
                got: count,
            });
        }
        rms = (sum / count as f64).sqrt();
        let chol = jtj.cholesky().ok_or_else(|| {
            StepError::Degenerate("pose refinement: the points do not fix the pose".into())
        })?;
        let delta = -chol.solve(&jtr);
        let update = Pose::new(
            Rotation3::new(Vec3::new(delta[3], delta[4], delta[5])),
            Vec3::new(delta[0], delta[1], delta[2]),
        );
        pose = update.compose(&pose);
        if !pose.is_finite() {
            return Err(StepError::NonFinite("the estimated pose"));
        }
        if delta.norm() < STEP_TOLERANCE {
            break;
        }
    }
    Ok((pose, rms))
}

#[cfg(test)]
mod tests {
    use super::super::testutil::*;
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Noise-free points: DLT then Gauss–Newton recover the pose to rounding.
        #[test]
        fn recovers_the_pose(t in prop::array::uniform3(-0.3..0.3f64), tu in prop::array::uniform3(-0.6..0.6f64)) {
            let pts = scene();
            let d_from_c = Pose::from_thetau(Vec3::from(t), Vec3::from(tu));
            let img = image(&d_from_c, &pts);
            prop_assume!(pts.iter().all(|x| d_from_c.inverse().transform(x).z > 0.2));
            let truth = d_from_c.inverse();
            let init = dlt_pose(&pts, &img).unwrap();
            prop_assert!((init.translation - truth.translation).norm() < 1e-6);
            let (p, rms) = refine_pose(&pts, &img, &init).unwrap();
            prop_assert!(rms < 1e-12);
            prop_assert!((p.translation - truth.translation).norm() < 1e-10);
            prop_assert!(geometry::pose::thetau_of(&(p.rotation.inverse() * truth.rotation)).norm() < 1e-10);
        }
    }

    #[test]
    fn coplanar_model_is_rejected() {
        let pts: Vec<Vec3> = scene().iter().map(|x| Vec3::new(x.x, x.y, 1.0)).collect();
        let img = image(&Pose::identity(), &pts);
        assert!(dlt_pose(&pts, &img).is_err());
    }
}
