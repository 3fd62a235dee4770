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
//! At set-up the geometry is checked: collinear image points are refused with a [`SetupError`];
//! a planar target takes the planar route of Algorithm 1 ([`crate::PlanarAnalysis`]; the notes
//! say which route ran); nearly collinear points, a weak parallax on the general route and a
//! start near an unstable equilibrium of Theorem 1 (a rotation of about 180° about a column of
//! dR*, eq. 58) are reported in [`LiveSession::warnings`].
//!
//! ```
//! use geometry::{CalibratedCamera, Camera, Pose, Vec3};
//! use servo::{LiveOptions, LiveSession, LiveSetup, LiveStatus, Method, MethodParams};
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

mod checks;
mod options;
mod params;

pub use options::{FrameError, LiveOptions, LiveOutput, LiveSetup, LiveStatus, TwistLimits};
pub use params::{live_params, LiveParamsError};

/// A robust weight below this marks a point as mismatched ([`LiveSession::frame_notes`]).
pub const MISMATCH_WEIGHT: f64 = 0.1;

/// What a client is told about a frame besides its twist (see [`LiveSession::frame_notes`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameNotes {
    /// The ids of the points the robust estimator ignored (weight below [`MISMATCH_WEIGHT`]).
    pub mismatched: Vec<u64>,
    /// A fragile geometry ([`LiveSession::frame_warning`]).
    pub warning: Option<String>,
}

use crate::{
    Controller, Measurement, Method, ReferenceView, Route, SetupContext, SetupError, Status,
};
use checks::{
    collinearity, equilibrium_warning, normalize_pixel, COLLINEAR_REFUSE, COLLINEAR_WARN,
};
use geometry::{CalibratedCamera, Twist, Vec3};
use std::collections::HashMap;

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

impl LiveSession {
    /// Checks the set-up (module doc), normalizes the images and builds the method's controller.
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
        crate::error::positive("max_dt", options.max_dt)?;
        if method == Method::Ibvs {
            // Its interaction matrix needs the points' depths, every frame (depth = "current" or
            // "mean") or at the goal ("desired"); a live session is given pixels only.
            return Err(SetupError::Degenerate {
                reason: "ibvs needs the depths of the points, which a live session is not given \
                         (the image-only methods: trifocal, trifocal-fov, homography, all-tensor, \
                         tensor-pbvs)"
                    .into(),
            });
        }
        let n = initial.len();
        if n < 4 {
            // Fewer than any method (or the homography check below) can use.
            return Err(geometry::GeometryError::TooFewPoints { needed: 4, got: n }.into());
        }
        if desired.len() != n {
            return Err(SetupError::Degenerate {
                reason: format!("{n} initial points but {} desired points", desired.len()),
            });
        }
        let ids: Vec<u64> = match ids {
            Some(ids) if ids.len() != n => {
                return Err(SetupError::Degenerate {
                    reason: format!("{} ids for {n} points", ids.len()),
                })
            }
            Some(ids) => ids.to_vec(),
            None => (0..n as u64).collect(),
        };
        let mut index_of = HashMap::with_capacity(n);
        for (k, id) in ids.iter().enumerate() {
            if index_of.insert(*id, k).is_some() {
                return Err(SetupError::Degenerate {
                    reason: format!("point id {id} given twice"),
                });
            }
        }
        let normalize_all = |pixels: &[[f64; 2]], which: &str| {
            pixels
                .iter()
                .zip(&ids)
                .map(|(p, id)| {
                    normalize_pixel(camera, p).map_err(|reason| SetupError::Degenerate {
                        reason: format!("{which} point {id}: {reason}"),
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
                return Err(SetupError::Degenerate { reason: format!(
                    "the {which} image points are collinear: no 3-D structure can be recovered from them"
                ) });
            }
            if ratio < COLLINEAR_WARN {
                warnings.push(format!(
                    "the {which} image points are nearly collinear (spread ratio {ratio:.1e}): the estimates will be ill-conditioned"
                ));
            }
        }
        // Algorithm 1 as the trifocal law runs it (set-up only): the route the geometry calls
        // for, and dRi for the equilibrium warning.
        let view = ReferenceView::generate(
            &camera.camera,
            &initial_m,
            &desired_m,
            &params.trifocal.reference,
        )
        .ok();
        if let Some(v) = &view {
            let rms_px = v.report.homography_rms_px;
            if v.report.route == Route::General && rms_px < options.weak_parallax_px {
                warnings.push(format!(
                    "weak parallax: one homography explains the initial→desired motion to {rms_px:.2} px; \
                     the target is nearly planar or the motion small, and the estimates are sensitive to noise"
                ));
            }
            if let Some(w) = equilibrium_warning(
                &v.desired_from_initial.rotation,
                params.trifocal.reference.dr_star_thetau_deg,
                options.equilibrium_margin_deg,
            ) {
                warnings.push(w);
            }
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
            let k = *self
                .index_of
                .get(id)
                .ok_or(FrameError::UnknownId { id: *id })?;
            if ids[..i].contains(id) {
                return Err(FrameError::DuplicateId { id: *id });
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

    /// The method's registry name.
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

    /// The session's options.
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

    /// A warning about the last frame's geometry, if it is fragile: points lost and fewer than
    /// eight tracked, the tracked points nearly collinear, or more than a quarter of them taken as
    /// mismatched by the robust estimator. Computed on demand (no cost when not asked).
    pub fn frame_warning(&self) -> Option<String> {
        let tracked = self.measured.iter().flatten().count();
        if tracked < 8 && tracked < self.measured.len() {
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
        let mismatched = self.suspected_mismatches(MISMATCH_WEIGHT).count();
        if 4 * mismatched > tracked {
            return Some(format!(
                "{mismatched} of {tracked} tracked points taken as mismatched"
            ));
        }
        None
    }

    /// The mismatched points and the geometry warning of the frame that gave `output`, both
    /// empty unless the task is running (a failed or converged frame has nothing to flag).
    pub fn frame_notes(&self, output: &LiveOutput) -> FrameNotes {
        match output.status {
            LiveStatus::Running => FrameNotes {
                mismatched: self.suspected_mismatches(MISMATCH_WEIGHT).collect(),
                warning: self.frame_warning(),
            },
            _ => FrameNotes::default(),
        }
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
        let (output, commanded) = match self.controller.step(&m, dt) {
            Ok(step) if !step.error_norm.is_finite() => {
                (failed("non-finite task error".into()), step.twist)
            }
            Ok(step) if step.status == Status::Converged => (
                LiveOutput {
                    twist: Twist::ZERO,
                    error_norm: Some(step.error_norm),
                    status: LiveStatus::Converged,
                },
                step.twist,
            ),
            Ok(step) if !step.twist.is_finite() => (failed("non-finite twist".into()), step.twist),
            Ok(step) => (
                LiveOutput {
                    twist: self.options.limits.saturate(&step.twist),
                    error_norm: Some(step.error_norm),
                    status: LiveStatus::Running,
                },
                step.twist,
            ),
            Err(e) => (failed(e.to_string()), Twist::ZERO),
        };
        // The robot gets the saturated (or zero) twist: tell a law that learns from its motion.
        if output.twist != commanded {
            self.controller.applied(&output.twist);
        }
        output
    }
}

fn failed(reason: String) -> LiveOutput {
    LiveOutput {
        twist: Twist::ZERO,
        error_norm: None,
        status: LiveStatus::Failed(reason),
    }
}

#[cfg(test)]
mod tests;
