//! Hartley's isotropic normalization (Hartley and Zisserman 2003, §4.4.4): translate the points
//! to their centroid and scale them so that their mean distance to it is √2. Linear estimates
//! of the tensor (eq. 3), the essential matrix (eq. 65) and homographies are computed in these
//! coordinates and mapped back, which roughly halves their error under noise.

use crate::{Mat3, Vec3};

/// The similarity x̂ = H x of Hartley's normalization, x̂ = s (x − c) on inhomogeneous parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HartleyNormalization {
    /// The scale s.
    pub scale: f64,
    /// The centroid c, x.
    pub cx: f64,
    /// The centroid c, y.
    pub cy: f64,
}

impl HartleyNormalization {
    /// No change of coordinates.
    pub const IDENTITY: HartleyNormalization = HartleyNormalization {
        scale: 1.0,
        cx: 0.0,
        cy: 0.0,
    };

    /// From points with a non-zero third coordinate; two passes over a cloneable iterator, so
    /// that the hot path allocates nothing.
    pub fn from_points<'a, I>(points: I) -> Self
    where
        I: IntoIterator<Item = &'a Vec3> + Clone,
    {
        let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
        for p in points.clone() {
            sx += p.x / p.z;
            sy += p.y / p.z;
            n += 1.0;
        }
        if n == 0.0 {
            return Self::IDENTITY;
        }
        let (cx, cy) = (sx / n, sy / n);
        let mean = points
            .into_iter()
            .map(|p| (p.x / p.z - cx).hypot(p.y / p.z - cy))
            .sum::<f64>()
            / n;
        let scale = if mean > 1e-300 {
            std::f64::consts::SQRT_2 / mean
        } else {
            1.0
        };
        HartleyNormalization { scale, cx, cy }
    }

    /// x̂ = H x (the third coordinate kept).
    #[inline]
    pub fn apply(&self, p: &Vec3) -> Vec3 {
        Vec3::new(
            self.scale * (p.x / p.z - self.cx),
            self.scale * (p.y / p.z - self.cy),
            1.0,
        )
    }

    /// H.
    pub fn matrix(&self) -> Mat3 {
        let s = self.scale;
        Mat3::new(s, 0.0, -s * self.cx, 0.0, s, -s * self.cy, 0.0, 0.0, 1.0)
    }

    /// H⁻¹.
    pub fn inverse_matrix(&self) -> Mat3 {
        let s = 1.0 / self.scale;
        Mat3::new(s, 0.0, self.cx, 0.0, s, self.cy, 0.0, 0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalized_points_have_zero_centroid_and_mean_distance_sqrt2() {
        let pts: Vec<Vec3> = (0..9)
            .map(|i| Vec3::new(0.1 * i as f64, 0.05 * (i * i) as f64, 1.0))
            .collect();
        let h = HartleyNormalization::from_points(&pts);
        let q: Vec<Vec3> = pts.iter().map(|p| h.apply(p)).collect();
        let c = q.iter().fold(Vec3::zeros(), |a, p| a + p) / 9.0;
        assert!(c.x.abs() < 1e-12 && c.y.abs() < 1e-12);
        let md: f64 = q
            .iter()
            .map(|p| (p.x.powi(2) + p.y.powi(2)).sqrt())
            .sum::<f64>()
            / 9.0;
        assert!((md - std::f64::consts::SQRT_2).abs() < 1e-12);
        assert!((h.matrix() * pts[3] - q[3]).norm() < 1e-12);
        assert!((h.inverse_matrix() * h.matrix() - Mat3::identity()).norm() < 1e-12);
    }
}
