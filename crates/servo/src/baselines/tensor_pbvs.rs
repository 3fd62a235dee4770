//! Method 3 of §6.1: the camera pose extracted from the estimated tensor each step, then PBVS.
//!
//! The normalized tensor (eq. 25–26) is T(j) = cR*(j) b̂ᵀ − â dR*ᵀ(j) with b̂ = dt*/d* and
//! â = ct*/d* (eq. 1 divided by d*), and dR*, b̂ are known from Algorithm 1. With P = I − b̂b̂ᵀ:
//! T(j) P = −â dR*ᵀ(j) P, whose least-squares solution is â = −½ Σ_j T(j) P dR*(j)
//! (Σ_j ‖P dR*(j)‖² = tr P = 2), and T(j) b̂ = cR*(j) − â (dR*ᵀ(j) b̂) gives the columns of cR*,
//! projected onto SO(3) by SVD (the nearest rotation). Then ᵈR_c = dR* cR*ᵀ and
//! ᵈt_c = d* (b̂ − ᵈR_c â), where the unknown d* is replaced by an approximation d̂*, and
//! ViSP's PBVS on (ᵈt_c, θu(ᵈR_c)) follows ([`super::pbvs_twist`]).

use super::tensor_tracking::TensorTracker;
use super::{baseline_controller, gains_of, LawCore};
use crate::{ReferenceViewParams, SetupContext, SetupError, StepError, TensorFeatures};
use geometry::{nearest_rotation, Mat3, Pose, Vec3};
use serde::{Deserialize, Serialize};

/// The `[tensor-pbvs]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TensorPbvsParams {
    /// The PBVS gain λ (1/s).
    pub lambda: f64,
    /// The approximation d̂* of d* = ‖dt*‖ (metres) that scales the extracted translation.
    pub d_star: f64,
    /// The task is converged when ‖[ᵈt_c; θu]‖ falls below this.
    pub stop_error: f64,
    /// Warm-start the tensor estimation with the previous step's tensor.
    pub warm_start: bool,
    /// Placement of the reference view (Algorithm 1).
    #[serde(deserialize_with = "crate::table")]
    pub reference: ReferenceViewParams,
}

impl Default for TensorPbvsParams {
    fn default() -> Self {
        TensorPbvsParams {
            lambda: 0.5,
            d_star: 0.4,
            stop_error: 1e-6,
            warm_start: true,
            reference: Default::default(),
        }
    }
}

gains_of!(TensorPbvsParams, d_star; reference);

/// ᶜM_* = (cR*, ct*/d*) from a normalized tensor and the known dR*, b̂ = dt*/d* (module doc).
pub fn pose_from_tensor(f: &TensorFeatures, dr_star: &Mat3, b_hat: &Vec3) -> Pose {
    let p = Mat3::identity() - b_hat * b_hat.transpose();
    let mut a = Vec3::zeros();
    for j in 0..3 {
        a -= f.t.t[j] * (p * dr_star.column(j));
    }
    a *= 0.5;
    let mut r = Mat3::zeros();
    for j in 0..3 {
        let col = f.t.t[j] * b_hat + a * dr_star.column(j).dot(b_hat);
        r.set_column(j, &col);
    }
    Pose::new(nearest_rotation(&r), a)
}

/// Method 3: pose from the tensor, then PBVS.
#[derive(Debug, Clone)]
pub struct TensorPbvs {
    core: LawCore,
    d_star: f64,
    tracker: TensorTracker,
    b_hat: Vec3,
}

impl TensorPbvs {
    /// Method 3 from the images of `ctx` (Algorithm 1 places the reference view).
    pub fn new(ctx: &SetupContext, params: &TensorPbvsParams) -> Result<Self, SetupError> {
        params.validate()?;
        let tracker = TensorTracker::new(ctx, &params.reference, params.warm_start)?;
        let dt_star = tracker.reference.desired_from_reference.translation;
        let b_hat = dt_star.normalize();
        let mut notes = tracker.reference.report.notes.clone();
        notes.push(format!(
            "tensor-pbvs: translation scaled by the approximation d* ≈ {} m",
            params.d_star
        ));
        Ok(TensorPbvs {
            core: LawCore::new(params.gains(), tracker.len(), 6, notes),
            d_star: params.d_star,
            tracker,
            b_hat,
        })
    }

    /// ᵈM_c from the current image, the translation in units of d̂*.
    pub fn estimate(&mut self, points: &[Option<Vec3>]) -> Result<Pose, StepError> {
        let f = self.tracker.features(points)?;
        let d_from_star = self.tracker.reference.desired_from_reference;
        let c_from_star = pose_from_tensor(&f, &d_from_star.rotation_matrix(), &self.b_hat);
        let d_from_c_rot = d_from_star.rotation * c_from_star.rotation.inverse();
        let t = (self.b_hat - d_from_c_rot * c_from_star.translation) * self.d_star;
        Ok(Pose::new(d_from_c_rot, t))
    }
}

baseline_controller!(TensorPbvs, "tensor-pbvs", pbvs);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{image, step_at, SetUp};
    use proptest::prelude::*;

    proptest! {
        /// The closed form recovers (cR*, ct*/d*) from the tensor of any poses (eq. 26).
        #[test]
        fn pose_from_tensor_inverts_eq26(ct in prop::array::uniform3(-0.5..0.5f64), cr in prop::array::uniform3(-1.5..1.5f64),
                                         dt in prop::array::uniform3(-0.5..0.5f64), dr in prop::array::uniform3(-1.0..1.0f64)) {
            let c = Pose::from_thetau(Vec3::from(ct), Vec3::from(cr));
            let d = Pose::from_thetau(Vec3::from(dt), Vec3::from(dr));
            prop_assume!(d.translation.norm() > 0.05);
            let f = TensorFeatures::from_poses(&c, &d);
            let dn = d.translation.norm();
            let p = pose_from_tensor(&f, &d.rotation_matrix(), &(d.translation / dn));
            prop_assert!((p.translation - c.translation / dn).norm() < 1e-9);
            prop_assert!(geometry::thetau_of(&(p.rotation.inverse() * c.rotation)).norm() < 1e-9);
        }
    }

    #[test]
    fn zero_twist_at_the_goal_and_pose_direction_elsewhere() {
        let start = Pose::from_thetau(Vec3::new(0.2, -0.1, -0.25), Vec3::new(0.1, -0.2, 0.3));
        let s = SetUp::table1(&start);
        let mut law = TensorPbvs::new(&s.context(false), &TensorPbvsParams::default()).unwrap();
        // At the start the rotation is exact and the translation is parallel to the truth.
        let est = law.estimate(&image(&start, &s.points)).unwrap();
        assert!(geometry::thetau_of(&(est.rotation.inverse() * start.rotation)).norm() < 1e-8);
        let direction = est.translation.normalize();
        assert!(direction.dot(&start.translation.normalize()) > 1.0 - 1e-9);
        let step = step_at(&mut law, &Pose::identity(), &s.points).unwrap();
        assert!(step.error_norm < 1e-8 && step.twist.to_vector6().norm() < 1e-8);
    }
}
