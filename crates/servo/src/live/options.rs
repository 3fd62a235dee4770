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
    /// Limits of the commanded twist.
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
    /// The camera: intrinsics and lens distortion.
    pub camera: &'a CalibratedCamera,
    /// The image at the start (pixels, as measured: distortion is removed here).
    pub initial: &'a [[f64; 2]],
    /// The image at the goal (pixels).
    pub desired: &'a [[f64; 2]],
    /// The tracker's id of each point (default 0, 1, 2, …).
    pub ids: Option<&'a [u64]>,
    /// The control law.
    pub method: Method,
    /// Its parameters (the tables of a scenario).
    pub params: &'a MethodParams,
    /// Limits and checks of the session.
    pub options: LiveOptions,
}

/// Where the task stands after a frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LiveStatus {
    /// The task error is above the method's threshold: keep servoing.
    Running,
    /// The task error is below the method's threshold: the twist is zero.
    Converged,
    /// The step could not be computed (the reason); the twist is zero and the session goes on.
    Failed(String),
}

impl LiveStatus {
    /// `running`, `converged` or `failed` (as `serve` writes it).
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
    /// Running, converged or failed.
    pub status: LiveStatus,
}

/// A frame that cannot be used at all; the caller commands a zero twist.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FrameError {
    /// The frame does not have one pixel (or None) per point of the set-up.
    #[error("expected {expected} points, got {got}")]
    WrongCount {
        /// Points of the set-up.
        expected: usize,
        /// Entries in the frame.
        got: usize,
    },
    /// A frame by id with a different number of ids and points.
    #[error("{ids} ids for {points} points")]
    IdsMismatch {
        /// Ids given.
        ids: usize,
        /// Points given.
        points: usize,
    },
    /// An id that is not a point of the set-up.
    #[error("unknown point id {id}")]
    UnknownId {
        /// The id.
        id: u64,
    },
    /// An id given twice in one frame.
    #[error("point id {id} given twice")]
    DuplicateId {
        /// The id.
        id: u64,
    },
    /// A period that is not finite, negative or too long.
    #[error("dt must be finite, ≥ 0 and ≤ {max} s (got {dt})")]
    Dt {
        /// The period given (s).
        dt: f64,
        /// The longest accepted (s).
        max: f64,
    },
    /// A pixel that cannot be normalized.
    #[error("point {id}: {reason}")]
    Pixel {
        /// The point's id.
        id: u64,
        /// Why.
        reason: String,
    },
}
