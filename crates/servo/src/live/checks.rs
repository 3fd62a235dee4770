//! The geometric checks of a live session: pixels that can be normalized, collinear points,
//! and a start near an unstable equilibrium of Theorem 1.

use geometry::{CalibratedCamera, Mat3, Vec3};
use nalgebra::{Rotation3, Vector2};

/// Collinearity: the smaller/larger eigenvalue of the scatter of the image points.
pub(crate) const COLLINEAR_REFUSE: f64 = 1e-8;
pub(crate) const COLLINEAR_WARN: f64 = 1e-3;

/// Eq. (2) on the undistorted pixel, for a finite pixel within one image size of the image.
pub(crate) fn normalize_pixel(camera: &CalibratedCamera, p: &[f64; 2]) -> Result<Vec3, String> {
    let c = &camera.camera;
    let (w, h) = (c.width as f64, c.height as f64);
    if !(p[0].is_finite() && p[1].is_finite()) {
        return Err(format!("pixel ({}, {}) is not finite", p[0], p[1]));
    }
    if p[0] < -w || p[0] > 2.0 * w || p[1] < -h || p[1] > 2.0 * h {
        return Err(format!(
            "pixel ({}, {}) is more than an image size outside the {}×{} image",
            p[0], p[1], c.width, c.height
        ));
    }
    camera.normalize(&Vector2::new(p[0], p[1])).ok_or_else(|| {
        format!(
            "pixel ({}, {}): the lens distortion cannot be inverted there",
            p[0], p[1]
        )
    })
}

/// The smaller over the larger eigenvalue of the scatter matrix of the points (x, y).
pub(crate) fn collinearity<'a, I>(points: I) -> f64
where
    I: IntoIterator<Item = &'a Vec3> + Clone,
{
    let n = points.clone().into_iter().count() as f64;
    if n < 2.0 {
        return 0.0;
    }
    let (mx, my) = points
        .clone()
        .into_iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.x / n, b + p.y / n));
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p.x - mx, p.y - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
    let (large, small) = (0.5 * tr + disc, 0.5 * tr - disc);
    if large > 0.0 {
        (small / large).max(0.0)
    } else {
        0.0
    }
}

/// Theorem 1 (eq. 38, 58): the unstable equilibria Ω2, Ω3, Ω4 of the trifocal law are the
/// current frames rotated 180° from Fd about dR*(3), dR*(2), dR*(1). At the start Fc = Fi, so a
/// rotation dRi (from Algorithm 1, whichever route it took) within the margin of such a rotation
/// starts near one of them (slow start).
pub(crate) fn equilibrium_warning(
    dri: &Rotation3<f64>,
    dr_star_thetau_deg: Option<[f64; 3]>,
    margin_deg: f64,
) -> Option<String> {
    let dri = *dri;
    let dr_star: Mat3 = match dr_star_thetau_deg {
        Some(tu) => *Rotation3::new(Vec3::from(tu) * std::f64::consts::PI / 180.0).matrix(),
        None => *dri.matrix(),
    };
    let margin = margin_deg.to_radians();
    // θu by the quaternion: Rotation3::axis_angle takes acos of a trace rounding can push past
    // 3 (NaN at the identity).
    let tu = geometry::thetau_of(&dri);
    let angle = tu.norm();
    if angle == 0.0 {
        return None;
    }
    let axis = tu / angle;
    if std::f64::consts::PI - angle > margin {
        return None;
    }
    let (column, alignment) = (0..3)
        .map(|j| (j, axis.dot(&dr_star.column(j)).abs()))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    if alignment < margin.cos() {
        return None;
    }
    let omega = ["Ω4", "Ω3", "Ω2"][column];
    Some(format!(
        "the initial view is rotated {:.1}° from the desired one about an axis {:.1}° from dR*({}): \
         near the unstable equilibrium {omega} of Theorem 1 (eq. 58), the start will be slow",
        angle.to_degrees(),
        alignment.clamp(-1.0, 1.0).acos().to_degrees(),
        column + 1
    ))
}
