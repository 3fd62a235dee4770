//! The controller wrapper the studies put around any registered law: a constant gain factor (so
//! that the initial input amplitudes of the compared methods match, as §6.2.1 does) and a
//! first-order low-pass on the commanded twist (an accuracy option against image noise).

use geometry::Twist;
use servo::{Controller, Measurement, Step, StepError};

/// A registered law with its commanded twist multiplied by `factor` (a common scaling of all
/// its gains) and then passed through a first-order low-pass of time constant `tau` (s):
/// u_k = u_{k−1} + α (x_k − u_{k−1}), α = dt / (τ + dt), starting at u_0 = x_0 (so the initial
/// amplitude is the law's). Image noise enters each step's twist independently, so averaging
/// over ~τ/dt steps divides its effect on the motion by about √(2τ/dt); the price is a lag τ,
/// small next to the time constants 1/k of the laws. τ = 0 is no filter. A failed step leaves
/// the filter's state as it was.
pub struct Shaped {
    inner: Box<dyn Controller>,
    factor: f64,
    tau: f64,
    state: Option<Twist>,
}

impl Controller for Shaped {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn step(&mut self, m: &Measurement, dt: f64) -> Result<Step, StepError> {
        let mut step = self.inner.step(m, dt)?;
        let x = Twist::new(step.twist.v * self.factor, step.twist.w * self.factor);
        let u = match self.state {
            Some(u) if self.tau > 0.0 => {
                let alpha = dt / (self.tau + dt);
                Twist::new(u.v + (x.v - u.v) * alpha, u.w + (x.w - u.w) * alpha)
            }
            _ => x,
        };
        self.state = Some(u);
        self.inner.applied(&u);
        step.twist = u;
        Ok(step)
    }

    fn error(&self) -> &[f64] {
        self.inner.error()
    }

    fn distance_estimate(&self) -> Option<f64> {
        self.inner.distance_estimate()
    }

    fn notes(&self) -> &[String] {
        self.inner.notes()
    }
}

/// Wraps `controller` with the study's gain factor and twist filter (unwrapped when neither
/// has an effect).
pub fn wrap(controller: Box<dyn Controller>, factor: f64, tau: f64) -> Box<dyn Controller> {
    if factor == 1.0 && tau == 0.0 {
        controller
    } else {
        Box::new(Shaped {
            inner: controller,
            factor,
            tau,
            state: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use servo::Status;

    /// A law that always commands the same twist.
    struct Constant(Twist);
    impl Controller for Constant {
        fn name(&self) -> &'static str {
            "constant"
        }
        fn step(&mut self, _: &Measurement, _: f64) -> Result<Step, StepError> {
            Ok(Step {
                twist: self.0,
                error_norm: 1.0,
                status: Status::Running,
            })
        }
        fn error(&self) -> &[f64] {
            &[]
        }
    }

    /// Alternates between two twists (noise of zero mean).
    struct Alternating(Twist, Twist, bool);
    impl Controller for Alternating {
        fn name(&self) -> &'static str {
            "alternating"
        }
        fn step(&mut self, _: &Measurement, _: f64) -> Result<Step, StepError> {
            self.2 = !self.2;
            Ok(Step {
                twist: if self.2 { self.0 } else { self.1 },
                error_norm: 1.0,
                status: Status::Running,
            })
        }
        fn error(&self) -> &[f64] {
            &[]
        }
    }

    fn step(c: &mut dyn Controller) -> Twist {
        c.step(&Measurement::points(&[]), 0.033).unwrap().twist
    }

    #[test]
    fn scaling_multiplies_the_twist() {
        let t = Twist::new([0.1, -0.2, 0.3].into(), [0.01, 0.02, -0.03].into());
        let mut c = wrap(Box::new(Constant(t)), 2.5, 0.0);
        let out = step(c.as_mut());
        assert!((out.v - t.v * 2.5).norm() < 1e-15 && (out.w - t.w * 2.5).norm() < 1e-15);
    }

    #[test]
    fn the_filter_passes_a_constant_and_damps_alternation() {
        let t = Twist::new([0.1, -0.2, 0.3].into(), [0.01, 0.02, -0.03].into());
        let mut c = wrap(Box::new(Constant(t)), 1.0, 0.5);
        for _ in 0..5 {
            let out = step(c.as_mut());
            assert!((out.v - t.v).norm() < 1e-15);
        }
        let a = Twist::new([1.0, 0.0, 0.0].into(), [0.0; 3].into());
        let b = Twist::new([-1.0, 0.0, 0.0].into(), [0.0; 3].into());
        let mut c = wrap(Box::new(Alternating(a, b, false)), 1.0, 0.5);
        let first = step(c.as_mut());
        assert_eq!(first.v.x, 1.0, "the first twist is the law's");
        let mut last = 0.0;
        for _ in 0..200 {
            last = step(c.as_mut()).v.x;
        }
        // α = 0.033 / 0.533: the alternation is damped to about α / (2 − α) ≈ 0.03.
        assert!(last.abs() < 0.05, "{last}");
    }
}
