//! The tags of a `serve` session: a tag's four corners as points with ids (4·id + corner).

use serde::Deserialize;

/// A tag of the init: its four corners in the initial and the desired images, in the
/// detector's order (the same order in every message).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TagInit {
    id: u64,
    initial: [[f64; 2]; TAG_CORNERS],
    desired: [[f64; 2]; TAG_CORNERS],
}

/// A tag detected in a frame.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TagFrame {
    id: u64,
    corners: [[f64; 2]; TAG_CORNERS],
}

/// Corners of a tag; corner c of tag t is the point of id `TAG_CORNERS · t + c`.
pub const TAG_CORNERS: usize = 4;

/// The point id of corner `corner` of tag `tag` (None when it does not fit in 64 bits).
pub fn tag_corner_id(tag: u64, corner: usize) -> Option<u64> {
    tag.checked_mul(TAG_CORNERS as u64)?
        .checked_add(corner as u64)
}

/// The points of a tag init: every tag's corners in order, with their ids (4·id + corner).
pub(super) type TagPoints = (Vec<[f64; 2]>, Vec<[f64; 2]>, Vec<u64>, Vec<u64>);

pub(super) fn tag_init(tags: &[TagInit]) -> Result<TagPoints, String> {
    let (mut initial, mut desired, mut ids, mut names) = (vec![], vec![], vec![], vec![]);
    for tag in tags {
        if names.contains(&tag.id) {
            return Err(format!("tag {} given twice", tag.id));
        }
        names.push(tag.id);
        for c in 0..TAG_CORNERS {
            ids.push(tag_corner_id(tag.id, c).ok_or_else(|| {
                format!("tag id {} is too large (at most {})", tag.id, u64::MAX / 4)
            })?);
            initial.push(tag.initial[c]);
            desired.push(tag.desired[c]);
        }
    }
    Ok((initial, desired, ids, names))
}

/// The point ids of a tag frame and their pixels.
pub(super) type TagFrameData = (Vec<u64>, Vec<Option<[f64; 2]>>);

/// The ids and pixels of a tag frame; tags the init did not name go to `unknown`.
pub(super) fn tag_frame(
    tags: &[TagFrame],
    known: &[u64],
    unknown: &mut Vec<u64>,
) -> Result<TagFrameData, String> {
    let (mut ids, mut points) = (vec![], vec![]);
    for (i, tag) in tags.iter().enumerate() {
        if tags[..i].iter().any(|t| t.id == tag.id) {
            return Err(format!("tag {} detected twice", tag.id));
        }
        if !known.contains(&tag.id) {
            unknown.push(tag.id);
            continue;
        }
        for (c, p) in tag.corners.iter().enumerate() {
            ids.push(tag_corner_id(tag.id, c).expect("a known tag's ids fit"));
            points.push(Some(*p));
        }
    }
    Ok((ids, points))
}
