//! Identities of trifocal-fov's geometric helpers on random data, and its set-up and steps on a
//! small scene.

use super::*;
use crate::testing::{reference_image, table1_camera, table1_scene as scene};
use proptest::prelude::*;
use std::f64::consts::PI;

fn vec3(r: f64) -> impl Strategy<Value = Vec3> {
    prop::array::uniform3(-r..r).prop_map(Vec3::from)
}

fn pose(t: f64, angle: f64) -> impl Strategy<Value = Pose> {
    (vec3(t), vec3(angle)).prop_map(|(t, tu)| Pose::from_thetau(t, tu))
}

fn close(a: &Pose, b: &Pose, tol: f64) -> bool {
    let (dt, dr) = a.distance_to(b);
    dt < tol && dr < tol
}

proptest! {
    /// τ = ct*/d* read off the normalized tensor (eq. 26) is F*'s centre in the current frame
    /// over ‖dt*‖, whatever the poses.
    #[test]
    fn reference_centre_is_ct_star_over_d_star(current in pose(1.0, PI), star in pose(1.0, PI)) {
        prop_assume!(star.translation.norm() > 0.05);
        let f = TensorFeatures::from_poses(&current, &star);
        let d = star.translation.norm();
        let tau = reference_centre(&f, &star.rotation_matrix(), &(star.translation / d));
        prop_assert!((tau - current.translation / d).norm() < 1e-9 * (1.0 + tau.norm()));
    }

    /// The camera's commanded motion against the change of τ gives d* exactly on exact data,
    /// across windows, whatever the twists (with some translation).
    #[test]
    fn distance_from_motion_is_exact_on_exact_data(
        star in pose(1.0, PI),
        start in pose(0.5, 1.0),
        twists in prop::collection::vec((vec3(0.3), vec3(0.5)), 5..80),
        metres in 0.05..5.0f64,
    ) {
        prop_assume!(star.translation.norm() > 0.05);
        // F* in metres at `metres` from Fd; the estimator sees τ = ct*/d*.
        let star = Pose::new(star.rotation, star.translation.normalize() * metres);
        let unit = star.translation / metres;
        let dt = 0.033;
        let mut estimator = DistanceFromMotion::default();
        let mut desired_from_camera = start;
        for (v, w) in &twists {
            let current_from_star = desired_from_camera.inverse().compose(&star);
            let f = TensorFeatures::from_poses(&current_from_star, &star);
            estimator.observe(reference_centre(&f, &star.rotation_matrix(), &unit), dt);
            let twist = Twist::new(*v, *w);
            estimator.applied(twist);
            desired_from_camera = desired_from_camera.compose(&Pose::exp(&twist, dt));
        }
        let d = estimator.distance(1e-6).expect("measured");
        prop_assert!((d - metres).abs() < 1e-7 * metres, "{} vs {}", d, metres);
    }

    /// Every candidate path starts at the initial pose and ends at the desired one; without a
    /// retreat, its pivot moves on a straight line in the camera frame and the rotation angle
    /// changes linearly along the geodesic.
    #[test]
    fn paths_join_the_initial_and_desired_poses(
        initial in pose(0.5, 3.0),
        centre in vec3(0.3),
        long_way in any::<bool>(),
        pivot in 0.0..1.0f64,
        retreat in 0.0..1.0f64,
        sigma in 0.0..1.0f64,
    ) {
        let centre = centre + Vec3::new(0.0, 0.0, 1.0);
        let shape = Shape { long_way, pivot, retreat };
        prop_assert!(close(&pose_at(&initial, &centre, shape, 0.0), &initial, 1e-9));
        prop_assert!(close(&pose_at(&initial, &centre, shape, 1.0), &Pose::identity(), 1e-9));
        let plain = Shape { retreat: 0.0, ..shape };
        let at = |s: f64| pose_at(&initial, &centre, plain, s);
        let q = centre * pivot;
        let in_camera = |p: Pose| p.inverse().transform(&q);
        let expected = in_camera(initial) * (1.0 - sigma) + q * sigma;
        prop_assert!((in_camera(at(sigma)) - expected).norm() < 1e-9);
        let angle = initial.thetau().norm();
        prop_assume!(!long_way && angle < PI - 1e-3);
        let turned = initial.inverse().compose(&at(sigma)).thetau().norm();
        prop_assert!((turned - sigma * angle).abs() < 1e-9, "{} vs {}", turned, sigma * angle);
    }

    /// Algorithm 1's reconstruction is the scene in the scale of dti.
    #[test]
    fn reconstruction_is_the_scene_over_the_baseline(initial in pose(0.5, 0.4)) {
        let points = scene();
        prop_assume!(initial.translation.norm() > 0.02);
        prop_assume!(points.iter().all(|x| initial.inverse().transform(x).z > 0.1));
        let s = initial.translation.norm();
        let unit = Pose::new(initial.rotation, initial.translation / s);
        let rebuilt = reconstruct(&unit, &reference_image(&initial, &points), &reference_image(&Pose::identity(), &points))
            .expect("in front of both views");
        for (x, y) in points.iter().zip(&rebuilt) {
            prop_assert!((x / s - y).norm() < 1e-8 * (x / s).norm(), "{} vs {}", x / s, y);
        }
    }

    /// F* at the requested distance, within 73° of §6's −dti, and Algorithm 2 at least as well
    /// conditioned there as at §6's F*.
    #[test]
    fn placement_conditions_algorithm_2(initial in pose(0.5, 1.0), distance in 0.1..2.0f64) {
        prop_assume!(initial.translation.norm() > 1e-3);
        let star = placement::place(&initial, distance);
        prop_assert!((star.translation.norm() - distance).abs() < 1e-12);
        prop_assert_eq!(star.rotation, initial.rotation);
        let away = -initial.translation.normalize();
        prop_assert!(star.translation.normalize().dot(&away) >= 0.3 - 1e-12);
        let paper = Pose::new(initial.rotation, away * distance);
        prop_assert!(algorithm2_margin(&star) >= algorithm2_margin(&paper) - 1e-12);
    }
}

#[test]
fn axis_aligned_translation_is_placed_where_algorithm_2_works() {
    // §6's F* for a translation along the optical axis and dRi = I: a1 = a2 for every pair
    // (Algorithm 2 fails), which three of the 1000 basin starts hit.
    let initial = Pose::new(Default::default(), Vec3::new(0.0, 0.0, -0.35));
    let paper = Pose::new(Default::default(), Vec3::new(0.0, 0.0, 0.5));
    assert!(algorithm2_margin(&paper) < 1e-3);
    let star = placement::place(&initial, 0.5);
    assert!(algorithm2_margin(&star) >= placement::GOOD_MARGIN);
}

#[test]
fn margin_is_the_distance_to_the_nearest_border() {
    let cam = table1_camera();
    let at = |u: f64, v: f64| Vec3::new((u - 320.0) / 700.0, (v - 240.0) / 700.0, 1.0);
    let id = Pose::identity();
    assert!((margin(&cam, &[at(320.0, 240.0)], &id) - 240.0).abs() < 1e-9);
    assert!((margin(&cam, &[at(320.0, 240.0), at(630.0, 100.0)], &id) - 10.0).abs() < 1e-9);
    assert!((margin(&cam, &[at(-5.0, 240.0)], &id) + 5.0).abs() < 1e-9);
    assert_eq!(margin(&cam, &[-at(320.0, 240.0)], &id), f64::NEG_INFINITY);
}

/// A start from which `trifocal` loses a point (iteration 55; sample 112 of `study basin
/// --samples 1000 --seed 3`): 57° and 38 cm from the goal.
fn corner_start() -> Pose {
    let deg = Vec3::new(-8.104, 10.871, -55.389) * (PI / 180.0);
    Pose::from_thetau(Vec3::new(-0.3228, -0.1837, -0.0731), deg)
}

#[test]
fn the_plan_keeps_the_predicted_points_in_the_image() {
    let cam = table1_camera();
    let points = scene();
    let initial = corner_start();
    assert!(
        margin(&cam, &points, &initial) > 0.0,
        "the start sees the scene"
    );
    let unit_length = |poses: &[Pose]| poses.len() as f64;
    let plan = plan::plan(&cam, &points, &initial, 20.0, &unit_length);
    assert!(close(&plan.poses[0], &initial, 1e-12));
    assert!(close(plan.poses.last().unwrap(), &Pose::identity(), 1e-12));
    for p in &plan.poses {
        assert!(margin(&cam, &points, p) >= plan.min_margin - 1e-9);
    }
    assert!(plan.min_margin > 0.0, "{plan:?}");
}

#[test]
fn parameters_are_checked_by_name() {
    let bad = |f: fn(&mut TrifocalFovParams)| {
        let mut p = TrifocalFovParams::default();
        f(&mut p);
        match p.validate() {
            Err(SetupError::Parameter { name, .. }) => name,
            other => panic!("{other:?}"),
        }
    };
    assert_eq!(bad(|p| p.margin_px = -1.0), "margin_px");
    assert_eq!(bad(|p| p.lookahead = 0.0), "lookahead");
    assert_eq!(bad(|p| p.tracking_gain = f64::NAN), "tracking_gain");
    assert_eq!(bad(|p| p.reference_distance = 0.0), "reference_distance");
    assert_eq!(bad(|p| p.translation_rate = -0.5), "translation_rate");
    assert_eq!(bad(|p| p.distance_tolerance = 0.0), "distance_tolerance");
    assert!(TrifocalFovParams::default().validate().is_ok());
}

/// Closed loop on exact images: the goal only moves forward, reaches the desired image, the
/// camera converges, no point leaves the image, and d* is measured exactly.
#[test]
fn follows_the_plan_to_the_goal() {
    let cam = table1_camera();
    let points = scene();
    let mut pose = corner_start();
    let desired = reference_image(&Pose::identity(), &points);
    let mut law = TrifocalFovLaw::new(
        &cam,
        &reference_image(&pose, &points),
        &desired,
        &TrifocalParams::default(),
        &TrifocalFovParams::default(),
    )
    .unwrap();
    let plan = law.plan().expect("planned").clone();
    assert_eq!(plan.shortfall_px, 0.0, "{plan:?}");
    let mut last_goal = 0;
    let mut converged = false;
    for _ in 0..1500 {
        assert!(margin(&cam, &points, &pose) > 0.0, "a point left the image");
        let m: Vec<Option<Vec3>> = reference_image(&pose, &points)
            .into_iter()
            .map(Some)
            .collect();
        let step = law.step(&Measurement::points(&m), 0.033).unwrap();
        let (goal, _) = law.goal_progress().unwrap();
        assert!(goal >= last_goal);
        last_goal = goal;
        if step.status == Status::Converged {
            converged = true;
            break;
        }
        pose = pose.compose(&Pose::exp(&step.twist, 0.033));
    }
    assert!(converged && !law.following());
    assert!(
        pose.translation.norm() < 1e-4 && pose.thetau().norm() < 1e-4,
        "{pose:?}"
    );
    // d* = ‖dt*‖ in metres: the scaled F* times the true baseline.
    let star = law.law().reference().desired_from_reference;
    let truth = star.translation.norm() * corner_start().translation.norm();
    let measured = law.measured_distance().expect("measured");
    assert!(
        (measured - truth).abs() < 1e-6 * truth,
        "{measured} vs {truth}"
    );
    assert_eq!(law.distance_estimate(), Some(measured));
}
