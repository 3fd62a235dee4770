//! The camera pose from image points and a known 3-D model (the PBVS front end, like ViSP's
//! vpPose): a linear DLT of the 3×4 projection matrix (Hartley and Zisserman 2003, §7.1, with
//! the model centred and scaled), its nearest rotation, then Gauss–Newton on the reprojection
//! error in normalized coordinates (the "virtual visual servoing" of Marchand and Chaumette
//! 2002, which ViSP's VIRTUAL_VS is), warm-started from the previous pose. Both take optional
//! per-point weights (the steps of an M-estimator). Used by PBVS and by the constrained
//! estimator of the online tensor ([`crate::ConstrainedTensorEstimator`]).

use crate::estimate::weighted_pairs;
use crate::linalg::smallest_eigenvector;
use crate::planar::{planar_pose, PlaneFit};
use crate::pose::nearest_rotation;
use crate::{skew, GeometryError, Mat3, Pose, Vec3};
use nalgebra::{Matrix6, Rotation3, SMatrix, SVector, Vector6};

/// Gauss–Newton stops when the update is below this (model units / radians).
const STEP_TOLERANCE: f64 = 1e-13;

/// The weight of point k (1 without weights).
fn weight(weights: Option<&[f64]>, k: usize) -> f64 {
    weights.map_or(1.0, |w| w[k])
}

/// The least-squares DLT estimate of `current_from_model` (X_c = R X + t) from ≥ 6 points not
/// all coplanar. `image` holds normalized coordinates, None for a point not measured; point k
/// weighs `weights[k]` (zero: not used).
pub fn dlt_pose(
    model: &[Vec3],
    image: &[Option<Vec3>],
    weights: Option<&[f64]>,
) -> Result<Pose, GeometryError> {
    let pairs = || weighted_pairs(model, image, weights).map(|(x, m, w)| (*x, m / m.z, w));
    let n = pairs().count();
    if n < 6 {
        return Err(GeometryError::TooFewPoints { needed: 6, got: n });
    }
    let centre = pairs().map(|(x, _, _)| x).sum::<Vec3>() / n as f64;
    let spread = pairs().map(|(x, _, _)| (x - centre).norm()).sum::<f64>() / n as f64;
    if !(spread > 0.0) {
        return Err(GeometryError::Degenerate {
            reason: "the model points coincide".into(),
        });
    }
    let scale = 3f64.sqrt() / spread;
    // Unknowns: P row-major (12). Rows of m × (P X̃) = 0 for the normalized model point X̃.
    let mut ata = SMatrix::<f64, 12, 12>::zeros();
    for (x, m, w) in pairs() {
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
        ata += w * (r1 * r1.transpose() + r2 * r2.transpose());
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
        return Err(GeometryError::Degenerate {
            reason: "DLT pose: the model points are coplanar or the image is degenerate".into(),
        });
    }
    let r = nearest_rotation(&m_orig);
    Ok(Pose::new(r, p4_orig / alpha))
}

/// Gauss–Newton on Σ w_i ‖m_i − π(R X_i + t)‖² from `start` (at most `max_iterations`), the
/// pose perturbed on the left (X_c ← exp(\[δω\]×) X_c + δt, so ∂X_c/∂δ = [I, −\[X_c\]×]): the
/// maximum-likelihood pose for Gaussian image noise. Returns the refined pose and the weighted
/// RMS residual (normalized coordinates).
pub fn refine_pose(
    model: &[Vec3],
    image: &[Option<Vec3>],
    weights: Option<&[f64]>,
    start: &Pose,
    max_iterations: usize,
) -> Result<(Pose, f64), GeometryError> {
    let mut pose = *start;
    let mut rms = f64::INFINITY;
    for _ in 0..max_iterations.max(1) {
        let mut jtj = Matrix6::<f64>::zeros();
        let mut jtr = Vector6::<f64>::zeros();
        let (mut sum, mut total, mut count) = (0.0, 0.0, 0usize);
        for (k, (x, m)) in model.iter().zip(image).enumerate() {
            let Some(m) = m else { continue };
            let w = weight(weights, k);
            if w == 0.0 {
                continue;
            }
            let xc = pose.transform(x);
            if !(xc.z > 0.0) {
                return Err(GeometryError::Degenerate {
                    reason: "pose refinement put a model point behind the camera".into(),
                });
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
            jtj += w * (j.transpose() * j);
            jtr += w * (j.transpose() * nalgebra::Vector2::new(r[0], r[1]));
            sum += w * (r[0] * r[0] + r[1] * r[1]);
            total += w;
            count += 1;
        }
        if count < 4 {
            return Err(GeometryError::TooFewPoints {
                needed: 4,
                got: count,
            });
        }
        rms = (sum / total).sqrt();
        let chol = jtj.cholesky().ok_or_else(|| GeometryError::Degenerate {
            reason: "pose refinement: the points do not fix the pose".into(),
        })?;
        let delta = -chol.solve(&jtr);
        let update = Pose::new(
            Rotation3::new(Vec3::new(delta[3], delta[4], delta[5])),
            Vec3::new(delta[0], delta[1], delta[2]),
        );
        pose = update.compose(&pose);
        if !pose.is_finite() {
            return Err(GeometryError::NonFinite {
                what: "the estimated pose",
            });
        }
        if delta.norm() < STEP_TOLERANCE {
            break;
        }
    }
    Ok((pose, rms))
}

/// Below this relative RMS distance of the model points to their plane
/// ([`PlaneFit::flatness`]) the cold start also tries the planar pose (a relief of 5 % of the
/// spread; the DLT is degenerate at 0 and ill-conditioned near it).
pub const PLANAR_START_FLATNESS: f64 = 0.05;

/// The pose without a previous one: the 3×4 DLT ([`dlt_pose`]) and, for a (nearly) planar model
/// (`plane`: its plane when [`PLANAR_START_FLATNESS`] holds), the pose from the plane's
/// homography ([`planar_pose`]), each refined by [`refine_pose`]; the one that explains the
/// image best, with its RMS residual.
pub fn initial_pose(
    model: &[Vec3],
    plane: Option<&PlaneFit>,
    image: &[Option<Vec3>],
    weights: Option<&[f64]>,
    max_iterations: usize,
) -> Result<(Pose, f64), GeometryError> {
    let mut best: Option<(Pose, f64)> = None;
    let mut error = None;
    let planar = match plane {
        Some(plane) => planar_pose(model, plane, image, weights),
        None => Err(GeometryError::Degenerate {
            reason: "the model is not planar".into(),
        }),
    };
    for start in [dlt_pose(model, image, weights), planar] {
        let start = match start {
            Ok(s) => s,
            Err(e) => {
                error.get_or_insert(e);
                continue;
            }
        };
        let refined = refine_pose(model, image, weights, &start, max_iterations)
            .unwrap_or((start, f64::INFINITY));
        if best.is_none_or(|(_, b)| refined.1 < b) {
            best = Some(refined);
        }
    }
    best.ok_or_else(|| {
        error.unwrap_or(GeometryError::Degenerate {
            reason: "no pose".into(),
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{scene, Gen};
    use proptest::prelude::*;

    fn image(current_from_model: &Pose, pts: &[Vec3]) -> Vec<Option<Vec3>> {
        pts.iter()
            .map(|x| {
                let c = current_from_model.transform(x);
                Some(c / c.z)
            })
            .collect()
    }

    proptest! {
        /// Noise-free points: DLT then Gauss–Newton recover the pose to rounding.
        #[test]
        fn recovers_the_pose(seed in any::<u64>(), n in 6usize..15) {
            let mut g = Gen(seed);
            let truth = g.pose(0.3, 0.6);
            let pts = scene(&mut g, n);
            prop_assume!(pts.iter().all(|x| truth.transform(x).z > 0.2));
            let img = image(&truth, &pts);
            let init = dlt_pose(&pts, &img, None).unwrap();
            prop_assert!((init.translation - truth.translation).norm() < 1e-6);
            let (p, rms) = refine_pose(&pts, &img, None, &init, 50).unwrap();
            prop_assert!(rms < 1e-12);
            prop_assert!((p.translation - truth.translation).norm() < 1e-10);
            prop_assert!(crate::pose::thetau_of(&(p.rotation.inverse() * truth.rotation)).norm() < 1e-10);
        }

        /// Zero weight is the same as not measured, for both steps.
        #[test]
        fn zero_weight_is_not_measured(seed in any::<u64>()) {
            let mut g = Gen(seed);
            let truth = g.pose(0.3, 0.6);
            let pts = scene(&mut g, 10);
            prop_assume!(pts.iter().all(|x| truth.transform(x).z > 0.2));
            let mut img = image(&truth, &pts);
            img[2] = Some(Vec3::new(0.3, -0.2, 1.0));
            let mut weights = vec![1.0; 10];
            weights[2] = 0.0;
            let mut missing = img.clone();
            missing[2] = None;
            let a = dlt_pose(&pts, &img, Some(&weights)).unwrap();
            let b = dlt_pose(&pts, &missing, None).unwrap();
            prop_assert!((a.translation - b.translation).norm() < 1e-12);
            let (a, _) = refine_pose(&pts, &img, Some(&weights), &a, 50).unwrap();
            prop_assert!((a.translation - truth.translation).norm() < 1e-10);
        }
    }

    #[test]
    fn coplanar_model_is_rejected() {
        let mut g = Gen(3);
        let pts: Vec<Vec3> = scene(&mut g, 9)
            .iter()
            .map(|x| Vec3::new(x.x, x.y, 1.0))
            .collect();
        let img = image(&Pose::identity(), &pts);
        assert!(dlt_pose(&pts, &img, None).is_err());
        assert!(dlt_pose(&pts[..5], &img[..5], None).is_err());
    }
}
