//! Runs the trifocal step many times on the general-motion frames (for profilers such as
//! `valgrind --tool=callgrind`): `cargo run --release -p trifocal-control --example profile_step
//! [REPS] [linear|constrained]`.
use geometry::{Camera, Pose, Vec3};
use servo::{AdaptiveTrifocalLaw, Controller, Measurement, TensorEstimation, TrifocalParams};

fn main() {
    let cam = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
    let z = [0.9, 1.05, 0.75, 1.05, 0.75, 0.9, 0.75, 0.9, 1.05];
    let pts: Vec<Vec3> = (0..9)
        .map(|k| {
            Vec3::new(
                -0.15 + 0.15 * (k % 3) as f64,
                -0.15 + 0.15 * (k / 3) as f64,
                z[k],
            )
        })
        .collect();
    let proj = |p: &Pose, x: &Vec3| {
        let c = p.inverse().transform(x);
        c / c.z
    };
    let tu = Vec3::new(-31.0f64, -24.0, -27.0).map(f64::to_radians);
    let start = Pose::from_thetau(Vec3::new(0.259995, -0.75126, 0.252607), tu);
    let mi: Vec<Vec3> = pts.iter().map(|x| proj(&start, x)).collect();
    let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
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
                *b = Some(proj(&pose, x));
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
