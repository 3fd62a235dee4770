use super::*;
use crate::texture::{render_faces, Texture, TexturedFace};
use geometry::{Camera, Pose, Twist, Vec3};

fn camera() -> Camera {
    Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480)
}

/// A textured wall 1.6 m × 1.2 m at 1 m, facing the desired camera.
fn wall() -> TexturedFace {
    TexturedFace {
        origin: Vec3::new(-0.8, -0.6, 1.0),
        edge_s: Vec3::new(1.6, 0.0, 0.0),
        edge_t: Vec3::new(0.0, 1.2, 0.0),
        texture: Texture::random(1200, 900, 2.0, 3),
        outward: None,
    }
}

/// Tracks the corners of the first frame over `frames` frames of a constant twist; returns the
/// tracking errors against the true image of each corner's wall point, and the live tracks
/// at the end.
fn track_sequence(twist: Twist, frames: usize) -> (Vec<f64>, usize, usize) {
    let cam = camera();
    let faces = vec![wall()];
    let mut pose = Pose::from_thetau(Vec3::new(0.02, -0.01, 0.0), Vec3::new(0.02, 0.03, 0.0));
    let mut image = GrayImage::new(cam.width, cam.height);
    let mut depth = Vec::new();
    render_faces(&cam, &pose, &faces, 128, &mut image, &mut depth);
    let params = CornerParams {
        max_corners: 40,
        ..Default::default()
    };
    let mut tracker = CornerTracker::detect(&image, params);
    let n = tracker.len();
    assert_eq!(n, 40);
    let coords: Vec<(f64, f64)> = tracker
        .positions()
        .iter()
        .map(|p| faces[0].coordinates_at(&cam, &pose, &p.unwrap()).unwrap())
        .collect();
    let mut out = vec![None; n];
    let mut errors = Vec::new();
    for _ in 1..frames {
        pose = pose.compose(&Pose::exp(&twist, 0.033));
        render_faces(&cam, &pose, &faces, 128, &mut image, &mut depth);
        tracker.track(&image, &mut out);
        for (m, (s, t)) in out.iter().zip(&coords) {
            if let Some(p) = m {
                let truth = faces[0].pixel_of(&cam, &pose, *s, *t).unwrap();
                errors.push((p - truth).norm());
            }
        }
    }
    // the tracks whose wall point is still well inside the image
    let inside = coords
        .iter()
        .filter(|(s, t)| {
            faces[0].pixel_of(&cam, &pose, *s, *t).is_some_and(|p| {
                p.x > 20.0
                    && p.y > 20.0
                    && p.x < cam.width as f64 - 20.0
                    && p.y < cam.height as f64 - 20.0
            })
        })
        .count();
    let live = out.iter().filter(|p| p.is_some()).count();
    (errors, live, inside)
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

#[test]
fn lucas_kanade_follows_a_known_motion_within_a_tenth_of_a_pixel() {
    let twist = Twist::new(Vec3::new(0.03, -0.02, 0.04), Vec3::new(0.02, -0.03, 0.1));
    let (errors, live, inside) = track_sequence(twist, 100);
    let med = median(errors.clone());
    let worst = errors.iter().cloned().fold(0.0, f64::max);
    println!("40 corners, {live} live after 100 frames ({inside} still well inside the image), median error {med:.4} px, max {worst:.3} px");
    assert!(med < 0.1, "median {med}");
    assert!(worst < 0.5, "max {worst}");
    assert!(
        live * 10 >= inside * 8,
        "{live} tracks survive, {inside} corners are still in view"
    );
}

#[test]
fn tracks_leaving_the_image_are_dropped_for_good() {
    // a fast sideways motion: most of the wall leaves the image to the left
    let twist = Twist::new(Vec3::new(0.4, 0.0, 0.0), Vec3::zeros());
    let (errors, live, inside) = track_sequence(twist, 40);
    println!("{live} of 40 live, {inside} in view");
    assert!(inside < 25, "{inside} of 40 corners still in view");
    assert!(live <= inside + 2, "{live} live, {inside} in view");
    // the survivors are still accurate
    assert!(median(errors) < 0.1);
}

#[test]
fn corners_keep_their_distance_and_avoid_flat_images() {
    let flat = GrayImage::from_pixel(200, 150, image::Luma([100]));
    assert!(shi_tomasi(&flat, &CornerParams::default()).is_empty());
    let cam = camera();
    let mut image = GrayImage::new(cam.width, cam.height);
    render_faces(
        &cam,
        &Pose::identity(),
        &[wall()],
        128,
        &mut image,
        &mut Vec::new(),
    );
    let params = CornerParams::default();
    let corners = shi_tomasi(&image, &params);
    assert_eq!(corners.len(), params.max_corners);
    for (i, a) in corners.iter().enumerate() {
        for b in &corners[..i] {
            assert!((a - b).norm() >= params.min_distance);
        }
    }
}

/// Tracks the desired image's corners from a start pose back to the desired pose (identity)
/// along a straight path; returns the final errors against the desired corner positions.
fn return_to_goal(with_goal: bool) -> Vec<f64> {
    let cam = camera();
    let faces = vec![wall()];
    let mut desired = GrayImage::new(cam.width, cam.height);
    let mut depth = Vec::new();
    render_faces(
        &cam,
        &Pose::identity(),
        &faces,
        128,
        &mut desired,
        &mut depth,
    );
    let params = CornerParams {
        max_corners: 30,
        ..Default::default()
    };
    let start = Pose::from_thetau(Vec3::new(0.06, -0.04, -0.05), Vec3::new(0.05, -0.08, 0.1));
    let frames = 60;
    let pose_at = |k: usize| {
        let a = 1.0 - k as f64 / frames as f64;
        Pose::from_thetau(start.translation * a, start.thetau() * a)
    };
    // the corners that are well inside the start image too
    let goal: Vec<Vector2<f64>> = shi_tomasi(&desired, &params)
        .into_iter()
        .filter(|p| {
            let (s, t) = faces[0].coordinates_at(&cam, &Pose::identity(), p).unwrap();
            faces[0].pixel_of(&cam, &pose_at(0), s, t).is_some_and(|q| {
                q.x > 30.0
                    && q.y > 30.0
                    && q.x < cam.width as f64 - 30.0
                    && q.y < cam.height as f64 - 30.0
            })
        })
        .collect();
    assert!(goal.len() >= 15, "{} corners", goal.len());
    let coords: Vec<(f64, f64)> = goal
        .iter()
        .map(|p| faces[0].coordinates_at(&cam, &Pose::identity(), p).unwrap())
        .collect();
    let mut image = GrayImage::new(cam.width, cam.height);
    render_faces(&cam, &pose_at(0), &faces, 128, &mut image, &mut depth);
    let first: Vec<Vector2<f64>> = coords
        .iter()
        .map(|(s, t)| faces[0].pixel_of(&cam, &pose_at(0), *s, *t).unwrap())
        .collect();
    let mut tracker = CornerTracker::with_points(&image, &first, params);
    if with_goal {
        let g: Vec<_> = goal.iter().copied().map(Some).collect();
        tracker.set_goal(&desired, &g).unwrap();
        assert!(tracker.set_goal(&desired, &g[1..]).is_err());
    }
    let mut out = vec![None; goal.len()];
    for k in 1..=frames {
        render_faces(&cam, &pose_at(k), &faces, 128, &mut image, &mut depth);
        tracker.track(&image, &mut out);
    }
    assert_eq!(
        tracker.locked_to_goal().iter().filter(|l| **l).count(),
        if with_goal { goal.len() } else { 0 }
    );
    out.iter()
        .zip(&goal)
        .map(|(m, g)| (m.expect("every track survives") - g).norm())
        .collect()
}

#[test]
fn tracks_measured_against_the_desired_image_end_exactly_on_the_goal() {
    let free = return_to_goal(false);
    let locked = return_to_goal(true);
    let worst = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    println!(
        "back at the desired pose: frame-to-frame tracks median {:.4} px (max {:.4}), with the goal windows max {:.1e} px",
        median(free.clone()),
        worst(&free),
        worst(&locked)
    );
    // frame-to-frame tracking drifts by hundredths of a pixel; against the desired image's
    // windows the tracks land on the desired corners themselves
    assert!(median(free.clone()) > 1e-3);
    assert!(worst(&locked) < 1e-3, "{locked:?}");
}
