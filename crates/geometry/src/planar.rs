//! Planar targets: the pose of a camera from a planar model through the homography of the
//! plane (the cold start of the pose estimate, where the 3×4 DLT of [`crate::dlt_pose`] is
//! degenerate), and the linear estimator of the online tensor T(t) for a planar scene (where
//! eq. 3 is degenerate: the 27 unknowns are not fixed by points on one plane).
//!
//! A camera X_c = R X + t sees the points of a plane nᵀX = d through the homography
//!
//! m_c ∝ H m,  H = R + t nᵀ/d                          (Faugeras and Lustman 1988)
//!
//! of any view m of the plane from the model frame. With the plane known (n, d), H fixes R and
//! t: for every u ⊥ n, H u = R u, so with u₁, u₂ an orthonormal basis of the plane,
//! R [u₁ u₂ n] = [H u₁, H u₂, H u₁ × H u₂] and t = d (H − R) n (H scaled so that ‖H u‖ = 1:
//! the Euclidean homography). On measured data H is a least-squares DLT and the matrix on the
//! right is projected on SO(3) (the planar pose of Zhang 2000, *A flexible new technique for
//! camera calibration*, §3.1 and appendix C, with the plane in a general position).

use crate::estimate::{reconstruct_first_view, weighted_pairs};
use crate::homography::dlt_rows;
use crate::linalg::smallest_eigenvector;
use crate::normalize::HartleyNormalization;
use crate::pose::nearest_rotation;
use crate::{
    CheckedPoints, GeometryError, Mat3, Pose, TrifocalTensor, Vec3, WeightedTensorEstimator,
};
use nalgebra::SMatrix;

/// The least-squares plane of a set of points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFit {
    /// The points' centroid (on the plane).
    pub centroid: Vec3,
    /// Unit normal (the eigenvector of the smallest eigenvalue of the scatter matrix).
    pub normal: Vec3,
    /// An orthonormal basis of the plane, with u₁ × u₂ = normal.
    pub basis: [Vec3; 2],
    /// RMS distance of the points to the plane.
    pub rms_distance: f64,
    /// RMS distance of the points to their centroid.
    pub rms_spread: f64,
}

impl PlaneFit {
    /// The plane of ≥ 3 points not all on one line; None otherwise.
    pub fn of<'a, I>(points: I) -> Option<PlaneFit>
    where
        I: IntoIterator<Item = &'a Vec3> + Clone,
    {
        let n = points.clone().into_iter().count();
        if n < 3 {
            return None;
        }
        let centroid = points.clone().into_iter().sum::<Vec3>() / n as f64;
        let scatter = points
            .into_iter()
            .map(|x| (x - centroid) * (x - centroid).transpose())
            .sum::<Mat3>();
        let eig = scatter.symmetric_eigen();
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let normal = eig.eigenvectors.column(order[0]).into_owned();
        let u1 = eig.eigenvectors.column(order[2]).into_owned();
        let u2 = normal.cross(&u1);
        let (small, middle) = (eig.eigenvalues[order[0]], eig.eigenvalues[order[1]]);
        let spread_in_two_directions = middle > 1e-24 * eig.eigenvalues[order[2]].max(1e-300);
        if !spread_in_two_directions {
            return None;
        }
        Some(PlaneFit {
            centroid,
            normal,
            basis: [u1, u2],
            rms_distance: (small.max(0.0) / n as f64).sqrt(),
            rms_spread: (eig.eigenvalues.sum().max(0.0) / n as f64).sqrt(),
        })
    }

    /// RMS distance to the plane over RMS spread: 0 for coplanar points.
    pub fn flatness(&self) -> f64 {
        self.rms_distance / self.rms_spread.max(1e-300)
    }

    /// The signed distance of the plane from the origin, nᵀc.
    pub fn distance(&self) -> f64 {
        self.normal.dot(&self.centroid)
    }
}

/// The weighted least-squares DLT of H with m₂ ∝ H m₁ (Hartley and Zisserman 2003, §4.1 with the
/// normalization of §4.4.4), by the smallest eigenvector of the 9×9 normal matrix Σ w AᵀA.
/// `first[k]` pairs with `second[k]` (None: not measured; weight 0: not used).
pub fn weighted_homography(
    first: &[Vec3],
    second: &[Option<Vec3>],
    weights: Option<&[f64]>,
) -> Result<Mat3, GeometryError> {
    let used = || weighted_pairs(first, second, weights);
    let n = used().count();
    if n < 4 {
        return Err(GeometryError::TooFewPoints { needed: 4, got: n });
    }
    let h1 = HartleyNormalization::from_points(used().map(|(a, _, _)| a));
    let h2 = HartleyNormalization::from_points(used().map(|(_, b, _)| b));
    let mut ata = SMatrix::<f64, 9, 9>::zeros();
    for (a, b, w) in used() {
        for row in dlt_rows(&h1.apply(a), &h2.apply(b)) {
            let r = SMatrix::<f64, 9, 1>::from_row_slice(&row);
            ata += w * (r * r.transpose());
        }
    }
    let (x, _) = smallest_eigenvector(&ata);
    let hhat = Mat3::from_fn(|i, j| x[3 * i + j]);
    let h = h2.inverse_matrix() * hhat * h1.matrix();
    if !h.iter().all(|v| v.is_finite()) {
        return Err(GeometryError::NonFinite { what: "homography" });
    }
    Ok(h)
}

/// R from the images a = R u₁, b = R u₂ of an orthonormal basis (u₁, u₂) of the plane of
/// normal n = u₁ × u₂ (measured, so projected on SO(3)): R [u₁ u₂ n] = [a, b, a × b].
fn rotation_from_plane_images(a: &Vec3, b: &Vec3, basis: &[Vec3; 2]) -> Mat3 {
    let frame = Mat3::from_columns(&[basis[0], basis[1], basis[0].cross(&basis[1])]);
    *nearest_rotation(&(Mat3::from_columns(&[*a, *b, a.cross(b)]) * frame.transpose())).matrix()
}

/// 1 / ‖H u‖ for u in the plane (the mean over the basis): the Euclidean scale of H.
fn euclidean_scale(h: &Mat3, basis: &[Vec3; 2]) -> Option<f64> {
    let s = 0.5 * ((h * basis[0]).norm() + (h * basis[1]).norm());
    (s.is_finite() && s > 1e-300).then(|| 1.0 / s)
}

/// The pose of a camera from a planar model (points `model` on the plane `plane`) and its image
/// (normalized coordinates, None = not measured; optional weights): the DLT of the homography
/// from the plane's coordinates, then R and t as in the module doc. In the plane's coordinates
/// q = (u₁ᵀ(X − c), u₂ᵀ(X − c), 1) the camera maps X_c = [R u₁, R u₂, R c + t] q, so H ∝ that
/// matrix. A start for [`crate::refine_pose`] where [`crate::dlt_pose`] is degenerate.
pub fn planar_pose(
    model: &[Vec3],
    plane: &PlaneFit,
    image: &[Option<Vec3>],
    weights: Option<&[f64]>,
) -> Result<Pose, GeometryError> {
    let q: Vec<Vec3> = model
        .iter()
        .map(|x| {
            let p = x - plane.centroid;
            Vec3::new(plane.basis[0].dot(&p), plane.basis[1].dot(&p), 1.0)
        })
        .collect();
    let h = weighted_homography(&q, image, weights)?;
    let degenerate = || GeometryError::Degenerate {
        reason: "planar pose: degenerate homography".into(),
    };
    // The centroid is in front of the camera: (λ H e₃)_z = (R c + t)_z > 0.
    let lambda =
        euclidean_scale(&h, &[Vec3::x(), Vec3::y()]).ok_or_else(degenerate)? * h[(2, 2)].signum();
    let (a, b) = (h.column(0) * lambda, h.column(1) * lambda);
    let r = rotation_from_plane_images(&a, &b, &plane.basis);
    let t = h.column(2) * lambda - r * plane.centroid;
    let pose = Pose::new(nalgebra::Rotation3::from_matrix_unchecked(r), t);
    if pose.is_finite() {
        Ok(pose)
    } else {
        Err(degenerate())
    }
}

/// The linear estimator of the online tensor T(t) on a planar scene, the planar counterpart of
/// the paper's eq. (3) (which is degenerate there): the DLT of the homography H_c* from the
/// reference view to the current one (8 unknowns instead of 27, linear in the measurements like
/// eq. 3), then (cR*, ct*) from H_c* and the plane of F*, known from Algorithm 1 (module doc), and
/// T(t) = eq. (1) of them with the known (dR*, dt*): a tensor synthesised from the homography.
/// Same inputs as [`crate::ConstrainedTensorEstimator`]: the points of F* and Fd and the pose of
/// Fd relative to F*; the points must be coplanar in space (as the planar route of Algorithm 1
/// makes them).
#[derive(Debug, Clone)]
pub struct PlanarTensorEstimator {
    /// m* of every point.
    first: Vec<Vec3>,
    /// The sign of each point's depth in F* (F* is virtual: the plane may be behind it).
    depth_sign: Vec<f64>,
    /// The plane nᵀX = d in F*, in units of ‖dt*‖, d > 0.
    normal: Vec3,
    distance: f64,
    basis: [Vec3; 2],
    /// (dR*, dt*/‖dt*‖).
    third_unit: Pose,
    dt_norm: f64,
    last: Option<Pose>,
}

impl PlanarTensorEstimator {
    /// The homography DLT needs four points.
    pub const MIN_POINTS: usize = 4;

    /// Relative RMS distance to the best plane above which the points are not taken as coplanar.
    pub const MAX_FLATNESS: f64 = 1e-6;

    /// From the points of the first (canonical, F*) and third (Fd) views, by index, and the pose of
    /// the third view relative to the first (X_3 = R X_1 + t, any scale).
    pub fn new(
        first: &[Vec3],
        third: &[Vec3],
        third_from_first: &Pose,
    ) -> Result<Self, GeometryError> {
        let (points, third_unit, dt_norm) =
            reconstruct_first_view(first, third, third_from_first, Self::MIN_POINTS)?;
        let plane = PlaneFit::of(&points).ok_or_else(|| GeometryError::Degenerate {
            reason: "the points of the reference view are collinear".into(),
        })?;
        if plane.flatness() > Self::MAX_FLATNESS {
            return Err(GeometryError::Degenerate { reason: format!(
                "the homography-synthesised tensor needs coplanar points (relative distance to their plane {:.1e})",
                plane.flatness()
            ) });
        }
        let (mut normal, mut distance) = (plane.normal, plane.distance());
        let mut basis = plane.basis;
        if distance < 0.0 {
            normal = -normal;
            distance = -distance;
            basis.swap(0, 1);
        }
        if distance < 1e-9 * plane.rms_spread {
            return Err(GeometryError::Degenerate {
                reason: "the plane of the points passes through the reference view's centre".into(),
            });
        }
        Ok(PlanarTensorEstimator {
            first: first.iter().map(|m| m / m.z).collect(),
            depth_sign: points.iter().map(|x| x.z.signum()).collect(),
            normal,
            distance,
            basis,
            third_unit,
            dt_norm,
            last: None,
        })
    }

    /// The number of points the estimator was built for.
    pub fn len(&self) -> usize {
        self.first.len()
    }

    /// Whether the estimator was built for no point at all.
    pub fn is_empty(&self) -> bool {
        self.first.is_empty()
    }

    /// The pose of the second (current) view relative to the first of the last estimate, in the
    /// scale of the dt* given to [`Self::new`].
    pub fn pose(&self) -> Option<Pose> {
        self.last
            .map(|p| Pose::new(p.rotation, p.translation * self.dt_norm))
    }

    /// Nothing to forget (the estimate does not depend on a start); clears [`Self::pose`].
    pub fn reset(&mut self) {
        self.last = None;
    }
}

impl WeightedTensorEstimator for PlanarTensorEstimator {
    const MIN_POINTS: usize = PlanarTensorEstimator::MIN_POINTS;
    const IN_FRONT: bool = true;
    // a linear estimate: no start
    type Start = ();
    fn start(&self) {}
    fn set_start(&mut self, _: ()) {}
    fn len(&self) -> usize {
        self.first.len()
    }
    /// Point k's two DLT equations weigh `weights[k]` when given (zero: not used).
    fn estimate_checked(&mut self, points: CheckedPoints) -> Result<TrifocalTensor, GeometryError> {
        let (second, weights) = (points.second(), points.weights());
        let h = weighted_homography(&self.first, second, weights)?;
        // Z_c m_c = Z* λ H m*: λ makes H Euclidean and puts the points in front of the camera.
        let side: f64 = self
            .first
            .iter()
            .zip(second)
            .zip(&self.depth_sign)
            .filter_map(|((ms, mc), s)| mc.map(|mc| s * mc.dot(&(h * ms)) / mc.norm()))
            .sum();
        let scale = euclidean_scale(&h, &self.basis).ok_or(GeometryError::Degenerate {
            reason: "homography of the current image".into(),
        })?;
        let he = h * (scale * side.signum());
        let r =
            rotation_from_plane_images(&(he * self.basis[0]), &(he * self.basis[1]), &self.basis);
        let t = (he - r) * self.normal * self.distance;
        let pose = Pose::new(nalgebra::Rotation3::from_matrix_unchecked(r), t);
        if !pose.is_finite() {
            return Err(GeometryError::NonFinite {
                what: "tensor estimate",
            });
        }
        self.last = Some(pose);
        Ok(TrifocalTensor::from_poses(&pose, &self.third_unit))
    }
    fn reset(&mut self) {
        PlanarTensorEstimator::reset(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{project, Gen};
    use crate::{pnp::refine_pose, ConstrainedTensorEstimator};
    use nalgebra::Rotation3;
    use proptest::prelude::*;

    /// A plane through (0, 0, depth) of the world (third view, Fd) tilted up to 45°, `n` points on
    /// it, the first (F*) and second (Fc) views relative to the world; None unless every point is
    /// in front of the second and third views (F* may see them from behind: it is virtual).
    pub(crate) fn planar_setup(seed: u64, n: usize) -> Option<(Pose, Pose, Vec<Vec3>)> {
        let mut g = Gen(seed);
        let axis = Vec3::new(g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), 0.0).normalize();
        let tilt = Rotation3::new(axis * g.uniform(0.0, 0.8));
        let centre = Vec3::new(0.0, 0.0, g.uniform(0.6, 1.4));
        let pts: Vec<Vec3> = (0..n)
            .map(|_| centre + tilt * Vec3::new(g.uniform(-0.3, 0.3), g.uniform(-0.3, 0.3), 0.0))
            .collect();
        let first_from_third = g.pose(0.4, 0.6);
        let second_from_third = g.pose(0.4, 0.6);
        let ok = pts.iter().all(|x| {
            x.z > 0.2
                && second_from_third.transform(x).z > 0.2
                && first_from_third.transform(x).z.abs() > 0.05
        });
        ok.then_some((first_from_third, second_from_third, pts))
    }

    proptest! {
        /// The planar pose recovers the pose of a camera from exact images of a planar model
        /// (any plane, not through the origin), and Gauss–Newton keeps it.
        #[test]
        fn planar_pose_recovers_the_pose(seed in any::<u64>(), n in 4usize..16) {
            let Some((_, c_from_d, pts)) = planar_setup(seed, n) else { return Ok(()) };
            let plane = PlaneFit::of(&pts).unwrap();
            prop_assert!(plane.flatness() < 1e-7, "flatness {}", plane.flatness());
            let image: Vec<Option<Vec3>> = pts.iter().map(|x| Some(project(&c_from_d, x))).collect();
            let pose = planar_pose(&pts, &plane, &image, None).unwrap();
            let (dt, dr) = pose.distance_to(&c_from_d);
            prop_assert!(dt < 1e-8 && dr < 1e-8, "{dt} {dr}");
            let (refined, rms) = refine_pose(&pts, &image, None, &pose, 10).unwrap();
            prop_assert!(rms < 1e-12);
            prop_assert!(refined.distance_to(&c_from_d).0 < 1e-9);
        }

        /// The homography-synthesised tensor equals eq. (1) up to scale on exact planar data, with
        /// dt* in any scale, and four of the points are enough.
        #[test]
        fn planar_tensor_equals_eq1(seed in any::<u64>(), n in 4usize..16, scale in 0.1..10.0f64) {
            let Some((star_from_d, c_from_d, pts)) = planar_setup(seed, n) else { return Ok(()) };
            let ms: Vec<Vec3> = pts.iter().map(|x| project(&star_from_d, x)).collect();
            let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
            let mc: Vec<Option<Vec3>> = pts.iter().map(|x| Some(project(&c_from_d, x))).collect();
            let d_from_star = star_from_d.inverse();
            let truth = TrifocalTensor::from_poses(&c_from_d.compose(&d_from_star), &d_from_star);
            let scaled = Pose::new(d_from_star.rotation, d_from_star.translation * scale);
            let mut est = PlanarTensorEstimator::new(&ms, &md, &scaled).unwrap();
            let t = est.estimate(&mc).unwrap();
            prop_assert!(t.distance_up_to_scale(&truth) < 1e-8, "{}", t.distance_up_to_scale(&truth));
            let pose = est.pose().unwrap();
            let expected = c_from_d.compose(&d_from_star);
            prop_assert!((pose.translation - expected.translation * scale).norm() < 1e-7 * scale.max(1.0));
            // and the constrained estimator starts cold on the plane (its DLT is degenerate)
            if n < ConstrainedTensorEstimator::MIN_POINTS {
                return Ok(());
            }
            let mut constrained = ConstrainedTensorEstimator::new(&ms, &md, &scaled).unwrap();
            let tc = constrained.estimate(&mc).unwrap();
            prop_assert!(tc.distance_up_to_scale(&truth) < 1e-8, "constrained {}", tc.distance_up_to_scale(&truth));
        }
    }

    #[test]
    fn the_planar_scenes_are_not_vacuous() {
        let kept = (0..200u64)
            .filter(|&s| planar_setup(s, 10).is_some())
            .count();
        assert!(kept > 100, "{kept} of 200 scenes kept");
    }

    #[test]
    fn non_coplanar_points_are_refused() {
        let mut g = Gen(5);
        let pts = crate::testing::scene(&mut g, 10);
        let star_from_d = Pose::from_thetau(Vec3::new(0.2, 0.0, 0.1), Vec3::new(0.0, 0.1, 0.0));
        let ms: Vec<Vec3> = pts.iter().map(|x| project(&star_from_d, x)).collect();
        let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
        let e = PlanarTensorEstimator::new(&ms, &md, &star_from_d.inverse()).unwrap_err();
        assert!(e.to_string().contains("coplanar"), "{e}");
    }
}
