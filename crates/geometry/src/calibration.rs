//! The camera of a real set-up: pinhole intrinsics and lens distortion, and the removal of the
//! distortion from measured pixels before eq. (2). (Reading calibration files is in the `io`
//! module: `CalibratedCamera::load`.)
//!
//! Distortion models:
//! - `plumb_bob` (Brown–Conrady, OpenCV): a normalized undistorted point (x, y), r² = x² + y²,
//!   is imaged at x_d = x (1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2x²),
//!   y_d = y (1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2y²) + 2 p2 x y. It has no closed-form
//!   inverse: [`Distortion::undistort`] inverts it by fixed-point iteration (as OpenCV's
//!   `undistortPoints`) and checks the result by distorting it again.
//! - ViSP `perspectiveProjWithDistortion`: u = u0 + px x (1 + kud r²) (undistorted → distorted),
//!   and the separately calibrated inverse x = (u − u0)/px · (1 + kdu r_d²) with r_d² the squared
//!   norm of the distorted normalized point (ViSP's `vpPixelMeterConversion`).

use crate::{Camera, CameraError, Interval, Vec3, MAX_DISTORTION_COEFFICIENT};
use nalgebra::Vector2;

/// A lens distortion model.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Distortion {
    /// A pinhole camera without distortion.
    #[default]
    None,
    /// OpenCV / ROS `plumb_bob` (see the module doc).
    PlumbBob {
        /// Radial coefficient of r².
        k1: f64,
        /// Radial coefficient of r⁴.
        k2: f64,
        /// First tangential coefficient.
        p1: f64,
        /// Second tangential coefficient.
        p2: f64,
        /// Radial coefficient of r⁶.
        k3: f64,
    },
    /// ViSP's one-coefficient radial model, with both directions calibrated (module doc).
    Visp {
        /// Undistorted → distorted radial coefficient (u = u0 + px x (1 + kud r²)).
        kud: f64,
        /// Distorted → undistorted radial coefficient (x = (u − u0)/px · (1 + kdu r_d²)).
        kdu: f64,
    },
}

/// Fixed-point iterations of the plumb_bob inversion, and the residual accepted (normalized
/// units, about 1e-7 px for f = 1000 px).
const UNDISTORT_ITERATIONS: usize = 50;
const UNDISTORT_TOLERANCE: f64 = 1e-10;

impl Distortion {
    /// plumb_bob from its coefficients `[k1, k2, p1, p2, k3]` (5 numbers, each within
    /// ±[`MAX_DISTORTION_COEFFICIENT`]).
    pub fn plumb_bob(coefficients: &[f64]) -> Result<Distortion, CameraError> {
        match *coefficients {
            [k1, k2, p1, p2, k3] => {
                let d = Distortion::PlumbBob { k1, k2, p1, p2, k3 };
                d.validate()?;
                Ok(d)
            }
            _ => Err(CameraError {
                field: "distortion.coefficients",
                reason: format!(
                    "plumb_bob needs 5 numbers [k1, k2, p1, p2, k3] (got {})",
                    coefficients.len()
                ),
            }),
        }
    }

    /// Checks that every coefficient lies within ±[`MAX_DISTORTION_COEFFICIENT`].
    ///
    /// ```
    /// use geometry::Distortion;
    ///
    /// assert!(Distortion::plumb_bob(&[-0.2, 0.05, 0.0, 0.0, 0.0]).is_ok());
    /// let e = Distortion::plumb_bob(&[1e308, 0.0, 0.0, 0.0, 0.0]).unwrap_err();
    /// assert_eq!(e.to_string(), "distortion.coefficients[0] (k1): must be in [-1000, 1000] (got 1e308)");
    /// ```
    pub fn validate(&self) -> Result<(), CameraError> {
        const PLUMB_BOB: [&str; 5] = [
            "distortion.coefficients[0] (k1)",
            "distortion.coefficients[1] (k2)",
            "distortion.coefficients[2] (p1)",
            "distortion.coefficients[3] (p2)",
            "distortion.coefficients[4] (k3)",
        ];
        let bound = Interval::symmetric(MAX_DISTORTION_COEFFICIENT);
        let named: Vec<(&'static str, f64)> = match *self {
            Distortion::None => Vec::new(),
            Distortion::PlumbBob { k1, k2, p1, p2, k3 } => {
                PLUMB_BOB.into_iter().zip([k1, k2, p1, p2, k3]).collect()
            }
            Distortion::Visp { kud, kdu } => vec![("kud", kud), ("kdu", kdu)],
        };
        for (field, x) in named {
            bound
                .check(x)
                .map_err(|reason| CameraError { field, reason })?;
        }
        Ok(())
    }

    /// Whether there is no distortion.
    pub fn is_none(&self) -> bool {
        matches!(self, Distortion::None)
    }

    /// Where the undistorted normalized point (x, y) is imaged (distorted normalized point).
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        match *self {
            Distortion::None => (x, y),
            Distortion::PlumbBob { k1, k2, p1, p2, k3 } => {
                let r2 = x * x + y * y;
                let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
                (
                    x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                    y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
                )
            }
            Distortion::Visp { kud, .. } => {
                let radial = 1.0 + kud * (x * x + y * y);
                (x * radial, y * radial)
            }
        }
    }

    /// The undistorted normalized point of a distorted normalized point; None when the inversion
    /// does not converge (a point far outside the calibrated field) or is not finite.
    pub fn undistort(&self, xd: f64, yd: f64) -> Option<(f64, f64)> {
        let out = match *self {
            Distortion::None => (xd, yd),
            Distortion::PlumbBob { k1, k2, p1, p2, k3 } => {
                let (mut x, mut y) = (xd, yd);
                for _ in 0..UNDISTORT_ITERATIONS {
                    let r2 = x * x + y * y;
                    let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
                    let dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
                    let dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
                    x = (xd - dx) / radial;
                    y = (yd - dy) / radial;
                }
                let (ex, ey) = self.distort(x, y);
                if !((ex - xd).hypot(ey - yd) <= UNDISTORT_TOLERANCE * (1.0 + xd.hypot(yd))) {
                    return None;
                }
                (x, y)
            }
            Distortion::Visp { kdu, .. } => {
                let radial = 1.0 + kdu * (xd * xd + yd * yd);
                (xd * radial, yd * radial)
            }
        };
        (out.0.is_finite() && out.1.is_finite()).then_some(out)
    }
}

/// A calibrated camera: pinhole intrinsics and image size, and the lens distortion.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibratedCamera {
    /// The pinhole intrinsics and image size.
    pub camera: Camera,
    /// The lens distortion.
    pub distortion: Distortion,
    /// The camera's name in the file, if it has one.
    pub name: Option<String>,
}

impl CalibratedCamera {
    /// A camera with that distortion, both checked ([`Camera::validate`],
    /// [`Distortion::validate`]).
    pub fn checked(camera: Camera, distortion: Distortion) -> Result<Self, CameraError> {
        camera.validate()?;
        distortion.validate()?;
        Ok(CalibratedCamera {
            camera,
            distortion,
            name: None,
        })
    }

    /// A camera without distortion.
    pub fn pinhole(camera: Camera) -> Self {
        CalibratedCamera {
            camera,
            distortion: Distortion::None,
            name: None,
        }
    }

    /// Eq. (2) on an undistorted pixel: the normalized coordinates m = K⁻¹ p of the distortion-free
    /// image of what was measured at `pixel`; None when the distortion cannot be inverted there.
    pub fn normalize(&self, pixel: &Vector2<f64>) -> Option<Vec3> {
        let c = &self.camera;
        let (xd, yd) = ((pixel.x - c.cx) / c.fx, (pixel.y - c.cy) / c.fy);
        let (x, y) = self.distortion.undistort(xd, yd)?;
        Some(Vec3::new(x, y, 1.0))
    }

    /// The distorted pixel of a normalized point (x, y, z), z > 0 (a simulated real camera).
    pub fn to_pixel(&self, m: &Vec3) -> Vector2<f64> {
        let (xd, yd) = self.distortion.distort(m.x / m.z, m.y / m.z);
        let c = &self.camera;
        Vector2::new(c.fx * xd + c.cx, c.fy * yd + c.cy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The iterative inversion of plumb_bob recovers the undistorted point over the image of a
        /// typical lens (barrel and pincushion, with tangential terms).
        #[test]
        fn plumb_bob_undistort_inverts_distort(
            x in -0.6..0.6f64, y in -0.45..0.45f64,
            k1 in -0.3..0.3f64, k2 in -0.1..0.1f64, p1 in -2e-3..2e-3f64, p2 in -2e-3..2e-3f64, k3 in -0.02..0.02f64,
        ) {
            let d = Distortion::PlumbBob { k1, k2, p1, p2, k3 };
            let (xd, yd) = d.distort(x, y);
            let (ux, uy) = d.undistort(xd, yd).unwrap();
            prop_assert!((ux - x).abs() < 1e-8 && (uy - y).abs() < 1e-8, "({ux}, {uy}) vs ({x}, {y})");
        }

        /// Undistortion never returns a non-finite point, whatever the input.
        #[test]
        fn undistort_is_finite_or_none(xd in -1e6..1e6f64, yd in -1e6..1e6f64, k1 in -1.0..1.0f64) {
            let d = Distortion::PlumbBob { k1, k2: 0.1, p1: 0.0, p2: 0.0, k3: 0.0 };
            if let Some((x, y)) = d.undistort(xd, yd) {
                prop_assert!(x.is_finite() && y.is_finite());
            }
        }
    }
}
