//! The pinhole camera of eq. (2): m = K⁻¹ p, with K = [fx 0 cx; 0 fy cy; 0 0 1].

use crate::{Interval, Mat3, Vec3, MAX_FOCAL_PX, MAX_IMAGE_SIDE};
use nalgebra::Vector2;
use thiserror::Error;

/// A camera parameter out of range: `fx: must be positive and finite (got 0)`. Callers put the
/// field in their own words (a scenario's `[camera] fx`, `serve`'s `camera.fx`).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {reason}")]
pub struct CameraError {
    /// The parameter (`fx`, `width`, `distortion.coefficients`).
    pub field: &'static str,
    /// Why it is invalid.
    pub reason: String,
}

/// Intrinsics of a pinhole camera and its image size (pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Focal length along x (pixels).
    pub fx: f64,
    /// Focal length along y (pixels).
    pub fy: f64,
    /// Principal point, x (pixels).
    pub cx: f64,
    /// Principal point, y (pixels).
    pub cy: f64,
    /// Image width (pixels).
    pub width: u32,
    /// Image height (pixels).
    pub height: u32,
}

impl Camera {
    /// A camera from its intrinsics and image size.
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64, width: u32, height: u32) -> Self {
        Camera {
            fx,
            fy,
            cx,
            cy,
            width,
            height,
        }
    }

    /// Checks the intrinsics: fx and fy in (0, [`MAX_FOCAL_PX`]], cx and cy within
    /// ±[`MAX_FOCAL_PX`], width and height in [1, [`MAX_IMAGE_SIDE`]].
    ///
    /// ```
    /// use geometry::Camera;
    ///
    /// assert!(Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480).validate().is_ok());
    /// let e = Camera::new(1e308, 700.0, 320.0, 240.0, 640, 480).validate().unwrap_err();
    /// assert_eq!(e.to_string(), "fx: must be in (0, 1000000] (got 1e308)");
    /// let e = Camera::new(700.0, 700.0, 320.0, 240.0, 100_000, 480).validate().unwrap_err();
    /// assert_eq!(e.to_string(), "width: must be in [1, 16384] (got 100000)");
    /// ```
    pub fn validate(&self) -> Result<(), CameraError> {
        let bad = |field, reason| Err(CameraError { field, reason });
        for (field, x) in [("fx", self.fx), ("fy", self.fy)] {
            if let Err(reason) = Interval::positive(MAX_FOCAL_PX).check(x) {
                return bad(field, reason);
            }
        }
        for (field, x) in [("cx", self.cx), ("cy", self.cy)] {
            if let Err(reason) = Interval::symmetric(MAX_FOCAL_PX).check(x) {
                return bad(field, reason);
            }
        }
        for (field, n) in [("width", self.width), ("height", self.height)] {
            if !(1..=MAX_IMAGE_SIDE).contains(&n) {
                return bad(field, format!("must be in [1, {MAX_IMAGE_SIDE}] (got {n})"));
            }
        }
        Ok(())
    }

    /// The calibration matrix K of eq. (2).
    pub fn k(&self) -> Mat3 {
        Mat3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// Eq. (2): the normalized Cartesian coordinates m = K⁻¹ p of a pixel p = (u, v, 1).
    #[inline]
    pub fn normalize(&self, pixel: &Vector2<f64>) -> Vec3 {
        Vec3::new(
            (pixel.x - self.cx) / self.fx,
            (pixel.y - self.cy) / self.fy,
            1.0,
        )
    }

    /// p = K m for normalized coordinates m = (x, y, 1).
    #[inline]
    pub fn to_pixel(&self, m: &Vec3) -> Vector2<f64> {
        Vector2::new(self.fx * m.x / m.z + self.cx, self.fy * m.y / m.z + self.cy)
    }

    /// Pixel of a 3-D point expressed in the camera frame, None if not strictly in front.
    ///
    /// ```
    /// use geometry::{Camera, Vec3};
    ///
    /// let camera = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
    /// let pixel = camera.project(&Vec3::new(0.1, -0.05, 1.0)).unwrap();
    /// assert_eq!((pixel.x, pixel.y), (390.0, 205.0));
    /// // eq. (2) back: the normalized coordinates m = K⁻¹ p.
    /// assert!((camera.normalize(&pixel) - Vec3::new(0.1, -0.05, 1.0)).norm() < 1e-15);
    /// assert!(camera.project(&Vec3::new(0.0, 0.0, -1.0)).is_none());
    /// ```
    #[inline]
    pub fn project(&self, x_c: &Vec3) -> Option<Vector2<f64>> {
        (x_c.z > 0.0).then(|| self.to_pixel(x_c))
    }

    /// Whether a pixel lies inside the image [0, width) × [0, height) (ViSP's test).
    #[inline]
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        p.x >= 0.0 && p.y >= 0.0 && p.x < self.width as f64 && p.y < self.height as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn normalize_inverts_to_pixel(u in 0.0..640.0f64, v in 0.0..480.0f64, f in 100.0..2000.0f64) {
            let cam = Camera::new(f, f * 1.1, 320.0, 240.0, 640, 480);
            let p = Vector2::new(u, v);
            let m = cam.normalize(&p);
            prop_assert!((cam.to_pixel(&m) - p).norm() < 1e-9);
            prop_assert!((cam.k() * m - Vec3::new(u, v, 1.0)).norm() < 1e-9);
        }
    }
}
