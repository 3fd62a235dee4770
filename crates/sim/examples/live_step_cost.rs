//! The cost of one live control step in Rust, beside the Python module's: the general-motion
//! loop through `servo::LiveSession` (pixels in, saturated twist out), the simulated camera
//! moved by each twist, only the `frame` calls timed. `cargo run --release -p trifocal-sim
//! --example live_step_cost [REPEATS]`; `python/examples/step_cost.py` is the same loop in Python.

use geometry::CalibratedCamera;
use servo::{LiveOptions, LiveSession, LiveSetup, LiveStatus, Method};
use sim::{Scenario, Simulator};
use std::time::{Duration, Instant};

fn pixels(sim: &Simulator) -> Vec<Option<[f64; 2]>> {
    sim.project()
        .iter()
        .map(|v| v.visible_pixel().map(|p| [p.x, p.y]))
        .collect()
}

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let scenario = Scenario::builtin("general-motion").expect("a built-in");
    let camera = CalibratedCamera::pinhole(scenario.camera);
    let start = Simulator::from_scenario(&scenario);
    let mut goal = start.clone();
    goal.desired_from_current = geometry::Pose::identity();
    let initial: Vec<[f64; 2]> = pixels(&start).into_iter().flatten().collect();
    let desired: Vec<[f64; 2]> = pixels(&goal).into_iter().flatten().collect();
    let dt = scenario.servo.dt;
    let mut best = Duration::MAX;
    let mut steps = 0;
    for _ in 0..repeats {
        let mut session = LiveSession::new(&LiveSetup {
            camera: &camera,
            initial: &initial,
            desired: &desired,
            ids: None,
            method: Method::Trifocal,
            params: &scenario.methods,
            options: LiveOptions::default(),
        })
        .expect("general-motion sets up");
        let mut sim = start.clone();
        let mut spent = Duration::ZERO;
        steps = 0;
        loop {
            let frame = pixels(&sim);
            let t0 = Instant::now();
            let out = session.frame(&frame, dt).expect("a usable frame");
            spent += t0.elapsed();
            steps += 1;
            if out.status != LiveStatus::Running || steps > scenario.servo.max_iterations {
                break;
            }
            sim.apply(&out.twist, dt);
        }
        best = best.min(spent);
    }
    println!(
        "general-motion through LiveSession (Rust): {} steps, {:.2} us per step (best of {repeats})",
        steps,
        best.as_secs_f64() * 1e6 / steps as f64
    );
}
