//! Method 4 of §6.1: 2.5-D visual servoing (Malis, Chaumette and Boudet 1999; Malis and
//! Chaumette 2000), in ViSP's form (vpFeaturePoint + vpFeatureDepth + vpFeatureThetaU(cdRc)):
//! e = [x − x*, y − y*, log(Z/Z*), θu(ᵈR_c)] for one reference point, L = [L_x; L_y; L_logZ;
//! [0, Lω]] at the current point with Z = (Z/Z*) Z*, and [v; ω] = −λ L⁺ e.
//!
//! The rotation and the depth ratio come each step from the Euclidean homography of a virtual
//! plane through three of the points ([`super::virtual_plane`]: plane + parallax with the
//! epipole of the essential matrix, valid for non-planar points), not from a DLT homography of
//! all points (valid only for a planar scene). With n* the plane's normal in Fd, every a ⊥ n*
//! has H a = ᶜR_d a, so ᶜR_d = [Ha, Hb, Ha × Hb] [a, b, n*]ᵀ (projected onto SO(3)) for an
//! orthonormal basis (a, b, n*); and Z/Z* = (H m*)_z for the reference point, which lies on the
//! plane. Like the ViSP reference, n* and Z* of the reference point are taken from the 3-D model
//! of the points in the desired frame.

use super::virtual_plane::VirtualPlane;
use super::{
    baseline_controller, log_depth_interaction, model_points, point_interaction,
    thetau_interaction, GainParams, LawCore, NormalEquations,
};
use crate::{Measurement, SetupContext, SetupError, StepError};
use geometry::{nearest_rotation, thetau_of, Mat3, Twist, Vec3};
use nalgebra::Vector6;

/// 2.5-D visual servoing with the virtual-plane homography.
#[derive(Debug, Clone)]
pub struct TwoHalfD {
    core: LawCore,
    plane: VirtualPlane,
    /// Orthonormal basis (a, b, n*) of Fd with n* the virtual plane's normal.
    basis: Mat3,
    /// Z* of the reference point (metres).
    z_star: f64,
}

impl TwoHalfD {
    /// 2.5-D servoing from the images and the 3-D model of `ctx` (the `["2.5d"]` table's gains).
    pub fn new(ctx: &SetupContext, params: &GainParams) -> Result<Self, SetupError> {
        params.validate()?;
        let model = model_points(
            ctx,
            "2.5d",
            "2.5d needs the normal of its virtual plane and the desired depth of its reference point (the 3-D model in the desired frame)",
        )?;
        let plane = VirtualPlane::new(ctx.desired)?;
        let [i0, i1, i2] = plane.plane;
        let (p0, p1, p2) = (model[i0], model[i1], model[i2]);
        let mut n = (p1 - p0).cross(&(p2 - p0));
        if n.norm() < 1e-12 {
            return Err(SetupError::Degenerate {
                reason: "2.5d: the three plane points are collinear in the model".into(),
            });
        }
        n = n.normalize();
        if n.dot(&p0) < 0.0 {
            n = -n;
        }
        // Any unit a ⊥ n*, then b = n* × a.
        let helper = if n.x.abs() < 0.9 {
            Vec3::x()
        } else {
            Vec3::y()
        };
        let a = n.cross(&helper).normalize();
        let b = n.cross(&a);
        let z_star = p0.z;
        if !(z_star.is_finite() && z_star > 0.0) {
            return Err(SetupError::Degenerate {
                reason: "2.5d: the reference point must be in front of the desired camera".into(),
            });
        }
        let notes = vec![format!(
            "2.5d: reference point {i0}, virtual plane through points {i0}, {i1}, {i2} (plane + parallax homography)"
        )];
        Ok(TwoHalfD {
            core: LawCore::new(*params, plane.len(), 6, notes),
            plane,
            basis: Mat3::from_columns(&[a, b, n]),
            z_star,
        })
    }

    /// The reference point of the law (its id).
    pub fn reference_point(&self) -> usize {
        self.plane.plane[0]
    }

    /// ᶜR_d and Z/Z* of the reference point from the current image.
    pub fn rotation_and_depth_ratio(
        &mut self,
        points: &[Option<Vec3>],
    ) -> Result<(Mat3, f64), StepError> {
        let h = self.plane.homography(points)?;
        let (a, b) = (self.basis.column(0), self.basis.column(1));
        let (ha, hb) = (h * a, h * b);
        let image = Mat3::from_columns(&[ha, hb, ha.cross(&hb)]);
        let r = nearest_rotation(&(image * self.basis.transpose()));
        let ratio = (h * self.plane.desired(self.reference_point())).z;
        if !(ratio.is_finite() && ratio > 0.0) {
            return Err(StepError::Degenerate {
                reason: format!("2.5d: the estimated depth ratio Z/Z* = {ratio} is not positive"),
            });
        }
        Ok((*r.matrix(), ratio))
    }

    /// [v; ω] = −λ L⁺ e on the reference point, its depth ratio and θu.
    fn task(&mut self, m: &Measurement) -> Result<Twist, StepError> {
        let (c_from_d, ratio) = self.rotation_and_depth_ratio(m.points)?;
        let i0 = self.reference_point();
        let p = m.points[i0].ok_or(StepError::TooFewPoints { needed: 1, got: 0 })?;
        let (x, y) = (p.x / p.z, p.y / p.z);
        let d = self.plane.desired(i0);
        let z = ratio * self.z_star;
        let tu = thetau_of(&nalgebra::Rotation3::from_matrix_unchecked(
            c_from_d.transpose(),
        ));
        let e = [x - d.x, y - d.y, ratio.ln(), tu.x, tu.y, tu.z];
        let [lx, ly] = point_interaction(x, y, z);
        let lz = log_depth_interaction(x, y, z);
        let lw = thetau_interaction(&tu);
        let mut ne = NormalEquations::new();
        ne.add_row(&lx, e[0]);
        ne.add_row(&ly, e[1]);
        ne.add_row(&lz, e[2]);
        for k in 0..3 {
            let row = Vector6::new(0.0, 0.0, 0.0, lw[(k, 0)], lw[(k, 1)], lw[(k, 2)]);
            ne.add_row(&row, e[3 + k]);
        }
        let xi = ne.pinv_solve()? * (-self.core.gains.lambda);
        self.core.task_error.copy_from_slice(&e);
        Ok(Twist::from_vector6(&xi))
    }
}

baseline_controller!(TwoHalfD, "2.5d");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{image, step_at, table1_scene, SetUp};
    use geometry::Pose;
    use proptest::prelude::*;

    fn build(s: &SetUp) -> TwoHalfD {
        TwoHalfD::new(&s.context(true), &GainParams::default()).unwrap()
    }

    proptest! {
        /// Rotation and depth ratio are exact on noise-free non-planar points.
        #[test]
        fn rotation_and_ratio_are_exact(t in prop::array::uniform3(-0.3..0.3f64), tu in prop::array::uniform3(-0.6..0.6f64)) {
            let pts = table1_scene();
            let d_from_c = Pose::from_thetau(Vec3::from(t), Vec3::from(tu));
            prop_assume!(pts.iter().all(|x| d_from_c.inverse().transform(x).z > 0.2));
            let mut law = build(&SetUp::table1(&Pose::identity()));
            let (r, ratio) = law.rotation_and_depth_ratio(&image(&d_from_c, &pts)).unwrap();
            let truth = d_from_c.inverse();
            prop_assert!((r - truth.rotation_matrix()).norm() < 1e-7);
            let i0 = law.reference_point();
            let z = truth.transform(&pts[i0]).z;
            prop_assert!((ratio - z / pts[i0].z).abs() < 1e-7);
        }
    }

    #[test]
    fn zero_error_and_twist_at_the_goal() {
        let s = SetUp::table1(&Pose::identity());
        let step = step_at(&mut build(&s), &Pose::identity(), &s.points).unwrap();
        assert!(step.error_norm < 1e-9 && step.twist.to_vector6().norm() < 1e-9);
    }
}
