//! Estimation of the online tensor T(t) among F*, Fc and Fd when the pose of Fd relative to F*
//! is known, as it is in the trifocal law: F* is placed by Algorithm 1, so dR* and dt* are
//! constants of the task and only the current camera moves.
//!
//! Eq. (1) with the second camera unknown is linear in X = [cR* | ct*] (3×4):
//!
//! T(j) = X(:, j) dt*ᵀ − X(:, 4) dR*ᵀ(j),
//!
//! so the incidence relation of eq. (3), [m_c]× (Σ_j m*_j T(j)) [m_d]× = 0₃ₓ₃, reads for every
//! f ⊥ m_d: [m_c]× X w_f = 0 with w_f = [(dt*ᵀ f) m*; −(dR* m*)ᵀ f]. On exact data
//! w_f ∝ [X*_p; 1], X*_p = Z*_p m*_p the point reconstructed in F* from (m*, m_d) with the known
//! dR*, dt*: eq. (3) restricted to eq. (1) is the projection of known 3-D points by the current
//! camera, X X̃*_p ∥ m_c. So the estimator
//!
//! 1. reconstructs X*_p once (m_d × (Z dR* m* + dt*) = 0 in the least-squares sense), in units
//!    of ‖dt*‖ (the scale of Algorithm 1 is arbitrary);
//! 2. each step estimates the current camera's pose (cR*, ct*) on them: Gauss–Newton on the
//!    reprojection error ([`crate::refine_pose`], the maximum-likelihood pose for Gaussian
//!    noise on m_c) from the previous step's pose, or without one from the normalized DLT
//!    ([`crate::dlt_pose`], 12 unknowns instead of the 27 of eq. 3) and, when the points are
//!    (nearly) coplanar — a planar target, where the DLT is degenerate — from the pose of the
//!    plane's homography ([`crate::planar_pose`]): [`crate::initial_pose`];
//! 3. returns T(t) = eq. (1) of that pose.
//!
//! It needs 6 points instead of 7 (4 on a plane), is exact on exact data, and the estimate is a tensor of the
//! form of eq. (1) by construction. Unlike the linear estimates (27 unknowns, or a 3×4 DLT, which
//! is ill-conditioned when the scene is shallow), the pose it returns is the one that explains
//! the current image best, so small persistent measurement errors move it (and the servo's
//! equilibrium) little.

use crate::estimate::reconstruct_first_view;
use crate::planar::PlaneFit;
use crate::pnp::{initial_pose, refine_pose, PLANAR_START_FLATNESS};
use crate::{CheckedPoints, GeometryError, Pose, TrifocalTensor, Vec3, WeightedTensorEstimator};

/// Most Gauss–Newton iterations of one pose refinement (it converges in a few from the previous
/// step's pose).
const REFINE_ITERATIONS: usize = 10;

/// The estimator of T(t) for a fixed first (F*) and third (Fd) view, with known third-from-first
/// pose (dR*, dt*, in any scale).
#[derive(Debug, Clone)]
pub struct ConstrainedTensorEstimator {
    /// X*_p of every point in F*, in units of ‖dt*‖.
    points: Vec<Vec3>,
    /// Their plane, when they are (nearly) coplanar: the cold start then also tries the pose
    /// from the plane's homography, since the 3×4 DLT is degenerate on a plane and
    /// ill-conditioned near one.
    plane: Option<PlaneFit>,
    /// (dR*, dt*/‖dt*‖): the third view in the units of the points.
    third_unit: Pose,
    dt_norm: f64,
    /// The last second-from-first pose (translation in units of ‖dt*‖), the start of the next
    /// refinement.
    warm: Option<Pose>,
    /// Start each refinement from the previous step's pose, else from the DLT every step.
    pub warm_start: bool,
    /// The RMS reprojection error of the last estimate (normalized image units).
    rms: f64,
}

impl ConstrainedTensorEstimator {
    /// The DLT of the pose needs six points.
    pub const MIN_POINTS: usize = 6;
    /// On a (nearly) planar model four are enough (the pose from the plane's homography).
    pub const PLANAR_MIN_POINTS: usize = 4;

    /// From the points of the first (canonical) and third views, by index, and the pose of the
    /// third view relative to the first (X_3 = R X_1 + t).
    ///
    /// Then one estimate per image of the moving view ([`WeightedTensorEstimator::estimate`]):
    ///
    /// ```
    /// use geometry::{ConstrainedTensorEstimator, Pose, TrifocalTensor, Vec3, WeightedTensorEstimator};
    ///
    /// let points: Vec<Vec3> = (0..8)
    ///     .map(|k| Vec3::new(0.1 * (k % 4) as f64 - 0.15, 0.2 * (k / 4) as f64 - 0.1, 1.0 + 0.1 * (k % 3) as f64))
    ///     .collect();
    /// let image = |p: &Pose| -> Vec<Vec3> {
    ///     points.iter().map(|x| { let c = p.transform(x); c / c.z }).collect()
    /// };
    /// let d_from_star = Pose::from_thetau(Vec3::new(0.3, -0.1, 0.2), Vec3::new(0.1, 0.0, -0.2));
    /// let mut estimator =
    ///     ConstrainedTensorEstimator::new(&image(&Pose::identity()), &image(&d_from_star), &d_from_star).unwrap();
    /// let c_from_star = Pose::from_thetau(Vec3::new(-0.1, 0.1, 0.05), Vec3::new(0.0, 0.15, 0.05));
    /// let current: Vec<Option<Vec3>> = image(&c_from_star).into_iter().map(Some).collect();
    /// let t = estimator.estimate(&current).unwrap();
    /// // A tensor of the form of eq. (1), here exactly that of the true pose.
    /// assert!(t.distance_up_to_scale(&TrifocalTensor::from_poses(&c_from_star, &d_from_star)) < 1e-9);
    /// let pose = estimator.pose().unwrap();
    /// assert!((pose.translation - c_from_star.translation).norm() < 1e-9);
    /// ```
    pub fn new(
        first: &[Vec3],
        third: &[Vec3],
        third_from_first: &Pose,
    ) -> Result<Self, GeometryError> {
        let (points, third_unit, dt_norm) =
            reconstruct_first_view(first, third, third_from_first, Self::PLANAR_MIN_POINTS)?;
        // A planar (or nearly planar) model: the cold start goes through the plane's homography.
        let plane = PlaneFit::of(&points).filter(|p| p.flatness() < PLANAR_START_FLATNESS);
        if plane.is_none() && points.len() < Self::MIN_POINTS {
            return Err(GeometryError::TooFewPoints {
                needed: Self::MIN_POINTS,
                got: points.len(),
            });
        }
        Ok(ConstrainedTensorEstimator {
            points,
            plane,
            third_unit,
            dt_norm,
            warm: None,
            warm_start: true,
            rms: f64::NAN,
        })
    }

    /// How many points the estimator was built with.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether it was built with no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The fewest measured points of an estimate: [`Self::MIN_POINTS`], or
    /// [`Self::PLANAR_MIN_POINTS`] on a (nearly) planar model.
    pub fn min_points(&self) -> usize {
        if self.plane.is_some() {
            Self::PLANAR_MIN_POINTS
        } else {
            Self::MIN_POINTS
        }
    }

    /// The (weighted) RMS reprojection error of the last estimate in normalized image units: how
    /// well a pose explains the current image on the points of F* (NaN before the first).
    pub fn rms(&self) -> f64 {
        self.rms
    }

    /// The pose of the second (current) view relative to the first of the last estimate
    /// (X_2 = cR* X_1 + ct*, in the scale of the dt* given to [`Self::new`]).
    pub fn pose(&self) -> Option<Pose> {
        self.warm
            .map(|p| Pose::new(p.rotation, p.translation * self.dt_norm))
    }

    /// Forget the previous solution (the next step starts from the DLT).
    pub fn reset(&mut self) {
        self.warm = None;
    }

    /// A guess of the next second-from-first pose (e.g. the initial one before the first step),
    /// used as the warm start of the next estimate.
    pub fn set_prior(&mut self, second_from_first: &Pose) {
        self.warm = Some(Pose::new(
            second_from_first.rotation,
            second_from_first.translation / self.dt_norm,
        ));
    }
}

impl WeightedTensorEstimator for ConstrainedTensorEstimator {
    const MIN_POINTS: usize = ConstrainedTensorEstimator::MIN_POINTS;
    const IN_FRONT: bool = true;
    /// [`ConstrainedTensorEstimator::min_points`]: a planar model needs only four points.
    fn required_points(&self) -> usize {
        self.min_points()
    }
    fn estimate_checked(&mut self, points: CheckedPoints) -> Result<TrifocalTensor, GeometryError> {
        let (second, weights) = (points.second(), points.weights());
        let warm = self.warm.filter(|_| self.warm_start).and_then(|start| {
            refine_pose(&self.points, second, weights, &start, REFINE_ITERATIONS).ok()
        });
        let (pose, rms) = match warm {
            Some(found) => found,
            None => initial_pose(
                &self.points,
                self.plane.as_ref(),
                second,
                weights,
                REFINE_ITERATIONS,
            )?,
        };
        if !pose.is_finite() {
            return Err(GeometryError::NonFinite {
                what: "tensor estimate",
            });
        }
        self.warm = Some(pose);
        self.rms = rms;
        // Eq. (1) of (cR*, ct*/‖dt*‖) and (dR*, dt*/‖dt*‖): the tensor divided by ‖dt*‖.
        Ok(TrifocalTensor::from_poses(&pose, &self.third_unit))
    }
    fn reset(&mut self) {
        ConstrainedTensorEstimator::reset(self)
    }
    fn len(&self) -> usize {
        self.points.len()
    }
    /// The pose the next refinement starts from (translation in units of ‖dt*‖).
    type Start = Option<Pose>;
    fn start(&self) -> Self::Start {
        self.warm
    }
    fn set_start(&mut self, start: Self::Start) {
        self.warm = start;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pnp::dlt_pose;
    // setup(): F* and Fc relative to Fd (the world), every point in front of all three.
    use crate::testing::{project, setup, Gen};
    use crate::Twist;
    use proptest::prelude::*;

    /// The images of `pts` (given in Fd) in F*, Fd and Fc, every point measured in Fc.
    fn three_views(
        star_from_d: &Pose,
        c_from_d: &Pose,
        pts: &[Vec3],
    ) -> (Vec<Vec3>, Vec<Vec3>, Vec<Option<Vec3>>) {
        let ms = pts.iter().map(|x| project(star_from_d, x)).collect();
        let md = pts.iter().map(|x| x / x.z).collect();
        let mc = pts.iter().map(|x| Some(project(c_from_d, x))).collect();
        (ms, md, mc)
    }

    proptest! {
        /// On exact data the estimate is eq. (1) up to scale (1e-9 cold, 1e-8 warm), with
        /// the dt* given in another scale (the scale of Algorithm 1 is arbitrary).
        #[test]
        fn estimate_equals_eq1_up_to_scale(seed in any::<u64>(), n in 7usize..20, scale in 0.1..10.0f64) {
            let Some((star_from_d, c_from_d, pts)) = setup(seed, n) else { return Ok(()) };
            let (ms, md, mc) = three_views(&star_from_d, &c_from_d, &pts);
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
            let (ms, md, mut mc) = three_views(&star_from_d, &c_from_d, &pts);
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

    /// Σ_p ‖π(R X_p + t) − π(m_p)‖² of a pose (second from first) on the first view's points.
    fn reprojection_cost(pose: &Pose, first_points: &[Vec3], second: &[Option<Vec3>]) -> f64 {
        first_points
            .iter()
            .zip(second)
            .map(|(x, m)| {
                let m = m.unwrap();
                let y = pose.transform(x);
                (y.x / y.z - m.x / m.z).powi(2) + (y.y / y.z - m.y / m.z).powi(2)
            })
            .sum()
    }

    /// A noisy second view: each point moved by up to `r` (normalized units) in x and y.
    fn noisy(g: &mut Gen, pts: &[Vec3], c_from_d: &Pose, r: f64) -> Vec<Option<Vec3>> {
        pts.iter()
            .map(|x| {
                let m = project(c_from_d, x);
                Some(Vec3::new(
                    m.x + g.uniform(-r, r),
                    m.y + g.uniform(-r, r),
                    1.0,
                ))
            })
            .collect()
    }

    proptest! {
        /// On noisy data the estimate is a minimum of the reprojection error: no small step of
        /// the pose along any of its six directions lowers it, and the tensor is eq. (1) of that
        /// pose.
        #[test]
        fn estimate_minimizes_the_reprojection_error(seed in any::<u64>(), n in 8usize..20) {
            let Some((star_from_d, c_from_d, pts)) = setup(seed, n) else { return Ok(()) };
            let mut g = Gen(seed ^ 0x5eed);
            let (ms, md, _) = three_views(&star_from_d, &c_from_d, &pts);
            let mc = noisy(&mut g, &pts, &c_from_d, 2e-3);
            let d_from_star = star_from_d.inverse();
            let mut est = ConstrainedTensorEstimator::new(&ms, &md, &d_from_star).unwrap();
            let t = est.estimate(&mc).unwrap();
            let pose = est.pose().unwrap();
            prop_assert!(t.distance_up_to_scale(&TrifocalTensor::from_poses(&pose, &d_from_star)) < 1e-12);
            // the points of F* are exact here (exact m* and m_d)
            let first: Vec<Vec3> = pts.iter().map(|x| star_from_d.transform(x)).collect();
            let best = reprojection_cost(&pose, &first, &mc);
            for k in 0..6 {
                for h in [-1e-5, 1e-5] {
                    let mut xi = [0.0; 6];
                    xi[k] = h;
                    let step = Pose::exp(&Twist::new(Vec3::new(xi[0], xi[1], xi[2]), Vec3::new(xi[3], xi[4], xi[5])), 1.0);
                    let moved = reprojection_cost(&step.compose(&pose), &first, &mc);
                    prop_assert!(moved >= best * (1.0 - 1e-9), "direction {k}: {moved} < {best}");
                }
            }
        }

        /// With the M-estimator, a point swapped for another does not move the pose.
        #[test]
        fn the_robust_constrained_estimate_ignores_a_swapped_point(seed in any::<u64>()) {
            let Some((star_from_d, c_from_d, pts)) = setup(seed, 12) else { return Ok(()) };
            let (ms, md, mut mc) = three_views(&star_from_d, &c_from_d, &pts);
            if (mc[3].unwrap() - mc[8].unwrap()).norm() < 0.05 {
                return Ok(());
            }
            mc[8] = mc[3];
            let d_from_star = star_from_d.inverse();
            let truth = TrifocalTensor::from_poses(&c_from_d.compose(&d_from_star), &d_from_star);
            let inner = ConstrainedTensorEstimator::new(&ms, &md, &d_from_star).unwrap();
            let mut est = crate::RobustTensorEstimator::with_estimator(inner, &ms, &md, Default::default()).unwrap();
            let t = est.estimate_robust(&mc).unwrap();
            prop_assert!(t.distance_up_to_scale(&truth) < 1e-8, "{}", t.distance_up_to_scale(&truth));
            prop_assert_eq!(est.weights()[8], 0.0);
        }
    }

    /// In shallow scenes (depths within ±2 % of the distance) the DLT of a full 3×4 camera is
    /// ill-conditioned: over 100 random scenes (8 noisy images each, 0.7 px)
    /// the refined pose's rotation error is on average at least 1.8 times smaller, and never
    /// more than 10 % larger.
    #[test]
    fn refinement_beats_the_linear_estimate_in_shallow_scenes() {
        let mut ratios = Vec::new();
        for seed in 0..100u64 {
            let mut g = Gen(seed);
            let pts: Vec<Vec3> = (0..12)
                .map(|_| {
                    Vec3::new(
                        g.uniform(-0.3, 0.3),
                        g.uniform(-0.3, 0.3),
                        g.uniform(0.98, 1.02),
                    )
                })
                .collect();
            let star_from_d = Pose::from_thetau(g.vec3(0.3), g.vec3(0.3));
            let c_from_d = Pose::from_thetau(g.vec3(0.1), g.vec3(0.1));
            if !pts
                .iter()
                .all(|x| star_from_d.transform(x).z > 0.3 && c_from_d.transform(x).z > 0.3)
            {
                continue;
            }
            let (ms, md, _) = three_views(&star_from_d, &c_from_d, &pts);
            let d_from_star = star_from_d.inverse();
            let truth = c_from_d.compose(&d_from_star);
            let mut est = ConstrainedTensorEstimator::new(&ms, &md, &d_from_star).unwrap();
            let (mut linear, mut refined) = (0.0, 0.0);
            for _ in 0..8 {
                let mc = noisy(&mut g, &pts, &c_from_d, 1e-3);
                let dlt = dlt_pose(&est.points, &mc, None).unwrap();
                let dlt = Pose::new(dlt.rotation, dlt.translation * est.dt_norm);
                est.reset();
                est.estimate(&mc).unwrap();
                let ml = est.pose().unwrap();
                let err = |p: &Pose| p.compose(&truth.inverse()).thetau().norm();
                linear += err(&dlt);
                refined += err(&ml);
            }
            assert!(
                refined < 1.1 * linear,
                "seed {seed}: refined {refined}, linear {linear}"
            );
            ratios.push(linear / refined);
        }
        assert!(ratios.len() >= 80, "{} scenes", ratios.len());
        let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
        assert!(mean > 1.8, "mean ratio {mean}");
    }

    #[test]
    fn bad_inputs_are_errors() {
        let p = vec![Vec3::new(0.0, 0.0, 1.0); 6];
        let same_centre = Pose::identity();
        assert!(ConstrainedTensorEstimator::new(&p, &p, &same_centre).is_err());
        let pose = Pose::new(nalgebra::Rotation3::identity(), Vec3::new(0.1, 0.0, 0.0));
        assert!(ConstrainedTensorEstimator::new(&p[..5], &p[..5], &pose).is_err());
        // the same ray in both views: no parallax, no depth
        assert!(ConstrainedTensorEstimator::new(&p, &p, &pose).is_err());
        // points at 1 m seen from 0.1 m aside
        let third: Vec<Vec3> = p.iter().map(|x| x + pose.translation).collect();
        let mut est = ConstrainedTensorEstimator::new(&p, &third, &pose).unwrap();
        let mut m: Vec<Option<Vec3>> = p.iter().copied().map(Some).collect();
        m[0] = Some(Vec3::new(f64::NAN, 0.0, 1.0));
        assert!(est.estimate(&m).is_err());
        assert!(est.estimate(&m[..3]).is_err());
        m[0] = Some(Vec3::new(0.0, 0.0, -1.0));
        assert!(est.estimate(&m).is_err(), "a point behind the camera");
    }
}
