//! Where the measured points of each control iteration come from: a [`MeasurementSource`]. The
//! exact projections with pixel noise ([`PixelNoise`], the default) are one; rendered images
//! and a tracker (`BlobSource`, `CornerSource`) are the others. Also the measurement of the
//! static reference images (initial and desired), with frames averaged.
//!
//! Below the closed loop (`run`), above the noise model (`noise`).

use crate::{PixelNoise, Projection};
use geometry::{Camera, Pose, Vec3};
use nalgebra::Vector2;
use results::TrackerStats;

/// The image of one control iteration, as a source is asked to measure it.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// The control iteration (the image's index).
    pub index: usize,
    /// The camera model the controller believes in: it normalizes the measured pixels.
    pub camera: &'a Camera,
    /// ᵈM_c: where the camera is.
    pub desired_from_camera: &'a Pose,
    /// The true projections of the points from there.
    pub views: &'a [Projection],
}

/// Where the measured points of each control iteration come from.
pub trait MeasurementSource {
    /// Measures `frame`: writes the normalized coordinates (eq. 2) of each point into `out`
    /// (one per view), None for a point not measured.
    fn measure(&mut self, frame: &Frame, out: &mut [Option<Vec3>]);

    /// Statistics of the source for the summary (trackers report theirs).
    fn tracker_stats(&self) -> Option<TrackerStats> {
        None
    }
}

impl MeasurementSource for PixelNoise {
    fn measure(&mut self, frame: &Frame, out: &mut [Option<Vec3>]) {
        PixelNoise::measure(self, frame.camera, frame.views, out);
    }
}

impl PixelNoise {
    /// Measures an image: the noisy normalized coordinates (eq. 2) of every point that is in
    /// front of the camera and inside the image, `None` for the others. `out` is overwritten
    /// and must have the length of `views`.
    pub fn measure(&mut self, camera: &Camera, views: &[Projection], out: &mut [Option<Vec3>]) {
        debug_assert_eq!(views.len(), out.len());
        for (view, m) in views.iter().zip(out.iter_mut()) {
            let pixel = self.perturb(&view.pixel);
            *m = view.in_image.then(|| camera.normalize(&pixel));
        }
    }

    /// Measures a reference image (initial or desired) in which every point is kept, even one
    /// outside the image; a point behind the camera has a meaningless pixel (scenario validation
    /// rules that out).
    pub fn measure_all(&mut self, camera: &Camera, views: &[Projection]) -> Vec<Vec3> {
        views
            .iter()
            .map(|v| camera.normalize(&self.perturb(&v.pixel)))
            .collect()
    }
}

/// How a reference image (initial or desired) is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ReferenceMeasurement {
    /// Noisy frames averaged (≥ 1).
    pub frames: usize,
    /// Keep the noise (else the exact pixels are used; the noise is still drawn).
    pub noisy: bool,
}

/// One reference image: `frames` noisy frames averaged in pixels (normalization is affine, so
/// this is the average of the normalized coordinates too), or the exact image when the noise
/// is on the current images only.
pub(crate) fn measure_reference(
    noise: &mut PixelNoise,
    camera: &Camera,
    views: &[Projection],
    how: ReferenceMeasurement,
) -> Vec<Vec3> {
    let frames = how.frames;
    let mut sum = vec![Vector2::zeros(); views.len()];
    for _ in 0..frames {
        for (s, v) in sum.iter_mut().zip(views) {
            *s += noise.perturb(&v.pixel);
        }
    }
    views
        .iter()
        .zip(sum)
        .map(|(v, s)| {
            let pixel = if how.noisy {
                s / frames as f64
            } else {
                v.pixel
            };
            camera.normalize(&pixel)
        })
        .collect()
}
