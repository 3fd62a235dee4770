//! Method 2 of §6.1: servoing on all 27 elements of the normalized tensor T(t) (§2.3):
//! s = [T(11); T(12); …; T(33)] (eq. 4), ṡ = L [v; ω] (eq. 8) with
//! L(jl) = [dR*(lj)/d̂* I₃, [T(jl)]×] (eq. 7 and 9 for the normalized tensor of eq. 25, whose rate
//! is eq. 28), and [v; ω] = −k L⁺ (s − s_d) (eq. 10). The distance d* = ‖dt*‖ that the
//! normalization hides is replaced by a constant approximation d̂* (0.4 m in §6.1).

use super::tensor_tracking::TensorTracker;
use super::{baseline_controller, gains_of, LawCore, NormalEquations};
use crate::{
    Measurement, ReferenceViewParams, SetupContext, SetupError, StepError, TensorFeatures,
};
use geometry::{skew, Mat3, Twist};
use nalgebra::Vector6;
use serde::{Deserialize, Serialize};

/// The `[all-tensor]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AllTensorParams {
    /// The gain k of eq. (10) (1/s).
    pub lambda: f64,
    /// The approximation d̂* of d* (metres) in L (§6.1 uses 0.4).
    pub d_star: f64,
    /// The task is converged when ‖s − s_d‖ falls below this.
    pub stop_error: f64,
    /// Warm-start the tensor estimation with the previous step's tensor.
    pub warm_start: bool,
    /// Placement of the reference view (Algorithm 1).
    #[serde(deserialize_with = "crate::table")]
    pub reference: ReferenceViewParams,
}

impl Default for AllTensorParams {
    fn default() -> Self {
        AllTensorParams {
            lambda: 0.5,
            d_star: 0.4,
            stop_error: 2e-5,
            warm_start: true,
            reference: Default::default(),
        }
    }
}

gains_of!(AllTensorParams, d_star; reference);

/// The three rows of L(jl) = [dR*(lj)/d̂* I₃, [T(jl)]×] (eq. 7, 0-based j, l).
pub fn tensor_interaction(
    f: &TensorFeatures,
    dr_star: &Mat3,
    d_star: f64,
    j: usize,
    l: usize,
) -> [Vector6<f64>; 3] {
    let tx = skew(&f.t_col(j, l));
    let a = dr_star[(l, j)] / d_star;
    std::array::from_fn(|k| {
        let mut row = Vector6::zeros();
        row[k] = a;
        row.fixed_rows_mut::<3>(3).copy_from(&tx.row(k).transpose());
        row
    })
}

/// Method 2: IBVS-like control on the 27 normalized tensor elements.
#[derive(Debug, Clone)]
pub struct AllTensorLaw {
    core: LawCore,
    d_star: f64,
    tracker: TensorTracker,
}

impl AllTensorLaw {
    /// Method 2 from the images of `ctx` (Algorithm 1 places the reference view).
    pub fn new(ctx: &SetupContext, params: &AllTensorParams) -> Result<Self, SetupError> {
        params.validate()?;
        let tracker = TensorTracker::new(ctx, &params.reference, params.warm_start)?;
        let mut notes = tracker.reference.report.notes.clone();
        notes.push(format!(
            "all-tensor: L uses the approximation d* ≈ {} m",
            params.d_star
        ));
        Ok(AllTensorLaw {
            core: LawCore::new(params.gains(), tracker.len(), 27, notes),
            d_star: params.d_star,
            tracker,
        })
    }

    /// [v; ω] = −k L⁺ (s − s_d) (eq. 10) on the 27 elements of the normalized tensor.
    fn task(&mut self, m: &Measurement) -> Result<Twist, StepError> {
        let f = self.tracker.features(m.points)?;
        let desired = self.tracker.reference.desired_features;
        let dr_star = self.tracker.dr_star();
        let mut ne = NormalEquations::new();
        for j in 0..3 {
            for l in 0..3 {
                let rows = tensor_interaction(&f, &dr_star, self.d_star, j, l);
                let e = f.t_col(j, l) - desired.t_col(j, l);
                for k in 0..3 {
                    ne.add_row(&rows[k], e[k]);
                    // s of eq. (4): T(jl) stacked, index 9j + 3l + k.
                    self.core.task_error[9 * j + 3 * l + k] = e[k];
                }
            }
        }
        let x = ne.pinv_solve()? * (-self.core.gains.lambda);
        Ok(Twist::from_vector6(&x))
    }
}

baseline_controller!(AllTensorLaw, "all-tensor");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{servo_from, step_at, SetUp};
    use geometry::{Pose, Vec3};

    fn setup() -> (AllTensorLaw, Vec<Vec3>, Pose) {
        let start = Pose::from_thetau(Vec3::new(0.2, -0.1, -0.25), Vec3::new(0.1, -0.2, 0.3));
        let s = SetUp::table1(&start);
        let law = AllTensorLaw::new(&s.context(false), &AllTensorParams::default()).unwrap();
        (law, s.points, start)
    }

    #[test]
    fn zero_error_and_twist_at_the_goal() {
        let (mut law, pts, _) = setup();
        let step = step_at(&mut law, &Pose::identity(), &pts).unwrap();
        assert!(step.error_norm < 1e-9, "{}", step.error_norm);
        assert!(step.twist.to_vector6().norm() < 1e-8);
    }

    proptest::proptest! {
        /// With d̂* = d*, L(jl) [v; ω] is the rate of T(jl) along the camera motion: a finite
        /// difference of eq. (26).
        #[test]
        fn interaction_matches_finite_difference(v in proptest::array::uniform3(-1.0..1.0f64), w in proptest::array::uniform3(-1.0..1.0f64)) {
            let (law, _, start) = setup();
            let d_from_star = law.tracker.reference.desired_from_reference;
            let c_from_star = start.inverse().compose(&d_from_star);
            let f0 = TensorFeatures::from_poses(&c_from_star, &d_from_star);
            let tw = Twist::new(Vec3::from(v), Vec3::from(w));
            let h = 1e-7;
            let c1 = Pose::exp(&tw, h).inverse().compose(&c_from_star);
            let f1 = TensorFeatures::from_poses(&c1, &d_from_star);
            let d = d_from_star.translation.norm();
            for j in 0..3 {
                for l in 0..3 {
                    let rows = tensor_interaction(&f0, &d_from_star.rotation_matrix(), d, j, l);
                    let fd = (f1.t_col(j, l) - f0.t_col(j, l)) / h;
                    for k in 0..3 {
                        proptest::prop_assert!((rows[k].dot(&tw.to_vector6()) - fd[k]).abs() < 1e-5);
                    }
                }
            }
        }
    }

    #[test]
    fn converges_from_a_moderate_displacement() {
        let (mut law, pts, start) = setup();
        let pose = servo_from(&mut law, &start, &pts, 1500);
        let (t, r) = (pose.translation.norm(), pose.thetau().norm());
        assert!(t < 1e-3 && r < 1e-3, "{pose:?}");
    }
}
