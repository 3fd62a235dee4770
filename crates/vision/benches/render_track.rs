//! One camera image of the nine-dot target at 640×480 rendered and tracked (the per-frame cost
//! of the loop closed through images), clean and with blur and sensor noise.

use criterion::{criterion_group, criterion_main, Criterion};
use geometry::testing::staggered_grid;
use geometry::{Camera, Pose, Twist, Vec3};
use nalgebra::Vector2;
use std::hint::black_box;
use vision::{disk_ellipse_centre, BlobTracker, BlobTrackerParams, DiskRenderer, RenderSettings};

fn bench_case(c: &mut Criterion, name: &str, settings: RenderSettings) {
    let camera = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
    let mut renderer = DiskRenderer::target(camera, &staggered_grid(), settings);
    let mut image = renderer.blank_image();
    let mut pose = Pose::from_thetau(Vec3::new(0.02, -0.01, -0.05), Vec3::new(0.05, -0.05, 0.1));
    renderer.render(&pose, 0, &mut image);
    let seeds: Vec<Vector2<f64>> = renderer
        .disks()
        .iter()
        .map(|d| disk_ellipse_centre(&camera, &pose.inverse(), d).unwrap())
        .collect();
    let mut tracker = BlobTracker::new(&image, &seeds, BlobTrackerParams::default()).unwrap();
    let mut out = vec![None; seeds.len()];
    // a slow back-and-forth rotation keeps the dots in view however long criterion runs
    let twist = Twist::new(Vec3::zeros(), Vec3::new(0.0, 0.0, 0.05));
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            k += 1;
            let sign = if (k / 200).is_multiple_of(2) {
                1.0
            } else {
                -1.0
            };
            pose = pose.compose(&Pose::exp(&twist, sign * 0.033));
            renderer.render(&pose, k, &mut image);
            tracker.track(black_box(&image), &mut out);
            black_box(&out);
        })
    });
    assert!(out.iter().all(Option::is_some), "a dot was lost");
}

fn render_and_track(c: &mut Criterion) {
    bench_case(
        c,
        "render+track 9 dots 640x480 clean",
        RenderSettings::default(),
    );
    bench_case(
        c,
        "render+track 9 dots 640x480 blur 1 px + noise 3",
        RenderSettings {
            blur_sigma_px: 1.0,
            noise_sigma: 3.0,
            ..Default::default()
        },
    );
}

criterion_group!(benches, render_and_track);
criterion_main!(benches);
