//! Algorithm 1 and the desired features on random exact data: the generated reference points are
//! the true projections at F*, Td and Qd are eq. (26) of the true poses, and at the desired pose
//! the law sees T = Td, Q = Qd (zero error, zero twist). Pure rotation and planar scenes.

use geometry::{Camera, Pose, Vec3};
use proptest::prelude::*;
use servo::{
    AdaptiveTrifocalLaw, Controller, Measurement, ReferenceView, ReferenceViewParams, SetupError,
    Status, TensorFeatures, TrifocalParams,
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

#[test]
fn a_planar_scene_is_refused_with_a_clear_message() {
    // Nine points on the plane Z = 1 m (the paper's eq. 3 and eq. 12 are degenerate).
    let pts: Vec<Vec3> = (0..9)
        .map(|k| {
            Vec3::new(
                -0.15 + 0.15 * (k % 3) as f64,
                -0.15 + 0.15 * (k / 3) as f64,
                1.0,
            )
        })
        .collect();
    let d_from_i = Pose::from_thetau(Vec3::new(0.1, -0.05, -0.2), Vec3::new(0.1, 0.2, 0.3));
    let mi = image(&d_from_i, &pts);
    let md = image(&Pose::identity(), &pts);
    match AdaptiveTrifocalLaw::new(&cam(), &mi, &md, &TrifocalParams::default()) {
        Err(SetupError::Degenerate { reason: msg }) => assert!(msg.contains("coplanar"), "{msg}"),
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("a planar scene was accepted"),
    }
}
