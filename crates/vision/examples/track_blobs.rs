//! The blob tracker on rendered images: nine black disks seen by a camera that moves, blurred
//! and noisy, tracked frame to frame: `cargo run -p trifocal-vision --example track_blobs`.

use geometry::{Camera, Pose, Twist, Vec3};
use vision::{BlobTracker, BlobTrackerParams, DiskRenderer, RenderSettings};

fn main() {
    let camera = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
    let points: Vec<Vec3> = (0..9)
        .map(|k| {
            Vec3::new(
                0.15 * (k % 3) as f64 - 0.15,
                0.15 * (k / 3) as f64 - 0.15,
                0.9,
            )
        })
        .collect();
    let settings = RenderSettings {
        blur_sigma_px: 0.8,
        noise_sigma: 3.0,
        ..RenderSettings::default()
    };
    let mut renderer = DiskRenderer::target(camera, &points, settings);
    let mut image = renderer.blank_image();
    let mut pose = Pose::identity();
    renderer.render(&pose, 0, &mut image);
    let seeds: Vec<_> = points
        .iter()
        .map(|x| camera.project(x).expect("in front"))
        .collect();
    let mut tracker = BlobTracker::new(&image, &seeds, BlobTrackerParams::default())
        .expect("a blob near every seed");
    let twist = Twist::new(Vec3::new(0.03, -0.02, 0.02), Vec3::new(0.01, 0.02, 0.1));
    let mut tracked = vec![None; points.len()];
    let mut worst: f64 = 0.0;
    for frame in 1..=60 {
        pose = pose.compose(&Pose::exp(&twist, 0.033));
        renderer.render(&pose, frame, &mut image);
        tracker.track(&image, &mut tracked);
        for (x, t) in points.iter().zip(&tracked) {
            let truth = camera
                .project(&pose.inverse().transform(x))
                .expect("in front");
            if let Some(t) = t {
                worst = worst.max((t - truth).norm());
            }
        }
    }
    let lost = tracked.iter().filter(|t| t.is_none()).count();
    println!(
        "60 frames: {lost} of {} points lost at the end, largest error {worst:.3} px against the true projections of the disk centres",
        points.len()
    );
}
