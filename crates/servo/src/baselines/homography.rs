//! Method 1 of §6.1: homography-based servoing with one point and homography elements
//! (Benhimane and Malis 2007; Silveira and Malis 2012, the feature-based form of their task
//! function), with no metric information:
//!
//! e_ν = (H − I) m*_p  (= (Z_p/Z*_p) m_p − m*_p for the point p of the plane seen at m*_p),
//! e_ω = vex(H − Hᵀ)   (= 2 sin θ u + n* × ᶜt_d / d* for ᶜR_d = exp(θ[u]×)),
//! v = λ e_ν, ω = λ_ω e_ω,
//!
//! where H = ᶜR_d + ᶜt_d n*ᵀ/d* maps the desired image to the current one. For non-planar
//! points H is the homography of the virtual plane through three points
//! ([`super::virtual_plane`], plane + parallax), and m*_p the centroid of the desired image (a
//! virtual point of that plane, as Benhimane and Malis take the target's centre).
//!
//! Near the goal (H ≈ I + [θu]× + ᶜt_d n*ᵀ/d*) the loop is ṫ = −λ (t/Z*_p + θu × m*_p),
//! θu̇ = −λ_ω (2θu + n* × t/d*): stable, but for m*_p ≈ n* ≈ z the (t_x, θu_y) block has the
//! eigenvalues of [[λ/d*, λ], [λ_ω/d*, 2λ_ω]], about 0.96/s and 0.16/s with the defaults and
//! d* ≈ 0.8 m, so the law is slow to settle.
//! (Silveira and Malis write H for the inverse mapping, hence their −λ.) The signs make the
//! error dynamics stable at the goal: under a pure translation ė_ν = −v/Z*, under a pure
//! rotation θ̇ = −2λ_ω sin θ. Translation and rotation are coupled in e, which is why §6.1 sees
//! superfluous motion.

use super::virtual_plane::VirtualPlane;
use super::{baseline_controller, gains_of, vex_antisymmetric, LawCore};
use crate::{Measurement, SetupContext, SetupError, StepError};
use geometry::{Mat3, Twist, Vec3};
use serde::{Deserialize, Serialize};

/// The `[homography]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HomographyParams {
    /// The translation gain λ of v = λ e_ν (1/s).
    pub lambda: f64,
    /// The rotation gain λ_ω of ω = λ_ω e_ω (1/s). e_ω ≈ 2θu near the goal, so the default
    /// λ/2 gives the rotation the same rate as the other laws (§6.1 tunes the gains so that the
    /// methods start with similar control amplitudes).
    pub lambda_w: f64,
    /// The task is converged when ‖[e_ν; e_ω]‖ falls below this.
    pub stop_error: f64,
}

impl Default for HomographyParams {
    fn default() -> Self {
        HomographyParams {
            lambda: 0.5,
            lambda_w: 0.25,
            stop_error: 1e-4,
        }
    }
}

gains_of!(HomographyParams, lambda_w);

/// Method 1.
#[derive(Debug, Clone)]
pub struct HomographyLaw {
    core: LawCore,
    /// λ_ω.
    lambda_w: f64,
    plane: VirtualPlane,
    /// m*_p: the centroid of the desired image (a virtual point of the plane).
    control_point: Vec3,
}

impl HomographyLaw {
    /// Method 1 from the desired image of `ctx`.
    pub fn new(ctx: &SetupContext, params: &HomographyParams) -> Result<Self, SetupError> {
        params.validate()?;
        let plane = VirtualPlane::new(ctx.desired)?;
        let [i0, i1, i2] = plane.plane;
        let notes = vec![format!(
            "homography: control point at the centroid of the desired image, virtual plane through points {i0}, {i1}, {i2}"
        )];
        let control_point =
            ctx.desired.iter().map(|m| m / m.z).sum::<Vec3>() / ctx.desired.len() as f64;
        Ok(HomographyLaw {
            core: LawCore::new(params.gains(), plane.len(), 6, notes),
            lambda_w: params.lambda_w,
            plane,
            control_point,
        })
    }

    /// e = [e_ν; e_ω] of a homography.
    pub fn task_error(&self, h: &Mat3) -> [f64; 6] {
        let ev = (h - Mat3::identity()) * self.control_point;
        let ew = vex_antisymmetric(h);
        [ev.x, ev.y, ev.z, ew.x, ew.y, ew.z]
    }

    /// v = λ e_ν, ω = λ_ω e_ω.
    fn task(&mut self, m: &Measurement) -> Result<Twist, StepError> {
        let h = self.plane.homography(m.points)?;
        let e = self.task_error(&h);
        self.core.task_error.copy_from_slice(&e);
        Ok(Twist::new(
            Vec3::new(e[0], e[1], e[2]) * self.core.gains.lambda,
            Vec3::new(e[3], e[4], e[5]) * self.lambda_w,
        ))
    }
}

baseline_controller!(HomographyLaw, "homography");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{servo_from, step_at, SetUp};
    use crate::Controller;
    use geometry::Pose;

    fn build(s: &SetUp) -> HomographyLaw {
        let params = HomographyParams {
            stop_error: 1e-7,
            ..Default::default()
        };
        HomographyLaw::new(&s.context(false), &params).unwrap()
    }

    #[test]
    fn zero_error_and_twist_at_the_goal() {
        let s = SetUp::table1(&Pose::identity());
        let step = step_at(&mut build(&s), &Pose::identity(), &s.points).unwrap();
        assert!(step.error_norm < 1e-9 && step.twist.to_vector6().norm() < 1e-9);
    }

    /// e_ν is the one-point form (Z/Z*) m − m* of the control point: the point of the virtual
    /// plane seen at the centroid of the desired image.
    #[test]
    fn translation_error_is_the_scaled_point() {
        let s = SetUp::table1(&Pose::identity());
        let mut law = build(&s);
        let d_from_c = Pose::from_thetau(Vec3::new(0.05, -0.03, 0.1), Vec3::new(0.1, 0.05, -0.1));
        step_at(&mut law, &d_from_c, &s.points).unwrap();
        let [a, b, c] = law.plane.plane.map(|i| s.points[i]);
        let n = (b - a).cross(&(c - a));
        let m_star = law.control_point;
        let x_star = m_star * (n.dot(&a) / n.dot(&m_star));
        let xc = d_from_c.inverse().transform(&x_star);
        let expect = xc / x_star.z - m_star;
        let e = law.error();
        assert!((Vec3::new(e[0], e[1], e[2]) - expect).norm() < 1e-8);
    }

    /// The linearised closed loop is stable: the error shrinks from a small displacement.
    #[test]
    fn converges_from_a_small_displacement() {
        let s = SetUp::table1(&Pose::identity());
        let start = Pose::from_thetau(Vec3::new(0.05, -0.03, 0.1), Vec3::new(0.1, 0.05, -0.1));
        let pose = servo_from(&mut build(&s), &start, &s.points, 3000);
        let (t, r) = (pose.translation.norm(), pose.thetau().norm());
        assert!(t < 1e-4 && r < 1e-4, "{pose:?}");
    }
}
