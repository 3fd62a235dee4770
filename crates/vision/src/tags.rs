//! AprilTags: detection with the AprilTag 3 library of the April Robotics Laboratory (the C
//! library ROS, ViSP and OpenCV's contrib use, statically linked through the `apriltag` crate,
//! which builds it from its bundled sources), and the tags' bitmaps for rendering them.
//!
//! Corners are in the library's order: they wrap counter-clockwise around the tag as it is
//! printed (seen with the image's y axis down): bottom-left, bottom-right, top-right, top-left of
//! the tag's bitmap. A tag's corner c is the point of id 4·id + c of a servo task. Pixel
//! coordinates put a pixel's centre at whole numbers, as the rest of this project (the library
//! itself, and so ViSP's vpDetectorAprilTag, put it at half-integers: their corners are ours plus
//! (0.5, 0.5)).

mod refine;

use crate::error::{invalid, within, SettingError};
use crate::{Texture, TexturedFace};
use geometry::Vec3;
use image::GrayImage;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// A tag family the detector decodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TagFamily {
    /// tag36h11, the recommended family (587 ids), the default.
    #[default]
    Tag36h11,
    /// tag25h9 (35 ids).
    Tag25h9,
    /// tag16h5 (30 ids; many false detections on textured scenes).
    Tag16h5,
    /// tagCircle21h7 (38 ids).
    TagCircle21h7,
    /// tagCircle49h12 (65535 ids).
    TagCircle49h12,
    /// tagCustom48h12 (42211 ids).
    TagCustom48h12,
    /// tagStandard41h12 (2115 ids).
    TagStandard41h12,
    /// tagStandard52h13 (48714 ids).
    TagStandard52h13,
}

impl TagFamily {
    /// Every family, as [`TagFamily::name`] names them.
    pub const ALL: [TagFamily; 8] = [
        TagFamily::Tag36h11,
        TagFamily::Tag25h9,
        TagFamily::Tag16h5,
        TagFamily::TagCircle21h7,
        TagFamily::TagCircle49h12,
        TagFamily::TagCustom48h12,
        TagFamily::TagStandard41h12,
        TagFamily::TagStandard52h13,
    ];

    /// The family's name as the library and the command line write it (`tag36h11`).
    pub fn name(self) -> &'static str {
        match self {
            TagFamily::Tag36h11 => "tag36h11",
            TagFamily::Tag25h9 => "tag25h9",
            TagFamily::Tag16h5 => "tag16h5",
            TagFamily::TagCircle21h7 => "tagcircle21h7",
            TagFamily::TagCircle49h12 => "tagcircle49h12",
            TagFamily::TagCustom48h12 => "tagcustom48h12",
            TagFamily::TagStandard41h12 => "tagstandard41h12",
            TagFamily::TagStandard52h13 => "tagstandard52h13",
        }
    }

    /// The family of a name (as [`TagFamily::name`], case-insensitive).
    pub fn from_name(name: &str) -> Option<TagFamily> {
        let name = name.to_ascii_lowercase();
        TagFamily::ALL.into_iter().find(|f| f.name() == name)
    }

    fn library(self) -> apriltag::Family {
        match self {
            TagFamily::Tag36h11 => apriltag::Family::tag_36h11(),
            TagFamily::Tag25h9 => apriltag::Family::tag_25h9(),
            TagFamily::Tag16h5 => apriltag::Family::tag_16h5(),
            TagFamily::TagCircle21h7 => apriltag::Family::tag_circle_21h7(),
            TagFamily::TagCircle49h12 => apriltag::Family::tag_circle_49h12(),
            TagFamily::TagCustom48h12 => apriltag::Family::tag_custom_48h12(),
            TagFamily::TagStandard41h12 => apriltag::Family::tag_standard_41h12(),
            TagFamily::TagStandard52h13 => apriltag::Family::tag_standard_52h13(),
        }
    }

    /// The tag's bitmap as printed, one texel per cell, white border included (tag36h11:
    /// 10 × 10, 0 = black, 255 = white), row 0 at the top; None for an id the family lacks.
    ///
    /// ```
    /// use vision::TagFamily;
    ///
    /// let tag = TagFamily::Tag36h11.bitmap(0).unwrap();
    /// assert_eq!(tag.dimensions(), (10, 10));
    /// // a white outer border, then a black one
    /// assert_eq!((tag.get_pixel(0, 0).0[0], tag.get_pixel(1, 1).0[0]), (255, 0));
    /// assert!(TagFamily::Tag36h11.bitmap(100_000).is_none());
    /// ```
    pub fn bitmap(self, id: u32) -> Option<GrayImage> {
        use apriltag::families::ApriltagFamily;
        let family = self.library().into_raw();
        // SAFETY: `family` is a valid family from its create function, read here and freed by
        // its destroy function below; the image apriltag_to_image returns is read within its
        // width, height and stride, then freed.
        unsafe {
            let bitmap = if id < (*family).ncodes {
                let img = apriltag_sys::apriltag_to_image(family, id as i32);
                let (w, h, stride) = ((*img).width, (*img).height, (*img).stride);
                let mut out = GrayImage::new(w as u32, h as u32);
                for y in 0..h {
                    for x in 0..w {
                        let v = *(*img).buf.add((y * stride + x) as usize);
                        out.put_pixel(x as u32, y as u32, image::Luma([v]));
                    }
                }
                apriltag_sys::image_u8_destroy(img);
                Some(out)
            } else {
                None
            };
            destroy(self, family);
            bitmap
        }
    }
}

impl TagFamily {
    /// The bitmap's side and the side of the square whose corners the detector reports, in
    /// cells (tag36h11: 10 and 8).
    pub fn layout(self) -> (u32, u32) {
        use apriltag::families::ApriltagFamily;
        let family = self.library().into_raw();
        // SAFETY: a valid family from its create function, read, then freed.
        unsafe {
            let layout = (
                (*family).total_width as u32,
                (*family).width_at_border as u32,
            );
            destroy(self, family);
            layout
        }
    }
}

/// Texels per cell of a rendered tag: the bilinear texture sampling then blurs only the cells'
/// edges, as a printed tag's are.
const TEXELS_PER_CELL: usize = 8;

/// A printed AprilTag in the scene of `simulate --images apriltag` (a `[[render.tags]]` entry of
/// a scenario): its id, where it is and how large.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TagSpec {
    /// The tag's id in the family of `[render] tag_family`.
    pub id: u32,
    /// The tag's centre in the desired camera's frame Fd (metres).
    pub centre: [f64; 3],
    /// The side of the tag's square whose corners are detected (metres; for tag36h11 the
    /// black square, 8 of its 10 cells).
    pub size: f64,
    /// The tag's orientation in Fd as θu (degrees): zero, the tag faces the desired camera
    /// upright (its x axis along the image's, its y axis down, its normal away from the camera).
    #[serde(default)]
    pub thetau_deg: [f64; 3],
}

impl TagSpec {
    /// Every value in range for `family`, else the field and why.
    pub fn validate(&self, family: TagFamily) -> Result<(), SettingError> {
        if family.bitmap(self.id).is_none() {
            return invalid("tags", format!("{} has no id {}", family.name(), self.id));
        }
        if !(self.size > 0.0 && self.size <= 10.0) {
            return invalid(
                "tags",
                format!("size must be in (0, 10] m (got {})", self.size),
            );
        }
        let finite = self
            .centre
            .iter()
            .chain(&self.thetau_deg)
            .all(|x| x.abs() <= 1e4);
        if !finite {
            return invalid(
                "tags",
                "centre and thetau_deg must be numbers within ±10000".into(),
            );
        }
        Ok(())
    }

    fn axes(&self) -> (Vec3, Vec3) {
        let r = nalgebra::Rotation3::new(Vec3::from(self.thetau_deg).map(f64::to_radians));
        (r * Vec3::x(), r * Vec3::y())
    }

    /// The four corners the detector reports, in its order (bottom-left, bottom-right,
    /// top-right, top-left of the printed tag), in Fd.
    pub fn corners(&self) -> [Vec3; 4] {
        let (x, y) = self.axes();
        let (c, h) = (Vec3::from(self.centre), 0.5 * self.size);
        [
            c - h * x + h * y,
            c + h * x + h * y,
            c + h * x - h * y,
            c - h * x - h * y,
        ]
    }

    /// The tag as a textured face: its whole bitmap, white border included (None for an id the
    /// family lacks).
    pub fn face(&self, family: TagFamily) -> Option<TexturedFace> {
        let bitmap = family.bitmap(self.id)?;
        let (total, border) = family.layout();
        let n = bitmap.width() as usize * TEXELS_PER_CELL;
        let texels: Vec<f32> = (0..n * n)
            .map(|k| {
                let (x, y) = ((k % n) / TEXELS_PER_CELL, (k / n) / TEXELS_PER_CELL);
                f32::from(bitmap.get_pixel(x as u32, y as u32).0[0])
            })
            .collect();
        let (x, y) = self.axes();
        let side = self.size * f64::from(total) / f64::from(border);
        Some(TexturedFace {
            origin: Vec3::from(self.centre) - 0.5 * side * (x + y),
            edge_s: side * x,
            edge_t: side * y,
            texture: Texture::from_texels(n, n, &texels),
            outward: None,
        })
    }
}

/// Frees a family made by its create function.
///
/// # Safety
/// `family` comes from `family_kind`'s create function and is not used afterwards.
unsafe fn destroy(family_kind: TagFamily, family: *mut apriltag_sys::apriltag_family_t) {
    use apriltag_sys as sys;
    match family_kind {
        TagFamily::Tag36h11 => sys::tag36h11_destroy(family),
        TagFamily::Tag25h9 => sys::tag25h9_destroy(family),
        TagFamily::Tag16h5 => sys::tag16h5_destroy(family),
        TagFamily::TagCircle21h7 => sys::tagCircle21h7_destroy(family),
        TagFamily::TagCircle49h12 => sys::tagCircle49h12_destroy(family),
        TagFamily::TagCustom48h12 => sys::tagCustom48h12_destroy(family),
        TagFamily::TagStandard41h12 => sys::tagStandard41h12_destroy(family),
        TagFamily::TagStandard52h13 => sys::tagStandard52h13_destroy(family),
    }
}

/// The detector's settings (the `[tracker]`-like `--tag-*` flags of `track`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TagDetectorParams {
    /// The family decoded.
    pub family: TagFamily,
    /// Quads are found on the image decimated by this factor (1: full resolution, the most
    /// accurate; 2: about twice as fast, the library's default), corners refined at full
    /// resolution.
    pub decimate: f64,
    /// Gaussian blur (pixels) before the quad search (0: none).
    pub blur_sigma: f64,
    /// Bits the decoder may correct (at most 2 here: more gives false detections).
    pub max_hamming: u32,
    /// Detections whose decision margin is below this are dropped (the library's measure of how
    /// well the bits are read; real tags score 30 to 200).
    pub min_margin: f64,
    /// Refine each corner as the intersection of its two edges located to sub-pixel accuracy
    /// (the library's own corners are ~0.15 px off on sharp synthetic edges); off: the
    /// library's corners, as ViSP reports them.
    pub refine_corners: bool,
}

impl Default for TagDetectorParams {
    fn default() -> Self {
        TagDetectorParams {
            family: TagFamily::Tag36h11,
            decimate: 1.0,
            blur_sigma: 0.0,
            max_hamming: 1,
            min_margin: 20.0,
            refine_corners: true,
        }
    }
}

impl TagDetectorParams {
    /// Every value in range, else the field and why.
    pub fn validate(&self) -> Result<(), SettingError> {
        within("decimate", self.decimate, 1.0, 8.0)?;
        within("blur_sigma", self.blur_sigma, 0.0, 10.0)?;
        if self.max_hamming > 2 {
            return invalid(
                "max_hamming",
                format!("must be 0, 1 or 2 (got {})", self.max_hamming),
            );
        }
        within("min_margin", self.min_margin, 0.0, 1e4)?;
        Ok(())
    }
}

/// Images narrower or lower than this (pixels) hold no tag: the smallest family's 6 cells at
/// two pixels each, plus a border.
pub const MIN_SIDE_PX: usize = 16;

/// One tag found in an image.
#[derive(Debug, Clone, PartialEq)]
pub struct TagDetection {
    /// The tag's id in its family.
    pub id: u32,
    /// The four corners (pixels, the library's order: see the module doc).
    pub corners: [Vector2<f64>; 4],
    /// The tag's centre (pixels).
    pub centre: Vector2<f64>,
    /// Bits corrected by the decoder.
    pub hamming: u32,
    /// The library's decision margin.
    pub margin: f64,
}

/// The AprilTag detector of one family.
pub struct TagDetector {
    params: TagDetectorParams,
    detector: apriltag::Detector,
    buffer: Option<apriltag::Image>,
    /// The family's width at the border (cells across the detected square), for refining.
    cells: u32,
}

impl std::fmt::Debug for TagDetector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TagDetector")
            .field("params", &self.params)
            .finish()
    }
}

// SAFETY: the detector and its image buffer are owned by this value and used only through
// `&mut self`; the library keeps no reference to them elsewhere (its worker pool is started and
// joined inside each detect call).
unsafe impl Send for TagDetector {}

impl TagDetector {
    /// A detector with these settings (checked).
    pub fn new(params: TagDetectorParams) -> Result<Self, SettingError> {
        params.validate()?;
        let mut detector = apriltag::DetectorBuilder::new()
            .add_family_bits(params.family.library(), params.max_hamming as usize)
            .build()
            .map_err(|e| SettingError {
                field: "family",
                reason: format!("the AprilTag library refused it: {e}"),
            })?;
        detector.set_decimation(params.decimate as f32);
        detector.set_sigma(params.blur_sigma as f32);
        detector.set_refine_edges(true);
        // one thread: the detections are then the same whatever the machine
        detector.set_thread_number(1);
        Ok(TagDetector {
            cells: params.family.layout().1,
            params,
            detector,
            buffer: None,
        })
    }

    /// The settings.
    pub fn params(&self) -> &TagDetectorParams {
        &self.params
    }

    /// The tags in `image`, by increasing id (a tag seen twice keeps its better detection).
    pub fn detect(&mut self, image: &GrayImage) -> Vec<TagDetection> {
        let (w, h) = (image.width() as usize, image.height() as usize);
        // The library reads past tiny images (a 1×1 image crashed it); no tag fits in one anyway.
        if w < MIN_SIDE_PX || h < MIN_SIDE_PX {
            return Vec::new();
        }
        let reuse = self
            .buffer
            .as_ref()
            .is_some_and(|b| (b.width(), b.height()) == (w, h));
        if !reuse {
            self.buffer = apriltag::Image::zeros_with_alignment(w, h, 96).ok();
        }
        let Some(buffer) = self.buffer.as_mut() else {
            return Vec::new();
        };
        let stride = buffer.stride();
        let dst = buffer.as_slice_mut();
        for (y, row) in image.as_raw().chunks_exact(w).enumerate() {
            dst[y * stride..y * stride + w].copy_from_slice(row);
        }
        let mut found: Vec<TagDetection> = self
            .detector
            .detect(buffer)
            .into_iter()
            .filter(|d| f64::from(d.decision_margin()) >= self.params.min_margin)
            .map(|d| {
                // The library puts a pixel's centre at (x + ½, y + ½); this project (its
                // camera, renderers and trackers, as ViSP's vpImagePoint and OpenCV) at (x, y).
                let pixel = |p: [f64; 2]| Vector2::new(p[0] - 0.5, p[1] - 0.5);
                TagDetection {
                    id: d.id() as u32,
                    corners: d.corners().map(pixel),
                    centre: pixel(d.center()),
                    hamming: d.hamming() as u32,
                    margin: f64::from(d.decision_margin()),
                }
            })
            .collect();
        if self.params.refine_corners {
            for d in &mut found {
                if let Some(c) = refine::refine_quad(image, &d.corners, self.cells) {
                    d.corners = c;
                }
            }
        }
        found.sort_by(|a, b| a.id.cmp(&b.id).then(b.margin.total_cmp(&a.margin)));
        found.dedup_by_key(|d| d.id);
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tag's bitmap drawn large on white, detected: its id and its four corners where they
    /// were drawn, in the documented order.
    #[test]
    fn a_drawn_tag_is_found_with_its_corners_in_order() {
        for family in [
            TagFamily::Tag36h11,
            TagFamily::Tag25h9,
            TagFamily::TagStandard41h12,
        ] {
            let id = 7;
            let bitmap = family.bitmap(id).unwrap();
            let cells = bitmap.width();
            let scale = 20;
            let margin = 40;
            let side = cells * scale + 2 * margin;
            let image = GrayImage::from_fn(side, side, |x, y| {
                let inside = |v: u32| v >= margin && v < margin + cells * scale;
                if inside(x) && inside(y) {
                    bitmap
                        .get_pixel((x - margin) / scale, (y - margin) / scale)
                        .to_owned()
                } else {
                    image::Luma([255])
                }
            });
            let mut detector = TagDetector::new(TagDetectorParams {
                family,
                ..Default::default()
            })
            .unwrap();
            let found = detector.detect(&image);
            assert_eq!(found.len(), 1, "{family:?}");
            assert_eq!(found[0].id, id);
            // the black square's corners: the tag proper lies inside the white border cells
            // (width_at_border of the family); its pixel edges are at whole pixels.
            let border = found[0].corners;
            let (lo, hi) = (
                border.iter().map(|p| p.x).fold(f64::MAX, f64::min),
                border.iter().map(|p| p.x).fold(f64::MIN, f64::max),
            );
            assert!(hi - lo > 90.0, "{border:?}");
            // order: bottom-left, bottom-right, top-right, top-left (y down)
            let [bl, br, tr, tl] = border;
            assert!(
                bl.x < br.x && tl.x < tr.x && bl.y > tl.y && br.y > tr.y,
                "{border:?}"
            );
            // refined corners on the edges between whole pixels: at half-pixels exactly
            let (total, inner) = family.layout();
            let lo = f64::from(margin + scale * (total - inner) / 2) - 0.5;
            let hi = f64::from(margin + scale * (total + inner) / 2) - 0.5;
            let expected = [[lo, hi], [hi, hi], [hi, lo], [lo, lo]];
            for (c, e) in border.iter().zip(expected) {
                let off = (c.x - e[0]).hypot(c.y - e[1]);
                assert!(off < 0.02, "{family:?}: {border:?} vs {expected:?}");
            }
        }
    }

    #[test]
    fn families_have_names_and_bad_settings_are_refused() {
        for f in TagFamily::ALL {
            assert_eq!(TagFamily::from_name(f.name()), Some(f));
            assert!(f.bitmap(0).is_some(), "{f:?}");
        }
        let bad = TagDetectorParams {
            decimate: 0.5,
            ..Default::default()
        };
        assert_eq!(
            TagDetector::new(bad).unwrap_err().to_string(),
            "decimate: must be in [1, 8] (got 0.5)"
        );
    }
}
