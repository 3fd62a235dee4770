//! A persistent measurement error (a tracker's drift: every point off by a fixed 0.01 px)
//! moves the trifocal law's equilibrium. On general-motion with the 24 box corners of the
//! image-in-the-loop case, averaged over eight bias patterns, the paper's linear estimate of T(t)
//! (eq. 3, 27 unknowns) leaves the camera about a millimetre off; the default (constrained,
//! maximum-likelihood pose) estimate, ten times less.

use geometry::Vec3;
use nalgebra::Vector2;
use servo::{Method, TensorEstimation};
use sim::*;

/// Exact projections, each moved by its own fixed offset (pixels).
struct Biased(Vec<Vector2<f64>>);

impl MeasurementSource for Biased {
    fn measure(&mut self, frame: &Frame, out: &mut [Option<Vec3>]) {
        for ((v, o), b) in frame.views.iter().zip(out.iter_mut()).zip(&self.0) {
            *o = Some(frame.camera.normalize(&(v.pixel + b)));
        }
    }
}

/// The final errors (m, deg) and convergence on the corner scene with every point moved by
/// `bias_px` in a direction drawn from `pattern`.
fn final_error(estimator: TensorEstimation, bias_px: f64, pattern: u64) -> (f64, f64, bool) {
    let base = Scenario::builtin("general-motion").unwrap();
    let (mut s, reference, _) = corner_setup(&base).expect("corners");
    s.methods.trifocal.estimator = estimator;
    let mut state = pattern.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let bias = (0..s.points.len())
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let a = (state >> 11) as f64 / (1u64 << 53) as f64 * std::f64::consts::TAU;
            Vector2::new(a.cos(), a.sin()) * bias_px
        })
        .collect();
    let opts = RunOptions::from_scenario(&s);
    let session = Session::with_reference(&s, opts, reference);
    let mut c = session.build_controller(Method::Trifocal).unwrap();
    let r = session.run_with(c.as_mut(), &mut Biased(bias));
    (
        r.summary.final_translation_error_m,
        r.summary.final_rotation_error_deg,
        r.summary.converged,
    )
}

#[test]
fn a_persistent_hundredth_of_a_pixel_moves_the_equilibrium_little_with_the_default_estimator() {
    let mean = |e: TensorEstimation| {
        let runs: Vec<_> = (1..=8).map(|p| final_error(e, 0.01, p)).collect();
        let t = runs.iter().map(|r| r.0).sum::<f64>() / 8.0;
        let r = runs.iter().map(|r| r.1).sum::<f64>() / 8.0;
        let converged = runs.iter().filter(|r| r.2).count();
        println!("{e:?}, 0.01 px: mean {t:.3e} m, {r:.3e} deg, {converged}/8 converged");
        (t, r, converged)
    };
    let (t_lin, r_lin, _) = mean(TensorEstimation::Linear);
    let (t_ml, r_ml, converged) = mean(TensorEstimation::Constrained);
    assert!(t_lin > 3e-4, "linear: {t_lin} m");
    assert!(
        t_ml < 2e-4 && r_ml < 0.01,
        "constrained: {t_ml} m, {r_ml} deg"
    );
    assert!(t_ml * 8.0 < t_lin && r_ml * 5.0 < r_lin);
    // the biased measurements are still consistent enough for the task error to vanish
    assert_eq!(converged, 8);
    // and without the bias both reach the goal
    for e in [TensorEstimation::Linear, TensorEstimation::Constrained] {
        let (t, _, converged) = final_error(e, 0.0, 1);
        assert!(converged && t < 1e-4, "{e:?}: {t} m");
    }
}
