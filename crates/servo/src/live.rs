//! The live loop of a real eye-in-hand robot: a [`LiveSession`] is built once from the camera
//! (intrinsics and distortion), the initial and desired images in pixels (with optional point
//! ids), a method of the registry ([`Method`]) and its parameters; each frame it takes the
//! tracked pixels (by id, some possibly lost) and the time since the previous frame and returns
//! the camera twist to command, with the task error norm and a status.
//!
//! Safety, whatever the input:
//! - the twist is saturated by scaling the whole of it (its direction kept) so that
//!   ‖v‖ ≤ `limits.linear` (m/s) and ‖ω‖ ≤ `limits.angular` (rad/s);
//! - a converged task commands zero;
//! - a frame that cannot be used (wrong point count, unknown id, a pixel that is not finite or is
//!   far outside the image, a bad dt) is an error, and a step the law cannot compute (too few
//!   points, a degenerate estimate) is a `Failed` status: in both cases the twist is zero;
//! - nothing that is not finite is ever returned.
//!
//! At set-up the geometry is checked: collinear image points and a planar target (one homography
//! maps the initial image onto the desired one, which makes the tensor estimates of eq. 3 and
//! eq. 12 degenerate) are refused with a [`SetupError`]; nearly collinear points, a weak parallax
//! and a start near an unstable equilibrium of Theorem 1 (a rotation of about 180° about a column
//! of dR*, eq. 58) are reported in [`LiveSession::warnings`].
//!
//! ```
//! use geometry::{CalibratedCamera, Camera, Pose, Vec3};
//! use servo::live::{LiveOptions, LiveSession, LiveSetup, LiveStatus};
//! use servo::{Method, MethodParams};
//!
//! let camera = CalibratedCamera::pinhole(Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480));
//! // Nine non-coplanar points seen from the desired pose and from a start 10 cm to the left.
//! let points: Vec<Vec3> = (0..9)
//!     .map(|k| Vec3::new(0.15 * (k % 3) as f64 - 0.15, 0.15 * (k / 3) as f64 - 0.15, 0.8 + 0.1 * (k % 2) as f64))
//!     .collect();
//! let start = Pose::from_thetau(Vec3::new(-0.1, 0.0, -0.05), Vec3::new(0.0, 0.05, 0.0));
//! let pixel = |pose: &Pose, x: &Vec3| {
//!     let c = pose.inverse().transform(x);
//!     let p = camera.to_pixel(&c);
//!     [p.x, p.y]
//! };
//! let initial: Vec<[f64; 2]> = points.iter().map(|x| pixel(&start, x)).collect();
//! let desired: Vec<[f64; 2]> = points.iter().map(|x| pixel(&Pose::identity(), x)).collect();
//! let params = MethodParams::default();
//! let mut session = LiveSession::new(&LiveSetup {
//!     camera: &camera,
//!     initial: &initial,
//!     desired: &desired,
//!     ids: None,
//!     method: Method::Trifocal,
//!     params: &params,
//!     options: LiveOptions::default(),
//! })
//! .unwrap();
//! // One frame at the start, point 4 lost by the tracker.
//! let mut frame: Vec<Option<[f64; 2]>> = initial.iter().copied().map(Some).collect();
//! frame[4] = None;
//! let out = session.frame(&frame, 0.033).unwrap();
//! assert_eq!(out.status, LiveStatus::Running);
//! assert!(out.twist.v.norm() > 0.0 && out.twist.v.norm() <= 0.5);
//! ```

use crate::{Controller, Measurement, Method, MethodParams, SetupContext, SetupError, Status};
use geometry::homography::homography_rms_error;
use geometry::{
    decompose_essential, estimate_essential, estimate_homography, rotation_from_homography,
    CalibratedCamera, Mat3, Twist, Vec3,
};
use nalgebra::{Rotation3, Vector2};
use std::collections::HashMap;
use thiserror::Error;

/// Limits of the commanded twist.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwistLimits {
    /// Largest ‖v‖ (m/s).
    pub linear: f64,
    /// Largest ‖ω‖ (rad/s).
    pub angular: f64,
}

impl Default for TwistLimits {
    fn default() -> Self {
        TwistLimits {
            linear: 0.5,
            angular: 1.0,
        }
    }
}

impl TwistLimits {
    /// The twist scaled as a whole (direction kept) into the limits; zero if it is not finite.
    pub fn saturate(&self, twist: &Twist) -> Twist {
        if !twist.is_finite() {
            return Twist::ZERO;
        }
        let t = twist.saturated(self.linear, self.angular);
        if t.is_finite() {
            t
        } else {
            Twist::ZERO
        }
    }

    fn validate(&self) -> Result<(), SetupError> {
        for (name, x) in [
            ("limits.linear", self.linear),
            ("limits.angular", self.angular),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(SetupError::Parameter {
                    name,
                    reason: format!("must be positive and finite (got {x})"),
                });
            }
        }
        Ok(())
    }
}

/// Settings of a live session besides the method's own parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveOptions {
    pub limits: TwistLimits,
    /// A frame more than this many seconds after the previous one is refused (s).
    pub max_dt: f64,
    /// Below this RMS transfer error (pixels) of one homography from the initial to the desired
    /// image, and unless the homography is a rotation (a start in pure rotation), the target is
    /// taken as planar and refused.
    pub planar_parallax_px: f64,
    /// Below this RMS homography transfer error (pixels) the parallax is weak: a warning.
    pub weak_parallax_px: f64,
    /// A rotation between the initial and desired views within this angle (degrees) of 180°
    /// about a column of dR* starts near an unstable equilibrium of Theorem 1: a warning.
    pub equilibrium_margin_deg: f64,
}

impl Default for LiveOptions {
    fn default() -> Self {
        LiveOptions {
            limits: TwistLimits::default(),
            max_dt: 1.0,
            planar_parallax_px: 1.0,
            weak_parallax_px: 4.0,
            equilibrium_margin_deg: 20.0,
        }
    }
}

/// What a session is built from.
#[derive(Debug, Clone, Copy)]
pub struct LiveSetup<'a> {
    pub camera: &'a CalibratedCamera,
    /// The image at the start (pixels, as measured: distortion is removed here).
    pub initial: &'a [[f64; 2]],
    /// The image at the goal (pixels).
    pub desired: &'a [[f64; 2]],
    /// The tracker's id of each point (default 0, 1, 2, …).
    pub ids: Option<&'a [u64]>,
    pub method: Method,
    pub params: &'a MethodParams,
    pub options: LiveOptions,
}

/// Where the task stands after a frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LiveStatus {
    Running,
    /// The task error is below the method's threshold: the twist is zero.
    Converged,
    /// The step could not be computed (the reason); the twist is zero and the session goes on.
    Failed(String),
}

impl LiveStatus {
    pub fn name(&self) -> &'static str {
        match self {
            LiveStatus::Running => "running",
            LiveStatus::Converged => "converged",
            LiveStatus::Failed(_) => "failed",
        }
    }
}

/// The command for one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveOutput {
    /// [v; ω] in the current camera frame (m/s, rad/s), saturated, finite.
    pub twist: Twist,
    /// ‖e‖ of the method's task error; None when the step failed.
    pub error_norm: Option<f64>,
    pub status: LiveStatus,
}

/// A frame that cannot be used at all; the caller commands a zero twist.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FrameError {
    #[error("expected {expected} points, got {got}")]
    WrongCount { expected: usize, got: usize },
    #[error("{ids} ids for {points} points")]
    IdsMismatch { ids: usize, points: usize },
    #[error("unknown point id {0}")]
    UnknownId(u64),
    #[error("point id {0} given twice")]
    DuplicateId(u64),
    #[error("dt must be finite, ≥ 0 and ≤ {max} s (got {dt})")]
    Dt { dt: f64, max: f64 },
    #[error("point {id}: {reason}")]
    Pixel { id: u64, reason: String },
}

/// A live servoing session (see the module doc).
pub struct LiveSession {
    camera: CalibratedCamera,
    options: LiveOptions,
    ids: Vec<u64>,
    index_of: HashMap<u64, usize>,
    controller: Box<dyn Controller>,
    measured: Vec<Option<Vec3>>,
    warnings: Vec<String>,
}

impl std::fmt::Debug for LiveSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveSession")
            .field("method", &self.controller.name())
            .field("points", &self.ids.len())
            .finish()
    }
}

/// Collinearity: the smaller/larger eigenvalue of the scatter of the image points.
const COLLINEAR_REFUSE: f64 = 1e-8;
const COLLINEAR_WARN: f64 = 1e-3;

impl LiveSession {
    pub fn new(setup: &LiveSetup<'_>) -> Result<Self, SetupError> {
        let LiveSetup {
            camera,
            initial,
            desired,
            ids,
            method,
            params,
            options,
        } = *setup;
        options.limits.validate()?;
        if !(options.max_dt.is_finite() && options.max_dt > 0.0) {
            return Err(SetupError::Parameter {
                name: "max_dt",
                reason: format!("must be positive and finite (got {})", options.max_dt),
            });
        }
        let n = initial.len();
        if n < 4 {
            // Fewer than any method (or the homography check below) can use.
            return Err(geometry::GeometryError::TooFewPoints { needed: 4, got: n }.into());
        }
        if desired.len() != n {
            return Err(SetupError::Degenerate(format!(
                "{n} initial points but {} desired points",
                desired.len()
            )));
        }
        let ids: Vec<u64> = match ids {
            Some(ids) if ids.len() != n => {
                return Err(SetupError::Degenerate(format!(
                    "{} ids for {n} points",
                    ids.len()
                )))
            }
            Some(ids) => ids.to_vec(),
            None => (0..n as u64).collect(),
        };
        let mut index_of = HashMap::with_capacity(n);
        for (k, id) in ids.iter().enumerate() {
            if index_of.insert(*id, k).is_some() {
                return Err(SetupError::Degenerate(format!("point id {id} given twice")));
            }
        }
        let normalize_all = |pixels: &[[f64; 2]], which: &str| {
            pixels
                .iter()
                .zip(&ids)
                .map(|(p, id)| {
                    normalize_pixel(camera, p).map_err(|reason| {
                        SetupError::Degenerate(format!("{which} point {id}: {reason}"))
                    })
                })
                .collect::<Result<Vec<Vec3>, _>>()
        };
        let initial_m = normalize_all(initial, "initial")?;
        let desired_m = normalize_all(desired, "desired")?;

        let mut warnings = Vec::new();
        for (which, pts) in [("initial", &initial_m), ("desired", &desired_m)] {
            let ratio = collinearity(pts);
            if ratio < COLLINEAR_REFUSE {
                return Err(SetupError::Degenerate(format!(
                    "the {which} image points are collinear: no 3-D structure can be recovered from them"
                )));
            }
            if ratio < COLLINEAR_WARN {
                warnings.push(format!(
                    "the {which} image points are nearly collinear (spread ratio {ratio:.1e}): the estimates will be ill-conditioned"
                ));
            }
        }
        let pixel_scale = 0.5 * (camera.camera.fx + camera.camera.fy);
        let pure_rotation = if n >= 4 {
            let h = estimate_homography(&initial_m, &desired_m)?;
            let rms_px = homography_rms_error(&h, &initial_m, &desired_m) * pixel_scale;
            let (_, orthogonality) = rotation_from_homography(&h);
            let is_rotation = orthogonality < 0.05;
            if rms_px < options.planar_parallax_px && !is_rotation {
                return Err(SetupError::Degenerate(format!(
                    "planar target: one homography maps the initial image onto the desired one to {rms_px:.2} px \
                     (< {} px) and it is not a rotation, so the points are coplanar (or the motion too small to show \
                     their depth); the trifocal tensor estimates of eq. 3 and eq. 12 are degenerate for planar scenes. \
                     Use a non-planar target",
                    options.planar_parallax_px
                )));
            }
            if rms_px < options.weak_parallax_px
                && !(is_rotation && rms_px < options.planar_parallax_px)
            {
                warnings.push(format!(
                    "weak parallax: one homography explains the initial→desired motion to {rms_px:.2} px; \
                     the target is nearly planar or the motion small, and the estimates are sensitive to noise"
                ));
            }
            is_rotation && rms_px < options.planar_parallax_px
        } else {
            false
        };
        if let Some(w) =
            equilibrium_warning(&initial_m, &desired_m, pure_rotation, params, &options)
        {
            warnings.push(w);
        }

        let controller = method.build(
            &SetupContext {
                camera: &camera.camera,
                initial: &initial_m,
                desired: &desired_m,
                desired_depths: None,
                model_points: None,
            },
            params,
        )?;
        Ok(LiveSession {
            camera: camera.clone(),
            options,
            ids,
            index_of,
            controller,
            measured: vec![None; n],
            warnings,
        })
    }

    /// One frame: the pixels of every point in the order of the set-up (None = lost), `dt`
    /// seconds after the previous frame.
    pub fn frame(
        &mut self,
        points: &[Option<[f64; 2]>],
        dt: f64,
    ) -> Result<LiveOutput, FrameError> {
        if points.len() != self.ids.len() {
            return Err(FrameError::WrongCount {
                expected: self.ids.len(),
                got: points.len(),
            });
        }
        self.check_dt(dt)?;
        for (k, p) in points.iter().enumerate() {
            let m = match p {
                Some(p) => Some(self.normalize(k, p)?),
                None => None,
            };
            self.measured[k] = m;
        }
        Ok(self.step(dt))
    }

    /// One frame by id: `points[i]` is the pixel of the point `ids[i]` (None = lost); points
    /// not listed are lost.
    pub fn frame_by_id(
        &mut self,
        ids: &[u64],
        points: &[Option<[f64; 2]>],
        dt: f64,
    ) -> Result<LiveOutput, FrameError> {
        if ids.len() != points.len() {
            return Err(FrameError::IdsMismatch {
                ids: ids.len(),
                points: points.len(),
            });
        }
        self.check_dt(dt)?;
        self.measured.iter_mut().for_each(|m| *m = None);
        for (i, (id, p)) in ids.iter().zip(points).enumerate() {
            let k = *self.index_of.get(id).ok_or(FrameError::UnknownId(*id))?;
            if ids[..i].contains(id) {
                return Err(FrameError::DuplicateId(*id));
            }
            if let Some(p) = p {
                self.measured[k] = Some(self.normalize(k, p)?);
            }
        }
        Ok(self.step(dt))
    }

    /// The ids of the points, in the order of the set-up.
    pub fn ids(&self) -> &[u64] {
        &self.ids
    }

    /// Warnings about the geometry found at set-up.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The method's notes from its construction.
    pub fn notes(&self) -> &[String] {
        self.controller.notes()
    }

    pub fn method_name(&self) -> &'static str {
        self.controller.name()
    }

    /// The law's distance estimate d̂* after the last step, if it has one.
    pub fn distance_estimate(&self) -> Option<f64> {
        self.controller.distance_estimate()
    }

    /// The task error vector of the last successful step.
    pub fn error(&self) -> &[f64] {
        self.controller.error()
    }

    /// The relative pose ᶜM_d the law's estimate implied at its last successful step (see
    /// [`Controller::estimated_current_from_desired`]).
    pub fn estimated_current_from_desired(&self) -> Option<geometry::Pose> {
        self.controller.estimated_current_from_desired()
    }

    pub fn options(&self) -> &LiveOptions {
        &self.options
    }

    /// The ids of the points the method's robust estimator took as mismatched at the last frame
    /// (weight below `max_weight`); empty when the method does not estimate robustly.
    pub fn suspected_mismatches(&self, max_weight: f64) -> impl Iterator<Item = u64> + '_ {
        let weights = self.controller.point_weights().unwrap_or(&[]);
        weights
            .iter()
            .zip(&self.ids)
            .zip(&self.measured)
            .filter(move |((w, _), m)| m.is_some() && **w < max_weight)
            .map(|((_, id), _)| *id)
    }

    /// A warning about the last frame's geometry, if it is fragile: fewer than eight points
    /// tracked, the tracked points nearly collinear, or more than a quarter of them taken as
    /// mismatched by the robust estimator. Computed on demand (no cost when not asked).
    pub fn frame_warning(&self) -> Option<String> {
        let tracked = self.measured.iter().flatten().count();
        if tracked < 8 {
            return Some(format!(
                "only {tracked} of {} points tracked",
                self.measured.len()
            ));
        }
        let ratio = collinearity(self.measured.iter().flatten());
        if ratio < COLLINEAR_WARN {
            return Some(format!(
                "the tracked points are nearly collinear (spread ratio {ratio:.1e})"
            ));
        }
        let mismatched = self.suspected_mismatches(0.1).count();
        if 4 * mismatched > tracked {
            return Some(format!(
                "{mismatched} of {tracked} tracked points taken as mismatched"
            ));
        }
        None
    }

    fn check_dt(&self, dt: f64) -> Result<(), FrameError> {
        if dt.is_finite() && dt >= 0.0 && dt <= self.options.max_dt {
            Ok(())
        } else {
            Err(FrameError::Dt {
                dt,
                max: self.options.max_dt,
            })
        }
    }

    fn normalize(&self, k: usize, p: &[f64; 2]) -> Result<Vec3, FrameError> {
        normalize_pixel(&self.camera, p).map_err(|reason| FrameError::Pixel {
            id: self.ids[k],
            reason,
        })
    }

    fn step(&mut self, dt: f64) -> LiveOutput {
        let m = Measurement::points(&self.measured);
        match self.controller.step(&m, dt) {
            Ok(step) if !step.error_norm.is_finite() => failed("non-finite task error".into()),
            Ok(step) if step.status == Status::Converged => LiveOutput {
                twist: Twist::ZERO,
                error_norm: Some(step.error_norm),
                status: LiveStatus::Converged,
            },
            Ok(step) if !step.twist.is_finite() => failed("non-finite twist".into()),
            Ok(step) => LiveOutput {
                twist: self.options.limits.saturate(&step.twist),
                error_norm: Some(step.error_norm),
                status: LiveStatus::Running,
            },
            Err(e) => failed(e.to_string()),
        }
    }
}

fn failed(reason: String) -> LiveOutput {
    LiveOutput {
        twist: Twist::ZERO,
        error_norm: None,
        status: LiveStatus::Failed(reason),
    }
}

/// Eq. (2) on the undistorted pixel, for a finite pixel within one image size of the image.
fn normalize_pixel(camera: &CalibratedCamera, p: &[f64; 2]) -> Result<Vec3, String> {
    let c = &camera.camera;
    let (w, h) = (c.width as f64, c.height as f64);
    if !(p[0].is_finite() && p[1].is_finite()) {
        return Err(format!("pixel ({}, {}) is not finite", p[0], p[1]));
    }
    if p[0] < -w || p[0] > 2.0 * w || p[1] < -h || p[1] > 2.0 * h {
        return Err(format!(
            "pixel ({}, {}) is more than an image size outside the {}×{} image",
            p[0], p[1], c.width, c.height
        ));
    }
    camera.normalize(&Vector2::new(p[0], p[1])).ok_or_else(|| {
        format!(
            "pixel ({}, {}): the lens distortion cannot be inverted there",
            p[0], p[1]
        )
    })
}

/// The smaller over the larger eigenvalue of the scatter matrix of the points (x, y).
fn collinearity<'a, I>(points: I) -> f64
where
    I: IntoIterator<Item = &'a Vec3> + Clone,
{
    let n = points.clone().into_iter().count() as f64;
    if n < 2.0 {
        return 0.0;
    }
    let (mx, my) = points
        .clone()
        .into_iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.x / n, b + p.y / n));
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p.x - mx, p.y - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
    let (large, small) = (0.5 * tr + disc, 0.5 * tr - disc);
    if large > 0.0 {
        (small / large).max(0.0)
    } else {
        0.0
    }
}

/// Theorem 1 (eq. 38, 58): the unstable equilibria Ω2, Ω3, Ω4 of the trifocal law are the
/// current frames rotated 180° from Fd about dR*(3), dR*(2), dR*(1). At the start Fc = Fi, so a
/// rotation dRi within the margin of such a rotation starts near one of them (slow start).
fn equilibrium_warning(
    initial: &[Vec3],
    desired: &[Vec3],
    pure_rotation: bool,
    params: &MethodParams,
    options: &LiveOptions,
) -> Option<String> {
    let dri: Rotation3<f64> = if pure_rotation {
        let h = estimate_homography(initial, desired).ok()?;
        rotation_from_homography(&h).0
    } else {
        let (e, _) = estimate_essential(initial, desired).ok()?;
        decompose_essential(&e, initial, desired).ok()?.rotation
    };
    let dr_star: Mat3 = match params.trifocal.reference.dr_star_thetau_deg {
        Some(tu) => *Rotation3::new(Vec3::from(tu) * std::f64::consts::PI / 180.0).matrix(),
        None => *dri.matrix(),
    };
    let margin = options.equilibrium_margin_deg.to_radians();
    let (axis, angle) = dri.axis_angle()?;
    if std::f64::consts::PI - angle > margin {
        return None;
    }
    let (column, alignment) = (0..3)
        .map(|j| (j, axis.dot(&dr_star.column(j)).abs()))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    if alignment < margin.cos() {
        return None;
    }
    let omega = ["Ω4", "Ω3", "Ω2"][column];
    Some(format!(
        "the initial view is rotated {:.1}° from the desired one about an axis {:.1}° from dR*({}): \
         near the unstable equilibrium {omega} of Theorem 1 (eq. 58), the start will be slow",
        angle.to_degrees(),
        alignment.min(1.0).acos().to_degrees(),
        column + 1
    ))
}

#[cfg(test)]
mod tests;
