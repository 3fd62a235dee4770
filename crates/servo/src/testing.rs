//! Fixtures for the tests, benchmarks and examples (feature `testing`; always in this crate's
//! own unit tests): the camera and the scene of the paper's Table 1, its general-motion start,
//! and exact images of the scene.
//!
//! The scene is the built-in scenarios' (`scenarios/general-motion.toml`): a 3×3 grid 0.3 m wide
//! at 0.9 m depth in the desired frame, with ±0.15 m depth offsets (non-coplanar).

use geometry::{Camera, Pose, Vec3};

/// The camera of Table 1: 640×480 pixels, f = 700 px, principal point at the centre.
pub fn table1_camera() -> Camera {
    Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480)
}

/// The nine scene points of Table 1 in the desired camera frame (metres), by id.
pub fn table1_scene() -> Vec<Vec3> {
    let z = [0.9, 1.05, 0.75, 1.05, 0.75, 0.9, 0.75, 0.9, 1.05];
    (0..9)
        .map(|k| {
            Vec3::new(
                -0.15 + 0.15 * (k % 3) as f64,
                -0.15 + 0.15 * (k / 3) as f64,
                z[k],
            )
        })
        .collect()
}

/// ᵈM_i of the general-motion case (Table 1): t = [0.26, −0.75, 0.25] m, θu = [−31, −24, −27]°.
pub fn general_motion_start() -> Pose {
    Pose::from_thetau(
        Vec3::new(0.259995, -0.75126, 0.252607),
        degrees([-31.0, -24.0, -27.0]),
    )
}

/// A vector of angles in degrees, in radians.
pub fn degrees(v: [f64; 3]) -> Vec3 {
    Vec3::from(v).map(f64::to_radians)
}

/// m = X_c / Z_c, the normalized image (eq. 2) of the point X_d seen from ᵈM_c.
pub fn project(desired_from_current: &Pose, x: &Vec3) -> Vec3 {
    let c = desired_from_current.inverse().transform(x);
    c / c.z
}

/// The exact image of every point from ᵈM_c, each measured.
pub fn image(desired_from_current: &Pose, pts: &[Vec3]) -> Vec<Option<Vec3>> {
    pts.iter()
        .map(|x| Some(project(desired_from_current, x)))
        .collect()
}

/// The exact image of every point from ᵈM_c, as the initial or desired image of a set-up.
pub fn reference_image(desired_from_current: &Pose, pts: &[Vec3]) -> Vec<Vec3> {
    pts.iter()
        .map(|x| project(desired_from_current, x))
        .collect()
}

/// The depth Z_c of every point seen from ᵈM_c.
pub fn depths(desired_from_current: &Pose, pts: &[Vec3]) -> Vec<f64> {
    pts.iter()
        .map(|x| desired_from_current.inverse().transform(x).z)
        .collect()
}
