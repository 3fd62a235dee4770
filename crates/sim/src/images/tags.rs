//! The servo loop closed through images of AprilTags (`simulate --images apriltag`): the tags of
//! `[[render.tags]]` are rendered as textured squares, and every image is given to the AprilTag
//! detector ([`vision::TagDetector`]); the four corners of each tag, in the detector's order,
//! are the points (corner c of the k-th tag of the list is point 4k + c), and a tag that is not
//! detected loses its four points. The initial and desired images the controller is built from
//! are detections too, not projections.

use super::{tracked_scenario, FaceScene, FaceSource, FaceTracker, ImageError};
use crate::{ReferenceImages, Scenario};
use geometry::{Pose, Vec3};
use nalgebra::Vector2;
use vision::{GrayImage, TagDetection, TagDetector, TagDetectorParams, TexturedFace};

/// Grey level behind the tags (a white wall would hide their white border).
const BACKGROUND: u8 = 160;

/// Renders the tags and detects them.
pub type TagSource<'s> = FaceSource<'s, TagTracker>;

/// The AprilTag detector as a tracker: the corners of the tags `ids` in each image, in point
/// order (corner c of the k-th tag is point 4k + c; a tag not detected loses its four).
pub struct TagTracker {
    ids: Vec<u32>,
    detector: TagDetector,
}

impl FaceTracker for TagTracker {
    const NAME: &'static str = "apriltag";
    fn follow(&mut self, image: &GrayImage, out: &mut [Option<Vector2<f64>>]) {
        let found = self.detector.detect(image);
        corners_of(&self.ids, &found, out);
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
    let detector = TagDetector::new(TagDetectorParams {
        family,
        ..Default::default()
    })
    .map_err(|e| ImageError::Tags {
        reason: e.to_string(),
    })?;
    let mut tracker = TagTracker { ids, detector };
    let mut scene = FaceScene::new(camera, faces, BACKGROUND, render);
    let mut image = GrayImage::new(camera.width, camera.height);
    let mut detect = |pose: &Pose, which: &'static str, image: &mut GrayImage| {
        scene.shoot(pose, image);
        let mut pixels = vec![None; points.len()];
        tracker.follow(image, &mut pixels);
        match tracker
            .ids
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
    // a tag that leaves the image is lost (its four points missing)
    let (tag_scenario, reference) = tracked_scenario(scenario, points, &initial, &desired);
    let source = FaceSource::new(scene, tracker, image, desired);
    Ok((tag_scenario, reference, source))
}

#[cfg(test)]
mod tests {
    use super::super::tests::assert_near_goal;
    use super::*;
    use crate::{RunOptions, Session};
    use servo::Method;

    const TWO_TAGS: &str = include_str!("../../../../scenarios/apriltag-two-tags.toml");

    /// The scenario `text` (file `name`, `corners` tag corners) run by the trifocal law through
    /// rendered images and the detector.
    fn run_tags(text: &str, name: &str, corners: usize) -> results::RunResult {
        let s = Scenario::from_toml_str(text, name).unwrap();
        let (scenario, reference, mut source) = tag_setup(&s).expect("tags");
        assert_eq!(scenario.points.len(), corners);
        let session =
            Session::with_reference(&scenario, RunOptions::from_scenario(&scenario), reference);
        let mut controller = session.build_controller(Method::Trifocal).unwrap();
        session.run_with(controller.as_mut(), &mut source)
    }

    /// The shipped two-tag scenario through rendered images and the AprilTag detector: it
    /// converges to < 1 mm and < 0.1°, every corner detected in every frame, within a few
    /// hundredths of a pixel of its true projection.
    #[test]
    fn two_tags_converge_through_the_detector() {
        let r = run_tags(TWO_TAGS, "apriltag-two-tags.toml", 8);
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
        let r = run_tags(text, "apriltag-folded-card.toml", 16);
        let general = r
            .summary
            .notes
            .iter()
            .any(|n| n.starts_with("route: general"));
        assert!(general, "{:?}", r.summary.notes);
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
