//! The run loop with scripted controllers: recording, convergence, failed steps, points leaving
//! the image, and the determinism of the noise.

use super::*;
use crate::PixelNoise;

/// A controller that commands a fixed twist and reports convergence at a given step, or fails.
struct Scripted {
    twist: Twist,
    converge_at: Option<usize>,
    fail: bool,
    steps: usize,
    /// The measurements it was given.
    seen: Vec<Vec<Option<Vec3>>>,
    depths_given: bool,
    error: [f64; 1],
    notes: Vec<String>,
}

impl Scripted {
    fn new(twist: Twist, converge_at: Option<usize>) -> Self {
        Scripted {
            twist,
            converge_at,
            fail: false,
            steps: 0,
            seen: Vec::new(),
            depths_given: false,
            error: [0.0],
            notes: vec!["scripted".into()],
        }
    }
}

impl Controller for Scripted {
    fn name(&self) -> &'static str {
        "scripted"
    }

    fn step(&mut self, m: &Measurement, _dt: f64) -> Result<servo::Step, StepError> {
        let k = self.steps;
        self.steps += 1;
        self.seen.push(m.points.to_vec());
        self.depths_given = m.depths.is_some_and(|d| d.len() == m.points.len());
        if self.fail {
            return Err(StepError::Degenerate {
                reason: "scripted failure".into(),
            });
        }
        self.error[0] = 1.0 / (k + 1) as f64;
        let status = if Some(k) == self.converge_at {
            Status::Converged
        } else {
            Status::Running
        };
        Ok(servo::Step {
            twist: self.twist,
            error_norm: self.error[0],
            status,
        })
    }

    fn error(&self) -> &[f64] {
        &self.error
    }

    fn distance_estimate(&self) -> Option<f64> {
        Some(0.5 + self.steps as f64)
    }

    fn notes(&self) -> &[String] {
        &self.notes
    }
}

fn scenario(max_iterations: usize) -> Scenario {
    let mut s = Scenario::builtin("general-motion").expect("built-in");
    s.servo.max_iterations = max_iterations;
    s
}

fn exact(s: &Scenario) -> RunOptions {
    RunOptions::from_scenario(s)
}

fn slow_twist() -> Twist {
    Twist::new(
        Vec3::new(0.001, -0.002, 0.003),
        Vec3::new(0.001, 0.0, -0.002),
    )
}

#[test]
fn records_every_iteration_until_convergence() {
    let s = scenario(100);
    let mut c = Scripted::new(slow_twist(), Some(5));
    let r = run(&s, &mut c, exact(&s));
    assert_eq!(r.rows.len(), 6);
    assert!(r.summary.converged && !r.summary.left_image && r.summary.failure.is_none());
    assert_eq!(r.summary.iterations, 5);
    assert!((r.summary.time_s - 5.0 * s.servo.dt).abs() < 1e-12);
    assert_eq!(r.summary.method, "scripted");
    assert_eq!(r.summary.scenario, "general-motion");
    assert_eq!(r.summary.notes, vec!["scripted".to_string()]);
    assert_eq!(c.steps, 6);
    assert!(c.depths_given);

    // row k holds the pose before the k-th twist is applied: ᵈM_i · exp(dt ξ)^k
    let mut pose = s.desired_from_initial;
    let mut path = 0.0;
    for (k, row) in r.rows.iter().enumerate() {
        assert_eq!(row.iteration, k);
        assert_eq!(row.translation, pose.translation);
        assert!((row.thetau_deg - pose.thetau().map(f64::to_degrees)).norm() < 1e-12);
        assert_eq!(row.twist, slow_twist());
        assert_eq!(row.error_norm, Some(1.0 / (k + 1) as f64));
        assert_eq!(row.d_hat, Some(0.5 + (k + 1) as f64));
        assert_eq!(row.pixels.len(), 9);
        if k < 5 {
            let next = pose.compose(&Pose::exp(&slow_twist(), s.servo.dt));
            path += (next.translation - pose.translation).norm();
            pose = next;
        }
    }
    assert!((r.summary.path_length_m - path).abs() < 1e-15);
    assert!((r.summary.final_translation_error_m - pose.translation.norm()).abs() < 1e-15);
    assert!((r.summary.final_rotation_error_deg - pose.thetau().norm().to_degrees()).abs() < 1e-12);
}

#[test]
fn stops_at_max_iterations() {
    let s = scenario(20);
    let mut c = Scripted::new(slow_twist(), None);
    let r = run(&s, &mut c, exact(&s));
    assert_eq!(r.rows.len(), 21);
    assert_eq!(r.summary.iterations, 20);
    assert!(!r.summary.converged);
    assert_eq!(
        r.summary.failure.as_deref(),
        Some("not converged after 20 iterations")
    );
}

#[test]
fn failed_steps_command_zero_twists() {
    let s = scenario(10);
    let mut c = Scripted::new(slow_twist(), None);
    c.fail = true;
    let r = run(&s, &mut c, exact(&s));
    assert_eq!(r.summary.failed_steps, 11);
    assert_eq!(
        r.summary.last_step_error.as_deref(),
        Some("scripted failure")
    );
    assert_says(&r.summary.failure, "scripted failure");
    assert!(r
        .rows
        .iter()
        .all(|row| row.twist == Twist::ZERO && row.error_norm.is_none()));
    assert_eq!(r.summary.path_length_m, 0.0);
    assert_eq!(r.rows[10].translation, s.desired_from_initial.translation);
}

/// `text` is there and says `what`.
fn assert_says(text: &Option<String>, what: &str) {
    let says = text.as_deref().is_some_and(|t| t.contains(what));
    assert!(says, "{text:?} does not say {what:?}");
}

#[test]
fn a_non_finite_twist_is_a_failed_step() {
    let s = scenario(3);
    let nan = Twist::new(Vec3::new(f64::NAN, 0.0, 0.0), Vec3::zeros());
    let mut c = Scripted::new(nan, None);
    let r = run(&s, &mut c, exact(&s));
    assert_eq!(r.summary.failed_steps, 4);
    assert!(!r.summary.left_image);
    assert!(r.rows.iter().all(|row| row.twist == Twist::ZERO));
    assert_says(&r.summary.last_step_error, "twist");
}

#[test]
fn a_point_leaving_the_image_ends_the_run() {
    let s = scenario(1000);
    // 1 m/s sideways: the grid leaves the 640-pixel-wide image within a few iterations.
    let fast = Twist::new(Vec3::new(1.0, 0.0, 0.0), Vec3::zeros());
    let mut c = Scripted::new(fast, Some(999));
    let r = run(&s, &mut c, exact(&s));
    assert!(r.summary.left_image && !r.summary.converged);
    let last = r.rows.len() - 1;
    assert!(last < 100, "ran {last} iterations");
    let failure = r.summary.failure.expect("failure message");
    assert!(
        failure.starts_with("point ")
            && failure.ends_with(&format!("left the image at iteration {last}")),
        "{failure}"
    );
    // the point that left is measured as lost
    let id: usize = failure["point ".len()..]
        .split(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .expect("point id");
    assert_eq!(c.seen[last][id], None);
    assert!(c.seen[0].iter().all(Option::is_some));
}

#[test]
fn without_stop_on_leave_the_run_goes_on() {
    let mut s = scenario(60);
    s.servo.stop_on_leave = false;
    let fast = Twist::new(Vec3::new(1.0, 0.0, 0.0), Vec3::zeros());
    let mut c = Scripted::new(fast, Some(50));
    let r = run(&s, &mut c, exact(&s));
    assert_eq!(r.rows.len(), 51);
    assert!(r.summary.left_image && !r.summary.converged);
    assert_says(&r.summary.failure, "left the image");
}

#[test]
fn exact_measurements_are_the_true_projections() {
    let s = scenario(1);
    let images = reference_images(&s, exact(&s));
    for (x, m) in s.points.iter().zip(&images.desired) {
        assert!((x / x.z - m).norm() < 1e-12);
    }
    let initial_from_desired = s.desired_from_initial.inverse();
    for (x, m) in s.points.iter().zip(&images.initial) {
        let x_i = initial_from_desired.transform(x);
        assert!((x_i / x_i.z - m).norm() < 1e-12);
    }
    let mut c = Scripted::new(Twist::ZERO, Some(0));
    run(&s, &mut c, exact(&s));
    for (seen, reference) in c.seen[0].iter().zip(&images.initial) {
        assert!((seen.expect("visible") - reference).norm() < 1e-12);
    }
}

#[test]
fn noise_is_deterministic_per_seed() {
    let s = scenario(3);
    let noisy = |seed| RunOptions::new(PixelSigma::new(0.5).unwrap(), seed);
    let a = reference_images(&s, noisy(7));
    assert_eq!(a, reference_images(&s, noisy(7)));
    assert_ne!(a, reference_images(&s, noisy(8)));
    assert_ne!(a, reference_images(&s, exact(&s)));

    let measured = |seed| {
        let mut c = Scripted::new(Twist::ZERO, None);
        let r = run(&s, &mut c, noisy(seed));
        assert_eq!(r.summary.noise_px, 0.5);
        assert_eq!(r.summary.seed, seed);
        c.seen
    };
    let first = measured(7);
    assert_eq!(first, measured(7));
    assert_ne!(first, measured(8));
    // a static camera sees a new noise draw in every image
    assert_ne!(first[0], first[1]);
}

#[test]
fn noise_has_the_requested_spread() {
    let mut noise = PixelNoise::new(PixelSigma::new(2.0).unwrap(), 42);
    assert_eq!(noise.sigma(), 2.0);
    let p = nalgebra::Vector2::new(100.0, 200.0);
    let n = 20_000;
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..n {
        let d = noise.perturb(&p) - p;
        sum += d.x + d.y;
        sum2 += d.x * d.x + d.y * d.y;
    }
    let mean = sum / (2 * n) as f64;
    let std = (sum2 / (2 * n) as f64 - mean * mean).sqrt();
    assert!(mean.abs() < 0.05, "mean {mean}");
    assert!((std - 2.0).abs() < 0.05, "std {std}");
    assert_eq!(PixelNoise::new(PixelSigma::ZERO, 1).perturb(&p), p);
}

#[test]
fn summary_serializes_every_field() {
    let s = scenario(2);
    let mut c = Scripted::new(Twist::ZERO, None);
    let r = run(&s, &mut c, exact(&s));
    let json = serde_json::to_value(&r.summary).expect("serializes");
    let object = json.as_object().expect("an object");
    let mut keys: Vec<&str> = object.keys().map(String::as_str).collect();
    keys.sort_unstable();
    // every field of summary.json, and no other (the tracker's statistics come with a tracker)
    assert_eq!(keys.join(" "), "converged diverged failed_steps failure final_feature_error_px final_rotation_error_deg final_translation_error_m iterations last_step_error left_image method noise_px notes path_length_m scenario seed time_s");
}
