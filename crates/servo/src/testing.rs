//! Fixtures for the tests, benchmarks and examples (feature `testing`; always in this crate's
//! own unit tests): the camera and the scene of the paper's Table 1, its general-motion start,
//! and exact images of the scene.
//!
//! The scene is the built-in scenarios' (`scenarios/general-motion.toml`): a 3×3 grid 0.3 m wide
//! at 0.9 m depth in the desired frame, with ±0.15 m depth offsets (non-coplanar).

use crate::{Controller, Measurement, SetupContext, Status, Step, StepError};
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

/// A set-up of Table 1's camera: the scene points (Fd), their images from the start ᵈM_i and
/// from the goal, and their desired depths.
#[derive(Debug, Clone)]
pub struct SetUp {
    /// Table 1's camera.
    pub camera: Camera,
    /// The scene points in the desired frame.
    pub points: Vec<Vec3>,
    /// The initial image.
    pub initial: Vec<Vec3>,
    /// The desired image.
    pub desired: Vec<Vec3>,
    /// Z* of every point.
    pub desired_depths: Vec<f64>,
}

impl SetUp {
    /// `points` seen from `start` and from the goal.
    pub fn new(points: Vec<Vec3>, start: &Pose) -> SetUp {
        SetUp {
            camera: table1_camera(),
            initial: reference_image(start, &points),
            desired: reference_image(&Pose::identity(), &points),
            desired_depths: points.iter().map(|x| x.z).collect(),
            points,
        }
    }

    /// Table 1's scene seen from `start` and from the goal.
    pub fn table1(start: &Pose) -> SetUp {
        SetUp::new(table1_scene(), start)
    }

    /// What a controller is built from: the images, and the 3-D model and the desired depths
    /// when `known`.
    pub fn context(&self, known: bool) -> SetupContext<'_> {
        SetupContext {
            camera: &self.camera,
            initial: &self.initial,
            desired: &self.desired,
            desired_depths: known.then_some(self.desired_depths.as_slice()),
            model_points: known.then_some(self.points.as_slice()),
        }
    }
}

/// One step of `law` on the exact image of `points` from ᵈM_c, with their true depths.
pub fn step_at(
    law: &mut dyn Controller,
    desired_from_current: &Pose,
    points: &[Vec3],
) -> Result<Step, StepError> {
    let image = image(desired_from_current, points);
    let depths = depths(desired_from_current, points);
    law.step(
        &Measurement {
            points: &image,
            depths: Some(&depths),
        },
        0.033,
    )
}

/// `law` in closed loop on exact images from `start` (dt = 0.033 s, the camera moved by
/// exp(dt [v; ω])) until it reports convergence or after `steps` steps: the final ᵈM_c.
pub fn servo_from(law: &mut dyn Controller, start: &Pose, points: &[Vec3], steps: usize) -> Pose {
    let mut pose = *start;
    for _ in 0..steps {
        let s = step_at(law, &pose, points).expect("a step on exact images");
        if s.status == Status::Converged {
            break;
        }
        pose = pose.compose(&Pose::exp(&s.twist, 0.033));
    }
    pose
}
