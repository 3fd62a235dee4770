//! What a live session is set up with and what a frame returns: the twist limits and options,
//! the set-up, the status and output of a frame, and why a frame is refused.

use crate::error::positive;
use crate::{Method, MethodParams, SetupError};
use geometry::{CalibratedCamera, Twist};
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

    /// Both limits positive and finite, else a parameter error naming the field.
    pub(crate) fn validate(&self) -> Result<(), SetupError> {
        positive("limits.linear", self.linear)?;
        positive("limits.angular", self.angular)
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
    #[error("unknown point id {id}")]
    UnknownId { id: u64 },
    #[error("point id {id} given twice")]
    DuplicateId { id: u64 },
    #[error("dt must be finite, ≥ 0 and ≤ {max} s (got {dt})")]
    Dt { dt: f64, max: f64 },
    #[error("point {id}: {reason}")]
    Pixel { id: u64, reason: String },
}
