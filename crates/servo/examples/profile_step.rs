//! Runs the trifocal step many times on the general-motion frames (for profilers such as
//! `valgrind --tool=callgrind`): `cargo run --release -p trifocal-control --example profile_step
//! [REPS] [linear|constrained]`.
use geometry::Pose;
use servo::testing::{general_motion_start, project, SetUp};
use servo::{AdaptiveTrifocalLaw, Controller, Measurement, TensorEstimation, TrifocalParams};

fn main() {
    // Table 1's camera and scene, from the general-motion start.
    let start = general_motion_start();
    let SetUp {
        camera: cam,
        points: pts,
        initial: mi,
        desired: md,
        ..
    } = SetUp::table1(&start);
    let reps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let estimator = match std::env::args().nth(2).as_deref() {
        Some("constrained") => TensorEstimation::Constrained,
        _ => TensorEstimation::Linear,
    };
    let params = TrifocalParams {
        estimator,
        ..Default::default()
    };
    let mut total = 0;
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        let mut law = AdaptiveTrifocalLaw::new(&cam, &mi, &md, &params).unwrap();
        let mut pose = start;
        let mut m = vec![None; 9];
        for _ in 0..1000 {
            for (b, x) in m.iter_mut().zip(&pts) {
                *b = Some(project(&pose, x));
            }
            let s = law.step(&Measurement::points(&m), 0.033).unwrap();
            pose = pose.compose(&Pose::exp(&s.twist, 0.033));
            total += 1;
        }
    }
    let el = t0.elapsed();
    let iters = geometry::inverse_iterations();
    println!(
        "{:.2} inverse iterations per step",
        iters as f64 / total as f64
    );
    println!(
        "{estimator:?}: {total} steps, {:.2} µs per step (including projection)",
        el.as_secs_f64() * 1e6 / total as f64
    );
}
