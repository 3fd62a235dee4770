//! Criterion benchmarks of the trifocal control step (estimation of eq. 3, sign, eq. 18 and 25,
//! Algorithm 2 errors, eq. 34–36) from 9 measured points, on the frames of a real run of the
//! general-motion case (so the warm start sees realistic frame-to-frame changes).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use geometry::{Camera, ConstrainedTensorEstimator, Pose, TensorEstimator, Vec3};
use servo::{AdaptiveTrifocalLaw, Controller, Measurement, TensorEstimation, TrifocalParams};
use std::hint::black_box;

fn scene() -> Vec<Vec3> {
    let z = [0.9, 1.05, 0.75, 1.05, 0.75, 0.9, 0.75, 0.9, 1.05];
    (0..9)
        .map(|k| {
            Vec3::new(
                -0.15 + 0.15 * (k % 3) as f64,
                -0.15 + 0.15 * (k / 3) as f64,
                z[k],
            )
        })
        .collect()
}

fn project(p: &Pose, x: &Vec3) -> Vec3 {
    let c = p.inverse().transform(x);
    c / c.z
}

/// Table 1's grid on one plane through (0, 0, 0.9 m), tilted 30° about x.
fn planar_scene() -> Vec<Vec3> {
    let r = nalgebra::Rotation3::new(Vec3::new(30f64.to_radians(), 0.0, 0.0));
    scene()
        .iter()
        .map(|p| Vec3::new(0.0, 0.0, 0.9) + r * Vec3::new(p.x, p.y, 0.0))
        .collect()
}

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
    let cam = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
    let tu = Vec3::new(-31.0f64, -24.0, -27.0) * std::f64::consts::PI / 180.0;
    let mut pose = Pose::from_thetau(Vec3::new(0.259995, -0.75126, 0.252607), tu);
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
    let cam = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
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
    let (law, _, frames) = general_motion(&scene(), 200);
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

    // A planar target (the grid on a tilted plane), planar route of Algorithm 1: the steady
    // state once the third view has decided (default and homography-synthesised estimators),
    // the step while it has not (two more pose fits), and the setup.
    let (start, resolved, frames) = general_motion(&planar_scene(), 200);
    assert!(resolved.reference().alternative.is_none());
    let mut g = c.benchmark_group("trifocal_planar");
    let linear = TrifocalParams {
        estimator: TensorEstimation::Linear,
        ..TrifocalParams::default()
    };
    for (name, reference, params) in [
        (
            "control_step_9pts",
            resolved.reference(),
            TrifocalParams::default(),
        ),
        ("control_step_9pts_homography", resolved.reference(), linear),
    ] {
        g.bench_function(name, |b| {
            let mut law = AdaptiveTrifocalLaw::with_reference(reference.clone(), &params).unwrap();
            let mut k = 0;
            b.iter(|| {
                let m = &frames[k % frames.len()];
                k += 1;
                black_box(law.step(&Measurement::points(black_box(m)), 0.033).unwrap())
            })
        });
    }
    // The third view decides after 11 frames: the law is set back every 10 (in the setup).
    g.bench_function("control_step_9pts_third_view", |b| {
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
