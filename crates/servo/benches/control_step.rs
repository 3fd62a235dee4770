//! Criterion benchmarks of the trifocal control step (estimation of eq. 3, sign, eq. 18 and 25,
//! Algorithm 2 errors, eq. 34–36) from 9 measured points, on the frames of a real run of the
//! general-motion case (so the warm start sees realistic frame-to-frame changes), on Table 1's
//! 3-D grid and on the same grid moved onto a tilted plane (the planar route of Algorithm 1).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use geometry::{ConstrainedTensorEstimator, Pose, TensorEstimator, Vec3};
use servo::testing::{
    degrees, general_motion_start, project, table1_camera, table1_planar_scene, table1_scene,
};
use servo::{AdaptiveTrifocalLaw, Controller, Measurement, TensorEstimation, TrifocalParams};
use std::hint::black_box;

/// The law after setup, the law after the first `n` frames of its run (for a planar target,
/// the third view has decided by then), and their measured points.
fn general_motion(
    pts: &[Vec3],
    n: usize,
) -> (
    AdaptiveTrifocalLaw,
    AdaptiveTrifocalLaw,
    Vec<Vec<Option<Vec3>>>,
) {
    let cam = table1_camera();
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
    (law, runner, frames)
}

/// Algorithm 1 and the law's set-up from the initial and desired images of `r`.
fn bench_setup(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    r: &servo::ReferenceView,
) {
    let cam = table1_camera();
    g.bench_function("setup_algorithm1", |b| {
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
}

fn bench(c: &mut Criterion) {
    let (law, _, frames) = general_motion(&table1_scene(), 200);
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
    g.bench_function("tensor_estimate_9pts_constrained", |b| {
        let r = law.reference();
        let mut est =
            ConstrainedTensorEstimator::new(&r.reference, &r.desired, &r.desired_from_reference)
                .unwrap();
        let mut k = 0;
        b.iter(|| {
            let m = &frames[k % frames.len()];
            k += 1;
            black_box(est.estimate(black_box(m)).unwrap())
        })
    });
    g.bench_function("tensor_estimate_9pts_eq3_warm", |b| {
        let r = law.reference();
        let mut est = TensorEstimator::new(&r.reference, &r.desired).unwrap();
        let mut k = 0;
        b.iter(|| {
            let m = &frames[k % frames.len()];
            k += 1;
            black_box(est.estimate(black_box(m)).unwrap())
        })
    });
    bench_setup(&mut g, law.reference());
    g.finish();

    // A planar target (the grid on a plane tilted 30° about x), planar route of Algorithm 1:
    // the steady state once the third view has decided (default and homography-synthesised
    // estimators), ten steps while it has not (two more pose fits each), and the setup.
    let (start, resolved, frames) =
        general_motion(&table1_planar_scene(degrees([30.0, 0.0, 0.0])), 200);
    assert!(resolved.reference().alternative.is_none());
    let mut g = c.benchmark_group("trifocal_planar");
    let linear = TrifocalParams {
        estimator: TensorEstimation::Linear,
        ..TrifocalParams::default()
    };
    for (name, params) in [
        ("control_step_9pts", TrifocalParams::default()),
        ("control_step_9pts_homography", linear),
    ] {
        g.bench_function(name, |b| {
            let mut law =
                AdaptiveTrifocalLaw::with_reference(resolved.reference().clone(), &params).unwrap();
            let mut k = 0;
            b.iter(|| {
                let m = &frames[k % frames.len()];
                k += 1;
                black_box(law.step(&Measurement::points(black_box(m)), 0.033).unwrap())
            })
        });
    }
    // The third view decides after 11 frames: ten steps from the set-up, the law set back each
    // time (in the setup of the batch).
    g.bench_function("ten_steps_9pts_third_view", |b| {
        let fresh = AdaptiveTrifocalLaw::with_reference(
            start.reference().clone(),
            &TrifocalParams::default(),
        )
        .unwrap();
        b.iter_batched_ref(
            || fresh.clone(),
            |law| {
                for m in &frames[..10] {
                    black_box(law.step(&Measurement::points(black_box(m)), 0.033).unwrap());
                }
            },
            BatchSize::SmallInput,
        )
    });
    bench_setup(&mut g, start.reference());
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
