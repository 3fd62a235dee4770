//! The servo loop closed through images (§6.1 of the paper: a camera images nine black dots and
//! ViSP's blob tracker measures them): each control iteration renders the camera image of the
//! scenario's target ([`vision::DiskRenderer`], the scenario's `[render]` table) and the blob
//! tracker ([`vision::BlobTracker`], `[tracker]`) turns it into the measured points. The initial
//! and desired reference images of the controller come from rendered images and the tracker
//! too, the tracker seeded at the true projections (as a user clicking on each dot).

use crate::run::{MeasurementSource, ReferenceImages, RunOptions, Session};
use crate::scenario::Scenario;
use crate::simulator::{Projection, Simulator};
use geometry::{Camera, Pose, Vec3};
use nalgebra::Vector2;
use serde::Serialize;
use thiserror::Error;
use vision::{BlobTracker, DiskRenderer, GrayImage, TrackError};

/// What the tracker did during a run (in `summary.json` as `tracker`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackerStats {
    /// `blobs`.
    pub tracker: String,
    /// Images tracked in the loop.
    pub frames: usize,
    /// Points missing in at least one image.
    pub lost_points: usize,
    /// (image, point) measurements missing.
    pub missing_measurements: usize,
    /// Of those, the ones whose disk was not occluded and whose true projection lay more than
    /// [`INSIDE_MARGIN_PX`] inside the image (a disk nearer the border may be cut by it).
    pub missing_inside: usize,
    /// Mean distance between the measured points and the true projections of the disk centres
    /// (pixels; null when nothing was measured).
    pub mean_error_px: Option<f64>,
    pub max_error_px: Option<f64>,
    /// Measurements nearer to the true projection of another point than to their own.
    pub identity_swaps: usize,
    /// Largest distance between the reference points (initial, desired) and their true
    /// projections (pixels).
    pub reference_error_px: f64,
}

/// A missing measurement of a point projected this far inside the image is unexplained.
pub const INSIDE_MARGIN_PX: f64 = 15.0;

/// One image of the loop as the tracker saw it (for saving frames).
#[derive(Debug, Clone, Copy)]
pub struct FrameView<'f> {
    pub frame: usize,
    pub image: &'f GrayImage,
    /// The tracked pixel of each point (None = missing).
    pub tracked: &'f [Option<Vector2<f64>>],
    /// The pixel of each point in the desired reference image.
    pub desired: &'f [Vector2<f64>],
}

/// Why the loop could not be set up through images.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ImageError {
    #[error("{image} image: {source}")]
    Track {
        image: &'static str,
        source: TrackError,
    },
    #[error("only {found} corners are visible in both the desired and the initial images (need {needed})")]
    TooFewCorners { found: usize, needed: usize },
}

/// The running tracker statistics of a loop closed through images.
#[derive(Debug, Clone)]
pub(crate) struct StatsAccumulator {
    ever_lost: Vec<bool>,
    frames: usize,
    missing: usize,
    missing_inside: usize,
    error_sum: f64,
    error_count: usize,
    error_max: f64,
    swaps: usize,
    reference_error: f64,
}

impl StatsAccumulator {
    pub(crate) fn new(points: usize, reference_error: f64) -> Self {
        StatsAccumulator {
            ever_lost: vec![false; points],
            frames: 0,
            missing: 0,
            missing_inside: 0,
            error_sum: 0.0,
            error_count: 0,
            error_max: 0.0,
            swaps: 0,
            reference_error,
        }
    }

    /// One image: the tracked pixels against the true projections `views`; `occluded(id)` tells
    /// a point hidden on purpose.
    pub(crate) fn record(
        &mut self,
        camera: &Camera,
        views: &[Projection],
        tracked: &[Option<Vector2<f64>>],
        occluded: impl Fn(usize) -> bool,
    ) {
        self.frames += 1;
        let (w, h) = (camera.width as f64, camera.height as f64);
        for (id, m) in tracked.iter().enumerate() {
            let v = &views[id];
            let Some(p) = m else {
                self.missing += 1;
                self.ever_lost[id] = true;
                let inside = v.in_front
                    && v.pixel.x > INSIDE_MARGIN_PX
                    && v.pixel.y > INSIDE_MARGIN_PX
                    && v.pixel.x < w - INSIDE_MARGIN_PX
                    && v.pixel.y < h - INSIDE_MARGIN_PX;
                if inside && !occluded(id) {
                    self.missing_inside += 1;
                }
                continue;
            };
            let error = (p - v.pixel).norm();
            self.error_sum += error;
            self.error_count += 1;
            self.error_max = self.error_max.max(error);
            let nearer_other = views
                .iter()
                .enumerate()
                .any(|(j, u)| j != id && u.in_front && (p - u.pixel).norm() < error);
            if nearer_other {
                self.swaps += 1;
            }
        }
    }

    pub(crate) fn stats(&self, tracker: &str) -> TrackerStats {
        let measured = self.error_count > 0;
        TrackerStats {
            tracker: tracker.into(),
            frames: self.frames,
            lost_points: self.ever_lost.iter().filter(|&&l| l).count(),
            missing_measurements: self.missing,
            missing_inside: self.missing_inside,
            mean_error_px: measured.then(|| self.error_sum / self.error_count as f64),
            max_error_px: measured.then_some(self.error_max),
            identity_swaps: self.swaps,
            reference_error_px: self.reference_error,
        }
    }
}

/// A [`MeasurementSource`] that renders each image and tracks the blobs in it.
pub struct ImageSource<'s> {
    renderer: DiskRenderer,
    tracker: BlobTracker,
    image: GrayImage,
    tracked: Vec<Option<Vector2<f64>>>,
    desired: Vec<Vector2<f64>>,
    stats: StatsAccumulator,
    sink: Option<FrameSink<'s>>,
}

/// A callback that sees every image of the loop.
pub(crate) type FrameSink<'s> = Box<dyn FnMut(&FrameView) + 's>;

/// Shows frame `frame` to the sink, if there is one.
pub(crate) fn show_frame(
    sink: &mut Option<FrameSink<'_>>,
    frame: usize,
    image: &GrayImage,
    tracked: &[Option<Vector2<f64>>],
    desired: &[Vector2<f64>],
) {
    if let Some(sink) = sink.as_mut() {
        sink(&FrameView {
            frame,
            image,
            tracked,
            desired,
        });
    }
}

impl std::fmt::Debug for ImageSource<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImageSource")
            .field("frames", &self.stats.frames)
            .field("tracked", &self.tracked)
            .finish_non_exhaustive()
    }
}

/// A session whose reference images were measured by the blob tracker on rendered images, and
/// the image source to run it with ([`Session::run_with`]).
pub fn image_session<'a, 's>(
    scenario: &'a Scenario,
    opts: RunOptions,
) -> Result<(Session<'a>, ImageSource<'s>), ImageError> {
    let sim = Simulator::from_scenario(scenario);
    let camera = sim.camera;
    let mut renderer = DiskRenderer::target(camera, &scenario.points, scenario.render.clone());
    let mut image = renderer.blank_image();
    let mut views = Vec::with_capacity(sim.points.len());

    // The desired image first: the tracker of the loop then starts from the initial image.
    sim.project_from(&Pose::identity(), &mut views);
    renderer.render(&Pose::identity(), 0, &mut image);
    let seeds: Vec<Vector2<f64>> = views.iter().map(|v| v.pixel).collect();
    let desired_tracker =
        BlobTracker::new(&image, &seeds, scenario.tracker).map_err(|source| ImageError::Track {
            image: "desired",
            source,
        })?;
    let desired: Vec<Vector2<f64>> = desired_tracker.positions().flatten().collect();
    let mut reference_error = max_distance(&desired, &seeds);

    let initial_pose = scenario.desired_from_initial;
    sim.project_from(&initial_pose, &mut views);
    renderer.render(&initial_pose, 0, &mut image);
    let seeds: Vec<Vector2<f64>> = views.iter().map(|v| v.pixel).collect();
    let tracker =
        BlobTracker::new(&image, &seeds, scenario.tracker).map_err(|source| ImageError::Track {
            image: "initial",
            source,
        })?;
    let initial: Vec<Vector2<f64>> = tracker.positions().flatten().collect();
    reference_error = reference_error.max(max_distance(&initial, &seeds));

    let normalize =
        |ps: &[Vector2<f64>]| -> Vec<Vec3> { ps.iter().map(|p| camera.normalize(p)).collect() };
    let reference = ReferenceImages {
        initial: normalize(&initial),
        desired: normalize(&desired),
    };
    let n = scenario.points.len();
    let source = ImageSource {
        renderer,
        tracker,
        image,
        tracked: vec![None; n],
        desired,
        stats: StatsAccumulator::new(n, reference_error),
        sink: None,
    };
    Ok((Session::with_reference(scenario, opts, reference), source))
}

impl<'s> ImageSource<'s> {
    /// Calls `sink` with every image of the loop, its tracked points and the desired points.
    pub fn with_frame_sink(mut self, sink: impl FnMut(&FrameView) + 's) -> Self {
        self.sink = Some(Box::new(sink));
        self
    }

    /// The desired reference points as tracked (pixels).
    pub fn desired_pixels(&self) -> &[Vector2<f64>] {
        &self.desired
    }
}

impl MeasurementSource for ImageSource<'_> {
    fn measure(
        &mut self,
        frame: usize,
        camera: &Camera,
        desired_from_camera: &Pose,
        views: &[Projection],
        out: &mut [Option<Vec3>],
    ) {
        self.renderer
            .render(desired_from_camera, frame, &mut self.image);
        self.tracker.track(&self.image, &mut self.tracked);
        for (m, o) in self.tracked.iter().zip(out.iter_mut()) {
            *o = m.map(|p| camera.normalize(&p));
        }
        let settings = self.renderer.settings();
        self.stats.record(camera, views, &self.tracked, |id| {
            settings.is_occluded(id, frame)
        });
        show_frame(
            &mut self.sink,
            frame,
            &self.image,
            &self.tracked,
            &self.desired,
        );
    }

    fn tracker_stats(&self) -> Option<TrackerStats> {
        Some(self.stats.stats("blobs"))
    }
}

fn max_distance(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests;
