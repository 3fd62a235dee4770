//! One closed-loop run: a row per control iteration, the summary (`summary.json`), the tracker's
//! statistics when the loop is closed through images, and what a report says of the set-up.

use geometry::{Twist, Vec3};
use nalgebra::Vector2;
use serde::Serialize;
use std::fmt;

/// One iteration of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The control iteration (0 at the initial pose).
    pub iteration: usize,
    /// `iteration` × dt (seconds).
    pub time_s: f64,
    /// ᵈt_c: the current camera centre in the desired frame (metres).
    pub translation: Vec3,
    /// θu of ᵈR_c (degrees).
    pub thetau_deg: Vec3,
    /// The twist commanded at this iteration (zero when the step failed).
    pub twist: Twist,
    /// ‖e‖ of the controller's task error; None when the step failed.
    pub error_norm: Option<f64>,
    /// The controller's estimate d̂* of the distance scale, if it has one.
    pub d_hat: Option<f64>,
    /// The controller's task error vector at this iteration (empty when the step failed).
    pub error: Vec<f64>,
    /// The true pixel of every point, None for a point behind the camera.
    pub pixels: Vec<Option<Vector2<f64>>>,
}

/// The fixed columns of a trajectory (`trajectory.csv`, the Python module's `trajectory`), in
/// the order of [`Row::cells`]; `u<i>,v<i>` for each point follow.
pub const TRAJECTORY_COLUMNS: [&str; 16] = [
    "iteration",
    "time_s",
    "tx",
    "ty",
    "tz",
    "tux",
    "tuy",
    "tuz",
    "vx",
    "vy",
    "vz",
    "wx",
    "wy",
    "wz",
    "error_norm",
    "d_hat",
];

/// The columns of a trajectory of `points` points: [`TRAJECTORY_COLUMNS`], then `u<i>,v<i>`.
pub fn trajectory_columns(points: usize) -> Vec<String> {
    let mut columns: Vec<String> = TRAJECTORY_COLUMNS.iter().map(|c| c.to_string()).collect();
    for i in 0..points {
        columns.push(format!("u{i}"));
        columns.push(format!("v{i}"));
    }
    columns
}

impl Row {
    /// Appends the row's cells to `out` in the order of [`trajectory_columns`]; None is a value
    /// the run does not have (no distance estimate, a failed step, a point behind the camera).
    pub fn cells(&self, out: &mut Vec<Option<f64>>) {
        out.push(Some(self.iteration as f64));
        out.push(Some(self.time_s));
        let (t, tu, v, w) = (
            &self.translation,
            &self.thetau_deg,
            &self.twist.v,
            &self.twist.w,
        );
        out.extend(
            t.iter()
                .chain(tu.iter())
                .chain(v.iter())
                .chain(w.iter())
                .map(|x| Some(*x)),
        );
        out.push(self.error_norm);
        out.push(self.d_hat);
        for p in &self.pixels {
            out.push(p.map(|p| p.x));
            out.push(p.map(|p| p.y));
        }
    }
}

/// What the tracker did during a run (in `summary.json` as `tracker`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackerStats {
    /// `blobs` or `corners`.
    pub tracker: String,
    /// Images tracked in the loop.
    pub frames: usize,
    /// Points missing in at least one image.
    pub lost_points: usize,
    /// (image, point) measurements missing.
    pub missing_measurements: usize,
    /// Of those, the ones whose point was not occluded and whose true projection lay well inside
    /// the image (a target nearer the border may be cut by it).
    pub missing_inside: usize,
    /// Mean distance between the measured points and the true projections (pixels; null when
    /// nothing was measured).
    pub mean_error_px: Option<f64>,
    /// The largest such distance (pixels; null when nothing was measured).
    pub max_error_px: Option<f64>,
    /// Measurements nearer to the true projection of another point than to their own.
    pub identity_swaps: usize,
    /// Largest distance between the reference points (initial, desired) and their true
    /// projections (pixels).
    pub reference_error_px: f64,
}

/// The outcome of a run (written as `summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The scenario's name.
    pub scenario: String,
    /// The method's registry name.
    pub method: String,
    /// The controller reported convergence and no point left the image.
    pub converged: bool,
    /// The last iteration (the number of twists applied to the camera).
    pub iterations: usize,
    /// `iterations` × dt (seconds).
    pub time_s: f64,
    /// ‖ᵈt_c‖ at the end (metres).
    pub final_translation_error_m: f64,
    /// ‖θu(ᵈR_c)‖ at the end (degrees).
    pub final_rotation_error_deg: f64,
    /// Mean distance (pixels) between the true current and desired projections of the points in
    /// front of the camera (null if none is).
    pub final_feature_error_px: f64,
    /// Sum of the camera-centre displacements (metres).
    pub path_length_m: f64,
    /// A point left the image (or went behind the camera).
    pub left_image: bool,
    /// The run was stopped because the camera went too far.
    pub diverged: bool,
    /// Why the run failed, null if it converged.
    pub failure: Option<String>,
    /// Standard deviation of the pixel noise (pixels).
    pub noise_px: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Steps at which the controller returned an error (a zero twist was commanded).
    pub failed_steps: usize,
    /// The message of the last failed step, if any.
    pub last_step_error: Option<String>,
    /// The controller's notes from its construction.
    pub notes: Vec<String>,
    /// The tracker's statistics when the loop is closed through images.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tracker: Option<TrackerStats>,
}

impl Summary {
    /// The run's pixel noise, as the outputs describe it.
    pub fn noise(&self) -> NoiseLabel {
        NoiseLabel {
            sigma_px: self.noise_px,
            seed: self.seed,
        }
    }
}

/// A trajectory and its summary.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// The outcome.
    pub summary: Summary,
    /// One row per iteration (empty when the run was told not to keep them).
    pub rows: Vec<Row>,
    /// The true pixel of every point in the desired image (the goal of the image trajectories).
    pub desired_pixels: Vec<Vector2<f64>>,
}

/// What the figures and reports say about the set-up of the runs they show.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    /// The scenario's name.
    pub scenario: String,
    /// Its description.
    pub description: String,
    /// The scene points in the desired camera frame (metres).
    pub points: Vec<Vec3>,
    /// Image width and height (pixels).
    pub image_size: (u32, u32),
    /// The control period (seconds).
    pub dt: f64,
}

/// The pixel noise of a run, as the outputs write it: `0.5 px (seed 3)`, or `none`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseLabel {
    /// Standard deviation (pixels); 0 = exact measurements.
    pub sigma_px: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl NoiseLabel {
    /// Whether the measurements are noisy.
    pub fn is_noisy(&self) -> bool {
        self.sigma_px > 0.0
    }

    /// `0.5 px (seed 3)`, whether or not the noise is zero.
    ///
    /// ```
    /// use results::NoiseLabel;
    ///
    /// let noise = NoiseLabel { sigma_px: 0.5, seed: 3 };
    /// assert_eq!(noise.sigma_and_seed(), "0.5 px (seed 3)");
    /// assert_eq!(noise.to_string(), "0.5 px (seed 3)");
    /// assert_eq!(NoiseLabel { sigma_px: 0.0, seed: 3 }.to_string(), "none");
    /// ```
    pub fn sigma_and_seed(&self) -> String {
        format!("{} px (seed {})", self.sigma_px, self.seed)
    }
}

impl fmt::Display for NoiseLabel {
    /// [`NoiseLabel::sigma_and_seed`] when noisy, else `none`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_noisy() {
            f.write_str(&self.sigma_and_seed())
        } else {
            f.write_str("none")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_labels() {
        let n = NoiseLabel {
            sigma_px: 0.5,
            seed: 3,
        };
        assert_eq!(n.to_string(), "0.5 px (seed 3)");
        let none = NoiseLabel {
            sigma_px: 0.0,
            seed: 1,
        };
        assert_eq!(none.to_string(), "none");
        assert_eq!(none.sigma_and_seed(), "0 px (seed 1)");
    }
}
