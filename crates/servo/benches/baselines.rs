//! Criterion benchmarks of one control step of each comparison law from 9 measured points, on
//! the frames of the method's own run of the general-motion case (so warm starts see realistic
//! frame-to-frame changes). Compare with `visp_oracle bench` (BENCH control_law_*), which times
//! vpServo's feature update + computeControlLaw on the same case.

use criterion::{criterion_group, criterion_main, Criterion};
use geometry::{Pose, Vec3};
use servo::testing::{depths, general_motion_start, image, SetUp};
use servo::{Controller, Measurement, Method, MethodParams};
use std::hint::black_box;

/// One frame: the measured points and their true depths.
type Frame = (Vec<Option<Vec3>>, Vec<f64>);

/// The controller after setup, and the first `n` frames of its own closed-loop run.
fn general_motion(method: Method, n: usize) -> (Box<dyn Controller>, Vec<Frame>) {
    let start = general_motion_start();
    let set_up = SetUp::table1(&start);
    let pts = &set_up.points;
    let frame = |pose: &Pose| -> Frame { (image(pose, pts), depths(pose, pts)) };
    let ctx = set_up.context(true);
    let params = MethodParams::default();
    let law = method.build(&ctx, &params).unwrap();
    let mut runner = method.build(&ctx, &params).unwrap();
    let mut pose = start;
    let mut frames = Vec::with_capacity(n);
    for _ in 0..n {
        let f = frame(&pose);
        let step = runner
            .step(
                &Measurement {
                    points: &f.0,
                    depths: Some(&f.1),
                },
                0.033,
            )
            .unwrap();
        pose = pose.compose(&Pose::exp(&step.twist, 0.033));
        frames.push(f);
    }
    (law, frames)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("baselines");
    for method in [
        Method::Ibvs,
        Method::Pbvs,
        Method::TwoHalfD,
        Method::Homography,
        Method::AllTensor,
        Method::TensorPbvs,
    ] {
        // PBVS-type laws lose points after ~20 frames of this case: stay within them.
        let (mut law, frames) = general_motion(method, 15);
        let name = format!("{}_step_9pts", method.name().replace(['-', '.'], "_"));
        g.bench_function(name, |b| {
            let mut k = 0;
            b.iter(|| {
                let f = &frames[k % frames.len()];
                k += 1;
                let m = Measurement {
                    points: black_box(&f.0),
                    depths: Some(&f.1),
                };
                black_box(law.step(&m, 0.033).unwrap())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
