//! Criterion benchmarks of the trifocal control step (estimation of eq. 3, sign, eq. 18 and 25,
//! Algorithm 2 errors, eq. 34–36) from 9 measured points, on the frames of a real run of the
//! general-motion case (so the warm start sees realistic frame-to-frame changes).

use criterion::{criterion_group, criterion_main, BatchSize, Bencher, Criterion};
use geometry::{ConstrainedTensorEstimator, Pose, TensorEstimator, Vec3, WeightedTensorEstimator};
use servo::testing::{general_motion_start, project, table1_camera, table1_scene};
use servo::{AdaptiveTrifocalLaw, Controller, Measurement, TensorEstimation, TrifocalParams};
use std::hint::black_box;

/// The law after setup, and the measured points of the first `n` frames of its run.
fn general_motion(n: usize) -> (AdaptiveTrifocalLaw, Vec<Vec<Option<Vec3>>>) {
    let cam = table1_camera();
    let pts = table1_scene();
    let mut pose = general_motion_start();
    let mi: Vec<Vec3> = pts.iter().map(|x| project(&pose, x)).collect();
    let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
    let law = AdaptiveTrifocalLaw::new(&cam, &mi, &md, &TrifocalParams::default()).unwrap();
    let mut runner = law.clone();
    let mut frames = Vec::with_capacity(n);
    for _ in 0..n {
        let m: Vec<Option<Vec3>> = pts.iter().map(|x| Some(project(&pose, x))).collect();
        let step = runner.step(&Measurement::points(&m), 0.033).unwrap();
        pose = pose.compose(&Pose::exp(&step.twist, 0.033));
        frames.push(m);
    }
    (law, frames)
}

/// One estimate of T(t) per frame, through the frames in turn (the warm start sees consecutive
/// frames).
fn estimates(b: &mut Bencher, mut est: impl WeightedTensorEstimator, frames: &[Vec<Option<Vec3>>]) {
    let mut k = 0;
    b.iter(|| {
        let m = &frames[k % frames.len()];
        k += 1;
        black_box(est.estimate(black_box(m)).unwrap())
    })
}

fn bench(c: &mut Criterion) {
    let (law, frames) = general_motion(200);
    let mut g = c.benchmark_group("trifocal");
    // Steady state: the controller steps through consecutive frames (warm start). The default
    // estimate of T(t) (constrained: Gauss-Newton pose on the points of F*), then the paper's
    // 27-unknown eq. (3) (warm inverse iteration, and from scratch every step), then the robust
    // M-estimator around each.
    let eq3 = TrifocalParams {
        estimator: TensorEstimation::Linear,
        ..TrifocalParams::default()
    };
    let variants = [
        ("control_step_9pts", TrifocalParams::default()),
        (
            "control_step_9pts_robust",
            TrifocalParams {
                robust: true,
                ..TrifocalParams::default()
            },
        ),
        ("control_step_9pts_eq3", eq3.clone()),
        (
            "control_step_9pts_eq3_cold",
            TrifocalParams {
                warm_start: false,
                ..eq3.clone()
            },
        ),
        (
            "control_step_9pts_eq3_robust",
            TrifocalParams {
                robust: true,
                ..eq3.clone()
            },
        ),
    ];
    for (name, params) in variants {
        g.bench_function(name, |b| {
            let mut law =
                AdaptiveTrifocalLaw::with_reference(law.reference().clone(), &params).unwrap();
            let mut k = 0;
            b.iter(|| {
                let m = &frames[k % frames.len()];
                k += 1;
                black_box(law.step(&Measurement::points(black_box(m)), 0.033).unwrap())
            })
        });
    }
    let r = law.reference();
    let constrained =
        ConstrainedTensorEstimator::new(&r.reference, &r.desired, &r.desired_from_reference)
            .unwrap();
    g.bench_function("tensor_estimate_9pts_constrained", |b| {
        estimates(b, constrained.clone(), &frames)
    });
    let eq3 = TensorEstimator::new(&r.reference, &r.desired).unwrap();
    g.bench_function("tensor_estimate_9pts_eq3_warm", |b| {
        estimates(b, eq3.clone(), &frames)
    });
    g.bench_function("setup_algorithm1", |b| {
        let r = law.reference();
        let cam = table1_camera();
        b.iter_batched(
            || (r.initial.clone(), r.desired.clone()),
            |(mi, md)| {
                black_box(
                    AdaptiveTrifocalLaw::new(&cam, &mi, &md, &TrifocalParams::default()).unwrap(),
                )
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
