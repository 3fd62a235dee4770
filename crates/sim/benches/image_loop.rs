//! Criterion benchmarks of the loop closed through rendered images (`simulate --images`): 100
//! control iterations of the general-motion case, each one rendering the camera image, tracking
//! the points in it and stepping the trifocal law; divide by 100 for the cost of one frame.
//! The set-up (rendering and tracking the reference images, Algorithm 1) is left out.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use servo::Method;
use sim::{blob_session, corner_setup, RunOptions, Scenario, Session};
use std::hint::black_box;

/// Control iterations per measured run.
const ITERATIONS: usize = 100;

fn bench(c: &mut Criterion) {
    let mut scenario = Scenario::builtin("general-motion").unwrap();
    scenario.servo.max_iterations = ITERATIONS;
    let mut g = c.benchmark_group("image_loop");
    g.sample_size(20);
    g.bench_function("corners: 100 iterations of general-motion", |b| {
        b.iter_batched(
            || corner_setup(&scenario).unwrap(),
            |(corners, reference, mut source)| {
                let opts = RunOptions::from_scenario(&corners);
                let session = Session::with_reference(&corners, opts, reference);
                let mut controller = session.build_controller(Method::Trifocal).unwrap();
                let r = session.run_with(controller.as_mut(), &mut source);
                assert_eq!(r.summary.iterations, ITERATIONS);
                black_box(r)
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("blobs: 100 iterations of general-motion", |b| {
        b.iter_batched(
            || blob_session(&scenario, RunOptions::from_scenario(&scenario)).unwrap(),
            |(session, mut source)| {
                let mut controller = session.build_controller(Method::Trifocal).unwrap();
                let r = session.run_with(controller.as_mut(), &mut source);
                assert_eq!(r.summary.iterations, ITERATIONS);
                black_box(r)
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
