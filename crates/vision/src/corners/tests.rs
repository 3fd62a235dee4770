use super::*;
use crate::status::PointStatus;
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

/// The wall seen from `pose`, its corners, and their wall coordinates.
fn wall_view(pose: &Pose) -> (GrayImage, Vec<Vector2<f64>>, Vec<(f64, f64)>) {
    let cam = camera();
    let faces = vec![wall()];
    let mut image = GrayImage::new(cam.width, cam.height);
    render_faces(&cam, pose, &faces, 128, &mut image, &mut Vec::new());
    let corners = shi_tomasi(
        &image,
        &CornerParams {
            max_corners: 30,
            ..Default::default()
        },
    );
    let coords = corners
        .iter()
        .map(|p| faces[0].coordinates_at(&cam, pose, p).unwrap())
        .collect();
    (image, corners, coords)
}

#[test]
fn an_occluded_corner_is_reported_lost_not_moved() {
    let (image, corners, _) = wall_view(&Pose::identity());
    let mut tracker = CornerTracker::with_points(&image, &corners, CornerParams::default());
    // a flat grey patch over corner 0 (something in front of it), the rest unchanged
    let mut occluded = image.clone();
    let c = corners[0];
    for y in (c.y as u32 - 12)..=(c.y as u32 + 12) {
        for x in (c.x as u32 - 12)..=(c.x as u32 + 12) {
            occluded.put_pixel(x, y, image::Luma([90]));
        }
    }
    let mut out = vec![None; corners.len()];
    tracker.track(&occluded, &mut out);
    assert!(out[0].is_none(), "{:?}", tracker.info(0));
    let (frame, reason) = tracker.info(0).lost.unwrap();
    assert_eq!(frame, 1);
    assert!(
        matches!(
            reason,
            LossReason::Flat | LossReason::Appearance { .. } | LossReason::ForwardBackward { .. }
        ),
        "{reason:?}"
    );
    assert_eq!(tracker.info(0).status, PointStatus::Lost);
    // the others are untouched and exact
    for (id, p) in out.iter().enumerate().skip(1) {
        if (corners[id] - c).norm() > 30.0 {
            assert!(
                (p.unwrap() - corners[id]).norm() < 1e-3,
                "{id}: {:?}",
                tracker.info(id)
            );
        }
    }
    // lost for good, even when the corner reappears
    tracker.track(&image, &mut out);
    assert!(out[0].is_none());
}

/// A jump of 21 px in one frame, with no motion seen before (so no prediction), on a wall
/// with structure at coarse scales too (the pyramid's coarse levels need some: the fine default
/// wall averages out to grey there).
#[test]
fn a_jump_of_20_pixels_is_followed_through_the_pyramid() {
    let cam = camera();
    let wall = TexturedFace {
        texture: Texture::random(600, 450, 2.0, 7),
        ..wall()
    };
    let mut image = GrayImage::new(cam.width, cam.height);
    render_faces(
        &cam,
        &Pose::identity(),
        std::slice::from_ref(&wall),
        128,
        &mut image,
        &mut Vec::new(),
    );
    let corners = shi_tomasi(
        &image,
        &CornerParams {
            max_corners: 30,
            ..Default::default()
        },
    );
    let mut tracker = CornerTracker::with_points(&image, &corners, CornerParams::default());
    // 3 cm sideways at 1 m: 21 px
    let moved = Pose::from_thetau(Vec3::new(0.03, 0.0, 0.0), Vec3::zeros());
    let mut next = GrayImage::new(cam.width, cam.height);
    render_faces(
        &cam,
        &moved,
        std::slice::from_ref(&wall),
        128,
        &mut next,
        &mut Vec::new(),
    );
    let mut out = vec![None; corners.len()];
    tracker.track(&next, &mut out);
    // every track kept is on its corner; of the corners well inside the image (a coarse
    // level's window must fit), nearly all are kept
    let (mut inside, mut kept) = (0, 0);
    for (p, c) in out.iter().zip(&corners) {
        let (s, t) = wall.coordinates_at(&cam, &Pose::identity(), c).unwrap();
        let truth = wall.pixel_of(&cam, &moved, s, t).unwrap();
        if let Some(p) = p {
            let id = corners.iter().position(|q| q == c).unwrap();
            assert!(
                (p - truth).norm() < 0.1,
                "{p:?} {truth} {:?} from {c}",
                tracker.info(id)
            );
        }
        let margin = truth
            .x
            .min(truth.y)
            .min(640.0 - truth.x)
            .min(480.0 - truth.y);
        if margin > 60.0 {
            inside += 1;
            kept += p.is_some() as usize;
        }
    }
    assert!(
        inside >= 15 && kept * 10 >= inside * 9,
        "{kept} of {inside}"
    );
}

#[test]
fn brightness_changes_do_not_move_the_tracks() {
    let (image, corners, _) = wall_view(&Pose::identity());
    let mut tracker = CornerTracker::with_points(&image, &corners, CornerParams::default());
    // 30 % brighter and offset: the same scene
    let brighter = GrayImage::from_fn(image.width(), image.height(), |x, y| {
        let v = image.get_pixel(x, y)[0] as f64 * 1.3 - 25.0;
        image::Luma([v.round().clamp(0.0, 255.0) as u8])
    });
    let mut out = vec![None; corners.len()];
    tracker.track(&brighter, &mut out);
    for (id, p) in out.iter().enumerate() {
        let p = p.unwrap_or_else(|| panic!("{id}: {:?}", tracker.info(id)));
        assert!(
            (p - corners[id]).norm() < 0.05,
            "{id}: {p} vs {}",
            corners[id]
        );
        assert!(tracker.info(id).ncc.unwrap() > 0.99);
    }
}

#[test]
fn a_seed_on_a_flat_spot_gets_a_window_that_holds_the_dot() {
    // a white disk of radius 22 px on black: flat at its centre
    let (cx, cy, r) = (150.0, 120.0, 22.0);
    let disk = |shift: f64| {
        GrayImage::from_fn(320, 240, |x, y| {
            let d = ((x as f64 + 0.5 - cx - shift).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
            image::Luma([(30.0 + 190.0 * (r + 0.5 - d).clamp(0.0, 1.0)) as u8])
        })
    };
    let first = disk(0.0);
    let seed = Vector2::new(cx - 0.5, cy - 0.5);
    let mut tracker = CornerTracker::with_points(&first, &[seed], CornerParams::default());
    let info = *tracker.info(0);
    assert!(info.window_half as f64 >= 0.8 * r, "{info:?}");
    let mut out = vec![None];
    for k in 1..=10 {
        tracker.track(&disk(0.7 * k as f64), &mut out);
        let p = out[0].unwrap_or_else(|| panic!("{:?}", tracker.info(0)));
        assert!(
            (p - seed - Vector2::new(0.7 * k as f64, 0.0)).norm() < 0.05,
            "{p}"
        );
    }
    // nowhere textured: lost from the start, said why
    let flat = GrayImage::from_pixel(320, 240, image::Luma([100]));
    let t = CornerTracker::with_points(
        &flat,
        &[seed, Vector2::new(3.0, 3.0)],
        CornerParams::default(),
    );
    assert_eq!(t.positions(), &[None, None]);
    assert_eq!(t.info(0).lost, Some((0, LossReason::Flat)));
    assert_eq!(t.info(1).lost, Some((0, LossReason::LeftImage)));
    assert_eq!(t.live(), 0);
}

#[test]
fn replenish_adds_new_corners_in_place_of_lost_ones() {
    let twist = Twist::new(Vec3::new(0.4, 0.0, 0.0), Vec3::zeros());
    let cam = camera();
    let mut pose = Pose::identity();
    let (image, corners, _) = wall_view(&pose);
    let params = CornerParams::default();
    let mut tracker = CornerTracker::with_points(&image, &corners, params);
    assert_eq!(tracker.replenish(30), 0, "nothing lost yet");
    let mut frame = image.clone();
    let mut out = Vec::new();
    let mut added = 0;
    for _ in 0..20 {
        pose = pose.compose(&Pose::exp(&twist, 0.033));
        render_faces(&cam, &pose, &[wall()], 128, &mut frame, &mut Vec::new());
        out.resize(tracker.len(), None);
        tracker.track(&frame, &mut out);
        let before = tracker.len();
        let n = tracker.replenish(30);
        added += n;
        assert_eq!(tracker.len(), before + n);
        for id in before..tracker.len() {
            assert_eq!(tracker.info(id).status, PointStatus::New);
            assert_eq!(tracker.info(id).born, tracker.frame());
        }
        assert!(tracker.live() <= 30);
        // new corners keep their distance from every live track
        let live: Vec<Vector2<f64>> = tracker.positions().iter().flatten().copied().collect();
        for (i, a) in live.iter().enumerate() {
            for b in &live[..i] {
                assert!((a - b).norm() >= params.min_distance - 1.0, "{a} {b}");
            }
        }
    }
    assert!(added >= 10, "{added} added");
    assert!(tracker.live() >= 25, "{} live", tracker.live());
}

#[test]
fn settings_are_checked_by_field() {
    assert!(CornerParams::default().validate().is_ok());
    let bad = |p: CornerParams| p.validate().unwrap_err().field;
    let d = CornerParams::default();
    assert_eq!(
        bad(CornerParams {
            max_corners: 0,
            ..d
        }),
        "max_corners"
    );
    assert_eq!(
        bad(CornerParams {
            window_half: 0,
            ..d
        }),
        "window_half"
    );
    assert_eq!(
        bad(CornerParams {
            max_window_half: 3,
            ..d
        }),
        "max_window_half"
    );
    assert_eq!(bad(CornerParams { min_ncc: 2.0, ..d }), "min_ncc");
    assert_eq!(
        bad(CornerParams {
            max_fb_error_px: f64::NAN,
            ..d
        }),
        "max_fb_error_px"
    );
    assert_eq!(bad(CornerParams { quality: 0.0, ..d }), "quality");
}
