//! Position-based visual servoing (Chaumette and Hutchinson 2006, §V; Wilson et al. 1996) on
//! (t, θu): the pose ᵈM_c is estimated each step from the measured points and the known 3-D
//! model in the desired frame (DLT at the first step, then Gauss–Newton warm-started from the
//! previous pose, like ViSP's vpPose DEMENTHON_VIRTUAL_VS then VIRTUAL_VS), and ViSP's PBVS
//! with vpFeatureTranslation(cdMc) + vpFeatureThetaU(cdRc) gives v = −λ ᵈR_cᵀ ᵈt_c, ω = −λ θu
//! (see [`super::pbvs_twist`]).

use super::{baseline_controller, pbvs_twist, GainParams, LawCore};
use crate::{Measurement, SetupContext, SetupError, StepError};
use geometry::{dlt_pose, refine_pose, Pose, Twist, Vec3};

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
        let model = ctx.model_points.ok_or_else(|| SetupError::Degenerate {
            reason: "pbvs needs the 3-D model of the points in the desired frame".into(),
        })?;
        if model.len() != ctx.desired.len() {
            return Err(SetupError::Degenerate {
                reason: format!(
                    "pbvs: {} model points for {} image points",
                    model.len(),
                    ctx.desired.len()
                ),
            });
        }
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

    /// The twist of ViSP's PBVS on the estimated pose; the task error is [ᵈt_c; θu].
    fn task(&mut self, m: &Measurement) -> Result<Twist, StepError> {
        let desired_from_current = self.estimate(m.points)?;
        let (twist, e) = pbvs_twist(&desired_from_current, self.core.gains.lambda);
        self.core.task_error.copy_from_slice(&e);
        Ok(twist)
    }
}

baseline_controller!(Pbvs, "pbvs");

#[cfg(test)]
mod tests {
    use super::super::pbvs_twist;
    use super::*;
    use crate::testing::*;
    use crate::Controller;
    use geometry::Camera;

    #[test]
    fn pose_is_recovered_and_twist_is_the_closed_form() {
        let pts = table1_scene();
        let cam = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
        let start = Pose::from_thetau(Vec3::new(0.1, -0.05, -0.2), Vec3::new(0.2, -0.1, 0.3));
        let init: Vec<Vec3> = pts.iter().map(|x| project(&start, x)).collect();
        let des: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
        let ctx = SetupContext {
            camera: &cam,
            initial: &init,
            desired: &des,
            desired_depths: None,
            model_points: Some(&pts),
        };
        let mut law = Pbvs::new(&ctx, &GainParams::default()).unwrap();
        let s = law
            .step(&Measurement::points(&image(&start, &pts)), 0.033)
            .unwrap();
        let (expected, _) = pbvs_twist(&start, 0.5);
        assert!((s.twist.to_vector6() - expected.to_vector6()).norm() < 1e-10);
        // At the goal: zero error, zero twist.
        let s = law
            .step(&Measurement::points(&image(&Pose::identity(), &pts)), 0.033)
            .unwrap();
        assert!(s.error_norm < 1e-10 && s.twist.to_vector6().norm() < 1e-10);
    }

    #[test]
    fn model_is_required() {
        let pts = table1_scene();
        let cam = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
        let des: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
        let ctx = SetupContext {
            camera: &cam,
            initial: &des,
            desired: &des,
            desired_depths: None,
            model_points: None,
        };
        assert!(Pbvs::new(&ctx, &GainParams::default()).is_err());
    }
}
