//! The corner tracker's settings and what it reports of each track.

use crate::error::{count, non_negative, positive, within, SettingError};
use crate::status::PointStatus;
use serde::{Deserialize, Serialize};

/// Detector and tracker settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CornerParams {
    /// Most corners detected.
    pub max_corners: usize,
    /// A corner's λ_min must be at least this fraction of the strongest one.
    pub quality: f64,
    /// Least distance between two corners (pixels).
    pub min_distance: f64,
    /// Smallest half size of a track's window (pixels; the window is 2h+1 square).
    pub window_half: usize,
    /// Largest half size a track's window may get when smaller ones are too flat.
    pub max_window_half: usize,
    /// A window is trackable when the smaller eigenvalue of its spatial gradient matrix (mean
    /// gradient removed), per pixel, is at least this ((grey levels / pixel)²); a track is
    /// lost when its window falls below a quarter of it.
    pub min_eigen: f64,
    /// Most pyramid levels (1 = no pyramid); each frame uses the fewest its motion needs.
    pub max_levels: usize,
    /// The motion bound (pixels per frame) of a new track, before it has moved; 0: a fortieth
    /// of the image diagonal.
    pub initial_motion_px: f64,
    /// Most Lucas–Kanade iterations per level (and alignment iterations).
    pub iterations: usize,
    /// Iterations stop when the update is below this (pixels).
    pub epsilon_px: f64,
    /// Forward–backward error above which a track is lost (pixels).
    pub max_fb_error_px: f64,
    /// ZNCC of the aligned window with the track's window below which a track is lost.
    pub min_ncc: f64,
    /// Largest distance between the Lucas–Kanade result and the aligned position (pixels).
    pub max_jump_px: f64,
    /// When the affine map has moved this far from the identity (Frobenius norm of A − I), the
    /// track's window is taken anew from the current image (each renewal may add a little
    /// drift).
    pub renew_affine: f64,
    /// Largest distance (pixels) between a track and its alignment with the desired image's
    /// window for the latter to be taken (see `CornerTracker::set_goal`).
    pub goal_lock_px: f64,
}

impl Default for CornerParams {
    fn default() -> Self {
        CornerParams {
            max_corners: 100,
            quality: 0.05,
            min_distance: 10.0,
            window_half: 7,
            max_window_half: 32,
            min_eigen: 4.0,
            max_levels: 5,
            initial_motion_px: 0.0,
            iterations: 30,
            epsilon_px: 1e-3,
            max_fb_error_px: 0.5,
            min_ncc: 0.8,
            max_jump_px: 1.5,
            renew_affine: 0.15,
            goal_lock_px: 0.5,
        }
    }
}

impl CornerParams {
    /// Checks every field; the error names the field and says why.
    pub fn validate(&self) -> Result<(), SettingError> {
        count("max_corners", self.max_corners, 1, 100_000)?;
        within("quality", self.quality, 1e-6, 1.0)?;
        non_negative("min_distance", self.min_distance)?;
        count("window_half", self.window_half, 1, 64)?;
        count(
            "max_window_half",
            self.max_window_half,
            self.window_half,
            64,
        )?;
        positive("min_eigen", self.min_eigen)?;
        count("max_levels", self.max_levels, 1, 10)?;
        non_negative("initial_motion_px", self.initial_motion_px)?;
        count("iterations", self.iterations, 1, 1000)?;
        positive("epsilon_px", self.epsilon_px)?;
        positive("max_fb_error_px", self.max_fb_error_px)?;
        within("min_ncc", self.min_ncc, -1.0, 1.0)?;
        positive("max_jump_px", self.max_jump_px)?;
        positive("renew_affine", self.renew_affine)?;
        positive("goal_lock_px", self.goal_lock_px)
    }

    /// The half windows a track may get, smallest first: `window_half`, then about 1.4 times
    /// larger each, up to `max_window_half`.
    pub(super) fn window_ladder(&self) -> impl Iterator<Item = usize> {
        let max = self.max_window_half.max(self.window_half);
        std::iter::successors(Some(self.window_half), move |&h| {
            (h < max).then(|| ((h * 7).div_ceil(5)).clamp(h + 1, max))
        })
    }
}

/// Why a track was lost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LossReason {
    /// Its window left the image (or could not be placed in it at the start).
    LeftImage,
    /// Its window is too flat to track: at the start no window up to `max_window_half` reaches
    /// `min_eigen`, or later it fell below a quarter of it.
    Flat,
    /// Tracked back to the previous image, it did not come back within `max_fb_error_px`.
    ForwardBackward {
        /// The forward–backward error (pixels; infinite when the backward search failed).
        error_px: f64,
    },
    /// The aligned window no longer looks like the track's window (ZNCC below `min_ncc`).
    Appearance {
        /// The ZNCC of the aligned window with the track's window.
        ncc: f64,
    },
    /// The alignment with the track's window did not settle, or its affine map degenerated.
    Misaligned,
    /// The aligned position and the frame-to-frame track disagree by more than `max_jump_px`.
    Inconsistent {
        /// Their distance (pixels).
        distance_px: f64,
    },
    /// It moved much farther from its prediction than it had ever been off before (twice its
    /// motion bound), and the second attempt (from no motion, deepest pyramid, strict checks)
    /// failed too.
    TooFast {
        /// How far from the prediction it landed (pixels).
        off_px: f64,
        /// The largest distance its motion allowed (pixels).
        bound_px: f64,
    },
}

impl std::fmt::Display for LossReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LossReason::LeftImage => write!(f, "its window left the image"),
            LossReason::Flat => write!(f, "its window is too flat to track"),
            LossReason::ForwardBackward { error_px } => {
                write!(f, "forward-backward error {error_px:.2} px")
            }
            LossReason::Appearance { ncc } => {
                write!(f, "its window no longer matches (ZNCC {ncc:.2})")
            }
            LossReason::Misaligned => write!(f, "its window could not be aligned"),
            LossReason::Inconsistent { distance_px } => write!(
                f,
                "aligned position {distance_px:.2} px from the frame-to-frame track"
            ),
            LossReason::TooFast { off_px, bound_px } => write!(
                f,
                "moved {off_px:.1} px from its prediction, more than the {bound_px:.1} px its motion allowed"
            ),
        }
    }
}

/// What the tracker knows of one track: its status, its window and the quality of its last
/// measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackInfo {
    /// Its state in the current frame.
    pub status: PointStatus,
    /// The frame it started in (0: the first image).
    pub born: usize,
    /// The frame it was lost in, and why.
    pub lost: Option<(usize, LossReason)>,
    /// Half size of its window (pixels).
    pub window_half: usize,
    /// The smaller eigenvalue per pixel of its window's gradient matrix at the start.
    pub eigen: f64,
    /// Its last forward–backward error (pixels; None before the first frame or while locked).
    pub fb_error_px: Option<f64>,
    /// The ZNCC of its last alignment (with its window, or the desired image's when locked).
    pub ncc: Option<f64>,
    /// The distance between its last frame-to-frame track and its aligned position (pixels).
    pub jump_px: Option<f64>,
    /// Whether its last measurement came from its window in the desired image.
    pub locked: bool,
}
