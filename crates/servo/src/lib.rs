//! Visual features and control laws for eye-in-hand 6-DOF visual servoing.
//!
//! One trait, [`Controller`], carries every method: the trifocal-tensor law of Zhang, Chaumette
//! and Chen (IJRR 2019, §3–5: [`trifocal::AdaptiveTrifocalLaw`]) and the baselines it is
//! compared with. A controller is built once from the initial and desired images (normalized
//! coordinates, eq. 2) and then stepped with the measured points of each new image; it returns
//! the camera twist `[v; ω]` in the current camera frame.

pub mod baselines;
pub mod features;
pub mod live;
pub mod methods;
pub mod reference;
pub mod trifocal;

pub use geometry::{Twist, Vec3};
pub use live::{LiveOptions, LiveOutput, LiveSession, LiveSetup, LiveStatus, TwistLimits};
pub use methods::{Method, MethodParams, SetupContext};
pub use reference::{ReferenceView, ReferenceViewParams, ReferenceViewReport};
pub use trifocal::{AdaptiveTrifocalLaw, PureRotationStrategy, TensorEstimation, TrifocalParams};

use thiserror::Error;

/// What a controller sees at one control step.
#[derive(Debug, Clone, Copy)]
pub struct Measurement<'a> {
    /// The measured points in normalized coordinates (eq. 2), by id; None = not measured.
    pub points: &'a [Option<Vec3>],
    /// The depth of each point in the current camera frame, when the caller knows it (a
    /// simulator does; IBVS with true depths uses it). Laws that do not need it ignore it.
    pub depths: Option<&'a [f64]>,
}

impl<'a> Measurement<'a> {
    pub fn points(points: &'a [Option<Vec3>]) -> Self {
        Measurement {
            points,
            depths: None,
        }
    }
}

/// Where a controller stands after a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The task error is above the stopping threshold: keep servoing.
    Running,
    /// The task error is below the stopping threshold; the twist returned is still the law's.
    Converged,
}

/// The result of one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    pub twist: Twist,
    /// ‖e‖ of the law's task error (its own units).
    pub error_norm: f64,
    pub status: Status,
}

/// Why a step could not be computed. The caller must then command a zero twist.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StepError {
    #[error("{got} points measured, the method needs at least {needed}")]
    TooFewPoints { needed: usize, got: usize },
    #[error("{0}")]
    Degenerate(String),
    #[error("non-finite value in {0}")]
    NonFinite(&'static str),
    #[error("expected {expected} points, got {got}")]
    WrongCount { expected: usize, got: usize },
}

impl From<geometry::GeometryError> for StepError {
    fn from(e: geometry::GeometryError) -> Self {
        match e {
            geometry::GeometryError::TooFewPoints { needed, got } => {
                StepError::TooFewPoints { needed, got }
            }
            geometry::GeometryError::Degenerate(s) => StepError::Degenerate(s),
            geometry::GeometryError::NonFinite(s) => StepError::NonFinite(s),
        }
    }
}

/// Why a controller could not be built from the initial and desired images.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SetupError {
    #[error("{0}")]
    Geometry(#[from] geometry::GeometryError),
    #[error("invalid parameter {name}: {reason}")]
    Parameter { name: &'static str, reason: String },
    #[error("{0}")]
    Degenerate(String),
}

/// A visual servoing control law (ViSP's vpServo + features, as one object).
pub trait Controller: Send {
    /// The method's short name (`trifocal`, `ibvs`, …).
    fn name(&self) -> &'static str;

    /// One control step from the current measurement, `dt` seconds after the previous one.
    /// On error the caller commands a zero twist; the controller stays usable.
    fn step(&mut self, measurement: &Measurement, dt: f64) -> Result<Step, StepError>;

    /// The task error vector of the last successful step (no allocation).
    fn error(&self) -> &[f64];

    /// The law's current estimate of the distance scale d* (adaptive laws), if any.
    fn distance_estimate(&self) -> Option<f64> {
        None
    }

    /// Human-readable notes from the construction (assumptions made, degeneracies seen).
    fn notes(&self) -> &[String] {
        &[]
    }

    /// The weight in [0, 1] a robust estimator gave each point at the last step (by id; near 0
    /// for a point taken as mismatched), if the method estimates robustly.
    fn point_weights(&self) -> Option<&[f64]> {
        None
    }

    /// The pose of the current camera relative to the desired one, ᶜM_d (X_c = cRd X_d + ctd),
    /// that the law's estimate implied at its last successful step, with ctd in the law's own
    /// unit of length (its direction is what it estimates); None for a law without one.
    fn estimated_current_from_desired(&self) -> Option<geometry::Pose> {
        None
    }
}
