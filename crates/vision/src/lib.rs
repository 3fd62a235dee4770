//! Images in the servo loop: synthetic camera images of the paper's target (§6.1: black disks on
//! white, drawn as their true perspective ellipses, anti-aliased, with blur, brightness change
//! and sensor noise) and of textured boxes, a dark-blob tracker in the spirit of ViSP's `vpDot2`
//! and a pyramidal Lucas–Kanade corner tracker that turn the images back into point
//! measurements, identities kept, a lost point reported missing.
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
mod render;
mod texture;

pub use annotate::{annotate, write_gif};
pub use blob::{detect_blobs, Blob, BlobTracker, BlobTrackerParams, TrackError};
pub use corners::{shi_tomasi, CornerParams, CornerTracker};
pub use error::SettingError;
pub use image::GrayImage;
pub use render::{disk_ellipse_centre, Disk, DiskRenderer, Occlusion, RenderSettings, Sensor};
pub use texture::{render_faces, BoxSpec, Texture, TexturedFace};
