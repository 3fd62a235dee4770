//! Algorithm 1 and the desired features on random exact data: the generated reference points are
//! the true projections at F*, Td and Qd are eq. (26) of the true poses, and at the desired pose
//! the law sees T = Td, Q = Qd (zero error, zero twist). Pure rotation, and the planar route
//! (homography decomposition, the rule between its two solutions, the third view).

use geometry::{Camera, Pose, Vec3};
use proptest::prelude::*;
use servo::{
    AdaptiveTrifocalLaw, Controller, Measurement, ReferenceView, ReferenceViewParams, Resolution,
    Route, SetupError, Status, TensorFeatures, TrifocalParams,
};

fn cam() -> Camera {
    Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480)
}

/// Points of a non-coplanar cloud about 1 m ahead of the desired camera.
fn cloud(offsets: &[[f64; 3]]) -> Vec<Vec3> {
    offsets
        .iter()
        .map(|o| Vec3::new(0.3 * o[0], 0.3 * o[1], 1.0 + 0.3 * o[2]))
        .collect()
}

fn image(camera_in_desired: &Pose, pts: &[Vec3]) -> Vec<Vec3> {
    let c_from_d = camera_in_desired.inverse();
    pts.iter()
        .map(|x| {
            let c = c_from_d.transform(x);
            c / c.z
        })
        .collect()
}

/// Largest componentwise difference of two tensors written as 27-vectors (eq. 4).
fn max_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// T and Q of normalized features as 27-vectors.
fn flat(f: &TensorFeatures) -> (Vec<f64>, Vec<f64>) {
    (
        f.t.to_vector().iter().copied().collect(),
        f.q.to_vector().iter().copied().collect(),
    )
}

fn offsets() -> impl Strategy<Value = Vec<[f64; 3]>> {
    prop::collection::vec(prop::array::uniform3(-1.0..1.0f64), 9..16)
}

fn initial_pose() -> impl Strategy<Value = Pose> {
    (
        prop::array::uniform3(-0.25..0.25f64),
        prop::array::uniform3(-0.35..0.35f64),
    )
        .prop_filter("a real translation", |(t, _)| Vec3::from(*t).norm() > 0.05)
        .prop_map(|(t, r)| Pose::from_thetau(Vec3::from(t), Vec3::from(r)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Algorithm 1 on exact images: m* are the projections at the true F* (dR* = dRi,
    /// dt* = −½ dti in metres), and Td, Qd equal eq. (26) of the true poses.
    #[test]
    fn algorithm1_recovers_the_true_reference_view(d_from_i in initial_pose(), o in offsets()) {
        let pts = cloud(&o);
        let mi = image(&d_from_i, &pts);
        let md = image(&Pose::identity(), &pts);
        let rv = ReferenceView::generate(&cam(), &mi, &md, &ReferenceViewParams::default()).unwrap();
        prop_assert!(!rv.report.pure_rotation);
        // The true F*, in metres.
        let d_from_star = Pose::new(d_from_i.rotation, -0.5 * d_from_i.translation);
        let truth = image(&d_from_star, &pts);
        for (m, t) in rv.reference.iter().zip(&truth) {
            prop_assert!((m - t).norm() < 1e-7, "reference point {m} vs {t}");
        }
        // dti is recovered up to its (positive) scale.
        let dti = rv.desired_from_initial.translation;
        prop_assert!((dti - d_from_i.translation.normalize()).norm() < 1e-7);
        // Td, Qd (eq. 29) against eq. (26) at Fc = Fd.
        // At Fc = Fd, cM* = dM*.
        let truth_feat = TensorFeatures::from_poses(&d_from_star, &d_from_star);
        let (te, qe) = flat(&truth_feat);
        let (tg, qg) = flat(&rv.desired_features);
        prop_assert!(max_dist(&te, &tg) < 1e-7, "Td differs from eq. 26 by {}", max_dist(&te, &tg));
        prop_assert!(max_dist(&qe, &qg) < 1e-7, "Qd differs from eq. 26 by {}", max_dist(&qe, &qg));
    }

    /// At the desired pose the measured T and Q are Td and Qd: the error and the twist vanish
    /// and the law reports convergence.
    #[test]
    fn at_the_desired_pose_t_is_td_and_q_is_qd(d_from_i in initial_pose(), o in offsets()) {
        let pts = cloud(&o);
        let mi = image(&d_from_i, &pts);
        let md = image(&Pose::identity(), &pts);
        // Algorithm 2 finds no admissible pair for a few clouds (the regression file keeps one:
        // best min(a1, a2, |a1 - a2|) = 1.16e-4), a refusal by design; those draws are
        // rejected (proptest fails the test if rejections pile up), never passed.
        let mut law = match AdaptiveTrifocalLaw::new(&cam(), &mi, &md, &TrifocalParams::default()) {
            Ok(law) => law,
            Err(SetupError::Degenerate { reason }) if reason.starts_with("Algorithm 2") => {
                return Err(TestCaseError::reject(reason));
            }
            Err(e) => return Err(TestCaseError::fail(e.to_string())),
        };
        let current: Vec<Option<Vec3>> = md.iter().copied().map(Some).collect();
        let step = law.step(&Measurement::points(&current), 0.033).unwrap();
        let f = law.last_features().unwrap();
        let d = &law.reference().desired_features;
        let (t, q) = flat(f);
        let (td, qd) = flat(d);
        prop_assert!(max_dist(&t, &td) < 1e-9, "T - Td = {}", max_dist(&t, &td));
        prop_assert!(max_dist(&q, &qd) < 1e-9, "Q - Qd = {}", max_dist(&q, &qd));
        prop_assert!(step.error_norm < 1e-9);
        prop_assert!(step.twist.v.norm() < 1e-9 && step.twist.w.norm() < 1e-9);
        prop_assert_eq!(step.status, Status::Converged);
    }
}

#[test]
fn a_pure_rotation_start_is_detected_and_reported() {
    let pts = cloud(&[
        [-1.0, -1.0, 0.2],
        [0.0, -1.0, -0.5],
        [1.0, -1.0, 0.0],
        [-1.0, 0.0, 0.5],
        [0.0, 0.0, 0.0],
        [1.0, 0.0, -0.4],
        [-1.0, 1.0, 0.0],
        [0.0, 1.0, 0.3],
        [1.0, 1.0, -0.2],
    ]);
    let tu = Vec3::new(0.05, -0.08, 0.6);
    let d_from_i = Pose::from_thetau(Vec3::zeros(), tu);
    let mi = image(&d_from_i, &pts);
    let md = image(&Pose::identity(), &pts);
    let rv = ReferenceView::generate(&cam(), &mi, &md, &ReferenceViewParams::default()).unwrap();
    assert!(rv.report.pure_rotation, "{:?}", rv.report);
    // dRi from the homography is the true rotation.
    let err = (rv.desired_from_initial.rotation.inverse() * d_from_i.rotation).angle();
    assert!(err < 1e-8, "dRi off by {err} rad");
    assert_eq!(rv.desired_from_initial.translation, Vec3::zeros());
    let note = rv.report.notes.join(" ");
    assert!(
        note.contains("pure rotation") && note.contains("assumed"),
        "{note}"
    );
}

/// A plane through (0, 0, 1 m) of Fd with the unit normal `normal`, and 9–15 points on it spread
/// over the desired image.
fn plane_points(normal: &Vec3, spread: &[[f64; 2]]) -> Vec<Vec3> {
    let centre = Vec3::new(0.0, 0.0, 1.0);
    spread
        .iter()
        .map(|s| {
            let ray = Vec3::new(0.35 * s[0], 0.27 * s[1], 1.0);
            ray * (normal.dot(&centre) / normal.dot(&ray))
        })
        .collect()
}

fn plane_normal() -> impl Strategy<Value = Vec3> {
    (prop::array::uniform2(-1.0..1.0f64), 0.0..45f64)
        .prop_filter("an axis", |(a, _)| a[0].hypot(a[1]) > 0.1)
        .prop_map(|(a, tilt)| {
            let axis = Vec3::new(a[0], a[1], 0.0).normalize();
            nalgebra::Rotation3::new(axis * tilt.to_radians()) * Vec3::z()
        })
}

fn spread() -> impl Strategy<Value = Vec<[f64; 2]>> {
    prop::collection::vec(prop::array::uniform2(-1.0..1.0f64), 9..16)
}

/// The initial camera on the printed side of the plane, seeing every point ahead of it.
fn sees_the_front(d_from_i: &Pose, normal: &Vec3, pts: &[Vec3]) -> bool {
    let centre = Vec3::new(0.0, 0.0, 1.0);
    normal.dot(&(centre - d_from_i.translation)) > 0.1
        && pts.iter().all(|x| d_from_i.inverse().transform(x).z > 0.2)
}

/// The planar reference view matches the truth: dRi, the direction of dti, the plane's normal,
/// m* the projections at the true F* (dR* = dRi, dt* = −½ dti) and Td, Qd eq. (26).
fn assert_true_planar_view(
    rv: &ReferenceView,
    d_from_i: &Pose,
    normal: &Vec3,
    pts: &[Vec3],
) -> Result<(), TestCaseError> {
    let dr = geometry::thetau_of(&(rv.desired_from_initial.rotation.inverse() * d_from_i.rotation))
        .norm();
    prop_assert!(dr < 1e-7, "dRi off by {dr} rad");
    prop_assert!(
        (rv.desired_from_initial.translation - d_from_i.translation.normalize()).norm() < 1e-7
    );
    let plane = rv.report.plane.expect("a plane");
    prop_assert!(
        (Vec3::from(plane.normal) - normal).norm() < 1e-7,
        "normal {:?} vs {normal}",
        plane.normal
    );
    // d_d in units of ‖dti‖
    prop_assert!(
        (plane.distance - normal.z / d_from_i.translation.norm()).abs() < 1e-6 * plane.distance
    );
    let d_from_star = Pose::new(d_from_i.rotation, -0.5 * d_from_i.translation);
    for (m, t) in rv.reference.iter().zip(&image(&d_from_star, pts)) {
        prop_assert!((m - t).norm() < 1e-7, "reference point {m} vs {t}");
    }
    let (te, qe) = flat(&TensorFeatures::from_poses(&d_from_star, &d_from_star));
    let (tg, qg) = flat(&rv.desired_features);
    prop_assert!(max_dist(&te, &tg) < 1e-7 && max_dist(&qe, &qg) < 1e-7);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The planar route of Algorithm 1 on random planar scenes: the route is chosen from the
    /// data, and the true solution of the homography's decomposition is the one taken or, when
    /// the two views cannot tell (the rule's third case), the alternative kept for the third view;
    /// with cheirality deciding, it is the one taken.
    #[test]
    fn the_planar_route_recovers_the_plane(d_from_i in initial_pose(), normal in plane_normal(), sp in spread()) {
        let pts = plane_points(&normal, &sp);
        prop_assume!(sees_the_front(&d_from_i, &normal, &pts));
        let (mi, md) = (image(&d_from_i, &pts), image(&Pose::identity(), &pts));
        let rv = ReferenceView::generate(&cam(), &mi, &md, &ReferenceViewParams::default()).unwrap();
        prop_assert_eq!(rv.report.route, Route::Planar, "{:?}", rv.report.notes);
        prop_assert!(rv.report.relief.unwrap() < 1e-6);
        let chosen_is_true = (Vec3::from(rv.report.plane.unwrap().normal) - normal).norm() < 1e-6;
        match rv.report.resolution.unwrap() {
            Resolution::Cheirality => prop_assert!(chosen_is_true),
            Resolution::Unresolved => prop_assert!(rv.alternative.is_some()),
            other => prop_assert!(false, "resolution {:?} without a prior", other),
        }
        if chosen_is_true {
            assert_true_planar_view(&rv, &d_from_i, &normal, &pts)?;
        } else {
            let other = rv.with_alternative(&ReferenceViewParams::default()).unwrap();
            assert_true_planar_view(&other, &d_from_i, &normal, &pts)?;
        }
    }

    /// With the target's normal given as a prior (here 5° off), the rule picks the true
    /// solution whenever it says the prior decided.
    #[test]
    fn a_normal_prior_picks_the_true_solution(d_from_i in initial_pose(), normal in plane_normal(), sp in spread()) {
        let pts = plane_points(&normal, &sp);
        prop_assume!(sees_the_front(&d_from_i, &normal, &pts));
        let (mi, md) = (image(&d_from_i, &pts), image(&Pose::identity(), &pts));
        let off = nalgebra::Rotation3::new(Vec3::new(5f64.to_radians(), 0.0, 0.0)) * normal;
        let params = ReferenceViewParams { plane_normal: Some(off.into()), ..Default::default() };
        let rv = ReferenceView::generate(&cam(), &mi, &md, &params).unwrap();
        let chosen_is_true = (Vec3::from(rv.report.plane.unwrap().normal) - normal).norm() < 1e-6;
        match rv.report.resolution.unwrap() {
            Resolution::Prior | Resolution::Cheirality => prop_assert!(chosen_is_true),
            Resolution::Unresolved => prop_assert!(rv.alternative.is_some()),
            Resolution::ThirdView => prop_assert!(false),
        }
    }

    /// The third view: servoing from the initial image, the law tells the two solutions apart
    /// within a few frames and ends on the true plane; at the desired image T = Td.
    #[test]
    fn the_third_view_finds_the_true_plane(d_from_i in initial_pose(), normal in plane_normal(), sp in spread()) {
        let pts = plane_points(&normal, &sp);
        prop_assume!(sees_the_front(&d_from_i, &normal, &pts));
        let (mi, md) = (image(&d_from_i, &pts), image(&Pose::identity(), &pts));
        let params = TrifocalParams::default();
        // Algorithm 2's refusals are rejected draws, as in the test of the general route above
        // (the regression file's draw is one).
        let mut law = match AdaptiveTrifocalLaw::new(&cam(), &mi, &md, &params) {
            Ok(law) => law,
            Err(SetupError::Degenerate { reason }) if reason.starts_with("Algorithm 2") => {
                return Err(TestCaseError::reject(reason));
            }
            Err(e) => return Err(TestCaseError::fail(e.to_string())),
        };
        let unresolved = law.reference().alternative.is_some();
        // The camera moved by the law's own twists for 40 frames.
        let mut pose = d_from_i;
        for _ in 0..40 {
            let m: Vec<Option<Vec3>> = image(&pose, &pts).into_iter().map(Some).collect();
            let step = law.step(&Measurement::points(&m), 0.033).unwrap();
            pose = pose.compose(&Pose::exp(&step.twist, 0.033));
        }
        let rv = law.reference();
        prop_assert!(rv.alternative.is_none(), "still unresolved after 40 frames");
        if unresolved {
            prop_assert_eq!(rv.report.resolution, Some(Resolution::ThirdView));
        }
        assert_true_planar_view(rv, &d_from_i, &normal, &pts)?;
        // at the desired image: zero error
        let m: Vec<Option<Vec3>> = md.iter().copied().map(Some).collect();
        let step = law.step(&Measurement::points(&m), 0.033).unwrap();
        prop_assert!(step.error_norm < 1e-8, "error at the desired image {}", step.error_norm);
    }
}

#[test]
fn a_near_pure_rotation_of_a_plane_is_a_small_translation() {
    // 2 cm of translation at 1 m: no parallax on a plane, but not a rotation either.
    let normal = Vec3::z();
    let pts = plane_points(
        &normal,
        &[
            [-1.0, -1.0],
            [0.0, -1.0],
            [1.0, -1.0],
            [-1.0, 0.0],
            [0.0, 0.0],
            [1.0, 0.0],
            [-1.0, 1.0],
            [0.0, 1.0],
            [1.0, 1.0],
        ],
    );
    let d_from_i = Pose::from_thetau(Vec3::new(0.02, 0.0, 0.0), Vec3::new(0.0, 0.2, 0.1));
    let (mi, md) = (image(&d_from_i, &pts), image(&Pose::identity(), &pts));
    let rv = ReferenceView::generate(&cam(), &mi, &md, &ReferenceViewParams::default()).unwrap();
    assert_eq!(rv.report.route, Route::Planar, "{:?}", rv.report.notes);
    assert!(!rv.report.pure_rotation);
}

/// `two_view`: the default is the paper's linear eq. (65), the same set-up as `linear` given
/// explicitly and without a note; `refined` on noisy images lowers the Sampson distance, says
/// so with both RMS in pixels, and moves dRi nearer the truth; on exact images both agree.
#[test]
fn the_two_view_refinement_is_an_option_of_the_general_route() {
    use servo::TwoViewEstimator;
    let d_from_i = Pose::from_thetau(Vec3::new(0.12, -0.05, 0.08), Vec3::new(0.1, 0.25, -0.15));
    let o: Vec<[f64; 3]> = (0..14)
        .map(|k| {
            let f = k as f64;
            [
                (0.7 * f).sin(),
                (1.3 * f + 0.4).cos(),
                (2.1 * f + 1.0).sin(),
            ]
        })
        .collect();
    let pts = cloud(&o);
    // ±1.5 px of deterministic noise at 700 px.
    let noise =
        |k: usize| Vec3::new((k * 7 % 5) as f64 - 2.0, (k * 3 % 4) as f64 - 1.5, 0.0) / 700.0;
    let md = image(&Pose::identity(), &pts);
    let exact = image(&d_from_i, &pts);
    let mi: Vec<Vec3> = exact
        .iter()
        .enumerate()
        .map(|(k, m)| m + noise(k))
        .collect();
    let refined = ReferenceViewParams {
        two_view: TwoViewEstimator::Refined,
        route: servo::RouteChoice::General,
        ..Default::default()
    };
    let linear = ReferenceViewParams {
        two_view: TwoViewEstimator::Linear,
        ..refined.clone()
    };
    let general = ReferenceViewParams {
        two_view: TwoViewEstimator::default(),
        ..linear.clone()
    };
    let default = ReferenceView::generate(&cam(), &mi, &md, &general).unwrap();
    let lin = ReferenceView::generate(&cam(), &mi, &md, &linear).unwrap();
    assert_eq!(default.report, lin.report);
    assert_eq!(default.desired_from_initial, lin.desired_from_initial);
    assert!(
        !lin.report.notes.iter().any(|n| n.contains("two_view")),
        "{:?}",
        lin.report.notes
    );
    let rv = ReferenceView::generate(&cam(), &mi, &md, &refined).unwrap();
    let note = rv
        .report
        .notes
        .iter()
        .find(|n| n.starts_with("two_view = \"refined\""))
        .expect("a note");
    let px: Vec<f64> = note
        .split(" px")
        .filter_map(|s| s.rsplit(' ').next()?.parse().ok())
        .collect();
    assert_eq!(px.len(), 2, "{note}");
    assert!(px[1] < px[0] && px[0] > 0.1, "{note}");
    let err = |p: &Pose| geometry::thetau_of(&(p.rotation.inverse() * d_from_i.rotation)).norm();
    assert!(
        err(&rv.desired_from_initial) < err(&lin.desired_from_initial),
        "{note}"
    );
    // Exact images: the refinement stays at the linear (exact) pose.
    let a = ReferenceView::generate(&cam(), &exact, &md, &refined).unwrap();
    let b = ReferenceView::generate(&cam(), &exact, &md, &linear).unwrap();
    let d = a
        .desired_from_initial
        .inverse()
        .compose(&b.desired_from_initial);
    assert!(
        d.thetau().norm() < 1e-9 && d.translation.norm() < 1e-9,
        "{d:?}"
    );
}
