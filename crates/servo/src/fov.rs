//! `trifocal-fov`: the trifocal law of Zhang, Chaumette and Chen (2019) made to keep every
//! point in the image. The paper proves that the pose converges from almost everywhere
//! (Theorem 1), but nothing in the law looks at where the points go, and a point that leaves the
//! image ends a real task. The features (eq. 17–25), the estimate of T(t) and the law (eq. 31,
//! 34–35) stay the paper's, run by [`AdaptiveTrifocalLaw`]; what is added uses nothing beyond
//! what `trifocal` has (the images and the intrinsics):
//!
//! 1. **A planned path** ([`plan`]). Algorithm 1 reconstructs the scene in Fd up to the scale
//!    of dti, so the image of any camera path can be predicted. Candidate paths from Fi to Fd are
//!    sampled (the rotation along the geodesic, or the other way round; a pivot point between the
//!    desired camera centre and the scene's centre on a straight line in the camera frame; an
//!    optional retreat along the optical axis), and the shortest one (in feature space, which is
//!    what sets the time to follow it) that keeps every predicted point `margin_px` inside the
//!    image is kept, or the one that comes closest. The prediction is scale-free: images do not
//!    change when the scene and the path are scaled together.
//! 2. **Virtual goals along it.** The desired features of the law (Td, Qd of eq. 29) are those of
//!    a sample of the path: at each step the goal moves to the farthest sample whose features are
//!    within `lookahead` of the measured ones (the norm of eq. 31's error), never back. The law
//!    thus regulates to a goal a short way ahead, and the camera follows the path; the last goal
//!    is the desired image's own Td and Qd, so the task ends exactly as `trifocal`'s (same
//!    equilibrium, same accuracy under noise). While a goal is fixed, eq. (39)'s V with respect to
//!    it decreases as in Theorem 1; the gains are `tracking_gain` times the law's until the last
//!    goal (the error to a goal is small, so the twist stays moderate). Because the goal is never
//!    far, the law never starts near its unstable equilibria Ω2–Ω4 (half turns about F*'s axes,
//!    eq. 38), which is what made the 165–180° starts fail: the planner chooses which way to turn.
//! 3. **F* and d\* for that** ([`placement`], [`distance`]). F* is placed as §6 does (dR* = dRi,
//!    dt* away from Fi), at `reference_distance` times the scene's mean depth from Fd rather than
//!    at half of ‖dti‖ (features then measure translations relative to the depth, as images do),
//!    and tilted when Algorithm 2 would be ill-conditioned. The distance d* that eq. (35) uses to
//!    compensate the translation a rotation induces is measured from the camera's own motion (the
//!    twist it was commanded against the change of the normalized tensor), instead of adapted by
//!    eq. (36), which does not converge to d*; once measured, k1 = `translation_rate` · d̂*, so
//!    that the translation error decays at a rate in 1/s whatever the scale of the scene.
//!
//! The prediction and the choice of the path are made once, at setup (and again after a
//! pure-rotation start has found its parallax); a step costs the law's step, a few 9-vector
//! distances and the distance update.

mod distance;
mod placement;
mod plan;
#[cfg(test)]
mod tests;

use crate::error::{bounded, positive};
use crate::features::{ErrorSelection, TensorFeatures};
use crate::reference::ReferenceView;
use crate::{
    AdaptiveTrifocalLaw, Controller, Measurement, SetupError, Status, Step, StepError,
    TrifocalParams,
};
use geometry::{Camera, Pose, Twist, Vec3};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

pub use distance::{reference_centre, DistanceFromMotion};
pub use placement::algorithm2_margin;
pub use plan::{margin, pose_at, reconstruct, Shape};

/// The options of trifocal-fov: the `[trifocal-fov]` table of a scenario. The law itself (gains,
/// estimator, robust estimation, pure-rotation handling) is configured by `[trifocal]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrifocalFovParams {
    /// The margin (pixels) the planned path keeps between every point and the image border
    /// (from a start closer to the border, the required margin rises to it over the first fifth
    /// of the path).
    pub margin_px: f64,
    /// How far ahead the virtual goal is: the norm of eq. (31)'s error between the measured
    /// features and the goal's.
    pub lookahead: f64,
    /// k1 and k2 are multiplied by this while the goal is a virtual one.
    pub tracking_gain: f64,
    /// Where F* is placed: `scene` (dR* = dRi, at `reference_distance` times the scene's mean
    /// depth) or `reference` (`[trifocal.reference]`, as `trifocal` does).
    pub placement: FovPlacement,
    /// ‖dt*‖ in units of the scene's mean depth in Fd (placement `scene`).
    pub reference_distance: f64,
    /// Measure d* from the camera's motion (then k1 = `translation_rate` · d̂*, and eq. 36 is
    /// off); false: eq. (36)'s adaptive d̂* and `[trifocal] k1`, as `trifocal`.
    pub measure_distance: bool,
    /// The rate (1/s) at which the translation error decays once d* is measured.
    pub translation_rate: f64,
    /// d* is used once its relative standard error is below this.
    pub distance_tolerance: f64,
}

/// Where trifocal-fov places the virtual reference view F*.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FovPlacement {
    /// dR* = dRi, dt* along −dti (tilted if Algorithm 2 is ill-conditioned there), at
    /// `reference_distance` times the scene's mean depth.
    Scene,
    /// `[trifocal.reference]`, as the paper's law.
    Reference,
}

impl Default for TrifocalFovParams {
    fn default() -> Self {
        TrifocalFovParams {
            margin_px: 20.0,
            lookahead: 0.2,
            tracking_gain: 3.0,
            placement: FovPlacement::Scene,
            reference_distance: 0.5,
            measure_distance: true,
            translation_rate: 0.5,
            distance_tolerance: 0.05,
        }
    }
}

impl TrifocalFovParams {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), SetupError> {
        bounded(
            "margin_px",
            self.margin_px,
            geometry::Interval::non_negative(geometry::MAX_IMAGE_SIDE as f64),
        )?;
        positive("lookahead", self.lookahead)?;
        positive("tracking_gain", self.tracking_gain)?;
        positive("reference_distance", self.reference_distance)?;
        positive("translation_rate", self.translation_rate)?;
        positive("distance_tolerance", self.distance_tolerance)
    }
}

/// The virtual goals: the features of the planned path's samples, and the one being servoed to.
#[derive(Debug, Clone)]
struct Goals {
    features: Vec<TensorFeatures>,
    /// [T(1l); Q(1l1); Q(2l2)] of each, the elements eq. (31) compares.
    vectors: Vec<SVector<f64, 9>>,
    index: usize,
}

/// [T(1l); Q(1l1); Q(2l2)]: the features eq. (31) subtracts.
fn selected(f: &TensorFeatures, sel: ErrorSelection) -> SVector<f64, 9> {
    let (t, q1, q2) = (f.t_col(0, sel.l), f.q_col(0, sel.l1), f.q_col(1, sel.l2));
    SVector::<f64, 9>::from_column_slice(&[t.x, t.y, t.z, q1.x, q1.y, q1.z, q2.x, q2.y, q2.z])
}

/// What was planned (for reports and tests).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanSummary {
    /// The candidate chosen.
    pub shape: Shape,
    /// The smallest predicted margin along the path (pixels).
    pub min_margin_px: f64,
    /// How far (pixels) the path falls short of the required margin (0: it keeps it).
    pub shortfall_px: f64,
    /// The length of the path in feature space (the norm of eq. 31's error, summed).
    pub feature_length: f64,
}

/// The trifocal law following a planned path that keeps the points in the image.
#[derive(Debug, Clone)]
pub struct TrifocalFovLaw {
    law: AdaptiveTrifocalLaw,
    camera: Camera,
    trifocal: TrifocalParams,
    params: TrifocalFovParams,
    /// Td and Qd of the desired image (the last goal).
    desired: TensorFeatures,
    goals: Option<Goals>,
    plan: Option<PlanSummary>,
    distance: DistanceFromMotion,
    notes: Vec<String>,
}

impl TrifocalFovLaw {
    /// Algorithm 1 with F* placed for the task, the plan, and Algorithm 2, from the initial and
    /// desired images (normalized coordinates, eq. 2).
    pub fn new(
        camera: &Camera,
        initial: &[Vec3],
        desired: &[Vec3],
        trifocal: &TrifocalParams,
        params: &TrifocalFovParams,
    ) -> Result<Self, SetupError> {
        params.validate()?;
        trifocal.validate()?;
        let mut law_params = trifocal.clone();
        let mut notes = Vec::new();
        if params.placement == FovPlacement::Scene {
            // Algorithm 1's steps 1–2 (dRi, dti) as `trifocal` runs them, then F* from the scene.
            let base = ReferenceView::generate(camera, initial, desired, &trifocal.reference)?;
            let scene = (!base.report.pure_rotation)
                .then(|| reconstruct(&base.desired_from_initial, initial, desired))
                .flatten();
            if let Some(scene) = scene {
                let depth = scene.iter().map(|x| x.z).sum::<f64>() / scene.len() as f64;
                let star = placement::place(
                    &base.desired_from_initial,
                    params.reference_distance * depth,
                );
                let t = star.translation;
                law_params.reference.dt_star = Some([t.x, t.y, t.z]);
                law_params.reference.dr_star_thetau_deg = None;
                notes.push(format!(
                    "trifocal-fov: F* at {:.3} of the scene's mean depth from Fd (Algorithm 2 margin {:.3})",
                    params.reference_distance,
                    algorithm2_margin(&star)
                ));
            }
        }
        let law = AdaptiveTrifocalLaw::new(camera, initial, desired, &law_params)?;
        notes.extend(law.notes().iter().cloned());
        let mut fov = TrifocalFovLaw {
            desired: law.reference().desired_features,
            law,
            camera: *camera,
            trifocal: trifocal.clone(),
            params: params.clone(),
            goals: None,
            plan: None,
            distance: DistanceFromMotion::default(),
            notes,
        };
        if !fov.law.in_rotation_phase() {
            fov.plan_path();
        }
        Ok(fov)
    }

    /// Plans the path from the reference view's initial image and builds the goals.
    fn plan_path(&mut self) {
        let reference = self.law.reference();
        let Some(scene) = reconstruct(
            &reference.desired_from_initial,
            &reference.initial,
            &reference.desired,
        ) else {
            self.notes.push(
                "trifocal-fov: the scene does not triangulate in front of both views: no path is planned, the law servoes to the desired image".into(),
            );
            return;
        };
        let star = reference.desired_from_reference;
        let sel = self.law.selection();
        let goal = |desired_from_goal: &Pose| {
            TensorFeatures::from_poses(&desired_from_goal.inverse().compose(&star), &star)
        };
        let length = |poses: &[Pose]| {
            let vectors: Vec<_> = poses
                .iter()
                .step_by(10)
                .map(|p| selected(&goal(p), sel))
                .collect();
            vectors
                .windows(2)
                .map(|w| (w[1] - w[0]).norm())
                .sum::<f64>()
        };
        let plan = plan::plan(
            &self.camera,
            &scene,
            &reference.desired_from_initial,
            self.params.margin_px,
            &length,
        );
        self.notes.push(format!(
            "trifocal-fov: planned path: {}; predicted margin ≥ {:.1} px (required {} px, short by {:.1} px), feature length {:.3}",
            plan.shape, plan.min_margin, self.params.margin_px, plan.shortfall, plan.length
        ));
        let features: Vec<TensorFeatures> = plan.poses.iter().map(goal).collect();
        let vectors = features.iter().map(|f| selected(f, sel)).collect();
        self.goals = Some(Goals {
            features,
            vectors,
            index: 0,
        });
        self.plan = Some(PlanSummary {
            shape: plan.shape,
            min_margin_px: plan.min_margin,
            shortfall_px: plan.shortfall,
            feature_length: plan.length,
        });
    }

    /// The planned path, if one was planned.
    pub fn plan(&self) -> Option<&PlanSummary> {
        self.plan.as_ref()
    }

    /// (goal index, number of goals): how far along the path the goal is (the last index is
    /// the desired image).
    pub fn goal_progress(&self) -> Option<(usize, usize)> {
        self.goals.as_ref().map(|g| (g.index, g.features.len()))
    }

    /// Whether the goal is still a virtual one (not yet the desired image).
    pub fn following(&self) -> bool {
        self.goals
            .as_ref()
            .is_some_and(|g| g.index + 1 < g.features.len())
    }

    /// The law underneath.
    pub fn law(&self) -> &AdaptiveTrifocalLaw {
        &self.law
    }

    /// The measured d* (metres), once its standard error is small enough.
    pub fn measured_distance(&self) -> Option<f64> {
        self.distance.distance(self.params.distance_tolerance)
    }

    /// Moves the goal forward to the farthest sample within `lookahead` of `s` (or closer to `s`
    /// than the current goal) and hands it to the law.
    fn advance(&mut self, s: &SVector<f64, 9>) {
        let Some(goals) = self.goals.as_mut() else {
            return;
        };
        let last = goals.vectors.len() - 1;
        while goals.index < last {
            let next = (s - goals.vectors[goals.index + 1]).norm();
            if next <= self.params.lookahead || next <= (s - goals.vectors[goals.index]).norm() {
                goals.index += 1;
            } else {
                break;
            }
        }
        self.law.set_goal(if goals.index < last {
            goals.features[goals.index]
        } else {
            self.desired
        });
    }

    fn tensor_step(&mut self, m: &Measurement, dt: f64) -> Result<Step, StepError> {
        let f = self.law.measure(m)?;
        let (mut k1, mut k3) = (self.trifocal.k1, self.trifocal.k3);
        if self.params.measure_distance {
            let star = self.law.reference().desired_from_reference;
            let unit = star.translation / star.translation.norm();
            let tau = reference_centre(&f, &star.rotation_matrix(), &unit);
            self.distance.observe(tau, dt);
            if let Some(d) = self.distance.distance(self.params.distance_tolerance) {
                self.law.set_distance_estimate(d);
                k1 = self.params.translation_rate * d;
                k3 = 0.0;
            }
        }
        let s = selected(&f, self.law.selection());
        self.advance(&s);
        let g = if self.following() {
            self.params.tracking_gain
        } else {
            1.0
        };
        self.law.set_gains(k1 * g, self.trifocal.k2 * g, k3);
        let mut step = self.law.control(f, dt)?;
        if self.following() {
            step.status = Status::Running;
        }
        Ok(step)
    }

    /// After a pure-rotation start has found parallax, the law has rebuilt its reference view
    /// from the current image: trifocal-fov rebuilds itself from it too.
    fn rebuild(&mut self) -> Result<(), StepError> {
        let reference = self.law.reference();
        let (initial, desired) = (reference.initial.clone(), reference.desired.clone());
        let mut notes = std::mem::take(&mut self.notes);
        let rebuilt = Self::new(
            &self.camera,
            &initial,
            &desired,
            &self.trifocal,
            &self.params,
        )
        .map_err(|e| StepError::Degenerate {
            reason: format!("re-planning after the pure rotation: {e}"),
        })?;
        notes.push(
            "parallax appeared: F* placed and the path planned from the current image".into(),
        );
        notes.extend(rebuilt.notes.iter().cloned());
        *self = rebuilt;
        self.notes = notes;
        Ok(())
    }
}

impl Controller for TrifocalFovLaw {
    fn name(&self) -> &'static str {
        "trifocal-fov"
    }

    fn step(&mut self, m: &Measurement, dt: f64) -> Result<Step, StepError> {
        let result = if self.law.in_rotation_phase()
            || m.points.len() != self.law.reference().desired.len()
            || !(dt.is_finite() && dt >= 0.0)
        {
            // The law's own checks and its rotation-only phase (a pure-rotation start).
            let was_rotating = self.law.in_rotation_phase();
            let step = self.law.step(m, dt);
            if step.is_ok() && was_rotating && !self.law.in_rotation_phase() {
                self.rebuild()?;
            }
            step
        } else {
            self.tensor_step(m, dt)
        };
        self.distance
            .applied(result.as_ref().map_or(Twist::ZERO, |s| s.twist));
        result
    }

    fn error(&self) -> &[f64] {
        self.law.error()
    }

    fn distance_estimate(&self) -> Option<f64> {
        self.law.distance_estimate()
    }

    fn notes(&self) -> &[String] {
        &self.notes
    }

    fn point_weights(&self) -> Option<&[f64]> {
        self.law.point_weights()
    }

    fn applied(&mut self, twist: &Twist) {
        self.distance.applied(*twist);
    }
}
