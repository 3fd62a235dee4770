//! The homography of a virtual plane through three of the points, for scenes that are not
//! planar (the idea of Malis and Chaumette 2000, §3: the plane through three points plus the
//! parallax of the others; Hartley and Zisserman 2003, §13.2 and result 13.6).
//!
//! With M* = [m*₀ m*₁ m*₂] and M = [m₀ m₁ m₂] the desired and current images of the three plane
//! points, the plane's homography is H = M D M*⁻¹ for an unknown D = diag(d). Every other point
//! i satisfies m_i ∝ H m*_i + β_i e (plane + parallax), with e the epipole in the current image;
//! so with a_i = M*⁻¹ m*_i, eᵀ (m_i × Σ_k d_k a_ik m_k) = 0, one linear equation in d per
//! off-plane point. The epipole is the left null vector of the essential matrix estimated
//! from all the points (eq. 65). When the translation vanishes, e is ill-determined but so is
//! the parallax: m_i ∝ H m*_i holds with any e, and the error in d stays bounded by the image
//! error (the product of the two), which keeps the estimate usable at convergence.
//!
//! H is then scaled to the Euclidean homography H = ᶜR_d + ᶜt_d n*ᵀ/d* (middle singular value
//! 1; Malis and Vargas 2007) with the sign that gives the plane points positive depth ratios
//! Z/Z* = (H m*)_z.

use crate::{SetupError, StepError};
use geometry::{estimate_essential, smallest_eigenvector, Mat3, Vec3};

/// The three plane points and the desired image in the plane's basis.
#[derive(Debug, Clone)]
pub(crate) struct VirtualPlane {
    /// The plane points; `plane[0]` is the reference point of the 2.5-D and homography laws.
    pub plane: [usize; 3],
    /// Desired images (z = 1), by point id.
    desired: Vec<Vec3>,
    /// a_i = M*⁻¹ m*_i, by point id.
    coords: Vec<Vec3>,
    m_star_inv: Mat3,
    /// Scratch buffers for the essential matrix.
    scratch_desired: Vec<Vec3>,
    scratch_current: Vec<Vec3>,
}

impl VirtualPlane {
    /// Chooses the triple with the largest triangle in the desired image (the first found in
    /// index order), its member nearest the principal point first — the same choice as the
    /// ViSP reference (visp_oracle's 2.5-D), so that both servo on the same point.
    pub fn new(desired: &[Vec3]) -> Result<Self, SetupError> {
        let n = desired.len();
        if n < 8 {
            return Err(SetupError::Degenerate { reason: format!(
                "the virtual-plane homography needs at least 8 points (3 on the plane and the epipole from the essential matrix), got {n}"
            ) });
        }
        let d: Vec<Vec3> = desired.iter().map(|m| m / m.z).collect();
        let (mut best, mut tri) = (-1.0, [0, 1, 2]);
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    let a = ((d[j].x - d[i].x) * (d[k].y - d[i].y)
                        - (d[k].x - d[i].x) * (d[j].y - d[i].y))
                        .abs();
                    if a > best {
                        best = a;
                        tri = [i, j, k];
                    }
                }
            }
        }
        tri.sort_by(|&a, &b| d[a].x.hypot(d[a].y).total_cmp(&d[b].x.hypot(d[b].y)));
        let m_star = Mat3::from_columns(&[d[tri[0]], d[tri[1]], d[tri[2]]]);
        let m_star_inv = m_star
            .try_inverse()
            .filter(|_| best > 1e-9)
            .ok_or_else(|| SetupError::Degenerate {
                reason: "the desired image points are collinear".into(),
            })?;
        let coords = d.iter().map(|m| m_star_inv * m).collect();
        Ok(VirtualPlane {
            plane: tri,
            desired: d,
            coords,
            m_star_inv,
            scratch_desired: Vec::with_capacity(n),
            scratch_current: Vec::with_capacity(n),
        })
    }

    pub fn len(&self) -> usize {
        self.desired.len()
    }

    /// The desired image of point `i` (z = 1).
    pub fn desired(&self, i: usize) -> Vec3 {
        self.desired[i]
    }

    /// The Euclidean homography H (m ∝ H m* on the plane, H = ᶜR_d + ᶜt_d n*ᵀ/d*).
    pub fn homography(&mut self, current: &[Option<Vec3>]) -> Result<Mat3, StepError> {
        let mut m = [Vec3::zeros(); 3];
        for (slot, &i) in m.iter_mut().zip(&self.plane) {
            let p = current[i].ok_or_else(|| StepError::Degenerate {
                reason: format!("plane point {i} of the homography is not measured"),
            })?;
            *slot = p / p.z;
        }
        self.scratch_desired.clear();
        self.scratch_current.clear();
        for (d, c) in self.desired.iter().zip(current) {
            if let Some(c) = c {
                self.scratch_desired.push(*d);
                self.scratch_current.push(c / c.z);
            }
        }
        // Eq. (65) with first = desired, third = current: m_cᵀ E m* = 0, E = [ᶜt_d]× ᶜR_d.
        let (e, _) = estimate_essential(&self.scratch_desired, &self.scratch_current)?;
        let (epipole, _) = smallest_eigenvector(&(e * e.transpose()));
        let mut normal = Mat3::zeros();
        let mut rows = 0;
        for (i, c) in current.iter().enumerate() {
            let Some(c) = c else { continue };
            if self.plane.contains(&i) {
                continue;
            }
            let c = c / c.z;
            let a = self.coords[i];
            let row = Vec3::new(
                a.x * epipole.dot(&c.cross(&m[0])),
                a.y * epipole.dot(&c.cross(&m[1])),
                a.z * epipole.dot(&c.cross(&m[2])),
            );
            normal += row * row.transpose();
            rows += 1;
        }
        if rows < 2 {
            return Err(StepError::TooFewPoints {
                needed: 5,
                got: rows + 3,
            });
        }
        let (d, _) = smallest_eigenvector(&normal);
        let mm = Mat3::from_columns(&m);
        let h = mm * Mat3::from_diagonal(&d) * self.m_star_inv;
        let sv = h.singular_values();
        let mut s = sv.as_slice().to_vec();
        s.sort_by(f64::total_cmp);
        let middle = s[1];
        if !(middle.is_finite() && middle > 1e-300) {
            return Err(StepError::Degenerate {
                reason: "the virtual-plane homography vanishes".into(),
            });
        }
        let mut h = h / middle;
        if (h * self.desired[self.plane[0]]).z < 0.0 {
            h = -h;
        }
        if !h.iter().all(|x| x.is_finite()) {
            return Err(StepError::NonFinite {
                what: "the virtual-plane homography",
            });
        }
        Ok(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::*;
    use geometry::Pose;
    use proptest::prelude::*;

    /// The true Euclidean homography of the plane through the chosen points.
    pub fn true_homography(plane: [usize; 3], pts: &[Vec3], d_from_c: &Pose) -> Mat3 {
        let (a, b, c) = (pts[plane[0]], pts[plane[1]], pts[plane[2]]);
        let mut n = (b - a).cross(&(c - a)).normalize();
        if n.dot(&a) < 0.0 {
            n = -n;
        }
        let dist = n.dot(&a);
        let c_from_d = d_from_c.inverse();
        c_from_d.rotation_matrix() + c_from_d.translation * n.transpose() / dist
    }

    proptest! {
        #[test]
        fn recovers_the_plane_homography(t in prop::array::uniform3(-0.3..0.3f64), tu in prop::array::uniform3(-0.5..0.5f64), tiny in any::<bool>()) {
            let pts = table1_scene();
            let t = if tiny { Vec3::from(t) * 1e-7 } else { Vec3::from(t) };
            let d_from_c = Pose::from_thetau(t, Vec3::from(tu));
            prop_assume!(pts.iter().all(|x| d_from_c.inverse().transform(x).z > 0.2));
            let des: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
            let mut vp = VirtualPlane::new(&des).unwrap();
            let h = vp.homography(&image(&d_from_c, &pts)).unwrap();
            let truth = true_homography(vp.plane, &pts, &d_from_c);
            prop_assert!((h - truth).norm() < 1e-7, "{} vs {}", h, truth);
        }
    }
}
