//! The loop closed through images of the paper's target (§6.1 of the paper: a camera images nine black dots and
//! ViSP's blob tracker measures them): each control iteration renders the camera image of the
//! scenario's target ([`vision::DiskRenderer`], the scenario's `[render]` table) and the blob
//! tracker ([`vision::BlobTracker`], `[tracker]`) turns it into the measured points. The initial
//! and desired reference images of the controller come from rendered images and the tracker
//! too, the tracker seeded at the true projections (as a user clicking on each dot).

use super::{ImageError, Tracking};
use crate::{Frame, MeasurementSource, ReferenceImages, RunOptions, Scenario, Session, Simulator};
use geometry::{Pose, Vec3};
use nalgebra::Vector2;
use results::TrackerStats;
use vision::{BlobTracker, DiskRenderer};

/// A [`MeasurementSource`] that renders each image and tracks the blobs in it.
pub struct BlobSource<'s> {
    renderer: DiskRenderer,
    tracker: BlobTracker,
    pub(super) tracking: Tracking<'s>,
}

/// A session whose reference images were measured by the blob tracker on rendered images, and
/// the image source to run it with ([`Session::run_with`]).
pub fn blob_session<'a, 's>(
    scenario: &'a Scenario,
    opts: RunOptions,
) -> Result<(Session<'a>, BlobSource<'s>), ImageError> {
    let sim = Simulator::from_scenario(scenario);
    let camera = sim.camera;
    let mut renderer = DiskRenderer::target(camera, &scenario.points, scenario.render.clone());
    let mut image = renderer.blank_image();
    let mut views = Vec::with_capacity(sim.points.len());

    // The tracker started on the image rendered from `pose`, seeded at the true projections:
    // the tracker, what it found and the largest distance from there to the seeds.
    let mut start = |which: &'static str, pose: &Pose| {
        sim.project_from(pose, &mut views);
        renderer.render(pose, 0, &mut image);
        let seeds: Vec<Vector2<f64>> = views.iter().map(|v| v.pixel).collect();
        let tracker = BlobTracker::new(&image, &seeds, scenario.tracker).map_err(|source| {
            ImageError::Track {
                image: which,
                source,
            }
        })?;
        let found: Vec<Vector2<f64>> = tracker.positions().flatten().collect();
        let error = max_distance(&found, &seeds);
        Ok::<_, ImageError>((tracker, found, error))
    };
    // The desired image first: the tracker of the loop then starts from the initial image.
    let (_, desired, desired_error) = start("desired", &Pose::identity())?;
    let (tracker, initial, initial_error) = start("initial", &scenario.desired_from_initial)?;
    let reference_error = desired_error.max(initial_error);

    let normalize =
        |ps: &[Vector2<f64>]| -> Vec<Vec3> { ps.iter().map(|p| camera.normalize(p)).collect() };
    let reference = ReferenceImages {
        initial: normalize(&initial),
        desired: normalize(&desired),
    };
    let source = BlobSource {
        renderer,
        tracker,
        tracking: Tracking::new(image, desired, reference_error),
    };
    Ok((Session::with_reference(scenario, opts, reference), source))
}

impl<'s> BlobSource<'s> {
    /// The desired reference points as tracked (pixels).
    pub fn desired_pixels(&self) -> &[Vector2<f64>] {
        &self.tracking.desired
    }
}

impl MeasurementSource for BlobSource<'_> {
    fn measure(&mut self, frame: &Frame, out: &mut [Option<Vec3>]) {
        let t = &mut self.tracking;
        self.renderer
            .render(frame.desired_from_camera, frame.index, &mut t.image);
        self.tracker.track(&t.image, &mut t.tracked);
        let settings = self.renderer.settings();
        t.publish(frame, out, |id| settings.is_occluded(id, frame.index));
    }

    fn tracker_stats(&self) -> Option<TrackerStats> {
        Some(self.tracking.stats.stats("blobs"))
    }
}

fn max_distance(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}
