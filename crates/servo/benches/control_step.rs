//! Criterion benchmarks of the trifocal control step (estimation of eq. 3, sign, eq. 18 and 25,
//! Algorithm 2 errors, eq. 34–36) from 9 measured points, on the frames of a real run of the
//! general-motion case (so the warm start sees realistic frame-to-frame changes), on Table 1's
//! 3-D grid and on the same grid moved onto a tilted plane (the planar route of Algorithm 1).

use criterion::{criterion_group, criterion_main, BatchSize, Bencher, Criterion};
use geometry::{ConstrainedTensorEstimator, Pose, TensorEstimator, Vec3, WeightedTensorEstimator};
use servo::testing::{
    degrees, general_motion_start, project, table1_camera, table1_planar_scene, table1_scene,
};
use servo::{
    AdaptiveTrifocalLaw, Controller, Measurement, ReferenceView, TensorEstimation, TrifocalFovLaw,
    TrifocalFovParams, TrifocalParams,
};
use std::hint::black_box;

/// `law` after the first `n` frames of its run from general-motion's start on `pts`, and the
/// measured points of those frames.
fn frames_of<L: Controller>(mut law: L, pts: &[Vec3], n: usize) -> (L, Vec<Vec<Option<Vec3>>>) {
    let mut pose = general_motion_start();
    let mut frames = Vec::with_capacity(n);
    for _ in 0..n {
        let m: Vec<Option<Vec3>> = pts.iter().map(|x| Some(project(&pose, x))).collect();
        let step = law.step(&Measurement::points(&m), 0.033).unwrap();
        pose = pose.compose(&Pose::exp(&step.twist, 0.033));
        frames.push(m);
    }
    (law, frames)
}

/// The law after setup on `pts`, the law after the first `n` frames of its run (for a planar
/// target, the third view has decided by then), and their measured points.
fn general_motion(
    pts: &[Vec3],
    n: usize,
) -> (
    AdaptiveTrifocalLaw,
    AdaptiveTrifocalLaw,
    Vec<Vec<Option<Vec3>>>,
) {
    let cam = table1_camera();
    let mi: Vec<Vec3> = pts
        .iter()
        .map(|x| project(&general_motion_start(), x))
        .collect();
    let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
    let law = AdaptiveTrifocalLaw::new(&cam, &mi, &md, &TrifocalParams::default()).unwrap();
    let (runner, frames) = frames_of(law.clone(), pts, n);
    (law, runner, frames)
}

/// Algorithm 1 (+ Td) and the law's set-up from the initial and desired images of `r`.
fn bench_setup(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    r: &servo::ReferenceView,
) {
    let cam = table1_camera();
    g.bench_function("setup_algorithm1", |b| {
        let params = TrifocalParams::default();
        b.iter_batched(
            || (r.initial.clone(), r.desired.clone()),
            |(mi, md)| black_box(AdaptiveTrifocalLaw::new(&cam, &mi, &md, &params)),
            BatchSize::SmallInput,
        )
    });
}

/// trifocal-fov after setup on the same start, and the measured points of its own first `n`
/// frames.
fn general_motion_fov(
    law: &AdaptiveTrifocalLaw,
    n: usize,
) -> (TrifocalFovLaw, Vec<Vec<Option<Vec3>>>) {
    let r = law.reference();
    let fov = TrifocalFovLaw::new(
        &table1_camera(),
        &r.initial,
        &r.desired,
        &TrifocalParams::default(),
        &TrifocalFovParams::default(),
    )
    .unwrap();
    frames_of(fov, &table1_scene(), n)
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

/// One control step per frame of a law set up from `reference` with `params`, through the
/// frames in turn.
fn steps(
    b: &mut Bencher,
    reference: &ReferenceView,
    params: &TrifocalParams,
    frames: &[Vec<Option<Vec3>>],
) {
    let mut law = AdaptiveTrifocalLaw::with_reference(reference.clone(), params).unwrap();
    let mut k = 0;
    b.iter(|| {
        let m = &frames[k % frames.len()];
        k += 1;
        black_box(law.step(&Measurement::points(black_box(m)), 0.033).unwrap())
    })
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
        g.bench_function(name, |b| steps(b, law.reference(), &params, &frames));
    }
    // trifocal-fov on its own run's frames (restarted from its set-up state every 200 frames,
    // so that its goal and distance estimate follow the frames).
    let (fov, fov_frames) = general_motion_fov(&law, 200);
    g.bench_function("fov_control_step_9pts", |b| {
        let mut law = fov.clone();
        let mut k = 0;
        b.iter(|| {
            if k % fov_frames.len() == 0 {
                law = fov.clone();
            }
            let m = &fov_frames[k % fov_frames.len()];
            k += 1;
            black_box(law.step(&Measurement::points(black_box(m)), 0.033).unwrap())
        })
    });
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
    // Set-up from the initial and desired images: Algorithm 1 (+ Td), and trifocal-fov's
    // (Algorithm 1 twice, the reconstruction, the plan and its goals).
    bench_setup(&mut g, r);
    let cam = table1_camera();
    g.bench_function("fov_setup_plan", |b| {
        let (trifocal, fov) = (TrifocalParams::default(), TrifocalFovParams::default());
        b.iter_batched(
            || (r.initial.clone(), r.desired.clone()),
            |(mi, md)| black_box(TrifocalFovLaw::new(&cam, &mi, &md, &trifocal, &fov)),
            BatchSize::SmallInput,
        )
    });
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
        g.bench_function(name, |b| steps(b, resolved.reference(), &params, &frames));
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
