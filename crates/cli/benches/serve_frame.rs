//! What one frame costs `trifocal-servo serve`: parse the JSON line, undistort and normalize the
//! points, step the law (tensor estimate, robust or plain), saturate, serialize the twist line.
//! The frames are those of a closed loop on the general-motion scenario (recorded first), fed
//! in a cycle.

use criterion::{criterion_group, criterion_main, Criterion};
use geometry::Twist;
use nalgebra::Vector3;
use sim::{Scenario, Simulator};
use std::hint::black_box;
use trifocal_servo::Server;

fn pixels_json(sim: &Simulator) -> String {
    let pts: Vec<String> = sim
        .project()
        .iter()
        .map(|p| format!("[{},{}]", p.pixel.x, p.pixel.y))
        .collect();
    format!("[{}]", pts.join(","))
}

fn init_line(scenario: &Scenario, robust: bool) -> String {
    let c = scenario.camera;
    let mut sim = Simulator::from_scenario(scenario);
    let initial = pixels_json(&sim);
    sim.desired_from_current = geometry::Pose::identity();
    let desired = pixels_json(&sim);
    format!(
        r#"{{"type":"init","camera":{{"fx":{},"fy":{},"cx":{},"cy":{},"width":{},"height":{}}},"initial":{initial},"desired":{desired},"method":"trifocal","params":{{"robust":{robust}}}}}"#,
        c.fx, c.fy, c.cx, c.cy, c.width, c.height
    )
}

/// The frame lines of a closed loop through the server.
fn record_frames(scenario: &Scenario, n: usize) -> Vec<String> {
    let mut server = Server::new(None);
    let mut out = Vec::new();
    server.handle_line(init_line(scenario, true).as_bytes(), &mut out);
    let mut sim = Simulator::from_scenario(scenario);
    let dt = scenario.servo.dt;
    let mut lines = Vec::with_capacity(n);
    for _ in 0..n {
        let line = format!(
            r#"{{"type":"frame","dt":{dt},"points":{}}}"#,
            pixels_json(&sim)
        );
        out.clear();
        server.handle_line(line.as_bytes(), &mut out);
        let reply: serde_json::Value = serde_json::from_slice(&out).expect("reply");
        let v: Vec<f64> = serde_json::from_value(reply["v"].clone()).expect("v");
        let w: Vec<f64> = serde_json::from_value(reply["w"].clone()).expect("w");
        sim.apply(
            &Twist::new(
                Vector3::new(v[0], v[1], v[2]),
                Vector3::new(w[0], w[1], w[2]),
            ),
            dt,
        );
        lines.push(line);
    }
    lines
}

fn bench(c: &mut Criterion) {
    let scenario = Scenario::default_builtin().expect("built-in scenario");
    let frames = record_frames(&scenario, 400);
    for robust in [true, false] {
        let mut server = Server::new(None);
        let mut out = Vec::with_capacity(1024);
        server.handle_line(init_line(&scenario, robust).as_bytes(), &mut out);
        let name = if robust {
            "serve frame (parse + robust step + serialize)"
        } else {
            "serve frame (parse + plain step + serialize)"
        };
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                out.clear();
                server.handle_line(black_box(frames[k % frames.len()].as_bytes()), &mut out);
                k += 1;
                black_box(&out);
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
