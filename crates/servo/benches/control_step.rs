//! Criterion benchmarks of the trifocal control step (estimation of eq. 3, sign, eq. 18 and 25,
//! Algorithm 2 errors, eq. 34–36) from 9 measured points, on the frames of a real run of the
//! general-motion case (so the warm start sees realistic frame-to-frame changes).

use criterion::{criterion_group, criterion_main, BatchSize, Bencher, Criterion};
use geometry::{ConstrainedTensorEstimator, Pose, TensorEstimator, Vec3, WeightedTensorEstimator};
use servo::testing::{general_motion_start, project, table1_camera, table1_scene};
use servo::{
    AdaptiveTrifocalLaw, Controller, Measurement, TensorEstimation, TrifocalFovLaw,
    TrifocalFovParams, TrifocalParams,
};
use std::hint::black_box;

/// The measured points of the first `n` frames of `law`'s run from general-motion's start.
fn frames_of(mut law: impl Controller, n: usize) -> Vec<Vec<Option<Vec3>>> {
    let pts = table1_scene();
    let mut pose = general_motion_start();
    let mut frames = Vec::with_capacity(n);
    for _ in 0..n {
        let m: Vec<Option<Vec3>> = pts.iter().map(|x| Some(project(&pose, x))).collect();
        let step = law.step(&Measurement::points(&m), 0.033).unwrap();
        pose = pose.compose(&Pose::exp(&step.twist, 0.033));
        frames.push(m);
    }
    frames
}

/// The law after setup, and the measured points of the first `n` frames of its run.
fn general_motion(n: usize) -> (AdaptiveTrifocalLaw, Vec<Vec<Option<Vec3>>>) {
    let cam = table1_camera();
    let pts = table1_scene();
    let mi: Vec<Vec3> = pts
        .iter()
        .map(|x| project(&general_motion_start(), x))
        .collect();
    let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
    let law = AdaptiveTrifocalLaw::new(&cam, &mi, &md, &TrifocalParams::default()).unwrap();
    let frames = frames_of(law.clone(), n);
    (law, frames)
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
    let frames = frames_of(fov.clone(), n);
    (fov, frames)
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
    let cam = table1_camera();
    let images = || (r.initial.clone(), r.desired.clone());
    g.bench_function("setup_algorithm1", |b| {
        let params = TrifocalParams::default();
        b.iter_batched(
            images,
            |(mi, md)| black_box(AdaptiveTrifocalLaw::new(&cam, &mi, &md, &params)),
            BatchSize::SmallInput,
        )
    });
    g.bench_function("fov_setup_plan", |b| {
        let (trifocal, fov) = (TrifocalParams::default(), TrifocalFovParams::default());
        b.iter_batched(
            images,
            |(mi, md)| black_box(TrifocalFovLaw::new(&cam, &mi, &md, &trifocal, &fov)),
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
