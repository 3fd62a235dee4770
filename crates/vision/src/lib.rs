//! Images in the servo loop: synthetic camera images of the paper's target (§6.1: black disks on
//! white, drawn as their true perspective ellipses, anti-aliased, with blur, brightness change
//! and sensor noise) and a dark-blob tracker in the spirit of ViSP's `vpDot2` that turns the
//! images back into point measurements, identities kept, a lost blob reported missing.
//!
//! This crate knows the camera model (`geometry`) but nothing of controllers or scenarios; the
//! loop through images is closed in `sim::images`.

pub mod annotate;
pub mod blob;
mod checks;
pub mod corners;
pub mod evaluate;
pub mod render;
pub mod sequence;
pub mod status;
pub mod texture;

pub use annotate::{annotate, annotate_points, write_gif};
pub use blob::{detect_blobs, Blob, BlobTracker, BlobTrackerParams, Polarity, TrackError};
pub use corners::{shi_tomasi, CornerParams, CornerTracker, LossReason, TrackInfo};
pub use evaluate::{
    compare_tracks, parse_point_track, read_point_track, PointTrack, TrackComparison,
};
pub use image::GrayImage;
pub use render::{disk_ellipse_centre, Disk, DiskRenderer, Occlusion, RenderSettings, Sensor};
pub use sequence::{read_gray, ImageReadError, ImageSequence, SequenceError};
pub use status::PointStatus;
pub use texture::{render_faces, BoxSpec, Texture, TexturedFace};
