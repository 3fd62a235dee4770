//! The one trait every control law implements, and what goes in and out of a step.

use crate::StepError;
use geometry::{Camera, Twist, Vec3};

/// What a controller is built from: the camera, the initial and desired images (normalized
/// coordinates, eq. 2, by point id) and, for the laws that need them, what a simulator or a
/// calibrated set-up knows besides.
#[derive(Debug, Clone, Copy)]
pub struct SetupContext<'a> {
    /// The camera model the images were normalized with.
    pub camera: &'a Camera,
    /// The image at the initial pose.
    pub initial: &'a [Vec3],
    /// The image at the desired pose.
    pub desired: &'a [Vec3],
    /// Depth of each point in the desired camera frame, when known (IBVS with desired depths).
    pub desired_depths: Option<&'a [f64]>,
    /// The 3-D model of the points in the desired camera frame, when known (PBVS).
    pub model_points: Option<&'a [Vec3]>,
}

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
    /// A measurement of points only (no depths).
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

impl Status {
    /// Running or converged, by comparing ‖e‖ with the stopping threshold.
    pub fn of(error_norm: f64, stop_error: f64) -> Status {
        if error_norm < stop_error {
            Status::Converged
        } else {
            Status::Running
        }
    }
}

/// The result of one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The camera twist [v; ω] to command, in the current camera frame (m/s, rad/s).
    pub twist: Twist,
    /// ‖e‖ of the law's task error (its own units).
    pub error_norm: f64,
    /// Running or converged.
    pub status: Status,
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

    /// The twist the camera was actually given after the last step, when the caller changed the
    /// one the law returned (saturation, a gain, a filter). A law that learns from its own motion
    /// (`trifocal-fov` measures d* from it) needs to know; the default ignores it.
    fn applied(&mut self, _twist: &Twist) {}
}
