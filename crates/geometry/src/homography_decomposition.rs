//! The decomposition of the homography induced by a plane into the motion and the plane (the
//! planar form of Algorithm 1, step 2: dRi and dti from the initial and desired images when the
//! target is a plane, where the essential matrix of eq. 12/65 is not defined).
//!
//! Two views of a plane nᵀX₁ = d (n a unit normal, d > 0 the distance from the first camera
//! centre, both in the first frame) with X₂ = R X₁ + t map points by
//!
//! m₂ ∝ H m₁,  H = R + (t/d) nᵀ                                   (Faugeras and Lustman 1988)
//!
//! The homography estimated from images is only known up to scale; the *Euclidean* homography is
//! the one with its middle singular value equal to 1 (σ₂(R + t nᵀ/d) = 1 for every R, t, n;
//! Ma, Soatto, Košecká and Sastry, *An Invitation to 3-D Vision*, 2004, Lemma 5.18), signed so
//! that m₂ᵀ H m₁ > 0 (the points in front of both cameras).
//!
//! Decomposition (Ma et al. 2004, §5.3.3, Theorem 5.19, the SVD form of Faugeras and Lustman):
//! with HᵀH = V diag(σ₁², 1, σ₃²) Vᵀ, columns v₁, v₂, v₃,
//!
//! u₁ = (√(1 − σ₃²) v₁ + √(σ₁² − 1) v₃) / √(σ₁² − σ₃²),
//! u₂ = (√(1 − σ₃²) v₁ − √(σ₁² − 1) v₃) / √(σ₁² − σ₃²),
//! Uₖ = [v₂, uₖ, v₂ × uₖ],  Wₖ = [H v₂, H uₖ, H v₂ × H uₖ],
//! Rₖ = Wₖ Uₖᵀ,  nₖ = v₂ × uₖ,  (t/d)ₖ = (H − Rₖ) nₖ,       k = 1, 2,
//!
//! and the two solutions (Rₖ, −(t/d)ₖ, −nₖ): four in all. v₂ and uₖ span the vectors whose length
//! H preserves, which R alone maps; n is normal to them. Cheirality on every point leaves two in
//! general: each point in front of the first camera, nᵀm₁ > 0 (its depth is Z₁ = d / nᵀm₁), and
//! both cameras on the same side of the plane, (R n)ᵀ m₂ > 0 (Malis and Vargas 2007, *Deeper
//! understanding of the homography decomposition for vision-based control*, INRIA RR-6303,
//! §4.1; the depth in the second view, Z₂ m₂ = Z₁ H m₁, is positive for every solution once H
//! is signed). Which of the remaining two is the scene cannot be told from two views (Faugeras
//! and Lustman 1988): a prior on the normal or a third view must decide (see `servo`'s planar
//! route of Algorithm 1).
//!
//! When σ₁ = σ₃ (= 1) the homography is a rotation: t = 0 and the plane is unobservable.

use crate::{GeometryError, Mat3, Vec3};
use nalgebra::Rotation3;

/// σ₁² − σ₃² of a Euclidean homography below this: a pure rotation (‖t‖/d ≲ 5e-7).
pub const PURE_ROTATION_TOLERANCE: f64 = 1e-12;

/// One solution (R, t/d, n) of H = R + (t/d) nᵀ, the second view relative to the first
/// (X₂ = R X₁ + t), the plane nᵀX₁ = d in the first frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarMotion {
    /// R = second_from_first rotation.
    pub rotation: Rotation3<f64>,
    /// t/d: the translation in units of the plane's distance from the first camera centre.
    pub translation: Vec3,
    /// The unit normal n of the plane in the first frame, pointing away from the first camera
    /// (nᵀX₁ = d > 0 on the plane).
    pub normal: Vec3,
    /// How many of the points given lie in front of both cameras with this solution.
    pub points_in_front: usize,
}

impl PlanarMotion {
    /// The plane's normal in the second frame, R n.
    pub fn normal_in_second(&self) -> Vec3 {
        self.rotation * self.normal
    }

    /// The plane's distance from the second camera centre in units of d: n₂ᵀX₂ = d₂ with
    /// d₂ / d = 1 + (R n)ᵀ (t/d).
    pub fn distance_ratio(&self) -> f64 {
        1.0 + self.normal_in_second().dot(&self.translation)
    }
}

/// The decomposition of a Euclidean homography.
#[derive(Debug, Clone, PartialEq)]
pub enum HomographyDecomposition {
    /// σ₁ = σ₃: H is the rotation R itself, t = 0, the plane unobservable.
    Rotation(Rotation3<f64>),
    /// The four solutions, in the order (R₁, t₁, n₁), (R₁, −t₁, −n₁), (R₂, t₂, n₂), (R₂, −t₂, −n₂)
    /// of the module doc, with their cheirality counts.
    Planar(Box<[PlanarMotion; 4]>),
}

/// The Euclidean homography of `h` (m₂ ∝ h m₁): scaled to σ₂ = 1 and signed so that
/// Σ m₂ᵀ H m₁ > 0 over the correspondences (Ma et al. 2004, Lemma 5.18 and §5.3.3).
pub fn euclidean_homography(
    h: &Mat3,
    first: &[Vec3],
    second: &[Vec3],
) -> Result<Mat3, GeometryError> {
    let sv = h.singular_values();
    let mut s = sv.as_slice().to_vec();
    s.sort_by(f64::total_cmp);
    let sigma2 = s[1];
    if !(sigma2.is_finite() && sigma2 > 1e-12 * s[2]) {
        return Err(GeometryError::Degenerate {
            reason: "homography of rank below 2: not induced by a plane".into(),
        });
    }
    let mut he = h / sigma2;
    let side: f64 = first
        .iter()
        .zip(second)
        .map(|(a, b)| b.dot(&(he * a)) / (a.norm() * b.norm()))
        .sum();
    if side < 0.0 {
        he = -he;
    }
    Ok(he)
}

/// The four solutions of H = R + (t/d) nᵀ for a Euclidean homography (module doc), each with
/// the number of correspondences (m₁, m₂) it puts in front of both cameras.
pub fn decompose_homography(
    h: &Mat3,
    first: &[Vec3],
    second: &[Vec3],
) -> Result<HomographyDecomposition, GeometryError> {
    if !h.iter().all(|x| x.is_finite()) {
        return Err(GeometryError::NonFinite { what: "homography" });
    }
    let eig = (h.transpose() * h).symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let s1 = eig.eigenvalues[order[0]];
    let s3 = eig.eigenvalues[order[2]];
    if s1 - s3 < PURE_ROTATION_TOLERANCE {
        let r = crate::pose::nearest_rotation(h);
        return Ok(HomographyDecomposition::Rotation(r));
    }
    let v = |k: usize| eig.eigenvectors.column(order[k]).into_owned();
    let (v1, v2, v3) = (v(0), v(1), v(2));
    // σ₂² = 1 for a Euclidean homography; clamp the rounding of the square roots.
    let a = (1.0 - s3).max(0.0).sqrt();
    let b = (s1 - 1.0).max(0.0).sqrt();
    let c = (s1 - s3).sqrt();
    let solution = |u: Vec3| {
        let hv2 = h * v2;
        let hu = h * u;
        let uu = Mat3::from_columns(&[v2, u, v2.cross(&u)]);
        let ww = Mat3::from_columns(&[hv2, hu, hv2.cross(&hu)]);
        let r = crate::pose::nearest_rotation(&(ww * uu.transpose()));
        let n = v2.cross(&u).normalize();
        let t = (h - r.matrix()) * n;
        (r, t, n)
    };
    let (r1, t1, n1) = solution((v1 * a + v3 * b) / c);
    let (r2, t2, n2) = solution((v1 * a - v3 * b) / c);
    let motion = |r: Rotation3<f64>, t: Vec3, n: Vec3| PlanarMotion {
        rotation: r,
        translation: t,
        normal: n,
        points_in_front: points_in_front(&r, &n, first, second),
    };
    Ok(HomographyDecomposition::Planar(Box::new([
        motion(r1, t1, n1),
        motion(r1, -t1, -n1),
        motion(r2, t2, n2),
        motion(r2, -t2, -n2),
    ])))
}

/// Cheirality of one solution on every correspondence: the point in front of the first camera
/// (nᵀm₁ > 0) and the second camera on the same side of the plane ((R n)ᵀ m₂ > 0).
fn points_in_front(r: &Rotation3<f64>, n: &Vec3, first: &[Vec3], second: &[Vec3]) -> usize {
    let n2 = r * n;
    first
        .iter()
        .zip(second)
        .filter(|(a, b)| n.dot(a) * a.z.signum() > 0.0 && n2.dot(b) * b.z.signum() > 0.0)
        .count()
}

/// The solutions of [`decompose_homography`] that put every correspondence in front of both
/// cameras (two in general, one or none with noise on a grazing view).
pub fn visible_solutions(
    decomposition: &HomographyDecomposition,
    points: usize,
) -> Vec<PlanarMotion> {
    match decomposition {
        HomographyDecomposition::Rotation(_) => Vec::new(),
        HomographyDecomposition::Planar(c) => c
            .iter()
            .filter(|m| m.points_in_front == points)
            .copied()
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::homography::estimate_homography;
    use crate::pose::thetau_of;
    use crate::testing::{project, Gen};
    use crate::Pose;
    use proptest::prelude::*;

    /// A plane through (0, 0, depth) of the first frame tilted by up to `tilt` rad, n points on it
    /// within ±0.3 of its centre, and a second camera by `motion`, all in front of both.
    fn planar_scene(g: &mut Gen, n: usize, tilt: f64) -> Option<(Pose, Vec3, f64, Vec<Vec3>)> {
        let axis = Vec3::new(g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), 0.0);
        let plane_rot = Rotation3::new(axis.normalize() * g.uniform(0.0, tilt));
        let depth = g.uniform(0.6, 1.5);
        let centre = Vec3::new(0.0, 0.0, depth);
        let pts: Vec<Vec3> = (0..n)
            .map(|_| {
                centre + plane_rot * Vec3::new(g.uniform(-0.3, 0.3), g.uniform(-0.3, 0.3), 0.0)
            })
            .collect();
        let normal = plane_rot * Vec3::z();
        let d = normal.dot(&centre);
        let second_from_first = g.pose(0.5, 0.8);
        // a printed target: both cameras on the side of the plane it is seen from
        let second_side =
            (second_from_first.rotation * normal).dot(&second_from_first.transform(&centre));
        (second_side > 0.05
            && pts
                .iter()
                .all(|x| x.z > 0.2 && second_from_first.transform(x).z > 0.2))
        .then_some((second_from_first, normal, d, pts))
    }

    proptest! {
        /// On random planar scenes the true (R, t/d, n) is one of the four solutions, to 1e-8,
        /// and it passes the cheirality test on every point; at most two do.
        #[test]
        fn the_true_motion_is_a_visible_solution(seed in any::<u64>(), n in 4usize..20) {
            let mut g = Gen(seed);
            let Some((p, normal, d, pts)) = planar_scene(&mut g, n, 0.8) else { return Ok(()) };
            prop_assume!(p.translation.norm() > 1e-3);
            let m1: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
            let m2: Vec<Vec3> = pts.iter().map(|x| project(&p, x)).collect();
            let h = estimate_homography(&m1, &m2).unwrap();
            let h = euclidean_homography(&h, &m1, &m2).unwrap();
            let truth = p.rotation.matrix() + p.translation * normal.transpose() / d;
            prop_assert!((h - truth).norm() < 1e-8, "H {}", (h - truth).norm());
            let dec = decompose_homography(&h, &m1, &m2).unwrap();
            let visible = visible_solutions(&dec, n);
            prop_assert!(!visible.is_empty() && visible.len() <= 2, "{} visible", visible.len());
            let found = visible.iter().any(|s| {
                thetau_of(&(s.rotation.inverse() * p.rotation)).norm() < 1e-7
                    && (s.translation - p.translation / d).norm() < 1e-7
                    && (s.normal - normal).norm() < 1e-7
            });
            prop_assert!(found, "the true motion is not among {:?}", visible);
            // every solution reproduces H
            if let HomographyDecomposition::Planar(all) = dec {
                for s in all.iter() {
                    let back = s.rotation.matrix() + s.translation * s.normal.transpose();
                    prop_assert!((back - h).norm() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn a_rotation_homography_is_recognised() {
        let r = Rotation3::new(Vec3::new(0.1, -0.3, 0.2));
        let m1 = vec![Vec3::new(0.1, 0.2, 1.0), Vec3::new(-0.1, 0.0, 1.0)];
        let m2: Vec<Vec3> = m1.iter().map(|m| r * m).collect();
        match decompose_homography(&(r.matrix() * 1.0), &m1, &m2).unwrap() {
            HomographyDecomposition::Rotation(q) => {
                assert!(thetau_of(&(q.inverse() * r)).norm() < 1e-12)
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn euclidean_scale_and_sign() {
        let p = Pose::from_thetau(Vec3::new(0.2, -0.1, 0.1), Vec3::new(0.1, 0.2, -0.1));
        let n = Vec3::new(0.1, -0.2, 1.0).normalize();
        let h = p.rotation.matrix() + p.translation * n.transpose() / 0.9;
        let m1 = vec![Vec3::new(0.0, 0.0, 1.0)];
        let m2 = vec![(h * m1[0]).normalize()];
        let he = euclidean_homography(&(h * -3.7), &m1, &m2).unwrap();
        assert!((he - h).norm() < 1e-12);
        assert!(euclidean_homography(&Mat3::zeros(), &m1, &m2).is_err());
    }
}
