//! A live servo loop as a robot program would write it, with a simulated camera in place of the
//! robot: `cargo run -p trifocal-control --example live_loop`.
//!
//! The camera has a real lens (plumb_bob distortion), the tracker adds pixel noise, loses two
//! points for a while and once reports one point where another one is; the session removes the
//! distortion, estimates the tensor robustly, saturates the twist and stops when converged.
//! The "robot" integrates the twist on SE(3): ᵈM_c ← ᵈM_c · exp(dt·[v; ω]) (camera frame).

use geometry::{CalibratedCamera, Camera, Distortion, Pose, Vec3};
use servo::{LiveOptions, LiveSession, LiveSetup, LiveStatus, Method, MethodParams};

fn main() {
    // What a calibration file gives (see geometry::CalibratedCamera::load for ROS / ViSP files).
    let camera = CalibratedCamera {
        camera: Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480),
        distortion: Distortion::PlumbBob {
            k1: -0.25,
            k2: 0.06,
            p1: 1e-3,
            p2: -5e-4,
            k3: 0.0,
        },
        name: Some("simulated".into()),
    };
    // Ten non-coplanar points (desired camera frame, metres) and the start pose ᵈM_i.
    let scene: Vec<Vec3> = (0..10)
        .map(|k| {
            let (i, j) = ((k % 4) as f64, (k / 4) as f64);
            Vec3::new(
                -0.15 + 0.1 * i,
                -0.12 + 0.12 * j,
                0.8 + 0.15 * ((k * 3) % 4) as f64 / 3.0,
            )
        })
        .collect();
    let start = Pose::from_thetau(
        Vec3::new(0.15, -0.3, 0.12),
        Vec3::new(-12.0, -10.0, -15.0) * std::f64::consts::PI / 180.0,
    );
    // The "tracker": distorted pixels of the scene from a pose, with a little deterministic noise.
    let track = |pose: &Pose, k: usize| -> Vec<Option<[f64; 2]>> {
        let camera_from_desired = pose.inverse();
        scene
            .iter()
            .enumerate()
            .map(|(i, x)| {
                let p = camera.to_pixel(&camera_from_desired.transform(x));
                let n = 0.2 * (((k * 31 + i * 17) % 11) as f64 / 5.0 - 1.0);
                Some([p.x + n, p.y - n])
            })
            .collect()
    };
    let initial: Vec<[f64; 2]> = track(&start, 0).into_iter().flatten().collect();
    let desired: Vec<[f64; 2]> = track(&Pose::identity(), 1).into_iter().flatten().collect();
    let ids: Vec<u64> = (100..110).collect();
    let mut params = MethodParams::default();
    // Stop above the noise floor of this tracker: 0.2 px of noise keeps ‖e‖ around 0.001–0.013
    // with the default estimator of T(t) (0.02–0.05 with the paper's linear one; the default
    // threshold suits exact simulated images).
    params.trifocal.stop_error = 0.015;
    // the tracker below locks onto a wrong feature for a while: the M-estimator ignores it
    params.trifocal.robust = true;
    let mut session = LiveSession::new(&LiveSetup {
        camera: &camera,
        initial: &initial,
        desired: &desired,
        ids: Some(&ids),
        method: Method::from_name("trifocal").expect("registered method"),
        params: &params,
        options: LiveOptions::default(),
    })
    .unwrap_or_else(|e| panic!("cannot set up: {e}"));
    for w in session.warnings() {
        println!("warning: {w}");
    }

    let dt = 1.0 / 30.0;
    let mut pose = start;
    for k in 0..3000 {
        let mut points = track(&pose, k);
        if (50..150).contains(&k) {
            points[2] = None; // lost
            points[7] = None;
        }
        if (200..260).contains(&k) {
            points[5] = points[6]; // tracker locked onto the wrong feature
        }
        let out = match session.frame(&points, dt) {
            Ok(out) => out,
            Err(e) => {
                println!("frame {k}: {e}; commanding zero");
                continue;
            }
        };
        if k % 100 == 0 {
            let mismatched: Vec<u64> = session.suspected_mismatches(0.1).collect();
            println!(
                "frame {k:4}: |e| = {:.2e}, |v| = {:.3} m/s, |w| = {:.3} rad/s, mismatched {mismatched:?}, {:.1} mm from the goal",
                out.error_norm.unwrap_or(f64::NAN),
                out.twist.v.norm(),
                out.twist.w.norm(),
                pose.translation.norm() * 1e3
            );
        }
        match out.status {
            LiveStatus::Converged => {
                println!(
                    "converged at frame {k}: {:.2} mm and {:.3}° from the goal",
                    pose.translation.norm() * 1e3,
                    pose.thetau().norm().to_degrees()
                );
                return;
            }
            LiveStatus::Failed(reason) => println!("frame {k}: step failed ({reason}): zero twist"),
            LiveStatus::Running => {}
        }
        pose = pose.compose(&Pose::exp(&out.twist, dt));
    }
    println!("not converged");
}
