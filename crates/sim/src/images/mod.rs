//! The servo loop closed through images: each control iteration renders the camera image and a
//! tracker turns it back into the measured points. Three scenes and trackers: the paper's black
//! dots and the blob tracker ([`blobs`], §6.1), textured boxes and the corner tracker
//! ([`corners`], §6.3), AprilTags and the AprilTag detector ([`tags`]).
//!
//! This file holds what both share: the tracker statistics kept as the loop runs, the frames
//! shown to a frame sink, the errors of the set-up, and the step from tracked pixels to measured
//! points ([`Tracking::publish`]).

mod blobs;
mod corners;
mod tags;

pub use blobs::{blob_session, BlobSource};
pub use corners::{corner_setup, drink_boxes, CornerSource};
pub use tags::{tag_setup, TagSource, TagTracker};

use crate::{Frame, MeasurementSource, Projection, ReferenceImages, Scenario};
use geometry::{Camera, Vec3};
use nalgebra::Vector2;
use results::TrackerStats;
use thiserror::Error;
use vision::{GrayImage, TrackError};

/// What every source has alike: `with_frame_sink` (the sink is shown each image of the loop,
/// its tracked points and the desired points, for saving frames) and `Debug` (the frames seen
/// and the points tracked; the renderer and the tracker are left out).
macro_rules! source_plumbing {
    ($source:ident $(<$t:ident>)?) => {
        impl<$($t)?> std::fmt::Debug for $source<'_ $(, $t)?> {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_struct(stringify!($source))
                    .field("frames", &self.tracking.stats.frames)
                    .field("tracked", &self.tracking.tracked)
                    .finish_non_exhaustive()
            }
        }

        impl<'s $(, $t)?> $source<'s $(, $t)?> {
            /// Calls `sink` with every image of the loop, its tracked points and the desired
            /// points.
            pub fn with_frame_sink(mut self, sink: impl FnMut(&FrameView) + 's) -> Self {
                self.tracking.sink = Some(Box::new(sink));
                self
            }
        }
    };
}
source_plumbing!(BlobSource);
source_plumbing!(FaceSource<T>);

/// What follows the points through the images of textured faces: the corner tracker
/// ([`CornerSource`]) or the AprilTag detector ([`TagSource`]).
pub trait FaceTracker {
    /// The tracker's name in the statistics.
    const NAME: &'static str;
    /// The points found in `image` into `out` (None = not found).
    fn follow(&mut self, image: &GrayImage, out: &mut [Option<Vector2<f64>>]);
}

/// A [`MeasurementSource`] that renders textured faces (boxes, tags) and follows the points
/// through each image with its [`FaceTracker`].
pub struct FaceSource<'s, T> {
    /// The faces, rendered (the sensor's view of them, [render] blur, gain, offset, noise, is
    /// `tracking.image`).
    scene: FaceScene,
    tracker: T,
    tracking: Tracking<'s>,
}

impl<'s, T> FaceSource<'s, T> {
    /// The source that starts from `image` (the initial one) towards the `desired` pixels.
    fn new(scene: FaceScene, tracker: T, image: GrayImage, desired: Vec<Vector2<f64>>) -> Self {
        FaceSource {
            scene,
            tracker,
            tracking: Tracking::new(image, desired, 0.0),
        }
    }
}

impl<T: FaceTracker> MeasurementSource for FaceSource<'_, T> {
    fn measure(&mut self, frame: &Frame, out: &mut [Option<Vec3>]) {
        let t = &mut self.tracking;
        self.scene.shoot(frame.desired_from_camera, &mut t.image);
        self.tracker.follow(&t.image, &mut t.tracked);
        t.publish(frame, out, |_| false);
    }

    fn tracker_stats(&self) -> Option<TrackerStats> {
        Some(self.tracking.stats.stats(T::NAME))
    }
}

/// The scenario with its points replaced by the rendered target's `points`, and `stop_on_leave`
/// off (a point that leaves the image is a lost track, not the end of the run), with the
/// reference images of its `initial` and `desired` pixels.
fn tracked_scenario(
    scenario: &Scenario,
    points: Vec<Vec3>,
    initial: &[Vector2<f64>],
    desired: &[Vector2<f64>],
) -> (Scenario, ReferenceImages) {
    let camera = scenario.camera;
    let normalized = |pixels: &[Vector2<f64>]| pixels.iter().map(|p| camera.normalize(p)).collect();
    let reference = ReferenceImages {
        initial: normalized(initial),
        desired: normalized(desired),
    };
    let mut tracked = scenario.clone();
    tracked.points = points;
    tracked.servo.stop_on_leave = false;
    (tracked, reference)
}

/// A missing measurement of a point projected this far inside the image is unexplained.
pub const INSIDE_MARGIN_PX: f64 = 15.0;

/// One image of the loop as the tracker saw it (for saving frames).
#[derive(Debug, Clone, Copy)]
pub struct FrameView<'f> {
    /// The control iteration.
    pub frame: usize,
    /// The image as the camera saw it.
    pub image: &'f GrayImage,
    /// The tracked pixel of each point (None = missing).
    pub tracked: &'f [Option<Vector2<f64>>],
    /// The pixel of each point in the desired reference image.
    pub desired: &'f [Vector2<f64>],
}

/// Why the loop could not be set up through images.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ImageError {
    /// The tracker could not start on a reference image.
    #[error("{image} image: {source}")]
    Track {
        /// `desired` or `initial`.
        image: &'static str,
        /// Why the tracker could not start.
        source: TrackError,
    },
    /// The AprilTag scene cannot be set up (no tags, a tag not detected in a reference image).
    #[error("{reason}")]
    Tags {
        /// Why.
        reason: String,
    },
    /// Too few corners of the boxes are visible from both reference poses.
    #[error("only {found} corners are visible in both the desired and the initial images (need {needed})")]
    TooFewCorners {
        /// Corners usable.
        found: usize,
        /// The fewest a scenario may have.
        needed: usize,
    },
}

/// Textured faces (boxes, tags) rendered from any pose and exposed through the sensor model.
struct FaceScene {
    camera: Camera,
    faces: Vec<vision::TexturedFace>,
    background: u8,
    sharp: GrayImage,
    sensor: vision::Sensor,
    depth: Vec<f32>,
}

impl FaceScene {
    fn new(
        camera: Camera,
        faces: Vec<vision::TexturedFace>,
        background: u8,
        render: &vision::RenderSettings,
    ) -> Self {
        FaceScene {
            camera,
            faces,
            background,
            sharp: GrayImage::new(camera.width, camera.height),
            sensor: vision::Sensor::new(render),
            depth: Vec::new(),
        }
    }

    /// The image the camera at `desired_from_camera` takes, into `image`.
    fn shoot(&mut self, desired_from_camera: &geometry::Pose, image: &mut GrayImage) {
        vision::render_faces(
            &self.camera,
            desired_from_camera,
            &self.faces,
            self.background,
            &mut self.sharp,
            &mut self.depth,
        );
        self.sensor.expose(&self.sharp, image);
    }
}

/// A callback that sees every image of the loop.
type FrameSink<'s> = Box<dyn FnMut(&FrameView) + 's>;

/// What a source closed through images keeps besides its renderer and tracker: the current
/// image, the tracked and the desired pixels, the running statistics and the frame sink.
struct Tracking<'s> {
    image: GrayImage,
    tracked: Vec<Option<Vector2<f64>>>,
    desired: Vec<Vector2<f64>>,
    stats: StatsAccumulator,
    sink: Option<FrameSink<'s>>,
}

impl<'s> Tracking<'s> {
    fn new(image: GrayImage, desired: Vec<Vector2<f64>>, reference_error: f64) -> Self {
        let n = desired.len();
        Tracking {
            image,
            tracked: vec![None; n],
            desired,
            stats: StatsAccumulator::new(n, reference_error),
            sink: None,
        }
    }

    /// The tracked pixels of `frame` (already in `self.tracked`) as measured points: normalized
    /// with the frame's camera into `out`, recorded against its true projections
    /// (`occluded(id)` tells a point hidden on purpose), and shown to the sink.
    fn publish(
        &mut self,
        frame: &Frame,
        out: &mut [Option<Vec3>],
        occluded: impl Fn(usize) -> bool,
    ) {
        for (m, o) in self.tracked.iter().zip(out.iter_mut()) {
            *o = m.map(|p| frame.camera.normalize(&p));
        }
        self.stats
            .record(frame.camera, frame.views, &self.tracked, occluded);
        if let Some(sink) = self.sink.as_mut() {
            sink(&FrameView {
                frame: frame.index,
                image: &self.image,
                tracked: &self.tracked,
                desired: &self.desired,
            });
        }
    }
}

/// The running tracker statistics of a loop closed through images.
#[derive(Debug, Clone)]
struct StatsAccumulator {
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
    fn new(points: usize, reference_error: f64) -> Self {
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
    fn record(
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

    fn stats(&self, tracker: &str) -> TrackerStats {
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

#[cfg(test)]
mod tests;
