use super::*;
use crate::render::{disk_ellipse_centre, DiskRenderer, Occlusion, RenderSettings};
use geometry::testing::staggered_grid;
use geometry::{Camera, Pose, Twist, Vec3};
use image::GrayImage;
use nalgebra::Vector2;

fn camera() -> Camera {
    Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480)
}

struct Sequence {
    renderer: DiskRenderer,
    pose: Pose,
    twist: Twist,
    image: GrayImage,
}

impl Sequence {
    fn new(settings: RenderSettings, start: Pose, twist: Twist) -> Self {
        let renderer = DiskRenderer::target(camera(), &staggered_grid(), settings);
        let image = renderer.blank_image();
        Sequence {
            renderer,
            pose: start,
            twist,
            image,
        }
    }

    fn frame(&mut self, k: usize) -> &GrayImage {
        self.renderer.render(&self.pose, k, &mut self.image);
        &self.image
    }

    fn advance(&mut self) {
        self.pose = self.pose.compose(&Pose::exp(&self.twist, 0.033));
    }

    /// The ellipse centre of each disk from the current pose.
    fn truth(&self) -> Vec<Vector2<f64>> {
        let inv = self.pose.inverse();
        self.renderer
            .disks()
            .iter()
            .map(|d| disk_ellipse_centre(self.renderer.camera(), &inv, d).unwrap())
            .collect()
    }
}

fn start_pose() -> Pose {
    Pose::from_thetau(Vec3::new(0.01, -0.01, -0.02), Vec3::new(0.03, -0.03, 0.1))
}

fn twist() -> Twist {
    Twist::new(Vec3::new(0.01, -0.01, -0.03), Vec3::new(0.02, 0.01, -0.3))
}

/// Tracks `frames` frames; returns the largest error against the ellipse centres, the number of
/// (frame, id) measurements missing while the disk was well inside the image (12 px margin),
/// and which ids were found in each frame. Panics on an identity swap or on a measurement of
/// a disk whose centre is outside the image.
fn run(
    seq: &mut Sequence,
    params: BlobTrackerParams,
    frames: usize,
) -> (f64, usize, Vec<Vec<bool>>) {
    let truth = seq.truth();
    let tracker_seeds: Vec<_> = truth.iter().map(|t| t + Vector2::new(1.5, -1.0)).collect();
    let first = seq.frame(0).clone();
    let mut tracker = BlobTracker::new(&first, &tracker_seeds, params).unwrap();
    let mut out = vec![None; truth.len()];
    let (mut worst, mut missing) = (0.0f64, 0);
    let mut found = Vec::new();
    let inside = |p: &Vector2<f64>, margin: f64| {
        p.x >= margin && p.y >= margin && p.x < 640.0 - margin && p.y < 480.0 - margin
    };
    for k in 1..frames {
        seq.advance();
        let truth = seq.truth();
        tracker.track(seq.frame(k), &mut out);
        found.push(out.iter().map(Option::is_some).collect());
        for (id, m) in out.iter().enumerate() {
            match m {
                Some(p) => {
                    let nearest = (0..truth.len())
                        .min_by(|&a, &b| (truth[a] - p).norm().total_cmp(&(truth[b] - p).norm()))
                        .unwrap();
                    assert_eq!(nearest, id, "identity swap at frame {k}");
                    assert!(
                        inside(&truth[id], 0.0),
                        "id {id} measured outside the image"
                    );
                    worst = worst.max((truth[id] - p).norm());
                }
                None if inside(&truth[id], 12.0) => missing += 1,
                None => {}
            }
        }
    }
    (worst, missing, found)
}

#[test]
fn clean_centroids_match_the_ellipse_centres() {
    let mut seq = Sequence::new(RenderSettings::default(), start_pose(), twist());
    let (worst, missing, _) = run(&mut seq, BlobTrackerParams::default(), 60);
    assert_eq!(missing, 0);
    assert!(worst < 0.03, "worst error {worst} px");
}

#[test]
fn noise_blur_and_brightness_degrade_gracefully() {
    let settings = RenderSettings {
        noise_sigma: 4.0,
        blur_sigma_px: 1.0,
        gain: 0.7,
        offset: 30.0,
        ..Default::default()
    };
    let mut seq = Sequence::new(settings, start_pose(), twist());
    let params = BlobTrackerParams {
        border_px: 3,
        ..Default::default()
    };
    let (worst, missing, _) = run(&mut seq, params, 40);
    assert_eq!(missing, 0);
    assert!(worst < 0.3, "worst error {worst} px");
}

#[test]
fn occluded_blob_is_missing_then_found_again() {
    // disk 4 hidden in frames 10 to 19
    let (point, from, to) = (4, 10, 20);
    let settings = RenderSettings {
        occlusions: vec![Occlusion { point, from, to }],
        ..Default::default()
    };
    let mut seq = Sequence::new(settings, start_pose(), twist());
    let (worst, missing, found) = run(&mut seq, BlobTrackerParams::default(), 40);
    assert_eq!(missing, 10);
    for (k, f) in found.iter().enumerate() {
        let frame = k + 1;
        assert_eq!(f[4], !(10..20).contains(&frame), "frame {frame}");
        assert!(f.iter().enumerate().all(|(id, &x)| id == 4 || x));
    }
    assert!(worst < 0.03);
}

#[test]
fn blob_leaving_the_image_is_reported_missing() {
    // a fast sideways motion: the left column of dots leaves the image
    let tw = Twist::new(Vec3::new(0.3, 0.0, 0.0), Vec3::zeros());
    let mut seq = Sequence::new(RenderSettings::default(), Pose::identity(), tw);
    let (worst, missing, found) = run(&mut seq, BlobTrackerParams::default(), 40);
    assert_eq!(missing, 0);
    let last = found.last().unwrap();
    // the camera moves to +x: the left column (ids 0, 3, 6) left the image
    assert!(!last[0] && !last[3] && !last[6], "{last:?}");
    assert!(last[2] && last[5] && last[8], "{last:?}");
    // 0.05 px when the dot leaving the image comes within 4 px of its neighbour, whose
    // moment border then picks up the anti-aliased edge of the other
    assert!(worst < 0.1, "worst {worst}");
}

#[test]
fn detection_finds_every_dot_in_raster_order() {
    let mut seq = Sequence::new(
        RenderSettings {
            noise_sigma: 2.0,
            ..Default::default()
        },
        Pose::identity(),
        twist(),
    );
    let truth = seq.truth();
    let blobs = detect_blobs(seq.frame(0), &BlobTrackerParams::default());
    assert_eq!(blobs.len(), 9);
    for t in &truth {
        assert!(
            blobs.iter().any(|b| (b.centre - t).norm() < 0.2),
            "no blob at {t}"
        );
    }
    let key = |b: &Blob| (b.centre.y.round() as i64, b.centre.x.round() as i64);
    assert!(blobs.windows(2).all(|w| key(&w[0]) <= key(&w[1])));
}

#[test]
fn a_seed_far_from_any_blob_is_an_error() {
    let mut seq = Sequence::new(RenderSettings::default(), Pose::identity(), twist());
    let image = seq.frame(0).clone();
    let err = BlobTracker::new(
        &image,
        &[Vector2::new(320.0, 60.0)],
        BlobTrackerParams::default(),
    )
    .unwrap_err();
    assert!(
        matches!(err, TrackError::NoBlobNearSeed { id: 0, .. }),
        "{err}"
    );
    let bad = BlobTrackerParams {
        area_ratio: 0.5,
        ..Default::default()
    };
    assert!(BlobTracker::new(&image, &[], bad).is_err());
}

/// A grey image with bright disks (centre, radius) on a dark background, 4×4 supersampled.
fn disks(w: u32, h: u32, discs: &[(f64, f64, f64)], rects: &[(u32, u32, u32, u32)]) -> GrayImage {
    GrayImage::from_fn(w, h, |x, y| {
        if rects
            .iter()
            .any(|&(x0, y0, x1, y1)| x >= x0 && x < x1 && y >= y0 && y < y1)
        {
            return image::Luma([220]);
        }
        let mut cover = 0.0;
        for sy in 0..4 {
            for sx in 0..4 {
                let (px, py) = (
                    x as f64 + (sx as f64 - 1.5) / 4.0,
                    y as f64 + (sy as f64 - 1.5) / 4.0,
                );
                if discs
                    .iter()
                    .any(|&(cx, cy, r)| (px - cx).powi(2) + (py - cy).powi(2) <= r * r)
                {
                    cover += 1.0 / 16.0;
                }
            }
        }
        image::Luma([(30.0 + 190.0 * cover) as u8])
    })
}

#[test]
fn bright_dots_are_tracked_from_their_seeds() {
    let frame = |k: usize| {
        disks(
            160,
            120,
            &[
                (40.0 + 0.7 * k as f64, 60.0, 6.0),
                (110.0, 50.0 + 0.4 * k as f64, 9.0),
            ],
            &[],
        )
    };
    let seeds = [Vector2::new(40.0, 60.0), Vector2::new(110.0, 50.0)];
    let mut t = BlobTracker::new(&frame(0), &seeds, BlobTrackerParams::default()).unwrap();
    let mut out = vec![None; 2];
    for k in 1..30 {
        t.track(&frame(k), &mut out);
        let (a, b) = (out[0].unwrap(), out[1].unwrap());
        assert!(
            (a - Vector2::new(40.0 + 0.7 * k as f64, 60.0)).norm() < 0.05,
            "{k}: {a}"
        );
        assert!(
            (b - Vector2::new(110.0, 50.0 + 0.4 * k as f64)).norm() < 0.05,
            "{k}: {b}"
        );
    }
}

/// Two dots that run into each other are both reported lost, never swapped or moved onto the
/// merged blob; a dot that runs into a bright region is lost too.
#[test]
fn merging_dots_are_lost_never_moved() {
    let params = BlobTrackerParams::default();
    // dot 0 at rest, dot 1 comes from the right and stops touching it; dot 2 slides into a
    // bright rectangle
    let frame = |k: usize| {
        let x1 = (100.0 - 2.0 * k as f64).max(60.0);
        let x2 = (40.0 + 1.5 * k as f64).min(150.0);
        disks(
            200,
            140,
            &[(50.0, 40.0, 6.0), (x1, 40.0, 6.0), (x2, 100.0, 6.0)],
            &[(92, 80, 140, 120)],
        )
    };
    let seeds = [
        Vector2::new(50.0, 40.0),
        Vector2::new(100.0, 40.0),
        Vector2::new(40.0, 100.0),
    ];
    let mut t = BlobTracker::new(&frame(0), &seeds, params).unwrap();
    let mut out = vec![None; 3];
    for k in 1..45 {
        t.track(&frame(k), &mut out);
        let x1 = (100.0 - 2.0 * k as f64).max(60.0);
        let x2 = (40.0 + 1.5 * k as f64).min(150.0);
        let truth = [
            Vector2::new(50.0, 40.0),
            Vector2::new(x1, 40.0),
            Vector2::new(x2, 100.0),
        ];
        for (id, p) in out.iter().enumerate() {
            if let Some(p) = p {
                assert!(
                    (p - truth[id]).norm() < 0.1,
                    "frame {k} dot {id} at {p}, truth {}",
                    truth[id]
                );
            }
        }
        if x1 <= 62.0 {
            // 10 px apart with radius 6: one blob
            assert!(out[0].is_none() && out[1].is_none(), "frame {k}: {out:?}");
        }
        if x2 + 6.0 >= 92.0 {
            assert!(out[2].is_none(), "frame {k}: {out:?}");
        }
    }
}
