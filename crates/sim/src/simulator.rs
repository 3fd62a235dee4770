//! A free-flying eye-in-hand camera, as ViSP's `vpSimulatorCamera`: the pose ᵈM_c of the
//! current camera in the desired frame is integrated exactly on SE(3) from the commanded twist,
//! ᵈM_c ← ᵈM_c · exp(dt·[v; ω]), and the scene points are projected with the pinhole model
//! (eq. 2) with their depth and visibility.

use crate::scenario::Scenario;
use geometry::{Camera, Pose, Twist, Vec3};
use nalgebra::Vector2;

/// One point seen from one camera pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// The true (noise-free) pixel; meaningless when the point is not in front of the camera.
    pub pixel: Vector2<f64>,
    /// The depth Z of the point in the camera frame (metres).
    pub depth: f64,
    /// Z > 0.
    pub in_front: bool,
    /// In front and its pixel inside the image [0, width) × [0, height).
    pub in_image: bool,
}

impl Projection {
    /// The pixel when the point is in front of the camera (and not so near its plane that the
    /// pixel is infinite).
    pub fn visible_pixel(&self) -> Option<Vector2<f64>> {
        (self.in_front && self.pixel.iter().all(|x| x.is_finite())).then_some(self.pixel)
    }
}

/// The simulated camera and scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulator {
    /// The camera (an ideal pinhole).
    pub camera: Camera,
    /// The scene points in the desired camera frame Fd (metres).
    pub points: Vec<Vec3>,
    /// ᵈM_c: the current camera frame in the desired frame.
    pub desired_from_current: Pose,
}

impl Simulator {
    /// A simulator of `points` (Fd) seen by `camera` at ᵈM_c = `desired_from_current`.
    pub fn new(camera: Camera, points: Vec<Vec3>, desired_from_current: Pose) -> Self {
        Simulator {
            camera,
            points,
            desired_from_current,
        }
    }

    /// The scenario's camera and scene, with the camera at the initial pose.
    pub fn from_scenario(scenario: &Scenario) -> Self {
        Simulator::new(
            scenario.camera,
            scenario.points.clone(),
            scenario.desired_from_initial,
        )
    }

    /// Moves the camera for `dt` seconds with the constant twist `[v; ω]` (camera frame):
    /// ᵈM_c ← ᵈM_c · exp(dt·[v; ω]).
    pub fn apply(&mut self, twist: &Twist, dt: f64) {
        self.desired_from_current = self.desired_from_current.compose(&Pose::exp(twist, dt));
    }

    /// The camera centre in the desired frame (metres).
    pub fn camera_centre(&self) -> Vec3 {
        self.desired_from_current.translation
    }

    /// Every point seen from the current pose.
    pub fn project(&self) -> Vec<Projection> {
        let mut out = Vec::with_capacity(self.points.len());
        self.project_into(&mut out);
        out
    }

    /// [`Simulator::project`] into a buffer (no allocation once it has the capacity).
    pub fn project_into(&self, out: &mut Vec<Projection>) {
        self.project_from(&self.desired_from_current, out);
    }

    /// Every point seen from a camera at `desired_from_camera` (the identity: the desired view).
    pub fn project_from(&self, desired_from_camera: &Pose, out: &mut Vec<Projection>) {
        let camera_from_desired = desired_from_camera.inverse();
        out.clear();
        out.extend(self.points.iter().map(|x_d| {
            let x_c = camera_from_desired.transform(x_d);
            let in_front = x_c.z > 0.0;
            let pixel = self.camera.to_pixel(&x_c);
            Projection {
                pixel,
                depth: x_c.z,
                in_front,
                in_image: in_front && self.camera.contains(&pixel),
            }
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn vec3(r: f64) -> impl Strategy<Value = Vec3> {
        (-r..r, -r..r, -r..r).prop_map(|(a, b, c)| Vec3::new(a, b, c))
    }

    fn sim(pose: Pose) -> Simulator {
        let cam = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
        Simulator::new(
            cam,
            vec![Vec3::new(0.1, -0.2, 1.0), Vec3::new(0.0, 0.0, -1.0)],
            pose,
        )
    }

    proptest! {
        /// Integration is exactly the composition with the SE(3) exponential, step after step.
        #[test]
        fn apply_equals_composed_exp(t in vec3(1.0), tu in vec3(1.5), v in vec3(0.5), w in vec3(1.0), dt in 0.001..0.1f64) {
            let start = Pose::from_thetau(t, tu);
            let mut s = sim(start);
            let tw = Twist::new(v, w);
            let mut expected = start;
            for _ in 0..10 {
                s.apply(&tw, dt);
                expected = expected.compose(&Pose::exp(&tw, dt));
            }
            prop_assert_eq!(s.desired_from_current, expected);
            // and constant twists compose into one exponential of the total time
            let whole = start.compose(&Pose::exp(&tw, 10.0 * dt));
            prop_assert!((whole.translation - s.desired_from_current.translation).norm() < 1e-9);
            prop_assert!(whole.inverse().compose(&s.desired_from_current).thetau().norm() < 1e-9);
        }
    }

    #[test]
    fn projection_reports_depth_and_visibility() {
        let s = sim(Pose::identity());
        let v = s.project();
        assert_eq!(v.len(), 2);
        assert!((v[0].pixel - Vector2::new(390.0, 100.0)).norm() < 1e-12);
        assert_eq!(v[0].depth, 1.0);
        assert!(v[0].in_front && v[0].in_image);
        assert!(!v[1].in_front && !v[1].in_image);
        assert_eq!(v[1].visible_pixel(), None);
    }

    #[test]
    fn projection_uses_the_current_pose() {
        // The camera moved 0.5 m along its optical axis: the point is 0.5 m closer.
        let s = sim(Pose::new(Default::default(), Vec3::new(0.0, 0.0, 0.5)));
        let v = s.project();
        assert!((v[0].depth - 0.5).abs() < 1e-12);
        // 0.1 / 0.5 * 700 + 320 = 460 (in image), -0.2/0.5*700+240 = -40 (out of image)
        assert!(v[0].in_front && !v[0].in_image);
    }

    #[test]
    fn zero_twist_keeps_the_pose() {
        let start = Pose::from_thetau(Vec3::new(0.1, 0.2, 0.3), Vec3::new(0.3, -0.2, 0.1));
        let mut s = sim(start);
        s.apply(&Twist::ZERO, 0.033);
        assert!((s.desired_from_current.translation - start.translation).norm() < 1e-15);
    }
}
