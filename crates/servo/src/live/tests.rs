use super::*;
use crate::{Method, MethodParams, TensorEstimation};
use geometry::{Camera, Distortion, Pose};
use proptest::prelude::*;

/// Some line of `lines` (notes or warnings) contains `text`.
fn assert_mentions(lines: &[String], text: &str) {
    assert!(lines.iter().any(|l| l.contains(text)), "{lines:?}");
}

fn camera() -> CalibratedCamera {
    CalibratedCamera::pinhole(Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480))
}

/// The 3×3 grid of the general-motion scenario (desired frame), or a 12-point version.
fn scene(n: usize) -> Vec<Vec3> {
    let z = [
        0.9, 1.05, 0.75, 1.05, 0.75, 0.9, 0.75, 0.9, 1.05, 0.8, 1.0, 0.95,
    ];
    (0..n)
        .map(|k| {
            let (i, j) = (k % 3, k / 3);
            Vec3::new(-0.15 + 0.15 * i as f64, -0.15 + 0.1 * j as f64, z[k])
        })
        .collect()
}

fn general_motion() -> Pose {
    Pose::from_thetau(
        Vec3::new(0.259995, -0.75126, 0.252607),
        Vec3::new(-31.0, -24.0, -27.0) * std::f64::consts::PI / 180.0,
    )
}

fn pixels(camera: &CalibratedCamera, pose: &Pose, points: &[Vec3]) -> Vec<[f64; 2]> {
    let from = pose.inverse();
    points
        .iter()
        .map(|x| {
            let p = camera.to_pixel(&from.transform(x));
            [p.x, p.y]
        })
        .collect()
}

/// The trifocal law with its robust estimate (what `serve` runs by default).
fn robust() -> MethodParams {
    let mut p = MethodParams::default();
    p.trifocal.robust = true;
    p
}

fn session(
    camera: &CalibratedCamera,
    start: &Pose,
    points: &[Vec3],
    params: &MethodParams,
) -> Result<LiveSession, SetupError> {
    let initial = pixels(camera, start, points);
    let desired = pixels(camera, &Pose::identity(), points);
    LiveSession::new(&LiveSetup {
        camera,
        initial: &initial,
        desired: &desired,
        ids: None,
        method: Method::Trifocal,
        params,
        options: LiveOptions::default(),
    })
}

/// The general-motion loop (3000 frames at most) with `fault` done to the tracked pixels of
/// every frame from frame 10 on.
fn from_frame_10(
    s: &mut LiveSession,
    camera: &CalibratedCamera,
    points: &[Vec3],
    fault: impl Fn(&mut Vec<Option<[f64; 2]>>),
) -> Outcome {
    close_loop(s, camera, general_motion(), points, 3000, |k, f| {
        if k >= 10 {
            fault(f)
        }
    })
}

struct Outcome {
    converged_at: Option<usize>,
    pose: Pose,
    max_v: f64,
    max_w: f64,
}

/// Closes the loop on an exact free-flying camera, ᵈM_c ← ᵈM_c · exp(dt·[v; ω]); `fault` edits
/// the tracked pixels of frame k.
fn close_loop(
    s: &mut LiveSession,
    camera: &CalibratedCamera,
    start: Pose,
    points: &[Vec3],
    iterations: usize,
    mut fault: impl FnMut(usize, &mut Vec<Option<[f64; 2]>>),
) -> Outcome {
    let dt = 0.033;
    let mut pose = start;
    let (mut max_v, mut max_w) = (0.0f64, 0.0f64);
    for k in 0..iterations {
        let mut frame: Vec<Option<[f64; 2]>> = pixels(camera, &pose, points)
            .into_iter()
            .map(Some)
            .collect();
        fault(k, &mut frame);
        // A pixel far out of the image: the camera went astray.
        let Ok(out) = s.frame(&frame, dt) else {
            break;
        };
        assert!(out.twist.is_finite());
        max_v = max_v.max(out.twist.v.norm());
        max_w = max_w.max(out.twist.w.norm());
        if out.status == LiveStatus::Converged {
            assert_eq!(out.twist, Twist::ZERO);
            return Outcome {
                converged_at: Some(k),
                pose,
                max_v,
                max_w,
            };
        }
        pose = pose.compose(&Pose::exp(&out.twist, dt));
    }
    Outcome {
        converged_at: None,
        pose,
        max_v,
        max_w,
    }
}

fn assert_at_goal(o: &Outcome) {
    assert!(o.converged_at.is_some(), "did not converge");
    assert!(
        o.pose.translation.norm() < 1e-3,
        "t {}",
        o.pose.translation.norm()
    );
    assert!(o.pose.thetau().norm().to_degrees() < 0.1);
}

#[test]
fn converges_on_the_general_motion_case_within_the_limits() {
    let (cam, pts) = (camera(), scene(9));
    let mut s = session(&cam, &general_motion(), &pts, &MethodParams::default()).unwrap();
    assert!(s.warnings().is_empty(), "{:?}", s.warnings());
    let o = close_loop(&mut s, &cam, general_motion(), &pts, 3000, |_, _| {});
    assert_at_goal(&o);
    let limits = TwistLimits::default();
    assert!(o.max_v <= limits.linear + 1e-12 && o.max_w <= limits.angular + 1e-12);
}

#[test]
fn converges_with_two_of_nine_points_lost_for_100_frames() {
    let (cam, pts) = (camera(), scene(9));
    let mut s = session(&cam, &general_motion(), &pts, &MethodParams::default()).unwrap();
    let o = close_loop(&mut s, &cam, general_motion(), &pts, 3000, |k, f| {
        if (20..120).contains(&k) {
            f[1] = None;
            f[6] = None;
        }
    });
    assert_at_goal(&o);
}

#[test]
fn converges_with_one_of_twelve_points_swapped_for_another() {
    let (cam, pts) = (camera(), scene(12));
    let mut s = session(&cam, &general_motion(), &pts, &robust()).unwrap();
    // From frame 10 on, the tracker reports point 8 where point 3 is (a lost-and-relocked track).
    let o = from_frame_10(&mut s, &cam, &pts, |f| f[8] = f[3]);
    assert_at_goal(&o);
    // The robust estimator names the mismatched point.
    let suspects: Vec<u64> = s.suspected_mismatches(0.1).collect();
    assert_eq!(suspects, vec![8]);
    // The plain estimates do not survive the same fault: the paper's linear one goes astray,
    // the constrained one settles centimetres away from the goal.
    for estimator in [TensorEstimation::Linear, TensorEstimation::Constrained] {
        let mut params = MethodParams::default();
        params.trifocal.robust = false;
        params.trifocal.estimator = estimator;
        let mut plain = session(&cam, &general_motion(), &pts, &params).unwrap();
        let o = from_frame_10(&mut plain, &cam, &pts, |f| f[8] = f[3]);
        let off = o.pose.translation.norm();
        println!(
            "{estimator:?}, plain: converged at {:?}, {off:.4} m off",
            o.converged_at
        );
        assert!(
            off > 0.01,
            "{estimator:?}: the plain estimate reached the goal too"
        );
    }
}

#[test]
fn converges_with_two_of_twelve_points_exchanged() {
    let (cam, pts) = (camera(), scene(12));
    let mut s = session(&cam, &general_motion(), &pts, &robust()).unwrap();
    // From frame 10 on, the tracker exchanges the labels of points 2 and 9.
    let o = from_frame_10(&mut s, &cam, &pts, |f| f.swap(2, 9));
    assert_at_goal(&o);
}

#[test]
fn converges_through_plumb_bob_distortion() {
    let mut cam = camera();
    cam.distortion = Distortion::PlumbBob {
        k1: -0.28,
        k2: 0.07,
        p1: 1e-3,
        p2: -5e-4,
        k3: 0.0,
    };
    let pts = scene(9);
    let mut s = session(&cam, &general_motion(), &pts, &MethodParams::default()).unwrap();
    let o = close_loop(&mut s, &cam, general_motion(), &pts, 3000, |_, _| {});
    assert_at_goal(&o);
}

/// The 3×3 grid on the plane z = 0.9 m + 0.5 x (tilted 27° about y), as a printed target.
fn tilted_grid() -> Vec<Vec3> {
    (0..9)
        .map(|k| {
            let (x, y) = (-0.15 + 0.15 * (k % 3) as f64, -0.15 + 0.15 * (k / 3) as f64);
            Vec3::new(x, y, 0.9 + 0.5 * x)
        })
        .collect()
}

/// A planar target takes the planar route of Algorithm 1 (the notes say so) and converges like
/// the 3-D grid does, with the robust estimate `serve` runs, from study-motion's start (the
/// general-motion start takes this sheet out of the image).
#[test]
fn a_planar_target_converges_on_the_planar_route() {
    let cam = camera();
    let start = Pose::from_thetau(
        Vec3::new(0.3, -0.5, 0.3),
        Vec3::new(-31.0, -24.0, -27.0) * std::f64::consts::PI / 180.0,
    );
    for params in [MethodParams::default(), robust()] {
        let pts = tilted_grid();
        let mut s = session(&cam, &start, &pts, &params).unwrap();
        assert_mentions(s.notes(), "route: planar");
        assert!(s.warnings().is_empty(), "{:?}", s.warnings());
        let o = close_loop(&mut s, &cam, start, &pts, 3000, |_, _| {});
        assert_at_goal(&o);
    }
}

/// With 0.3 px of tracker error on the initial image the planar route is still taken.
#[test]
fn a_noisy_planar_init_takes_the_planar_route() {
    let cam = camera();
    let pts = tilted_grid();
    let mut initial = pixels(&cam, &general_motion(), &pts);
    let desired = pixels(&cam, &Pose::identity(), &pts);
    for (k, p) in initial.iter_mut().enumerate() {
        p[0] += 0.3 * ((k * 7 % 5) as f64 - 2.0) / 2.0;
    }
    let params = MethodParams::default();
    let s = LiveSession::new(&LiveSetup {
        camera: &cam,
        initial: &initial,
        desired: &desired,
        ids: None,
        method: Method::Trifocal,
        params: &params,
        options: LiveOptions::default(),
    })
    .unwrap();
    assert_mentions(s.notes(), "route: planar");
}

#[test]
fn collinear_points_are_refused() {
    let cam = camera();
    let pts: Vec<Vec3> = (0..9)
        .map(|k| Vec3::new(-0.2 + 0.05 * k as f64, 0.0, 0.8 + 0.03 * k as f64))
        .collect();
    let e = session(&cam, &Pose::identity(), &pts, &MethodParams::default()).unwrap_err();
    assert!(e.to_string().contains("collinear"), "{e}");
}

#[test]
fn a_start_near_180_degrees_about_the_optical_axis_is_warned() {
    let (cam, pts) = (camera(), scene(9));
    let start = Pose::from_thetau(
        Vec3::new(0.05, -0.03, 0.02),
        Vec3::new(0.0, 0.0, 178f64.to_radians()),
    );
    let s = session(&cam, &start, &pts, &MethodParams::default()).unwrap();
    assert_mentions(s.warnings(), "Ω2");
}

#[test]
fn impossible_frames_are_errors_and_the_session_goes_on() {
    let (cam, pts) = (camera(), scene(9));
    let mut s = session(&cam, &general_motion(), &pts, &MethodParams::default()).unwrap();
    let good: Vec<Option<[f64; 2]>> = pixels(&cam, &general_motion(), &pts)
        .into_iter()
        .map(Some)
        .collect();
    assert!(matches!(
        s.frame(&good[..8], 0.033),
        Err(FrameError::WrongCount {
            expected: 9,
            got: 8
        })
    ));
    let mut bad = good.clone();
    bad[2] = Some([f64::NAN, 3.0]);
    assert!(matches!(
        s.frame(&bad, 0.033),
        Err(FrameError::Pixel { id: 2, .. })
    ));
    bad[2] = Some([1e300, 3.0]);
    assert!(matches!(
        s.frame(&bad, 0.033),
        Err(FrameError::Pixel { id: 2, .. })
    ));
    assert!(matches!(s.frame(&good, -1.0), Err(FrameError::Dt { .. })));
    assert!(matches!(
        s.frame(&good, f64::INFINITY),
        Err(FrameError::Dt { .. })
    ));
    // Too few points (the constrained estimate needs six): a failed step, zero twist.
    let mut few = vec![None; 9];
    few[..5].copy_from_slice(&good[..5]);
    let out = s.frame(&few, 0.033).unwrap();
    assert_eq!(out.twist, Twist::ZERO);
    assert!(
        matches!(out.status, LiveStatus::Failed(ref r) if r.contains("at least 6")),
        "{:?}",
        out.status
    );
    // By id: unknown and duplicate ids, then a valid subset.
    assert!(matches!(
        s.frame_by_id(&[99], &[Some([1.0, 2.0])], 0.03),
        Err(FrameError::UnknownId { id: 99 })
    ));
    assert!(matches!(
        s.frame_by_id(&[1, 1], &[good[1], good[1]], 0.03),
        Err(FrameError::DuplicateId { id: 1 })
    ));
    let ids: Vec<u64> = (0..9).rev().collect();
    let reordered: Vec<Option<[f64; 2]>> = ids.iter().map(|&i| good[i as usize]).collect();
    // dt = 0: the adaptive estimate d̂* is not updated, so both frames command the same twist.
    let by_id = s.frame_by_id(&ids, &reordered, 0.0).unwrap();
    let in_order = s.frame(&good, 0.0).unwrap();
    assert_eq!(by_id.status, LiveStatus::Running);
    assert!((by_id.twist.v - in_order.twist.v).norm() < 1e-9 * in_order.twist.v.norm());
}

proptest! {
    /// Saturation keeps the direction and the limits.
    #[test]
    fn saturation_keeps_direction_and_limits(
        v in prop::array::uniform3(-1e3..1e3f64), w in prop::array::uniform3(-1e3..1e3f64),
        lin in 0.01..2.0f64, ang in 0.01..3.0f64,
    ) {
        let t = Twist::new(Vec3::from(v), Vec3::from(w));
        let limits = TwistLimits { linear: lin, angular: ang };
        let s = limits.saturate(&t);
        prop_assert!(s.v.norm() <= lin * (1.0 + 1e-12) && s.w.norm() <= ang * (1.0 + 1e-12));
        // One common factor on all six components.
        let (a, b) = (t.to_vector6(), s.to_vector6());
        let k = b.norm() / a.norm();
        prop_assert!((a * k - b).norm() <= 1e-9 * b.norm().max(1e-300));
        prop_assert!(k <= 1.0 + 1e-12);
    }

    /// Random point sets (lost points, noise, outliers, points anywhere in or around the image)
    /// never panic the step and never give a non-finite twist.
    #[test]
    fn random_frames_never_give_non_finite_output(
        frames in prop::collection::vec(
            prop::collection::vec(prop::option::weighted(0.8, (-700.0..1400.0f64, -500.0..1000.0f64)), 9),
            1..6),
        dt in 0.0..0.5f64,
    ) {
        let (cam, pts) = (camera(), scene(9));
        let mut s = session(&cam, &general_motion(), &pts, &MethodParams::default()).unwrap();
        for f in frames {
            let f: Vec<Option<[f64; 2]>> = f.into_iter().map(|p| p.map(|(u, v)| [u, v])).collect();
            if let Ok(out) = s.frame(&f, dt) {
                prop_assert!(out.twist.is_finite());
                prop_assert!(out.error_norm.is_none_or(f64::is_finite));
                let l = TwistLimits::default();
                prop_assert!(out.twist.v.norm() <= l.linear * (1.0 + 1e-12));
                prop_assert!(out.twist.w.norm() <= l.angular * (1.0 + 1e-12));
            }
        }
    }
}

#[test]
fn fragile_frames_are_warned() {
    let (cam, pts) = (camera(), scene(9));
    let mut s = session(&cam, &general_motion(), &pts, &MethodParams::default()).unwrap();
    let mut frame: Vec<Option<[f64; 2]>> = pixels(&cam, &general_motion(), &pts)
        .into_iter()
        .map(Some)
        .collect();
    s.frame(&frame, 0.033).unwrap();
    assert_eq!(s.frame_warning(), None);
    frame[0] = None;
    frame[5] = None;
    assert_eq!(s.frame(&frame, 0.033).unwrap().status, LiveStatus::Running);
    assert_eq!(
        s.frame_warning().as_deref(),
        Some("only 7 of 9 points tracked")
    );
}
