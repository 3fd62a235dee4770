//! The run options the studies use: noise on the current images only, averaged reference
//! frames, a fixed iteration count, no rows, divergence, calibration, goal tolerance.

use super::*;
use results::RunResult;

fn scenario() -> Scenario {
    crate::default_study_scenario().unwrap()
}

fn summary_of(s: &Scenario, opts: RunOptions) -> RunResult {
    let session = Session::new(s, opts);
    let mut c = session.build_controller(Method::Trifocal).unwrap();
    session.run(c.as_mut())
}

#[test]
fn current_only_noise_keeps_exact_references_and_the_same_current_noise() {
    let s = scenario();
    let exact = reference_images(&s, RunOptions::new(PixelSigma::ZERO, 3));
    let noisy = RunOptions::new(PixelSigma::new(1.0).unwrap(), 3);
    assert_ne!(reference_images(&s, noisy), exact);
    assert_eq!(
        reference_images(&s, noisy.with_noise_on_reference(false)),
        exact
    );
}

#[test]
fn averaged_frames_shrink_the_reference_noise() {
    let s = scenario();
    let exact = reference_images(&s, RunOptions::new(PixelSigma::ZERO, 3));
    let rms = |frames: usize| {
        let mut sum = 0.0;
        let mut n = 0;
        for seed in 0..20 {
            let opts =
                RunOptions::new(PixelSigma::new(1.0).unwrap(), seed).with_reference_frames(frames);
            let r = reference_images(&s, opts);
            for (a, b) in r.initial.iter().zip(&exact.initial) {
                sum += ((a - b) * s.camera.fx).norm_squared();
                n += 1;
            }
        }
        (sum / n as f64).sqrt()
    };
    let one = rms(1);
    let sixteen = rms(16);
    // σ √2 per point for 1 frame (two coordinates), σ √2 / 4 for 16.
    assert!((one - 2f64.sqrt()).abs() < 0.25, "{one}");
    assert!((sixteen * 4.0 - 2f64.sqrt()).abs() < 0.25, "{sixteen}");
    // One frame is the plain measurement.
    let opts = RunOptions::new(PixelSigma::new(1.0).unwrap(), 5);
    assert_eq!(
        reference_images(&s, opts.with_reference_frames(1)),
        reference_images(&s, opts)
    );
}

#[test]
fn fixed_iterations_run_past_convergence_and_rows_are_optional() {
    let s = scenario();
    let opts = RunOptions::new(PixelSigma::ZERO, 1);
    let free = summary_of(&s, opts);
    assert!(free.summary.converged);
    let n = free.summary.iterations + 50;
    let fixed = summary_of(&s, opts.with_fixed_iterations(n));
    assert_eq!(fixed.summary.iterations, n);
    assert_eq!(fixed.rows.len(), n + 1);
    assert!(
        fixed.summary.converged,
        "still below the threshold at the end"
    );
    let bare = summary_of(&s, opts.with_fixed_iterations(n).with_rows(false));
    assert!(bare.rows.is_empty());
    assert_eq!(bare.summary, fixed.summary);
}

#[test]
fn divergence_and_goal_tolerance_stop_the_run() {
    let s = scenario();
    let opts = RunOptions::new(PixelSigma::ZERO, 1);
    // The start is 0.74 m from the goal: a 0.5 m limit stops it at once.
    let r = summary_of(&s, opts.with_divergence_distance(0.5));
    assert!(r.summary.diverged && !r.summary.converged);
    assert_eq!(r.summary.iterations, 0);
    assert!(r.summary.failure.unwrap().starts_with("diverged"));
    let goal = summary_of(&s, opts.with_goal_tolerance(0.01, 1f64.to_radians()));
    let free = summary_of(&s, opts);
    assert!(goal.summary.converged);
    assert!(goal.summary.iterations < free.summary.iterations);
    assert!(goal.summary.final_translation_error_m <= 0.01);
}

#[test]
fn a_coarse_calibration_changes_the_measurements_not_the_simulation() {
    let s = scenario();
    let mut coarse = Belief::of(&s);
    coarse.camera = crate::study::coarse_camera(&s.camera);
    let opts = RunOptions::new(PixelSigma::ZERO, 1);
    let good = reference_images(&s, opts);
    let bad = Session::believing(&s, coarse, opts).reference().clone();
    for (g, b) in good.initial.iter().zip(&bad.initial) {
        // Same pixel, focal 10 % longer: normalized coordinates 1/1.1 of the true ones.
        assert!((b.x * 1.1 - g.x).abs() < 1e-12 && (b.y * 1.1 - g.y).abs() < 1e-12);
    }
}
