//! Classic image-based visual servoing on every point (Chaumette and Hutchinson 2006, eq. 3–5
//! and 11), as ViSP's vpServo (EYEINHAND_CAMERA) with vpFeaturePoint features:
//! e = s − s* with s = (x₁, y₁, …, x_n, y_n) in normalized coordinates, v = −λ L̂⁺ e, where L̂ is
//! the interaction matrix at the current points with the true depths (ViSP's CURRENT, the
//! default), at the current points with the desired depths, or ViSP's MEAN ½(L + L*).

use super::{baseline_controller, gains_of, point_interaction, LawCore, NormalEquations};
use crate::{Measurement, SetupContext, SetupError, StepError};
use geometry::{Twist, Vec3};
use serde::{Deserialize, Serialize};

/// Which depths the interaction matrix uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DepthMode {
    /// L(s, Z) with the true current depths (a simulator provides them): ViSP's CURRENT.
    Current,
    /// L(s, Z*) at the current points with the desired depths.
    Desired,
    /// ½ (L(s, Z) + L(s*, Z*)): ViSP's MEAN.
    Mean,
}

/// The `[ibvs]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IbvsParams {
    /// The gain λ of v = −λ L̂⁺ e (1/s).
    pub lambda: f64,
    /// Which depths the interaction matrix uses.
    pub depth: DepthMode,
    /// The task is converged when ‖e‖ (normalized coordinates) falls below this.
    pub stop_error: f64,
}

impl Default for IbvsParams {
    fn default() -> Self {
        IbvsParams {
            lambda: 0.5,
            depth: DepthMode::Current,
            stop_error: 1e-5,
        }
    }
}

gains_of!(IbvsParams);

/// IBVS on all points. Steps without allocating.
#[derive(Debug, Clone)]
pub struct Ibvs {
    core: LawCore,
    depth: DepthMode,
    desired: Vec<Vec3>,
    desired_depths: Option<Vec<f64>>,
}

impl Ibvs {
    /// IBVS on the desired image of `ctx` (and its desired depths, for `desired` and `mean`).
    pub fn new(ctx: &SetupContext, params: &IbvsParams) -> Result<Self, SetupError> {
        params.validate()?;
        let n = ctx.desired.len();
        if n < 3 {
            return Err(SetupError::Degenerate {
                reason: format!(
                    "ibvs needs at least 3 points to control 6 degrees of freedom (got {n})"
                ),
            });
        }
        let desired_depths = match (params.depth, ctx.desired_depths) {
            (DepthMode::Current, _) => None,
            (_, Some(z)) if z.len() == n && z.iter().all(|z| z.is_finite() && *z > 0.0) => {
                Some(z.to_vec())
            }
            (_, Some(_)) => {
                return Err(SetupError::Degenerate {
                    reason: "ibvs: the desired depths must be one positive finite value per point"
                        .into(),
                })
            }
            (_, None) => return Err(SetupError::Degenerate {
                reason:
                    "ibvs with depth = \"desired\" or \"mean\" needs the desired depths of the points"
                        .into(),
            }),
        };
        Ok(Ibvs {
            core: LawCore::new(params.gains(), n, 2 * n, Vec::new()),
            depth: params.depth,
            desired: ctx.desired.iter().map(|m| m / m.z).collect(),
            desired_depths,
        })
    }

    /// v = −λ L̂⁺ e on the measured points (a point not measured has no row and zero error).
    fn task(&mut self, m: &Measurement) -> Result<Twist, StepError> {
        let n = self.desired.len();
        let current_depths = match (self.depth, m.depths) {
            (DepthMode::Desired, _) => None,
            (_, Some(z)) if z.len() == n => Some(z),
            (_, _) => return Err(StepError::Degenerate {
                reason:
                    "ibvs with depth = \"current\" or \"mean\" needs the current depths of the points"
                        .into(),
            }),
        };
        // The mode's depths have one entry per point: checked above and at construction.
        let z_now: &[f64] = current_depths.unwrap_or(&[]);
        let z_star: &[f64] = self.desired_depths.as_deref().unwrap_or(&[]);
        let mut ne = NormalEquations::new();
        let mut used = 0;
        for i in 0..n {
            let Some(p) = m.points[i] else {
                // A point not measured contributes neither a row nor an error.
                self.core.task_error[2 * i] = 0.0;
                self.core.task_error[2 * i + 1] = 0.0;
                continue;
            };
            let (x, y) = (p.x / p.z, p.y / p.z);
            let d = self.desired[i];
            let e = [x - d.x, y - d.y];
            let rows = match self.depth {
                DepthMode::Current => point_interaction(x, y, z_now[i]),
                DepthMode::Desired => point_interaction(x, y, z_star[i]),
                DepthMode::Mean => {
                    let a = point_interaction(x, y, z_now[i]);
                    let b = point_interaction(d.x, d.y, z_star[i]);
                    [(a[0] + b[0]) * 0.5, (a[1] + b[1]) * 0.5]
                }
            };
            if !rows.iter().all(|r| r.iter().all(|v| v.is_finite())) {
                return Err(StepError::NonFinite {
                    what: "the interaction matrix (depth ≤ 0?)",
                });
            }
            ne.add_row(&rows[0], e[0]);
            ne.add_row(&rows[1], e[1]);
            self.core.task_error[2 * i] = e[0];
            self.core.task_error[2 * i + 1] = e[1];
            used += 1;
        }
        if used < 3 {
            return Err(StepError::TooFewPoints {
                needed: 3,
                got: used,
            });
        }
        let x = ne.pinv_solve()? * (-self.core.gains.lambda);
        Ok(Twist::from_vector6(&x))
    }
}

baseline_controller!(Ibvs, "ibvs");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{depths, image, step_at, SetUp};
    use crate::Controller;
    use geometry::Pose;

    fn build(depth: DepthMode, initial: &Pose) -> (Ibvs, Vec<Vec3>) {
        let s = SetUp::table1(initial);
        let p = IbvsParams {
            depth,
            ..Default::default()
        };
        (Ibvs::new(&s.context(true), &p).unwrap(), s.points)
    }

    #[test]
    fn zero_error_and_twist_at_the_goal() {
        for mode in [DepthMode::Current, DepthMode::Desired, DepthMode::Mean] {
            let (mut law, pts) = build(mode, &Pose::identity());
            let s = step_at(&mut law, &Pose::identity(), &pts).unwrap();
            assert!(s.error_norm < 1e-15);
            assert!(s.twist.to_vector6().norm() < 1e-15);
            assert_eq!(s.status, crate::Status::Converged);
        }
    }

    /// Near the goal the closed loop decreases the error as ė = −λ e (L̂⁺L = I).
    #[test]
    fn error_decays_exponentially_near_the_goal() {
        let start = Pose::from_thetau(Vec3::new(0.01, -0.02, 0.01), Vec3::new(0.01, 0.0, -0.02));
        let (mut law, pts) = build(DepthMode::Current, &start);
        let (mut pose, dt) = (start, 0.01);
        let mut norms = Vec::new();
        for _ in 0..50 {
            let (img, z) = (image(&pose, &pts), depths(&pose, &pts));
            let m = Measurement {
                points: &img,
                depths: Some(&z),
            };
            let s = law.step(&m, dt).unwrap();
            norms.push(s.error_norm);
            pose = pose.compose(&Pose::exp(&s.twist, dt));
        }
        let rate = (norms[49] / norms[0]).ln() / (49.0 * dt);
        assert!((rate + 0.5).abs() < 0.02, "decay rate {rate}");
    }

    /// A point that is not measured drops out of the task; the others still give the
    /// pseudo-inverse solution of their own rows.
    #[test]
    fn missing_points_drop_out() {
        let start = Pose::from_thetau(Vec3::new(0.05, -0.02, 0.1), Vec3::new(0.05, 0.0, -0.1));
        let (mut law, pts) = build(DepthMode::Current, &start);
        let z = depths(&start, &pts);
        let mut img = image(&start, &pts);
        img[4] = None;
        let m = Measurement {
            points: &img,
            depths: Some(&z),
        };
        let s = law.step(&m, 0.033).unwrap();
        assert!(s.twist.is_finite());
        assert_eq!(&law.error()[8..10], &[0.0, 0.0]);
        // The same as an IBVS built on the other eight points only.
        let keep: Vec<usize> = (0..9).filter(|&i| i != 4).collect();
        let eight_points: Vec<Vec3> = keep.iter().map(|&i| pts[i]).collect();
        let eight_setup = SetUp::new(eight_points, &Pose::identity());
        let mut eight = Ibvs::new(&eight_setup.context(false), &IbvsParams::default()).unwrap();
        let img8: Vec<Option<Vec3>> = keep.iter().map(|&i| img[i]).collect();
        let z8: Vec<f64> = keep.iter().map(|&i| z[i]).collect();
        let m8 = Measurement {
            points: &img8,
            depths: Some(&z8),
        };
        let s8 = eight.step(&m8, 0.033).unwrap();
        assert!((s.twist.to_vector6() - s8.twist.to_vector6()).norm() < 1e-14);
        // Fewer than three points cannot fix six degrees of freedom.
        let few: Vec<Option<Vec3>> = img
            .iter()
            .enumerate()
            .map(|(i, m)| if i < 2 { *m } else { None })
            .collect();
        let m = Measurement {
            points: &few,
            depths: Some(&z),
        };
        assert!(matches!(
            law.step(&m, 0.033),
            Err(StepError::TooFewPoints { needed: 3, got: 2 })
        ));
    }

    #[test]
    fn current_depths_are_required() {
        let (mut law, pts) = build(DepthMode::Current, &Pose::identity());
        let img = image(&Pose::identity(), &pts);
        assert!(law.step(&Measurement::points(&img), 0.033).is_err());
        let (mut law, _) = build(DepthMode::Desired, &Pose::identity());
        assert!(law.step(&Measurement::points(&img), 0.033).is_ok());
    }
}
