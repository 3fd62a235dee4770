use super::*;
use geometry::{Camera, Vec3};

/// Twelve non-coplanar points about a metre in front of the object frame's origin.
fn scene() -> Vec<Vec3> {
    (0..12)
        .map(|k| {
            let (i, j) = ((k % 4) as f64, (k / 4) as f64);
            Vec3::new(
                -0.15 + 0.1 * i,
                -0.1 + 0.1 * j,
                0.9 + 0.12 * ((k * 7) % 3) as f64,
            )
        })
        .collect()
}

fn camera() -> CalibratedCamera {
    CalibratedCamera::pinhole(Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480))
}

/// The pose ᶜM_o of the camera along a path of `frames` frames (the object frame is the scene's).
fn camera_from_object(k: usize, frames: usize) -> Pose {
    let a = k as f64 / (frames - 1) as f64;
    // the camera centre and orientation in the object frame
    let object_from_camera = Pose::from_thetau(
        Vec3::new(0.2 - 0.3 * a, -0.15 + 0.2 * a, -0.1 + 0.15 * a),
        Vec3::new(0.15 - 0.25 * a, -0.2 + 0.3 * a, 0.1 * a),
    );
    object_from_camera.inverse()
}

fn pixels_at(pose: &Pose, points: &[Vec3]) -> Vec<Option<Vector2<f64>>> {
    let cam = camera();
    points
        .iter()
        .map(|x| {
            let c = pose.transform(x);
            Some(cam.to_pixel(&(c / c.z)))
        })
        .collect()
}

/// Per frame, per point: the pixel, None while not tracked.
type Tracks = Vec<Vec<Option<Vector2<f64>>>>;

fn sequence(frames: usize) -> (Tracks, Vec<Option<Pose>>) {
    let pts = scene();
    let poses: Vec<Option<Pose>> = (0..frames)
        .map(|k| Some(camera_from_object(k, frames)))
        .collect();
    let tracks = poses.iter().map(|p| pixels_at(&p.unwrap(), &pts)).collect();
    (tracks, poses)
}

fn run(
    tracks: &[Vec<Option<Vector2<f64>>>],
    poses: Option<&[Option<Pose>]>,
    initial: usize,
    desired: usize,
) -> Result<ReplayResult, ReplayError> {
    let params = MethodParams::default();
    replay(&ReplayInput {
        camera: &camera(),
        tracks,
        initial_frame: initial,
        desired_frame: desired,
        dt: 0.04,
        params: &params,
        reference_poses: poses,
    })
}

#[test]
fn exact_tracks_give_the_true_relative_pose_in_every_frame() {
    let (tracks, poses) = sequence(40);
    let r = run(&tracks, Some(&poses), 0, 30).unwrap();
    assert_eq!(r.rows.len(), 40);
    assert_eq!(r.summary.ids.len(), 12);
    assert_eq!(r.summary.failed_frames, 0);
    for row in &r.rows {
        let reference = row.reference.expect("a reference");
        assert!(reference.rot_diff_deg.unwrap() < 1e-6, "{row:?}");
        // the truth at frame D is the identity, with no direction
        if row.frame == 30 {
            assert!(reference.dir_diff_deg.is_none());
            assert!(reference.thetau_deg.norm() < 1e-9);
            assert!(row.error_norm.unwrap() < 1e-9, "{row:?}");
            assert_eq!(row.status, FrameStatus::Converged);
            assert_eq!(row.twist.unwrap().v.norm(), 0.0);
        } else if let Some(d) = reference.dir_diff_deg {
            assert!(d < 1e-5, "{row:?}");
        }
        assert!(row.twist.unwrap().is_finite());
        assert!(row.d_hat.unwrap().is_finite());
        // the estimated θu is the reference's
        let est = row.thetau_deg.unwrap();
        assert!((est - reference.thetau_deg).norm() < 1e-5, "{row:?}");
    }
    assert!(r.summary.median_rot_diff_deg.unwrap() < 1e-6);
    assert!(r.summary.median_dir_diff_deg.unwrap() < 1e-5);
    let true_angle = thetau_of(
        &camera_from_object(0, 40)
            .compose(&camera_from_object(30, 40).inverse())
            .rotation,
    )
    .norm()
    .to_degrees();
    assert!((r.summary.reference_rotation_deg.unwrap() - true_angle).abs() < 1e-9);
    // the first frame is the initial image: the law commands what a live session would
    assert_eq!(r.rows[0].status, FrameStatus::Running);
    assert!(r.rows[0].twist.unwrap().v.norm() > 0.0);
}

#[test]
fn the_desired_frame_may_come_first_and_lost_points_are_left_out() {
    let (mut tracks, poses) = sequence(30);
    // point 3 lost from frame 12 on, point 7 between frames 5 and 9
    for (k, row) in tracks.iter_mut().enumerate() {
        if k >= 12 {
            row[3] = None;
        }
        if (5..10).contains(&k) {
            row[7] = None;
        }
    }
    let r = run(&tracks, Some(&poses), 25, 2).unwrap();
    assert_eq!(r.summary.ids, vec![0, 1, 2, 4, 5, 6, 7, 8, 9, 10, 11]);
    assert_eq!(r.rows[6].tracked, 10);
    assert_eq!(r.summary.failed_frames, 0);
    assert!(r.summary.median_rot_diff_deg.unwrap() < 1e-6);
}

#[test]
fn frames_with_too_few_points_fail_without_a_nan() {
    let (mut tracks, poses) = sequence(20);
    for row in tracks.iter_mut().skip(10).take(3) {
        for p in row.iter_mut().skip(5) {
            *p = None;
        }
    }
    let r = run(&tracks, Some(&poses), 0, 19).unwrap();
    assert_eq!(r.summary.failed_frames, 3);
    for row in &r.rows[10..13] {
        assert!(
            matches!(row.status, FrameStatus::Failed(ref why) if !why.is_empty()),
            "{row:?}"
        );
        assert!(row.twist.is_none() && row.error_norm.is_none() && row.thetau_deg.is_none());
        let reference = row.reference.unwrap();
        assert!(reference.rot_diff_deg.is_none() && reference.dir_diff_deg.is_none());
        assert!(reference.thetau_deg.iter().all(|x| x.is_finite()));
    }
    // the frames after recover
    assert_eq!(r.rows[13].status, FrameStatus::Running);
}

#[test]
fn bad_inputs_are_errors() {
    let (tracks, poses) = sequence(10);
    let e = run(&tracks, None, 0, 10).unwrap_err().to_string();
    assert_eq!(
        e,
        "desired frame 10 is outside the sequence (frames 0 to 9)"
    );
    let mut few = tracks.clone();
    for row in &mut few {
        row.truncate(6);
    }
    let e = run(&few, None, 0, 9).unwrap_err().to_string();
    assert!(e.starts_with("only 6 points are tracked in both"), "{e}");
    let mut no_desired = poses.clone();
    no_desired[9] = None;
    let e = run(&tracks, Some(&no_desired), 0, 9)
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "the reference poses have no pose for the desired frame 9"
    );
    let e = run(&tracks, None, 4, 4).unwrap_err().to_string();
    assert_eq!(
        e,
        "desired frame: must differ from the initial frame (both are 4)"
    );
    // collinear points: the set-up refuses them
    let line: Vec<Vec<Option<Vector2<f64>>>> = tracks
        .iter()
        .enumerate()
        .map(|(k, row)| {
            (0..row.len())
                .map(|i| Some(Vector2::new(100.0 + 20.0 * i as f64 + k as f64, 200.0)))
                .collect()
        })
        .collect();
    let e = run(&line, None, 0, 9).unwrap_err().to_string();
    assert!(
        e.starts_with("setting up the controller on frames 0 and 9: "),
        "{e}"
    );
}

#[test]
fn quantiles_are_nearest_rank() {
    assert_eq!(quantile(&[], 0.5), None);
    assert_eq!(quantile(&[3.0, 1.0, 2.0], 0.5), Some(2.0));
    assert_eq!(quantile(&[4.0, 1.0, 3.0, 2.0], 0.5), Some(2.0));
    assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.95), Some(5.0));
}
