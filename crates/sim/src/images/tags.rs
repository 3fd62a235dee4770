//! The servo loop closed through images of AprilTags (`simulate --images apriltag`): the tags of
//! `[[render.tags]]` are rendered as textured squares, and every image is given to the AprilTag
//! detector ([`vision::TagDetector`]); the four corners of each tag, in the detector's order,
//! are the points (corner c of the k-th tag of the list is point 4k + c), and a tag that is not
//! detected loses its four points. The initial and desired images the controller is built from
//! are detections too, not projections.

use super::{FaceScene, FrameView, ImageError, Tracking};
use crate::{Frame, MeasurementSource, ReferenceImages, Scenario};
use geometry::{Pose, Vec3};
use nalgebra::Vector2;
use results::TrackerStats;
use vision::{GrayImage, TagDetection, TagDetector, TagDetectorParams, TexturedFace};

/// Grey level behind the tags (a white wall would hide their white border).
const BACKGROUND: u8 = 160;

/// Renders the tags and detects them.
pub struct TagSource<'s> {
    scene: FaceScene,
    ids: Vec<u32>,
    detector: TagDetector,
    tracking: Tracking<'s>,
}

impl std::fmt::Debug for TagSource<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TagSource")
            .field("tags", &self.ids)
            .finish_non_exhaustive()
    }
}

/// The corners of the tags `ids` among `found`, in point order (None: the tag was not found).
fn corners_of(ids: &[u32], found: &[TagDetection], out: &mut [Option<Vector2<f64>>]) {
    for (k, id) in ids.iter().enumerate() {
        let tag = found.iter().find(|d| d.id == *id);
        for c in 0..4 {
            out[4 * k + c] = tag.map(|t| t.corners[c]);
        }
    }
}

/// The scenario with its points replaced by the tags' corners, the reference images (detected),
/// and the source of the loop.
pub fn tag_setup<'s>(
    scenario: &Scenario,
) -> Result<(Scenario, ReferenceImages, TagSource<'s>), ImageError> {
    let render = &scenario.render;
    let family = render.tag_family;
    if render.tags.is_empty() {
        return Err(ImageError::Tags {
            reason: "the scenario has no [[render.tags]]".into(),
        });
    }
    let ids: Vec<u32> = render.tags.iter().map(|t| t.id).collect();
    if let Some(id) = ids
        .iter()
        .enumerate()
        .find_map(|(k, id)| ids[..k].contains(id).then_some(id))
    {
        return Err(ImageError::Tags {
            reason: format!("tag {id} is given twice"),
        });
    }
    let faces: Vec<TexturedFace> = render.tags.iter().filter_map(|t| t.face(family)).collect();
    let points: Vec<Vec3> = render.tags.iter().flat_map(|t| t.corners()).collect();
    let camera = scenario.camera;
    let mut detector = TagDetector::new(TagDetectorParams {
        family,
        ..Default::default()
    })
    .map_err(|e| ImageError::Tags {
        reason: e.to_string(),
    })?;
    let mut scene = FaceScene::new(camera, faces, BACKGROUND, render);
    let mut image = GrayImage::new(camera.width, camera.height);
    let mut detect = |pose: &Pose, which: &'static str, image: &mut GrayImage| {
        scene.shoot(pose, image);
        let found = detector.detect(image);
        let mut pixels = vec![None; points.len()];
        corners_of(&ids, &found, &mut pixels);
        match ids
            .iter()
            .zip(pixels.chunks(4))
            .find(|(_, c)| c[0].is_none())
        {
            Some((id, _)) => Err(ImageError::Tags {
                reason: format!("tag {id} is not detected in the {which} image"),
            }),
            None => Ok(pixels.into_iter().flatten().collect::<Vec<_>>()),
        }
    };
    let desired = detect(&Pose::identity(), "desired", &mut image)?;
    let initial = detect(&scenario.desired_from_initial, "initial", &mut image)?;
    let mut tag_scenario = scenario.clone();
    tag_scenario.points = points;
    // a tag that leaves the image is lost (its points missing), not the end of the run
    tag_scenario.servo.stop_on_leave = false;
    let reference = ReferenceImages {
        initial: initial.iter().map(|p| camera.normalize(p)).collect(),
        desired: desired.iter().map(|p| camera.normalize(p)).collect(),
    };
    let source = TagSource {
        scene,
        ids,
        detector,
        tracking: Tracking::new(image, desired, 0.0),
    };
    Ok((tag_scenario, reference, source))
}

impl<'s> TagSource<'s> {
    /// Shows every image of the loop to `sink` (for saving frames).
    pub fn with_frame_sink(mut self, sink: impl FnMut(&FrameView) + 's) -> Self {
        self.tracking.sink = Some(Box::new(sink));
        self
    }
}

impl MeasurementSource for TagSource<'_> {
    fn measure(&mut self, frame: &Frame, out: &mut [Option<Vec3>]) {
        let t = &mut self.tracking;
        self.scene.shoot(frame.desired_from_camera, &mut t.image);
        let found = self.detector.detect(&t.image);
        corners_of(&self.ids, &found, &mut t.tracked);
        t.publish(frame, out, |_| false);
    }

    fn tracker_stats(&self) -> Option<TrackerStats> {
        Some(self.tracking.stats.stats("apriltag"))
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::assert_near_goal;
    use super::*;
    use crate::{RunOptions, Session};
    use servo::Method;

    const TWO_TAGS: &str = include_str!("../../../../scenarios/apriltag-two-tags.toml");

    /// The shipped two-tag scenario through rendered images and the AprilTag detector: it
    /// converges to < 1 mm and < 0.1°, every corner detected in every frame, within a few
    /// hundredths of a pixel of its true projection.
    #[test]
    fn two_tags_converge_through_the_detector() {
        let s = Scenario::from_toml_str(TWO_TAGS, "apriltag-two-tags.toml").unwrap();
        let (scenario, reference, mut source) = tag_setup(&s).expect("tags");
        assert_eq!(scenario.points.len(), 8);
        let session =
            Session::with_reference(&scenario, RunOptions::from_scenario(&scenario), reference);
        let mut controller = session.build_controller(Method::Trifocal).unwrap();
        let r = session.run_with(controller.as_mut(), &mut source);
        let t = r.summary.tracker.as_ref().unwrap();
        println!("{:?}", r.summary);
        assert!(r.summary.converged, "{:?}", r.summary);
        assert_near_goal(&r.summary, "two tags", 1e-3, 0.1);
        assert_eq!((t.lost_points, t.identity_swaps), (0, 0), "{t:?}");
        assert!(t.mean_error_px.unwrap() < 0.01, "{t:?}");
        assert!(t.max_error_px.unwrap() < 0.05, "{t:?}");
    }

    /// Four tags on a card folded in two (two planes, 25° each way): the general route, and
    /// the same convergence.
    #[test]
    fn tags_on_two_planes_converge_by_the_general_route() {
        let text = include_str!("../../../../scenarios/apriltag-folded-card.toml");
        let s = Scenario::from_toml_str(text, "apriltag-folded-card.toml").unwrap();
        let (scenario, reference, mut source) = tag_setup(&s).expect("tags");
        assert_eq!(scenario.points.len(), 16);
        let session =
            Session::with_reference(&scenario, RunOptions::from_scenario(&scenario), reference);
        let mut controller = session.build_controller(Method::Trifocal).unwrap();
        let r = session.run_with(controller.as_mut(), &mut source);
        assert!(
            r.summary
                .notes
                .iter()
                .any(|n| n.starts_with("route: general")),
            "{:?}",
            r.summary.notes
        );
        assert!(r.summary.converged, "{:?}", r.summary);
        assert_near_goal(&r.summary, "folded card", 1e-3, 0.1);
    }

    #[test]
    fn a_tag_out_of_view_or_twice_is_a_clear_error() {
        let s = Scenario::from_toml_str(TWO_TAGS, "t.toml").unwrap();
        let mut behind = s.clone();
        behind.render.tags[1].centre = [2.0, 0.0, 0.5];
        let e = tag_setup(&behind).unwrap_err().to_string();
        assert_eq!(e, "tag 1 is not detected in the desired image");
        let mut twice = s.clone();
        twice.render.tags[1].id = 0;
        assert_eq!(
            tag_setup(&twice).unwrap_err().to_string(),
            "tag 0 is given twice"
        );
        let mut none = s;
        none.render.tags.clear();
        assert!(tag_setup(&none)
            .unwrap_err()
            .to_string()
            .contains("no [[render.tags]]"));
    }
}
