//! The adaptive trifocal-tensor law of Zhang, Chaumette and Chen (2019, §5.1):
//!
//! ω = −k2 LQ⁺ eQ                                  (eq. 35, LQ of eq. 34)
//! v = (1 / dR*(l1)) (−k1 eT − d̂* [T(1l)]× ω)       (eq. 35)
//! d̂*' = k3 eTᵀ [T(1l)]× ω                          (eq. 36, integrated over each period)
//!
//! with eT, eQ the errors of Algorithm 2 (eq. 31) on the normalized tensors (eq. 25) estimated
//! each step from the current, desired and reference images (eq. 3).

use crate::error::{bounded, positive};
use crate::{
    Controller, ErrorSelection, Measurement, ReferenceView, ReferenceViewParams, Resolution, Route,
    SelectionRule, SetupError, Status, Step, StepError, TensorFeatures,
};
use geometry::{
    skew, Camera, ConstrainedTensorEstimator, PlanarTensorEstimator, RobustParams,
    RobustTensorEstimator, Twist, Vec3, WeightedTensorEstimator,
};
use serde::{Deserialize, Serialize};

mod estimator;
mod plane_check;

use estimator::{robust, Estimator};
use plane_check::{PlaneCheck, PlaneVerdict};
pub use plane_check::{PLANE_CHECK_FLOOR, PLANE_CHECK_FRAMES, PLANE_CHECK_RATIO};

/// Gains and options of the trifocal law: the `[trifocal]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrifocalParams {
    /// Translation gain k1 (eq. 35), m/s per unit of eT.
    pub k1: f64,
    /// Rotation gain k2 (eq. 35), 1/s.
    pub k2: f64,
    /// Adaptation gain k3 (eq. 36).
    pub k3: f64,
    /// Initial estimate d̂*(0) of the distance d* = ‖dt*‖ (metres).
    pub d_hat0: f64,
    /// The task is converged when ‖[eT; eQ]‖ falls below this.
    pub stop_error: f64,
    /// Warm-start the tensor estimation with the previous step's tensor.
    pub warm_start: bool,
    /// Estimate the tensor with the M-estimator of `geometry::robust` (IRLS warm-started at the
    /// previous tensor), which ignores mismatched or swapped points; off (the default: it costs
    /// several times the plain step), the plain estimate. `serve` turns it on.
    pub robust: bool,
    /// Placement of the reference view (Algorithm 1).
    #[serde(deserialize_with = "crate::table")]
    pub reference: ReferenceViewParams,
    /// What to do after a start in pure rotation (Algorithm 1 found no parallax).
    pub pure_rotation: PureRotationStrategy,
    /// How T(t) is estimated each step: `constrained` (the default) or the paper's `linear`.
    pub estimator: TensorEstimation,
    /// How Algorithm 2 picks the errors: `best-conditioned` (the default, this project's
    /// choice) or `paper` (the first admissible elements, as Algorithm 2 is written).
    pub selection: SelectionRule,
}

/// The estimator of the online tensor T(t) among F*, Fc and Fd.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TensorEstimation {
    /// The paper's: the 27 elements from eq. (3), linear, with Hartley normalization. Its
    /// equilibrium is very sensitive to measurement errors that persist (a tracker's bias of
    /// 0.01 px on 24 points leaves the camera about a millimetre off on general-motion), and 1 px
    /// of noise on every image leaves it ~3 cm off (the paper's Table 2).
    Linear,
    /// The default: eq. (3) restricted to the tensors of eq. (1) with the known dR*, dt* of
    /// Algorithm 1 ([`geometry::ConstrainedTensorEstimator`]): the maximum-likelihood pose
    /// (cR*, ct*) of the current camera on the points of F* (Gauss–Newton on the reprojection
    /// error, from the previous step's pose), and T(t) = eq. (1) of it. Identical to `linear` on
    /// exact data; under 1 px noise on every image the final error is about 7× smaller, and a
    /// tracker's persistent bias moves the equilibrium ~18× less.
    Constrained,
}

/// The handling of a start in pure rotation (dti = 0), where Ti vanishes and the depths of the
/// points are unobservable, so the reference points m* cannot be transferred (eq. 16).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PureRotationStrategy {
    /// Servo the rotation alone from the homography between the current and desired images
    /// (ω = −k2 θu(ᵈR_c), v = 0) while no parallax appears; if the camera is found to have
    /// translated (the homography no longer explains the images), Algorithm 1 is re-run with the
    /// current image as the initial one and the tensor law takes over.
    RotateFirst,
    /// §6.2.2 as written: dR* = dRi from the homography and the chosen dt*; the points of the
    /// reference view are built on the assumed sphere of `pure_rotation_depth`. These virtual
    /// points are not consistent with the real scene once the camera translates, so the tensor
    /// estimates drift: this mode is only exact when the reference image is real (§6.2.1).
    Paper,
}

impl Default for TrifocalParams {
    fn default() -> Self {
        TrifocalParams {
            k1: 0.15,
            k2: 0.5,
            k3: 1.0,
            d_hat0: 0.4,
            stop_error: 2e-5,
            warm_start: true,
            robust: false,
            reference: Default::default(),
            pure_rotation: PureRotationStrategy::RotateFirst,
            estimator: TensorEstimation::Constrained,
            selection: SelectionRule::BestConditioned,
        }
    }
}

impl TrifocalParams {
    /// Every value in range, else a parameter error naming the field.
    pub fn validate(&self) -> Result<(), SetupError> {
        positive("k1", self.k1)?;
        positive("k2", self.k2)?;
        positive("stop_error", self.stop_error)?;
        bounded(
            "k3",
            self.k3,
            geometry::Interval::non_negative(geometry::MAX_PARAMETER),
        )?;
        // d̂*(0) estimates a distance; its sign is free, its size is a scene's.
        bounded(
            "d_hat0",
            self.d_hat0,
            geometry::Interval::symmetric(geometry::MAX_DISTANCE_M),
        )?;
        self.reference.validate()?;
        Ok(())
    }
}

/// The paper's controller: tensor estimation, features, Algorithm 2 and the adaptive law.
#[derive(Debug, Clone)]
pub struct AdaptiveTrifocalLaw {
    params: TrifocalParams,
    reference: ReferenceView,
    estimator: Estimator,
    selection: ErrorSelection,
    d_hat: f64,
    error: [f64; 9],
    last: Option<TensorFeatures>,
    notes: Vec<String>,
    /// Set while a pure-rotation start is servoed from the homography alone.
    rotation_phase: Option<RotationPhase>,
    /// Set while the third view has not told the two solutions of a planar target apart.
    plane_check: Option<Box<PlaneCheck>>,
}

/// The rotation-only phase after a start in pure rotation ([`PureRotationStrategy::RotateFirst`]).
#[derive(Debug, Clone)]
struct RotationPhase {
    camera: Camera,
    /// The homography residual (pixels) above which the camera has translated.
    parallax_px: f64,
    current: Vec<Vec3>,
    desired: Vec<Vec3>,
}

impl AdaptiveTrifocalLaw {
    /// Builds the reference view (Algorithm 1) from the initial and desired images (normalized
    /// coordinates, eq. 2) and chooses the errors (Algorithm 2).
    ///
    /// ```
    /// use geometry::{Camera, Pose, Vec3};
    /// use servo::{AdaptiveTrifocalLaw, Controller, Measurement, Status, TrifocalParams};
    ///
    /// // Nine non-coplanar points in the desired camera frame, and a start 20 cm to the side.
    /// let points: Vec<Vec3> = (0..9)
    ///     .map(|k| Vec3::new(0.15 * (k % 3) as f64 - 0.15, 0.15 * (k / 3) as f64 - 0.15, 0.8 + 0.1 * (k % 2) as f64))
    ///     .collect();
    /// let image = |d_from_c: &Pose| -> Vec<Vec3> {
    ///     points.iter().map(|x| { let c = d_from_c.inverse().transform(x); c / c.z }).collect()
    /// };
    /// let start = Pose::from_thetau(Vec3::new(0.2, -0.1, -0.1), Vec3::new(0.05, -0.1, 0.1));
    /// let camera = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
    /// let mut law = AdaptiveTrifocalLaw::new(&camera, &image(&start), &image(&Pose::identity()), &TrifocalParams::default()).unwrap();
    /// // The closed loop: measure, step, move the camera by exp(dt [v; ω]).
    /// let mut pose = start;
    /// for _ in 0..3000 {
    ///     let m: Vec<Option<Vec3>> = image(&pose).into_iter().map(Some).collect();
    ///     let step = law.step(&Measurement::points(&m), 0.033).unwrap();
    ///     if step.status == Status::Converged {
    ///         break;
    ///     }
    ///     pose = pose.compose(&Pose::exp(&step.twist, 0.033));
    /// }
    /// assert!(pose.translation.norm() < 1e-4 && pose.thetau().norm() < 1e-4);
    /// ```
    pub fn new(
        camera: &Camera,
        initial: &[Vec3],
        desired: &[Vec3],
        params: &TrifocalParams,
    ) -> Result<Self, SetupError> {
        params.validate()?;
        let reference = ReferenceView::generate(camera, initial, desired, &params.reference)?;
        let pure_rotation = reference.report.pure_rotation;
        let mut law = Self::with_reference(reference, params)?;
        if pure_rotation && params.pure_rotation == PureRotationStrategy::RotateFirst {
            law.rotation_phase = Some(RotationPhase {
                camera: *camera,
                parallax_px: params.reference.pure_rotation_parallax_px,
                current: Vec::with_capacity(desired.len()),
                desired: Vec::with_capacity(desired.len()),
            });
            law.notes.push(
                "pure rotation: the rotation is servoed from the homography of the current and desired \
                 images (ω = −k2 θu(ᵈR_c), v = 0); Algorithm 1 is re-run from the current image if parallax appears"
                    .into(),
            );
        }
        Ok(law)
    }

    /// One step of the rotation-only phase, or None when parallax has appeared and the tensor
    /// law must take over (the reference view is then rebuilt from the current image).
    fn rotation_step(&mut self, m: &Measurement) -> Result<Option<Step>, StepError> {
        let Some(phase) = self.rotation_phase.as_mut() else {
            return Ok(None);
        };
        phase.current.clear();
        phase.desired.clear();
        for (c, d) in m.points.iter().zip(&self.reference.desired) {
            if let Some(c) = c {
                phase.current.push(*c);
                phase.desired.push(*d);
            }
        }
        // H ∝ ᵈR_c for a camera that has only rotated (m_d ∝ ᵈR_c m_c).
        let h = geometry::estimate_homography(&phase.current, &phase.desired)?;
        let pixel_scale = 0.5 * (phase.camera.fx + phase.camera.fy);
        let rms = geometry::homography_rms_error(&h, &phase.current, &phase.desired) * pixel_scale;
        let (rotation, orthogonality) = geometry::rotation_from_homography(&h);
        if rms < phase.parallax_px && orthogonality < 0.05 {
            let tu = geometry::thetau_of(&rotation);
            let twist = Twist::new(Vec3::zeros(), -self.params.k2 * tu);
            if !twist.is_finite() {
                return Err(StepError::NonFinite { what: "twist" });
            }
            self.error = [0.0; 9];
            self.error[3..6].copy_from_slice(tu.as_slice());
            let error_norm = tu.norm();
            return Ok(Some(Step {
                twist,
                error_norm,
                status: Status::of(error_norm, self.params.stop_error),
            }));
        }
        // Parallax: the translation is observable now; Algorithm 1 from the current image.
        if phase.current.len() < m.points.len() {
            return Err(StepError::Degenerate { reason: "parallax appeared during the pure-rotation phase, but Algorithm 1 needs every point".into() });
        }
        let camera = phase.camera;
        let current = std::mem::take(&mut phase.current);
        let reference = ReferenceView::generate(
            &camera,
            &current,
            &self.reference.desired,
            &self.params.reference,
        )
        .map_err(|e| StepError::Degenerate {
            reason: format!("re-running Algorithm 1: {e}"),
        })?;
        let rebuilt =
            Self::with_reference(reference, &self.params).map_err(|e| StepError::Degenerate {
                reason: format!("re-running Algorithm 1: {e}"),
            })?;
        let mut notes = std::mem::take(&mut self.notes);
        notes.push("parallax appeared: Algorithm 1 re-run from the current image".into());
        *self = rebuilt;
        self.notes = notes;
        Ok(None)
    }

    /// The law on a reference view built elsewhere (e.g. from real points, §6.2.1).
    pub fn with_reference(
        reference: ReferenceView,
        params: &TrifocalParams,
    ) -> Result<Self, SetupError> {
        params.validate()?;
        let mut reference = reference;
        // At the first step the current view is the initial one, where T(0) = T* (eq. 15).
        let unresolved = reference.alternative.is_some();
        let plane_check = PlaneCheck::new(&reference, &params.reference)?;
        let estimator = match params.estimator {
            _ if unresolved => Self::planar_estimator(&reference)?,
            TensorEstimation::Linear if reference.report.route == Route::Planar => {
                Self::planar_estimator(&reference)?
            }
            TensorEstimation::Linear => {
                let mut e = RobustTensorEstimator::new(
                    &reference.reference,
                    &reference.desired,
                    RobustParams::default(),
                )?;
                e.estimator_mut().warm_start = params.warm_start;
                e.set_prior(&reference.initial_tensor);
                Estimator::Linear(e)
            }
            TensorEstimation::Constrained => {
                let mut e = ConstrainedTensorEstimator::new(
                    &reference.reference,
                    &reference.desired,
                    &reference.desired_from_reference,
                )?;
                e.warm_start = params.warm_start;
                // Td and Qd by the same estimator as T(t), on the desired image (Fc = Fd: not
                // degenerate for the constrained form, unlike eq. 3): then T = Td exactly when
                // the current image is the desired one, noise in m* and m_d included, instead
                // of where two different estimators happen to agree.
                let desired: Vec<Option<Vec3>> =
                    reference.desired.iter().copied().map(Some).collect();
                let td = e.estimate(&desired)?;
                reference.desired_features = TensorFeatures::from_estimate(
                    &td,
                    &reference.dr_star(),
                    &reference.sign_test,
                    &desired,
                    None,
                )
                .map_err(|err| SetupError::Degenerate {
                    reason: format!("desired tensor Td: {err}"),
                })?;
                e.set_prior(
                    &reference
                        .desired_from_initial
                        .inverse()
                        .compose(&reference.desired_from_reference),
                );
                Estimator::Constrained(robust(e, &reference)?)
            }
        };
        let selection = ErrorSelection::choose_by(
            params.selection,
            &reference.desired_features,
            &reference.dr_star(),
        )?;
        let mut notes = reference.report.notes.clone();
        notes.push(format!(
            "Algorithm 2{}: eT from T(1{}), eQ from Q(1{}) and Q(2{})",
            match params.selection {
                SelectionRule::Paper => " (as written: the first admissible elements)",
                SelectionRule::BestConditioned => "",
            },
            selection.l + 1,
            selection.l1 + 1,
            selection.l2 + 1
        ));
        Ok(AdaptiveTrifocalLaw {
            params: params.clone(),
            reference,
            estimator,
            selection,
            d_hat: params.d_hat0,
            error: [0.0; 9],
            last: None,
            notes,
            rotation_phase: None,
            plane_check,
        })
    }

    /// The homography-synthesised estimator of a planar reference view (its Td already comes
    /// from this estimator, see `ReferenceView::generate`).
    fn planar_estimator(reference: &ReferenceView) -> Result<Estimator, SetupError> {
        let e = PlanarTensorEstimator::new(
            &reference.reference,
            &reference.desired,
            &reference.desired_from_reference,
        )?;
        Ok(Estimator::Planar(robust(e, reference)?))
    }

    /// One frame of the third view's test ([`PlaneCheck`]); when it decides, the law is rebuilt
    /// on the solution found.
    fn check_plane(&mut self, m: &Measurement) {
        let Some(check) = self.plane_check.as_mut() else {
            return;
        };
        let Some(PlaneVerdict {
            winner,
            frames,
            rms_winner,
            rms_other,
        }) = check.observe(m)
        else {
            return;
        };
        let check = self.plane_check.take().expect("checked above");
        let mut reference = if winner == 0 {
            let mut r = self.reference.clone();
            r.alternative = None;
            r
        } else {
            check.alternative
        };
        reference.report.resolution = Some(Resolution::ThirdView);
        let mut notes = std::mem::take(&mut self.notes);
        match Self::with_reference(reference, &self.params) {
            Ok(mut rebuilt) => {
                notes.push(format!(
                    "plane: the third view decided after {frames} frames for {} solution (RMS reprojection error {rms_winner:.1e} against {rms_other:.1e}, normalized units): T(t) from the {} estimator from now on",
                    if winner == 0 { "the starting" } else { "the other" },
                    match self.params.estimator {
                        TensorEstimation::Constrained => "constrained",
                        TensorEstimation::Linear => "homography-synthesised",
                    }
                ));
                // Algorithm 2 may choose other elements on the other solution's F*.
                if let Some(selection) = rebuilt.notes.last().filter(|n| !notes.contains(n)) {
                    notes.push(selection.clone());
                }
                rebuilt.d_hat = self.d_hat;
                rebuilt.notes = notes;
                *self = rebuilt;
            }
            Err(e) => {
                notes.push(format!("plane: the third view's solution could not be set up ({e}); the starting one is kept"));
                self.notes = notes;
            }
        }
    }

    /// The reference view of Algorithm 1 the law servos with.
    pub fn reference(&self) -> &ReferenceView {
        &self.reference
    }

    /// The errors chosen by Algorithm 2.
    pub fn selection(&self) -> ErrorSelection {
        self.selection
    }

    /// The normalized features of the last successful step.
    pub fn last_features(&self) -> Option<&TensorFeatures> {
        self.last.as_ref()
    }

    /// The law's parameters.
    pub fn params(&self) -> &TrifocalParams {
        &self.params
    }
}

impl Controller for AdaptiveTrifocalLaw {
    fn name(&self) -> &'static str {
        "trifocal"
    }

    fn step(&mut self, m: &Measurement, dt: f64) -> Result<Step, StepError> {
        if m.points.len() != self.estimator.len() {
            return Err(StepError::WrongCount {
                expected: self.estimator.len(),
                got: m.points.len(),
            });
        }
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(StepError::NonFinite { what: "dt" });
        }
        if let Some(step) = self.rotation_step(m)? {
            return Ok(step);
        }
        // A planar target's third view (it may rebuild the law on the other solution).
        self.check_plane(m);
        let f = self.measure(m)?;
        self.control(f, dt)
    }

    fn error(&self) -> &[f64] {
        &self.error
    }

    fn distance_estimate(&self) -> Option<f64> {
        Some(self.d_hat)
    }

    fn notes(&self) -> &[String] {
        &self.notes
    }

    fn point_weights(&self) -> Option<&[f64]> {
        if self.params.robust {
            self.estimator.weights()
        } else {
            None
        }
    }

    /// From the last normalized tensor (eq. 25–26): (cR*, ct*/d*) in closed form
    /// ([`crate::pose_from_tensor`]), then cRd = cR* dR*ᵀ and
    /// ctd = ct* − cRd dt*, in units of d* = ‖dt*‖.
    fn estimated_current_from_desired(&self) -> Option<geometry::Pose> {
        let f = self.last.as_ref()?;
        let desired_from_reference = &self.reference.desired_from_reference;
        let b_hat = desired_from_reference.translation.try_normalize(1e-12)?;
        let dr_star = self.reference.dr_star();
        let current_from_reference = crate::pose_from_tensor(f, &dr_star, &b_hat);
        let current_from_desired_rotation =
            current_from_reference.rotation * desired_from_reference.rotation.inverse();
        let ctd = current_from_reference.translation - current_from_desired_rotation * b_hat;
        Some(geometry::Pose::new(current_from_desired_rotation, ctd))
    }
}

/// The two halves of a step, for the laws built on this one (`trifocal-fov`), which act
/// between the measurement of the features and the control law.
impl AdaptiveTrifocalLaw {
    /// Whether the step is servoed from the homography alone (a pure-rotation start).
    pub(crate) fn in_rotation_phase(&self) -> bool {
        self.rotation_phase.is_some()
    }

    /// The normalized features of the current image: eq. (3) on (m*, m_c, m_d), then the sign,
    /// eq. (18) and eq. (25).
    pub(crate) fn measure(&mut self, m: &Measurement) -> Result<TensorFeatures, StepError> {
        let raw = self.estimator.estimate(m.points, self.params.robust)?;
        TensorFeatures::from_estimate(
            &raw,
            &self.reference.dr_star(),
            &self.reference.sign_test,
            m.points,
            self.last.as_ref(),
        )
    }

    /// The law (eq. 31, 34–36) on measured features: the twist, and d̂* integrated over `dt`.
    pub(crate) fn control(&mut self, f: TensorFeatures, dt: f64) -> Result<Step, StepError> {
        let dr_star = self.reference.dr_star();
        let sel = self.selection;
        let (et, eq) = sel.errors(&f, &self.reference.desired_features);
        // ω = −k2 (LQᵀLQ)⁻¹ LQᵀ eQ; LQᵀLQ is positive definite (Property 1).
        let lq = sel.interaction_q(&f);
        let chol = (lq.transpose() * lq)
            .cholesky()
            .ok_or_else(|| StepError::Degenerate {
                reason: "LQᵀLQ is not positive definite (Property 1 violated)".into(),
            })?;
        let w = -self.params.k2 * chol.solve(&(lq.transpose() * eq));
        let t1l = f.t_col(0, sel.l);
        let t_cross_w = skew(&t1l) * w;
        let v = (-self.params.k1 * et - self.d_hat * t_cross_w) / dr_star[(sel.l, 0)];
        let twist = Twist::new(v, w);
        if !twist.is_finite() {
            return Err(StepError::NonFinite { what: "twist" });
        }
        // Eq. (36), integrated over the control period.
        self.d_hat += dt * self.params.k3 * et.dot(&t_cross_w);
        self.error[..3].copy_from_slice(et.as_slice());
        self.error[3..].copy_from_slice(eq.as_slice());
        self.last = Some(f);
        let error_norm = (et.norm_squared() + eq.norm_squared()).sqrt();
        Ok(Step {
            twist,
            error_norm,
            status: Status::of(error_norm, self.params.stop_error),
        })
    }

    /// Replaces d̂* (eq. 35–36's estimate of the distance d*).
    pub(crate) fn set_distance_estimate(&mut self, d_hat: f64) {
        self.d_hat = d_hat;
    }

    /// Replaces the gains k1, k2, k3 of eq. (35)–(36).
    pub(crate) fn set_gains(&mut self, k1: f64, k2: f64, k3: f64) {
        self.params.k1 = k1;
        self.params.k2 = k2;
        self.params.k3 = k3;
    }

    /// Replaces the desired features Td, Qd (a virtual goal); Algorithm 2's choice stays.
    pub(crate) fn set_goal(&mut self, desired: TensorFeatures) {
        self.reference.desired_features = desired;
    }
}
