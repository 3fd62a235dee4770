//! What a dry run of the controller on recorded footage (`trifocal-servo replay`) produces, as
//! data: one row per frame (the twist the law would command, its task error, the relative pose
//! its estimate implies) and the figures over the run. `sim` computes it; `report` draws it.

use geometry::{Twist, Vec3};
use nalgebra::Vector2;

/// The true relative pose of one frame and the estimate's angles from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceRow {
    /// θu of the true cRd (degrees).
    pub thetau_deg: Vec3,
    /// The angle of cRd(estimated) cRd(true)ᵀ (degrees); None when the step failed.
    pub rot_diff_deg: Option<f64>,
    /// The angle between the estimated and the true direction of ctd (degrees); None when the
    /// step failed or the true translation is too small to have a direction (below
    /// `sim::MIN_TRANSLATION_FRACTION` of the largest of the sequence).
    pub dir_diff_deg: Option<f64>,
}

/// The outcome of one frame's control step.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameStatus {
    /// The law commanded a twist.
    Running,
    /// The task error is below the law's `stop_error` (the twist is zero).
    Converged,
    /// The step could not be computed (why).
    Failed(String),
}

impl FrameStatus {
    /// `running`, `converged` or `failed`.
    pub fn name(&self) -> &'static str {
        match self {
            FrameStatus::Running => "running",
            FrameStatus::Converged => "converged",
            FrameStatus::Failed(_) => "failed",
        }
    }
}

/// One frame of a replay.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayRow {
    /// The frame (0 = the first image).
    pub frame: usize,
    /// How the step went.
    pub status: FrameStatus,
    /// ‖e‖ (None when failed).
    pub error_norm: Option<f64>,
    /// The task error vector (empty when failed).
    pub error: Vec<f64>,
    /// d̂* after the step (metres; None when failed).
    pub d_hat: Option<f64>,
    /// The twist the law would command, in the current camera frame (None when failed).
    pub twist: Option<Twist>,
    /// θu of the estimated cRd (degrees; None when failed).
    pub thetau_deg: Option<Vec3>,
    /// The estimated unit direction of ctd (None when failed or undefined).
    pub direction: Option<Vec3>,
    /// Points of the session measured in this frame.
    pub tracked: usize,
    /// Of those, the points the robust estimator took as mismatched.
    pub mismatched: usize,
    /// The truth, with reference poses.
    pub reference: Option<ReferenceRow>,
}

/// Figures over a whole replay.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplaySummary {
    /// Frames replayed.
    pub frames: usize,
    /// Frame I (the initial image of Algorithm 1).
    pub initial_frame: usize,
    /// Frame D (the desired image).
    pub desired_frame: usize,
    /// The tracks' ids used (tracked in both I and D).
    pub ids: Vec<usize>,
    /// Frames whose step failed.
    pub failed_frames: usize,
    /// Frames whose step converged.
    pub converged_frames: usize,
    /// The set-up's warnings.
    pub warnings: Vec<String>,
    /// The law's notes.
    pub notes: Vec<String>,
    /// With reference poses: the median of `rot_diff_deg` over the frames that have one.
    pub median_rot_diff_deg: Option<f64>,
    /// With reference poses: the 95th percentile of `rot_diff_deg`.
    pub p95_rot_diff_deg: Option<f64>,
    /// With reference poses: the median of `dir_diff_deg` over the frames that have one.
    pub median_dir_diff_deg: Option<f64>,
    /// With reference poses: the 95th percentile of `dir_diff_deg`.
    pub p95_dir_diff_deg: Option<f64>,
    /// With reference poses: the true rotation angle between frames I and D (degrees).
    pub reference_rotation_deg: Option<f64>,
}

/// A whole replay.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayResult {
    /// One row per frame.
    pub rows: Vec<ReplayRow>,
    /// The figures over all rows.
    pub summary: ReplaySummary,
    /// `pixels[k][i]`: the pixel of the session's point i (`summary.ids[i]`) in frame k.
    pub pixels: Vec<Vec<Option<Vector2<f64>>>>,
    /// The image size (pixels).
    pub image_size: (u32, u32),
    /// The time between frames (s).
    pub dt: f64,
}
