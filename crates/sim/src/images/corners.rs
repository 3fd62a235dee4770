//! The servo loop closed through images of textured boxes and the corner tracker (§6.3 of the
//! paper follows corners on three drink boxes): three boxes with a random texture on each face
//! stand in front of the desired camera; Shi–Tomasi corners of the desired image whose window
//! lies inside one face and which are visible from the initial pose become the points; their
//! 3-D points come from the rendered geometry, and their initial pixels are the projections of
//! those points (the correspondences a feature matcher would give). In the loop, pyramidal
//! Lucas–Kanade ([`vision::CornerTracker`]) follows them from the initial image on; a dropped
//! track is a missing point.

use super::{tracked_scenario, FaceScene, FaceSource, FaceTracker, ImageError};
use crate::{ReferenceImages, Scenario, MIN_POINTS};
use geometry::{Camera, Pose, Vec3};
use nalgebra::Vector2;
use vision::{shi_tomasi, BoxSpec, CornerParams, CornerTracker, GrayImage, TexturedFace};

/// Grey level behind the boxes.
const BACKGROUND: u8 = 128;
/// Most corners taken from the desired image.
const MAX_CORNERS: usize = 80;

/// Three textured boxes (10 × 20 × 7 cm) turned about the vertical by −30°, 0 and 30°, 0.8 to
/// 1.0 m in front of the desired camera: non-coplanar faces. The scene of `--images corners`
/// when the scenario gives no `[[render.boxes]]`.
pub fn drink_boxes() -> Vec<BoxSpec> {
    let size = [0.10, 0.20, 0.07];
    vec![
        BoxSpec::new([-0.16, 0.02, 0.85], size, -0.5f64.to_degrees()),
        BoxSpec::new([0.0, -0.03, 0.95], size, 0.0),
        BoxSpec::new([0.16, 0.02, 0.8], size, 0.5f64.to_degrees()),
    ]
}

/// The faces of `boxes`, box i's textures drawn from seed·100 + 10·i.
fn box_faces(boxes: &[BoxSpec], seed: u64) -> Vec<TexturedFace> {
    boxes
        .iter()
        .enumerate()
        .flat_map(|(i, b)| b.faces(seed.wrapping_mul(100).wrapping_add(10 * i as u64)))
        .collect()
}

/// The face seen at pixel `p` from `desired_from_camera` and the 3-D point there (frame Fd).
fn visible_point(
    camera: &Camera,
    faces: &[TexturedFace],
    desired_from_camera: &Pose,
    p: &Vector2<f64>,
) -> Option<(usize, Vec3)> {
    let camera_from_desired = desired_from_camera.inverse();
    faces
        .iter()
        .enumerate()
        .filter_map(|(i, f)| {
            let (s, t) = f.coordinates_at(camera, desired_from_camera, p)?;
            let x = f.origin + s * f.edge_s + t * f.edge_t;
            Some((camera_from_desired.transform(&x).z, i, x))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, i, x)| (i, x))
}

/// Whether the whole tracking window around `p` shows face `face` (no silhouette edge in it).
fn window_on_face(
    camera: &Camera,
    faces: &[TexturedFace],
    desired_from_camera: &Pose,
    p: &Vector2<f64>,
    face: usize,
    half: f64,
) -> bool {
    let (w, h) = (camera.width as f64, camera.height as f64);
    [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)]
        .iter()
        .all(|(dx, dy)| {
            let q = p + Vector2::new(dx * half, dy * half);
            q.x > 2.0
                && q.y > 2.0
                && q.x < w - 3.0
                && q.y < h - 3.0
                && visible_point(camera, faces, desired_from_camera, &q)
                    .is_some_and(|(i, _)| i == face)
        })
}

/// A [`crate::MeasurementSource`] that renders the boxes and tracks the corners.
pub type CornerSource<'s> = FaceSource<'s, CornerTracker>;

impl FaceTracker for CornerTracker {
    const NAME: &'static str = "corners";
    fn follow(&mut self, image: &GrayImage, out: &mut [Option<Vector2<f64>>]) {
        self.track(image, out)
    }
}

/// The scenario with its points replaced by the corners' 3-D points (and `stop_on_leave` off:
/// a corner leaving the image is a dropped track), the reference images, and the source.
pub fn corner_setup<'s>(
    scenario: &Scenario,
) -> Result<(Scenario, ReferenceImages, CornerSource<'s>), ImageError> {
    let camera = scenario.camera;
    let boxes = if scenario.render.boxes.is_empty() {
        drink_boxes()
    } else {
        scenario.render.boxes.clone()
    };
    let faces = box_faces(&boxes, scenario.render.seed);
    let params = CornerParams {
        max_corners: MAX_CORNERS,
        min_distance: 15.0,
        ..Default::default()
    };
    let half = params.window_half as f64 + 3.0;
    let mut scene = FaceScene::new(camera, faces, BACKGROUND, &scenario.render);
    let faces = scene.faces.clone();
    let mut image = GrayImage::new(camera.width, camera.height);
    let identity = Pose::identity();
    scene.shoot(&identity, &mut image);
    let initial_pose = scenario.desired_from_initial;
    let initial_from_desired = initial_pose.inverse();
    let mut points = Vec::new();
    let mut desired = Vec::new();
    let mut initial = Vec::new();
    for c in shi_tomasi(&image, &params) {
        let Some((face, x)) = visible_point(&camera, &faces, &identity, &c) else {
            continue;
        };
        if !window_on_face(&camera, &faces, &identity, &c, face, half) {
            continue;
        }
        let Some(p) = camera.project(&initial_from_desired.transform(&x)) else {
            continue;
        };
        let seen = visible_point(&camera, &faces, &initial_pose, &p);
        let same = seen.is_some_and(|(i, y)| i == face && (y - x).norm() < 1e-6);
        if !same || !window_on_face(&camera, &faces, &initial_pose, &p, face, half) {
            continue;
        }
        points.push(x);
        desired.push(c);
        initial.push(p);
    }
    if points.len() < MIN_POINTS {
        return Err(ImageError::TooFewCorners {
            found: points.len(),
            needed: MIN_POINTS,
        });
    }
    let desired_image = image.clone();
    scene.shoot(&initial_pose, &mut image);
    let mut tracker = CornerTracker::with_points(&image, &initial, params);
    let goal: Vec<_> = desired.iter().copied().map(Some).collect();
    tracker
        .set_goal(&desired_image, &goal)
        .expect("one goal per track");
    let (corner_scenario, reference) = tracked_scenario(scenario, points, &initial, &desired);
    let source = FaceSource::new(scene, tracker, image, desired);
    Ok((corner_scenario, reference, source))
}

#[cfg(test)]
mod tests {
    use super::super::tests::assert_near_goal;
    use super::*;
    use crate::{RunOptions, Session};
    use results::RunResult;
    use servo::{Method, TensorEstimation};

    /// The loop through rendered boxes and tracked corners, with the given estimator of T(t).
    fn corner_run(estimator: TensorEstimation) -> (usize, RunResult) {
        let s = Scenario::builtin("general-motion").unwrap();
        let (mut scenario, reference, mut source) = corner_setup(&s).expect("corners");
        scenario.methods.trifocal.estimator = estimator;
        let opts = RunOptions::from_scenario(&scenario);
        let session = Session::with_reference(&scenario, opts, reference);
        let mut controller = session
            .build_controller(Method::Trifocal)
            .expect("controller");
        let r = session.run_with(controller.as_mut(), &mut source);
        let t = r.summary.tracker.as_ref().unwrap();
        println!(
            "{estimator:?}: {} corners: converged {}, {} iterations, {:.2e} m, {:.2e} deg, lost {} points, tracking error mean {:?} max {:?} px, {} swaps",
            scenario.points.len(),
            r.summary.converged,
            r.summary.iterations,
            r.summary.final_translation_error_m,
            r.summary.final_rotation_error_deg,
            t.lost_points,
            t.mean_error_px,
            t.max_error_px,
            t.identity_swaps
        );
        (scenario.points.len(), r)
    }

    #[test]
    fn general_motion_converges_through_tracked_corners() {
        let (n, r) = corner_run(TensorEstimation::Constrained);
        assert!(n >= 20, "{n} corners");
        let t = r.summary.tracker.as_ref().unwrap();
        assert_eq!(t.identity_swaps, 0);
        // the tracks are measured against the desired image's windows (teach by showing), so
        // they are within a few hundredths of a pixel of the truth and exact at the goal
        assert!(t.mean_error_px.unwrap() < 0.03, "{t:?}");
        assert!(t.max_error_px.unwrap() < 0.1, "{t:?}");
        assert!(t.lost_points * 4 <= n, "{t:?}");
        assert!(r.summary.converged, "{:?}", r.summary);
        assert_near_goal(&r.summary, "final", 1e-3, 0.1);
    }

    /// The paper's 27-unknown estimate of eq. (3) on the same tracks: its equilibrium moves by
    /// about a millimetre per hundredth of a pixel of persistent tracking error, so it settles
    /// millimetres from the goal (this test pins that weakness; it fails if the estimate
    /// starts to converge, or to do much worse).
    #[test]
    fn the_papers_estimator_settles_millimetres_off_through_tracked_corners() {
        let (_, r) = corner_run(TensorEstimation::Linear);
        assert!(!r.summary.converged, "{:?}", r.summary);
        let e = r.summary.final_translation_error_m;
        assert!((5e-4..2e-2).contains(&e), "{e} m");
    }
}
