//! The distance d* = ‖dt*‖ (metres) measured from the camera's own motion.
//!
//! The law needs d* where eq. (35) compensates the translation that a rotation induces
//! (v ∋ −d̂* [T(1l)]× ω / dR*(l1)): with d̂* ≠ d*, the point of F* whose image the law moves on a
//! straight line drifts as if the camera had rotated by (1 − d̂*/d*) ω too. Eq. (36) adapts d̂*
//! to make eq. (39)'s V decrease, not to find d* (§5.1). But d* is observable once the camera
//! translates: the normalized tensor (eq. 26) gives τ = ct*/d*, and a camera that moved by
//! (R_Δ, t_Δ) = exp(dt ξ) (the twist ξ it was commanded, in metres) sees
//! τ' = R_Δᵀ (τ − t_Δ / d*). So 1/d* is the least-squares solution of
//!
//! R_Δ τ' − τ = −t_Δ / d*
//!
//! over the images so far, each compared with the first of its window of [`WINDOW`] images, with
//! a standard error from the residuals.
//!
//! τ from the normalized tensor: eq. (26) applied to x_j = dR*(j) − (dR*(j)ᵀ û) û, û = dt*/d*,
//! gives T(j) x_j = −τ (1 − (dR*(j)ᵀ û)²), and Σ_j (dR*(j)ᵀ û)² = 1, so τ = −½ Σ_j T(j) x_j.

use crate::features::TensorFeatures;
use geometry::{Mat3, Pose, Twist, Vec3};

/// τ = ct*/d*: F*'s centre in the current camera frame in units of d*, from the normalized
/// features (eq. 26) and F* (dR*, the unit û = dt*/d*).
pub fn reference_centre(f: &TensorFeatures, dr_star: &Mat3, dt_unit: &Vec3) -> Vec3 {
    let mut sum = Vec3::zeros();
    for j in 0..3 {
        let a = dr_star.column(j).into_owned();
        sum += f.t.t[j] * (a - dt_unit * a.dot(dt_unit));
    }
    -0.5 * sum
}

/// Steps over which the motion is integrated from one anchor image: the equations of a window
/// compare each image with the window's first, so the signal grows with the distance travelled
/// while the image noise does not (a step-to-step difference would drown in it).
pub const WINDOW: usize = 60;

/// The running least-squares estimate of 1/d* from the motion of a run.
#[derive(Debug, Clone, Default)]
pub struct DistanceFromMotion {
    /// Σ −t·r, Σ ‖t‖², Σ ‖r‖² over the equations, r = R τ_k − τ_a with (R, t) the motion from
    /// the anchor image a to image k.
    cross: f64,
    travel: f64,
    residual: f64,
    equations: usize,
    /// τ at the anchor image and the camera's motion since (anchor_from_camera).
    anchor: Option<(Vec3, Pose)>,
    steps_in_window: usize,
    /// The twist applied since the last image.
    twist: Twist,
}

impl DistanceFromMotion {
    /// Adds the image whose τ was just measured, `dt` after the previous one (during which the
    /// last [`Self::applied`] twist moved the camera).
    pub fn observe(&mut self, tau: Vec3, dt: f64) {
        if !tau.iter().all(|x| x.is_finite()) {
            return;
        }
        match self.anchor.as_mut() {
            Some((anchor, moved)) if self.steps_in_window < WINDOW => {
                *moved = moved.compose(&Pose::exp(&self.twist, dt));
                let t = moved.translation;
                if t.norm_squared() > 0.0 {
                    let r = moved.rotation * tau - *anchor;
                    self.cross -= t.dot(&r);
                    self.travel += t.norm_squared();
                    self.residual += r.norm_squared();
                    self.equations += 1;
                }
                self.steps_in_window += 1;
            }
            _ => {
                self.anchor = Some((tau, Pose::identity()));
                self.steps_in_window = 0;
            }
        }
        self.twist = Twist::ZERO;
    }

    /// The twist applied to the camera from the last observed image on.
    pub fn applied(&mut self, twist: Twist) {
        self.twist = twist;
    }

    /// The estimate of d* (metres) once its relative standard error is below `tolerance`.
    pub fn distance(&self, tolerance: f64) -> Option<f64> {
        if self.equations == 0 || !(self.travel > 0.0 && self.cross > 0.0) {
            return None;
        }
        let rho = self.cross / self.travel;
        // Residual sum of squares of the fit: 3 equations per image, 1 unknown.
        let rss = (self.residual - 2.0 * rho * self.cross + rho * rho * self.travel).max(0.0);
        let dof = (3 * self.equations - 1) as f64;
        let standard_error = (rss / dof / self.travel).sqrt();
        (standard_error <= tolerance * rho).then_some(1.0 / rho)
    }

    /// Images compared with an anchor so far.
    pub fn equations(&self) -> usize {
        self.equations
    }
}
