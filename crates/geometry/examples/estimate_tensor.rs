//! Estimating the trifocal tensor T(t) among F*, Fc and Fd from the three images of a scene, as
//! the servo loop does each step: `cargo run -p trifocal-geometry --example estimate_tensor`.
//!
//! The images carry 0.5 px of Gaussian-like noise (a deterministic pseudo-random sequence); the
//! paper's linear estimate of eq. (3) (27 unknowns), the same through the servo loop's
//! estimator (normal equations, warm start), and the pose-constrained estimate (the default of
//! the trifocal law) are compared with eq. (1) of the true poses.

use geometry::{
    ConstrainedTensorEstimator, Pose, RobustParams, RobustTensorEstimator, TensorEstimator,
    TrifocalTensor, Vec3, WeightedTensorEstimator,
};

fn main() {
    // Twelve non-coplanar points about a metre in front of F*, and the poses of Fc and Fd.
    let points: Vec<Vec3> = (0..12)
        .map(|k| {
            Vec3::new(
                0.1 * (k % 4) as f64 - 0.15,
                0.12 * (k / 4) as f64 - 0.12,
                0.9 + 0.1 * ((k * 7) % 5) as f64 / 4.0,
            )
        })
        .collect();
    let c_from_star = Pose::from_thetau(Vec3::new(0.2, 0.1, -0.1), Vec3::new(-0.1, 0.1, 0.1));
    let d_from_star = Pose::from_thetau(Vec3::new(-0.3, 0.2, 0.1), Vec3::new(0.1, 0.2, 0.0));
    let truth = TrifocalTensor::from_poses(&c_from_star, &d_from_star);

    // Normalized images (eq. 2) with 0.5 px of noise at f = 700 px.
    let mut state = 0x5eed_u64;
    let mut noise = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * 0.5 / 700.0
    };
    let mut image = |p: &Pose| -> Vec<Vec3> {
        points
            .iter()
            .map(|x| {
                let c = p.transform(x);
                Vec3::new(c.x / c.z + noise(), c.y / c.z + noise(), 1.0)
            })
            .collect()
    };
    let (star, current, desired) = (
        image(&Pose::identity()),
        image(&c_from_star),
        image(&d_from_star),
    );
    let measured: Vec<Option<Vec3>> = current.iter().copied().map(Some).collect();

    let svd = TrifocalTensor::estimate(&star, &current, &desired).expect("eq. (3) by SVD");
    let mut normal = TensorEstimator::new(&star, &desired).expect("fixed views");
    let linear = normal
        .estimate(&measured)
        .expect("eq. (3), normal equations");
    let mut constrained =
        ConstrainedTensorEstimator::new(&star, &desired, &d_from_star).expect("fixed views");
    let pose = constrained.estimate(&measured).expect("pose-constrained");
    let mut robust = RobustTensorEstimator::with_estimator(
        constrained.clone(),
        &star,
        &desired,
        RobustParams::default(),
    )
    .expect("robust");
    let mut swapped = measured.clone();
    swapped.swap(2, 9);
    let robust_estimate = robust.estimate_robust(&swapped).expect("robust estimate");

    println!("distance to eq. (1) of the true poses (unit norm, up to sign):");
    for (name, t) in [
        ("eq. (3), SVD of the design matrix", svd),
        ("eq. (3), the servo loop's normal equations", linear),
        ("pose-constrained (the default)", pose),
        (
            "pose-constrained, robust, two points swapped",
            robust_estimate,
        ),
    ] {
        println!("  {name:48} {:.2e}", t.distance_up_to_scale(&truth));
    }
    println!(
        "  the robust estimate took points 2 and 9 as mismatched: weights {:.3} and {:.3}",
        robust.weights()[2],
        robust.weights()[9]
    );
}
