//! The loop closed through rendered images and the blob tracker: the Table 1 cases and random
//! cases converge, identities never swap, the centroids sit on the true projections, and the
//! loop degrades gracefully (reports, never panics) with noise, blur and occlusions.

use crate::{blob_session, RunOptions, Scenario, Session, Simulator};
use geometry::testing::{look_at, Gen};
use geometry::{Pose, Vec3};
use results::{RunResult, Summary};
use servo::Method;

fn run_images(scenario: &Scenario) -> RunResult {
    let opts = RunOptions::from_scenario(scenario);
    let (session, mut source) = blob_session(scenario, opts).expect("trackers start");
    let mut controller = session
        .build_controller(Method::Trifocal)
        .expect("controller");
    session.run_with(controller.as_mut(), &mut source)
}

/// The run ended within `t_m` metres and `r_deg` degrees of the goal (`what` names it).
pub(super) fn assert_near_goal(s: &Summary, what: &str, t_m: f64, r_deg: f64) {
    let (t, r) = (s.final_translation_error_m, s.final_rotation_error_deg);
    assert!(t < t_m, "{what}: {t} m ({s:?})");
    assert!(r < r_deg, "{what}: {r} deg ({s:?})");
}

fn assert_converged_cleanly(name: &str, r: &RunResult) {
    let s = &r.summary;
    let t = s.tracker.as_ref().expect("tracker statistics");
    assert!(s.converged, "{name}: {:?}", s.failure);
    assert_near_goal(s, name, 1e-3, 0.1);
    assert_eq!(t.identity_swaps, 0, "{name}");
    // general-motion brings a dot within a few pixels of the bottom edge: it is reported
    // missing while its disk touches the border, never elsewhere
    assert_eq!(t.missing_inside, 0, "{name}");
    assert_eq!(t.frames, s.iterations + 1, "{name}");
    // 7 mm disks parallel to the desired image plane: the ellipse centre is within 0.05 px of
    // the projected disk centre all along the run (and exactly on it at the desired pose)
    assert!(
        t.reference_error_px < 0.05,
        "{name}: reference {}",
        t.reference_error_px
    );
    assert!(
        t.max_error_px.unwrap() < 0.05,
        "{name}: max {:?}",
        t.max_error_px
    );
}

#[test]
fn table1_cases_converge_through_images() {
    for name in Scenario::builtin_names() {
        let s = Scenario::builtin(name).unwrap();
        let r = run_images(&s);
        assert_converged_cleanly(name, &r);
        println!(
            "{name}: {} iterations, {:.2e} m, {:.2e} deg, tracking error mean {:.4} max {:.4} px",
            r.summary.iterations,
            r.summary.final_translation_error_m,
            r.summary.final_rotation_error_deg,
            r.summary.tracker.as_ref().unwrap().mean_error_px.unwrap(),
            r.summary.tracker.as_ref().unwrap().max_error_px.unwrap()
        );
    }
}

/// The pixels of the points from `desired_from_camera` if all are inside the image with
/// `margin` and at least `spacing` apart.
fn well_spread(s: &Scenario, desired_from_camera: &Pose, margin: f64, spacing: f64) -> bool {
    let sim = Simulator::from_scenario(s);
    let mut views = Vec::new();
    sim.project_from(desired_from_camera, &mut views);
    let (w, h) = (s.camera.width as f64, s.camera.height as f64);
    views.iter().all(|v| {
        v.in_front
            && v.pixel.x > margin
            && v.pixel.y > margin
            && v.pixel.x < w - margin
            && v.pixel.y < h - margin
    }) && views.iter().enumerate().all(|(i, a)| {
        views[..i]
            .iter()
            .all(|b| (a.pixel - b.pixel).norm() > spacing)
    })
}

/// Random cases like the core's (initial poses up to 0.4 m and ~60°, 8–12 non-coplanar points),
/// fewer of them: each renders and tracks every image of the run.
#[test]
fn random_cases_converge_through_images() {
    let mut g = Gen(6);
    let base = Scenario::builtin("general-motion").unwrap();
    let mut done = 0;
    let mut tries = 0;
    while done < 4 {
        tries += 1;
        assert!(tries < 10_000, "no random case found");
        let mut s = base.clone();
        let n = 8 + (g.next_f64() * 5.0) as usize;
        s.points = g.target_points(n);
        s.servo.max_iterations = 3000;
        if !well_spread(&s, &Pose::identity(), 20.0, 25.0) {
            continue;
        }
        let Some(centre) = g.start_centre() else {
            continue;
        };
        let target = g.look_target();
        s.desired_from_initial = look_at(centre, target, g.uniform(-0.9, 0.9), Vec3::zeros());
        let angle = s.desired_from_initial.thetau().norm().to_degrees();
        if angle > 62.0 || !well_spread(&s, &s.desired_from_initial, 40.0, 25.0) {
            continue;
        }
        // The constrained estimate of T(t) (12 unknowns, [trifocal] estimator = "constrained"):
        // with the paper's 27-unknown eq. 3, the tracker's ~0.002 px deviations (8-bit grey
        // levels) in the initial image leave one of these cases 2.4 mm / 0.14° off; constrained
        // to the known F*–Fd geometry, every case ends within 0.25 mm / 0.05°.
        s.methods.trifocal.estimator = servo::TensorEstimation::Constrained;
        let r = run_images(&s);
        if r.summary.left_image {
            // the law does not control the image path (the core's random cases allow a few)
            eprintln!("random case {done}: {:?}", r.summary.failure);
            continue;
        }
        let t = r.summary.tracker.as_ref().unwrap();
        // The 1 mm / 0.1° bar of the issue. The runs stop at max_iterations rather than at the
        // stopping threshold: the tracker's deviations put ‖e‖'s floor above 2e-5.
        println!(
            "random case {done}: {} points, converged {}, {} iterations, {:.2e} m, {:.2e} deg, mean tracking error {:.4} px, {} missing",
            n,
            r.summary.converged,
            r.summary.iterations,
            r.summary.final_translation_error_m,
            r.summary.final_rotation_error_deg,
            t.mean_error_px.unwrap(),
            t.missing_measurements
        );
        assert!(
            r.summary
                .failure
                .as_deref()
                .is_none_or(|f| f.starts_with("not converged")),
            "case {done}: {:?}",
            r.summary.failure
        );
        assert_near_goal(&r.summary, &format!("case {done}"), 1e-3, 0.1);
        assert!(
            t.max_error_px.unwrap() < 0.05,
            "case {done}: {:?}",
            t.max_error_px
        );
        assert_eq!(t.identity_swaps, 0, "case {done}");
        assert_eq!(t.missing_inside, 0, "case {done}");
        done += 1;
    }
}

#[test]
fn noise_and_blur_still_converge() {
    let mut s = Scenario::builtin("general-motion").unwrap();
    s.render.noise_sigma = 3.0;
    s.render.blur_sigma_px = 0.8;
    s.render.gain = 0.8;
    s.render.offset = 20.0;
    s.tracker.border_px = 3;
    let r = run_images(&s);
    let t = r.summary.tracker.as_ref().unwrap();
    assert_eq!(t.identity_swaps, 0);
    assert_eq!(t.missing_inside, 0);
    assert!(t.mean_error_px.unwrap() < 0.2, "{t:?}");
    // noisy measurements: the controller still gets close (its stopping threshold may not be
    // reached, but the run ends without a failure of the tracker)
    assert_near_goal(&r.summary, "final", 5e-3, 0.5);
}

/// The built-in scenario `name` with the disk of `point` hidden in the frames `frames`.
fn occluded(name: &str, point: usize, frames: std::ops::Range<usize>) -> Scenario {
    let mut s = Scenario::builtin(name).unwrap();
    let (from, to) = (frames.start, frames.end);
    s.render.occlusions = vec![vision::Occlusion { point, from, to }];
    s
}

#[test]
fn an_occluded_blob_is_reported_and_recovered() {
    let s = occluded("pure-translation", 2, 20..50);
    let r = run_images(&s);
    let t = r.summary.tracker.as_ref().unwrap();
    assert_eq!(t.lost_points, 1);
    assert_eq!(t.missing_measurements, 30);
    assert_eq!(t.identity_swaps, 0);
    assert_eq!(t.missing_inside, 0);
    // the pose reaches the bar (the law's ‖e‖ may stall just above its stopping threshold
    // after the gap: see random_cases_converge_through_images)
    assert!(
        !r.summary.left_image && r.summary.failed_steps == 0,
        "{:?}",
        r.summary
    );
    assert_near_goal(&r.summary, "final", 1e-3, 0.1);
}

#[test]
fn an_occluded_reference_blob_is_an_error() {
    let s = occluded("general-motion", 4, 0..1);
    let opts = RunOptions::from_scenario(&s);
    let err = blob_session(&s, opts).unwrap_err();
    assert!(err.to_string().contains("desired image"), "{err}");
    assert!(err.to_string().contains("seed 4"), "{err}");
}

/// The corner scene comes from the scenario's boxes, and the corners' 3-D points lie on them.
#[test]
fn corner_points_lie_on_the_scenario_boxes() {
    let mut s = Scenario::builtin("general-motion").unwrap();
    let b = vision::BoxSpec::new([0.0, 0.0, 0.9], [0.3, 0.25, 0.12], 25.0);
    s.render.boxes = vec![b.clone()];
    let (scenario, reference, _) = crate::corner_setup(&s).expect("corners on one box");
    assert!(scenario.points.len() >= 8, "{}", scenario.points.len());
    let r = nalgebra::Rotation3::new(Vec3::new(0.0, b.yaw_deg.to_radians(), 0.0));
    for x in &scenario.points {
        // in the box's frame, on its surface: inside the half-sizes, one coordinate at the limit
        let local = r.inverse() * (x - Vec3::from(b.centre));
        let half = Vec3::from(b.size) * 0.5;
        let inside = (0..3).all(|i| local[i].abs() <= half[i] + 1e-9);
        let on_face = (0..3).any(|i| (local[i].abs() - half[i]).abs() < 1e-9);
        assert!(inside && on_face, "{x:?} is not on the box ({local:?})");
    }
    assert_eq!(reference.initial.len(), scenario.points.len());
}

/// The corner loop honours the [render] sensor: with noise and blur the tracks are noisier
/// than on clean images, yet still within a tenth of a pixel over a short run.
#[test]
fn the_corner_loop_sees_through_the_sensor() {
    let run = |noise: f64, blur: f64| {
        let mut s = Scenario::builtin("general-motion").unwrap();
        s.render.noise_sigma = noise;
        s.render.blur_sigma_px = blur;
        s.servo.max_iterations = 40;
        let (scenario, reference, mut source) = crate::corner_setup(&s).expect("corners");
        let opts = RunOptions::from_scenario(&scenario);
        let session = Session::with_reference(&scenario, opts, reference);
        let mut c = session.build_controller(Method::Trifocal).unwrap();
        let r = session.run_with(c.as_mut(), &mut source);
        r.summary.tracker.unwrap().mean_error_px.unwrap()
    };
    let clean = run(0.0, 0.0);
    let noisy = run(3.0, 0.8);
    println!("mean tracking error: clean {clean:.4} px, noise 3 + blur 0.8: {noisy:.4} px");
    assert!(noisy > clean, "{noisy} vs {clean}");
    assert!(noisy < 0.1, "{noisy}");
}
