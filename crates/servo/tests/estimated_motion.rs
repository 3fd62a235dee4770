//! The relative pose ᶜM_d the trifocal law's estimate implies (what `replay` reports): on exact
//! images it is the true cRd and the direction of ctd, with either estimator of T(t), from
//! random initial and current poses.

use geometry::thetau_of;
use geometry::{Camera, Pose, Vec3};
use proptest::prelude::*;
use servo::{AdaptiveTrifocalLaw, Controller, Measurement, TensorEstimation, TrifocalParams};

/// Ten non-coplanar points 0.7 to 1.1 m in front of the desired camera.
fn scene() -> Vec<Vec3> {
    (0..10)
        .map(|k| {
            let a = k as f64 * 2.4;
            Vec3::new(
                0.2 * a.cos(),
                0.15 * a.sin(),
                0.7 + 0.04 * ((k * 3) % 11) as f64,
            )
        })
        .collect()
}

fn image(desired_from_camera: &Pose, points: &[Vec3]) -> Vec<Vec3> {
    points
        .iter()
        .map(|x| {
            let c = desired_from_camera.inverse().transform(x);
            c / c.z
        })
        .collect()
}

fn pose(t: [f64; 3], tu_deg: [f64; 3]) -> Pose {
    Pose::from_thetau(
        Vec3::from(t),
        Vec3::from(tu_deg) * std::f64::consts::PI / 180.0,
    )
}

/// (rotation error in degrees, direction error in degrees) of the law's estimate at `current`;
/// None when the law cannot be set up from `initial` (Algorithm 2 finds no admissible errors).
fn estimate_errors(
    estimator: TensorEstimation,
    initial: Pose,
    current: Pose,
) -> Option<(f64, f64)> {
    let cam = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
    let pts = scene();
    let params = TrifocalParams {
        estimator,
        ..Default::default()
    };
    let mut law = AdaptiveTrifocalLaw::new(
        &cam,
        &image(&initial, &pts),
        &image(&Pose::identity(), &pts),
        &params,
    )
    .ok()?;
    assert!(
        law.estimated_current_from_desired().is_none(),
        "no step yet"
    );
    let m: Vec<Option<Vec3>> = image(&current, &pts).into_iter().map(Some).collect();
    law.step(&Measurement::points(&m), 0.033).expect("step");
    let est = law.estimated_current_from_desired().expect("an estimate");
    let truth = current.inverse(); // ᶜM_d
    let rot = thetau_of(&(est.rotation * truth.rotation.inverse()))
        .norm()
        .to_degrees();
    let dir = est
        .translation
        .normalize()
        .dot(&truth.translation.normalize())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees();
    Some((rot, dir))
}

#[test]
fn the_estimate_is_the_true_relative_pose_on_exact_images() {
    let initial = pose([0.26, -0.75, 0.25], [-31.0, -24.0, -27.0]);
    for estimator in [TensorEstimation::Constrained, TensorEstimation::Linear] {
        for current in [
            initial,
            pose([0.1, -0.3, 0.1], [-10.0, -8.0, -9.0]),
            pose([-0.05, 0.02, -0.1], [3.0, 0.0, 5.0]),
        ] {
            let (rot, dir) = estimate_errors(estimator, initial, current).expect("setup");
            assert!(rot < 1e-6 && dir < 1e-5, "{estimator:?}: {rot}° {dir}°");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn the_estimate_follows_random_poses(
        ti in prop::array::uniform3(-0.2..0.2f64), ri in prop::array::uniform3(-15.0..15.0f64),
        tc in prop::array::uniform3(-0.2..0.2f64), rc in prop::array::uniform3(-15.0..15.0f64),
    ) {
        let (initial, current) = (pose(ti, ri), pose(tc, rc));
        // a start too close to the goal has no usable translation direction (Algorithm 1)
        prop_assume!(initial.translation.norm() > 0.05 && current.translation.norm() > 0.02);
        let errors = estimate_errors(TensorEstimation::Constrained, initial, current);
        prop_assume!(errors.is_some());
        let (rot, dir) = errors.unwrap();
        prop_assert!(rot < 1e-6 && dir < 1e-5, "{}° {}°", rot, dir);
    }
}
