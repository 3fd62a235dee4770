//! Images in the servo loop: synthetic camera images of the paper's target (§6.1: black disks on
//! white, drawn as their true perspective ellipses, anti-aliased, with blur, brightness change
//! and sensor noise) and of textured boxes; a blob tracker at the level of ViSP's `vpDot2` (bright
//! or dark dots, on our renders and on real footage) and a pyramidal Lucas–Kanade corner tracker
//! that turn the images back into point measurements, identities kept, each point's status
//! ([`PointStatus`]) reported; image sequences as users hold them ([`ImageSequence`]) and the
//! comparison of a track with a reference one ([`compare_tracks`]).
//!
//! This crate knows the camera model (`geometry`) but nothing of controllers or scenarios; the
//! loop through images is closed in the simulator (`sim`), which sits above this crate.
//!
//! Every item is exported here, at the crate root; the modules are private.

#![deny(missing_docs)]

mod annotate;
mod blob;
mod corners;
mod error;
mod evaluate;
mod render;
mod sequence;
mod status;
mod tags;
mod texture;

pub use annotate::{annotate, annotate_points, write_gif};
pub use blob::{detect_blobs, Blob, BlobTracker, BlobTrackerParams, Polarity, TrackError};
pub use corners::{shi_tomasi, CornerParams, CornerTracker, LossReason, TrackInfo};
pub use error::SettingError;
pub use evaluate::{
    compare_tracks, parse_point_track, read_point_track, PointTrack, TrackComparison,
};
pub use image::GrayImage;
pub use render::{disk_ellipse_centre, Disk, DiskRenderer, Occlusion, RenderSettings, Sensor};
pub use sequence::{read_gray, ImageReadError, ImageSequence, SequenceError};
pub use status::PointStatus;
pub use tags::{TagDetection, TagDetector, TagDetectorParams, TagFamily, TagSpec, MIN_SIDE_PX};
pub use texture::{render_faces, BoxSpec, Texture, TexturedFace};
