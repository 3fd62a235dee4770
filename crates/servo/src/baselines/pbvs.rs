//! Position-based visual servoing (Chaumette and Hutchinson 2006, §V; Wilson et al. 1996) on
//! (t, θu): the pose ᵈM_c is estimated each step from the measured points and the known 3-D
//! model in the desired frame (DLT at the first step, then Gauss–Newton warm-started from the
//! previous pose, like ViSP's vpPose DEMENTHON_VIRTUAL_VS then VIRTUAL_VS), and ViSP's PBVS
//! with vpFeatureTranslation(cdMc) + vpFeatureThetaU(cdRc) gives v = −λ ᵈR_cᵀ ᵈt_c, ω = −λ θu
//! (see [`super::pbvs_twist`]).

use super::{baseline_controller, model_points, GainParams, LawCore};
use crate::{SetupContext, SetupError, StepError};
use geometry::{dlt_pose, refine_pose, Pose, Vec3};

/// Most Gauss–Newton iterations of one pose estimate (it stops at a 1e-13 update).
const REFINE_ITERATIONS: usize = 50;

/// PBVS from an estimated pose.
#[derive(Debug, Clone)]
pub struct Pbvs {
    core: LawCore,
    model: Vec<Vec3>,
    /// ᶜM_d of the last step (the warm start of the next estimate).
    last: Option<Pose>,
}

impl Pbvs {
    /// PBVS on the 3-D model of `ctx` (the `[pbvs]` table's gains).
    pub fn new(ctx: &SetupContext, params: &GainParams) -> Result<Self, SetupError> {
        params.validate()?;
        let model = model_points(
            ctx,
            "pbvs",
            "pbvs needs the 3-D model of the points in the desired frame",
        )?;
        // The DLT must work on the initial image, or the first step would fail.
        let initial: Vec<Option<Vec3>> = ctx.initial.iter().copied().map(Some).collect();
        dlt_pose(model, &initial, None).map_err(|e| SetupError::Degenerate {
            reason: format!("pbvs: {e}"),
        })?;
        let notes = vec!["pbvs: pose by DLT (first step) then Gauss–Newton on the reprojection error, warm-started".into()];
        Ok(Pbvs {
            core: LawCore::new(*params, model.len(), 6, notes),
            model: model.to_vec(),
            last: None,
        })
    }

    /// ᵈM_c estimated from the measured points.
    pub fn estimate(&mut self, points: &[Option<Vec3>]) -> Result<Pose, StepError> {
        let start = match self.last {
            Some(p) => p,
            None => dlt_pose(&self.model, points, None)?,
        };
        let (current_from_desired, _) =
            refine_pose(&self.model, points, None, &start, REFINE_ITERATIONS)?;
        self.last = Some(current_from_desired);
        Ok(current_from_desired.inverse())
    }
}

baseline_controller!(Pbvs, "pbvs", pbvs);

#[cfg(test)]
mod tests {
    use super::super::pbvs_twist;
    use super::*;
    use crate::testing::{step_at, SetUp};

    #[test]
    fn pose_is_recovered_and_twist_is_the_closed_form() {
        let start = Pose::from_thetau(Vec3::new(0.1, -0.05, -0.2), Vec3::new(0.2, -0.1, 0.3));
        let s = SetUp::table1(&start);
        let mut law = Pbvs::new(&s.context(true), &GainParams::default()).unwrap();
        let step = step_at(&mut law, &start, &s.points).unwrap();
        let (expected, _) = pbvs_twist(&start, 0.5);
        assert!((step.twist.to_vector6() - expected.to_vector6()).norm() < 1e-10);
        // At the goal: zero error, zero twist.
        let step = step_at(&mut law, &Pose::identity(), &s.points).unwrap();
        assert!(step.error_norm < 1e-10 && step.twist.to_vector6().norm() < 1e-10);
    }

    #[test]
    fn model_is_required() {
        let s = SetUp::table1(&Pose::identity());
        assert!(Pbvs::new(&s.context(false), &GainParams::default()).is_err());
    }
}
