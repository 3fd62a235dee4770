//! A blob tracker at the level of ViSP's `vpDot2` (the dots of §6.1 of the paper), for bright
//! or dark dots on real footage and on our renders.
//!
//! Each dot learns from its seed, and follows over time, its **polarity** (brighter or darker
//! than its surroundings; `auto` takes it from the seed), its **grey levels** (the blob's and
//! its surroundings': the threshold is halfway), its **area**, **extent** and **shape** (second
//! moments). Each frame, a dot is looked for from its predicted position (last position plus
//! last motion): the 4-connected component of blob pixels there, filled within a window sized
//! from the dot's own extent and motion. The component must pass the checks against the model:
//! area and elongation within a ratio of the last ones, grey level and contrast consistent,
//! and vpDot2's ellipse test (the blob fills its moment ellipse and background surrounds it: a
//! dot that merged with another region fails). When the component there fails, the dot is
//! searched in a window of five times its size (as vpDot2 does), and the valid blob nearest
//! to the prediction is taken, unless it is another dot's or nearer to another dot's
//! prediction. A dot found nowhere is reported LOST ([`PointStatus::Lost`]), never moved onto
//! another blob; two dots that find the same blob (they merged) are both lost. A lost dot
//! moves with the image of the others (the affine map of the dots still tracked) and is
//! looked for around that prediction in a window that grows while it stays lost; when found
//! it is reported [`PointStatus::Reacquired`].
//!
//! The sub-pixel centre is the centroid of the blob and a border around it, each pixel
//! weighted by its coverage clamp((I − b) / (l − b), 0, 1) (l the blob's grey level, b the
//! surroundings'), so that anti-aliased edge pixels count with their share: within a few
//! hundredths of a pixel of the true ellipse centre on our renders. (vpDot2 takes the centroid
//! of the binary region inside its threshold; the two agree to about 0.1 px on real dots.)
//!
//! A blob cut by the image border is still followed (as vpDot2 does) but reported
//! [`PointStatus::Clipped`]: its centre is that of its visible part only.
mod detect;
mod ellipse;
mod locate;
mod measure;
mod params;
mod segment;
mod start;
mod tracker;

pub use detect::detect_blobs;
pub use params::{Blob, BlobTrackerParams, Polarity, TrackError};
pub use tracker::BlobTracker;

#[cfg(test)]
mod tests;
