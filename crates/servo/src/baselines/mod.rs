//! The control laws the trifocal law is compared with (§6.1 of Zhang, Chaumette and Chen 2019):
//! classic IBVS and PBVS (Chaumette and Hutchinson 2006, as ViSP's vpServo implements them),
//! Method 1 (homography, Silveira and Malis 2012), Method 2 (all 27 normalized tensor elements,
//! eq. 8–10), Method 3 (pose from the tensor, then PBVS) and Method 4 (2.5-D, Malis and
//! Chaumette 2000). Each is a [`crate::Controller`] registered in [`crate::Method`].
//!
//! This file holds what they share: the gain parameters, the plumbing of their `Controller`
//! implementation ([`LawCore`] and `baseline_controller!`), the pseudo-inverse, and the
//! interaction matrices of their features.

mod all_tensor;
mod homography;
mod ibvs;
mod pbvs;
mod tensor_pbvs;
mod tensor_tracking;
mod two_half_d;
mod virtual_plane;

pub use all_tensor::{tensor_interaction, AllTensorLaw, AllTensorParams};
pub use homography::{HomographyLaw, HomographyParams};
pub use ibvs::{DepthMode, Ibvs, IbvsParams};
pub use pbvs::Pbvs;
pub use tensor_pbvs::{pose_from_tensor, TensorPbvs, TensorPbvsParams};
pub use two_half_d::TwoHalfD;

use crate::error::positive;
use crate::{Measurement, SetupContext, SetupError, Status, Step, StepError};
use geometry::{skew, Mat3, Pose, Twist, Vec3};
use nalgebra::{Matrix3, Matrix6, Vector6};
use serde::{Deserialize, Serialize};

/// The gain λ and the stopping threshold of a proportional law: the whole `[pbvs]` and
/// `["2.5d"]` tables, and the first fields of the other baselines' tables.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GainParams {
    /// The gain λ (1/s).
    pub lambda: f64,
    /// The task is converged when ‖e‖ (the law's units) falls below this.
    pub stop_error: f64,
}

impl Default for GainParams {
    fn default() -> Self {
        GainParams {
            lambda: 0.5,
            stop_error: 1e-6,
        }
    }
}

impl GainParams {
    /// Both positive and finite, else a parameter error naming the field.
    pub fn validate(&self) -> Result<(), SetupError> {
        positive("lambda", self.lambda)?;
        positive("stop_error", self.stop_error)
    }
}

/// What every baseline keeps besides its own state: its gains, the number of points it
/// expects, the task error of the last successful step and its notes.
#[derive(Debug, Clone)]
pub(crate) struct LawCore {
    pub gains: GainParams,
    points: usize,
    error: Vec<f64>,
    /// The task error of the step being computed; it becomes the law's error once the twist is
    /// known to be finite.
    pub task_error: Vec<f64>,
    notes: Vec<String>,
}

impl LawCore {
    /// A law of `points` points whose task error has `dims` components.
    pub fn new(gains: GainParams, points: usize, dims: usize, notes: Vec<String>) -> Self {
        LawCore {
            gains,
            points,
            error: vec![0.0; dims],
            task_error: vec![0.0; dims],
            notes,
        }
    }

    /// One entry per point and a valid period.
    pub fn check(&self, m: &Measurement, dt: f64) -> Result<(), StepError> {
        check_measurement(self.points, m.points.len(), dt)
    }

    /// The step of the twist computed with `task_error`: the twist must be finite; then the task
    /// error is kept and ‖e‖ decides the status.
    pub fn finish(&mut self, twist: Twist) -> Result<Step, StepError> {
        let twist = finite_twist(twist)?;
        self.error.copy_from_slice(&self.task_error);
        step_result(twist, &self.error, self.gains.stop_error)
    }

    pub fn error(&self) -> &[f64] {
        &self.error
    }

    pub fn notes(&self) -> &[String] {
        &self.notes
    }
}

/// `impl Controller` for a baseline `$law` named `$name`: `$law` has a `core: LawCore` and a
/// `fn task(&mut self, m: &Measurement) -> Result<Twist, StepError>` that computes the twist
/// and writes its task error into `core.task_error`.
macro_rules! baseline_controller {
    ($law:ty, $name:literal) => {
        impl $crate::Controller for $law {
            fn name(&self) -> &'static str {
                $name
            }

            fn step(
                &mut self,
                m: &$crate::Measurement,
                dt: f64,
            ) -> Result<$crate::Step, $crate::StepError> {
                self.core.check(m, dt)?;
                let twist = self.task(m)?;
                self.core.finish(twist)
            }

            fn error(&self) -> &[f64] {
                self.core.error()
            }

            fn notes(&self) -> &[String] {
                self.core.notes()
            }
        }
    };
    // A law whose `fn estimate(&self, points) -> Result<Pose, StepError>` estimates ᵈM_c, then
    // servoes it with ViSP's PBVS ([`pbvs_twist`]); the task error is [ᵈt_c; θu].
    ($law:ty, $name:literal, pbvs) => {
        impl $law {
            fn task(
                &mut self,
                m: &$crate::Measurement,
            ) -> Result<geometry::Twist, $crate::StepError> {
                let desired_from_current = self.estimate(m.points)?;
                let (twist, e) = super::pbvs_twist(&desired_from_current, self.core.gains.lambda);
                self.core.task_error.copy_from_slice(&e);
                Ok(twist)
            }
        }
        baseline_controller!($law, $name);
    };
}
pub(crate) use baseline_controller;

/// `gains()` and `validate()` for a parameter table `$table` with the fields `lambda` and
/// `stop_error`, and the further fields `$positive` that must be positive and finite.
macro_rules! gains_of {
    ($table:ty $(, $positive:ident)*; reference) => {
        gains_of!(@impl $table, |p: &$table| p.reference.validate() $(, $positive)*);
    };
    ($table:ty $(, $positive:ident)*) => {
        gains_of!(@impl $table, |_: &$table| Ok(()) $(, $positive)*);
    };
    (@impl $table:ty, $more:expr $(, $positive:ident)*) => {
        impl $table {
            /// The gain λ and the stopping threshold.
            pub fn gains(&self) -> $crate::GainParams {
                $crate::GainParams {
                    lambda: self.lambda,
                    stop_error: self.stop_error,
                }
            }

            /// Every value in range, else a parameter error naming the field.
            pub fn validate(&self) -> Result<(), $crate::SetupError> {
                self.gains().validate()?;
                $($crate::error::positive(stringify!($positive), self.$positive)?;)*
                ($more)(self)
            }
        }
    };
}
pub(crate) use gains_of;

/// The 3-D model of `ctx` (one point per image point), which the law `law` needs; `missing`
/// says what for when there is none.
pub(crate) fn model_points<'a>(
    ctx: &SetupContext<'a>,
    law: &str,
    missing: &str,
) -> Result<&'a [Vec3], SetupError> {
    let model = ctx.model_points.ok_or_else(|| SetupError::Degenerate {
        reason: missing.into(),
    })?;
    if model.len() != ctx.desired.len() {
        return Err(SetupError::Degenerate {
            reason: format!(
                "{law}: {} model points for {} image points",
                model.len(),
                ctx.desired.len()
            ),
        });
    }
    Ok(model)
}

/// ViSP's default threshold of the pseudo-inverse (vpServo, vpMatrix::pseudoInverse): singular
/// values below this fraction of the largest one are treated as zero.
pub const PINV_THRESHOLD: f64 = 1e-6;

/// The normal equations LᵀL, Lᵀe of a task with any number of rows, accumulated row by row
/// (no allocation), and the pseudo-inverse solution L⁺e.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NormalEquations {
    ltl: Matrix6<f64>,
    lte: Vector6<f64>,
}

impl NormalEquations {
    pub fn new() -> Self {
        NormalEquations {
            ltl: Matrix6::zeros(),
            lte: Vector6::zeros(),
        }
    }

    #[inline]
    pub fn add_row(&mut self, row: &Vector6<f64>, e: f64) {
        self.ltl += row * row.transpose();
        self.lte += row * e;
    }

    /// x = L⁺ e with the SVD pseudo-inverse L⁺ = V Σ⁻¹ Uᵀ (singular values below
    /// [`PINV_THRESHOLD`] × σ_max dropped), computed as V Σ⁻² Vᵀ (Lᵀe) from the eigen-decomposition
    /// LᵀL = V Σ² Vᵀ: the same matrix, on a fixed 6×6 problem whatever the number of rows.
    pub fn pinv_solve(&self) -> Result<Vector6<f64>, StepError> {
        let eig = self.ltl.symmetric_eigen();
        let max = eig.eigenvalues.max();
        if !(max.is_finite() && max > 0.0) {
            return Err(StepError::Degenerate {
                reason: "the interaction matrix is zero or not finite".into(),
            });
        }
        let cut = max * PINV_THRESHOLD * PINV_THRESHOLD;
        let mut x = Vector6::zeros();
        for i in 0..6 {
            let l = eig.eigenvalues[i];
            if l > cut {
                let v = eig.eigenvectors.column(i);
                x += v * (v.dot(&self.lte) / l);
            }
        }
        Ok(x)
    }
}

/// The two rows of the interaction matrix of an image point (x, y) at depth Z (Chaumette and
/// Hutchinson 2006, eq. 11; ViSP's vpFeaturePoint):
/// ẋ = [−1/Z, 0, x/Z, xy, −(1 + x²), y] [v; ω], ẏ = [0, −1/Z, y/Z, 1 + y², −xy, −x] [v; ω].
#[inline]
pub fn point_interaction(x: f64, y: f64, z: f64) -> [Vector6<f64>; 2] {
    let iz = 1.0 / z;
    [
        Vector6::new(-iz, 0.0, x * iz, x * y, -(1.0 + x * x), y),
        Vector6::new(0.0, -iz, y * iz, 1.0 + y * y, -x * y, -x),
    ]
}

/// The row of log(Z/Z*) for a point (x, y) at depth Z (Malis et al. 1999; ViSP's
/// vpFeatureDepth): d/dt log Z = [0, 0, −1/Z, −y, x, 0] [v; ω].
#[inline]
pub fn log_depth_interaction(x: f64, y: f64, z: f64) -> Vector6<f64> {
    Vector6::new(0.0, 0.0, -1.0 / z, -y, x, 0.0)
}

/// Lω of θu for the rotation ᶜ*R_c (ViSP's vpFeatureThetaU, cdRc; Malis et al. 1999):
/// d(θu)/dt = Lω ω with Lω = I + (θ/2)\[u\]× + (1 − sinc θ / sinc²(θ/2)) \[u\]×².
pub fn thetau_interaction(thetau: &Vec3) -> Matrix3<f64> {
    let theta = thetau.norm();
    if theta < 1e-12 {
        return Matrix3::identity();
    }
    let u = thetau / theta;
    let sinc = |x: f64| if x.abs() < 1e-12 { 1.0 } else { x.sin() / x };
    let ux = skew(&u);
    Matrix3::identity()
        + ux * (0.5 * theta)
        + ux * ux * (1.0 - sinc(theta) / sinc(0.5 * theta).powi(2))
}

/// ViSP's PBVS with the features vpFeatureTranslation(cdMc) and vpFeatureThetaU(cdRc):
/// e = [ᵈt_c; θu(ᵈR_c)], L = [[ᵈR_c, 0], [0, Lω]], so v = −λ L⁻¹ e gives
/// v = −λ ᵈR_cᵀ ᵈt_c and ω = −λ Lω⁻¹ θu = −λ θu (θu is an eigenvector of Lω with eigenvalue 1).
/// Returns the twist and the error e.
///
/// ```
/// use geometry::{Pose, Vec3};
/// use servo::pbvs_twist;
///
/// // 10 cm in front of the goal: move back along the optical axis, do not turn.
/// let d_from_c = Pose::new(Default::default(), Vec3::new(0.0, 0.0, 0.1));
/// let (twist, error) = pbvs_twist(&d_from_c, 0.5);
/// assert_eq!(twist.v, Vec3::new(0.0, 0.0, -0.05));
/// assert_eq!(twist.w, Vec3::zeros());
/// assert_eq!(error, [0.0, 0.0, 0.1, 0.0, 0.0, 0.0]);
/// ```
pub fn pbvs_twist(desired_from_current: &Pose, lambda: f64) -> (Twist, [f64; 6]) {
    let t = desired_from_current.translation;
    let tu = desired_from_current.thetau();
    let v = -lambda * (desired_from_current.rotation.inverse() * t);
    let w = -lambda * tu;
    (Twist::new(v, w), [t.x, t.y, t.z, tu.x, tu.y, tu.z])
}

/// The step of a proportional law: ‖e‖ of its task error and the status it implies.
fn step_result(twist: Twist, error: &[f64], stop_error: f64) -> Result<Step, StepError> {
    let error_norm = error.iter().map(|e| e * e).sum::<f64>().sqrt();
    Ok(Step {
        twist,
        error_norm,
        status: Status::of(error_norm, stop_error),
    })
}

/// Checks a twist before it is returned.
pub(crate) fn finite_twist(twist: Twist) -> Result<Twist, StepError> {
    if twist.is_finite() {
        Ok(twist)
    } else {
        Err(StepError::NonFinite { what: "twist" })
    }
}

/// vex(M − Mᵀ): the vector a with [a]× = M − Mᵀ.
pub(crate) fn vex_antisymmetric(m: &Mat3) -> Vec3 {
    Vec3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    )
}

/// Checks that the measurement has one entry per point and a valid period.
fn check_measurement(n: usize, got: usize, dt: f64) -> Result<(), StepError> {
    if got != n {
        return Err(StepError::WrongCount { expected: n, got });
    }
    if !(dt.is_finite() && dt >= 0.0) {
        return Err(StepError::NonFinite { what: "dt" });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The eigen route to L⁺e equals the SVD pseudo-inverse for full-rank L.
        #[test]
        fn pinv_matches_svd(seed in prop::array::uniform32(-1.0..1.0f64)) {
            let l = nalgebra::SMatrix::<f64, 10, 6>::from_fn(|i, j| {
                seed[(7 * i + 3 * j) % 32] + if i == j { 1.0 } else { 0.0 }
            });
            let e = nalgebra::SVector::<f64, 10>::from_fn(|i, _| seed[(3 * i) % 32]);
            let mut ne = NormalEquations::new();
            for i in 0..10 {
                ne.add_row(&l.row(i).transpose(), e[i]);
            }
            let x = ne.pinv_solve().unwrap();
            let svd = l.svd(true, true);
            prop_assume!(svd.singular_values.min() > 1e-3 * svd.singular_values.max());
            let xs = svd.pseudo_inverse(1e-12).unwrap() * e;
            prop_assert!((x - xs).norm() < 1e-8 * (1.0 + xs.norm()), "{} vs {}", x, xs);
        }

        /// Point and log-depth rows against finite differences of a moving camera.
        #[test]
        fn point_rows_match_finite_difference(p in prop::array::uniform3(-0.5..0.5f64), v in prop::array::uniform3(-1.0..1.0f64), w in prop::array::uniform3(-1.0..1.0f64)) {
            let x_c = Vec3::new(p[0], p[1], 1.0 + p[2]);
            let tw = Twist::new(Vec3::from(v), Vec3::from(w));
            let h = 1e-7;
            // The camera moves by exp(h ξ): the point in the new frame is exp(h ξ)⁻¹ X.
            let x1 = Pose::exp(&tw, h).inverse().transform(&x_c);
            let (m0, m1) = (x_c / x_c.z, x1 / x1.z);
            let rows = point_interaction(m0.x, m0.y, x_c.z);
            let xi = tw.to_vector6();
            prop_assert!(((m1.x - m0.x) / h - rows[0].dot(&xi)).abs() < 1e-5);
            prop_assert!(((m1.y - m0.y) / h - rows[1].dot(&xi)).abs() < 1e-5);
            let lz = log_depth_interaction(m0.x, m0.y, x_c.z);
            prop_assert!((((x1.z / x_c.z).ln()) / h - lz.dot(&xi)).abs() < 1e-5);
        }

        /// Lω against a finite difference of θu(ᵈR_c) as the camera turns.
        #[test]
        fn thetau_rows_match_finite_difference(tu in prop::array::uniform3(-1.5..1.5f64), w in prop::array::uniform3(-1.0..1.0f64)) {
            let pose = Pose::from_thetau(Vec3::zeros(), Vec3::from(tu));
            let w = Vec3::from(w);
            let h = 1e-7;
            let moved = pose.compose(&Pose::exp(&Twist::new(Vec3::zeros(), w), h));
            let fd = (moved.thetau() - pose.thetau()) / h;
            let lw = thetau_interaction(&pose.thetau());
            prop_assert!((fd - lw * w).norm() < 1e-5, "{} vs {}", fd, lw * w);
        }
    }

    #[test]
    fn pbvs_twist_is_zero_at_the_goal() {
        let (tw, e) = pbvs_twist(&Pose::identity(), 0.5);
        assert_eq!(tw, Twist::ZERO);
        assert_eq!(e, [0.0; 6]);
    }
}
