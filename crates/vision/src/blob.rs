//! A dark-blob tracker in the spirit of ViSP's `vpDot2` (used in §6.1 of the paper on the nine
//! black dots): in a search window around the predicted position (previous position plus
//! velocity), pixels darker than the window's mid grey level are grouped into 4-connected
//! components; the blob's sub-pixel centre is the intensity-weighted centroid
//! c = Σ w p / Σ w with w = b − I (b the background level: the median grey level of the window's
//! outline; the threshold is halfway between b and the darkest pixel) over the component's pixels
//! and a border around them, so that the anti-aliased edge pixels count with their coverage.
//!
//! Identities never swap: a track accepts only a component inside its own window, of a
//! consistent area and elongation, not closer to another track's prediction than to its own and
//! not already taken by another track in the same frame. A blob that is not found (occluded,
//! leaving the image, cut by the image border, lost in noise) is reported missing (`None`).

mod detect;
mod params;

pub use detect::detect_blobs;
pub use params::{Blob, BlobTrackerParams, TrackError};

use detect::{Scratch, Window};
use image::GrayImage;
use nalgebra::Vector2;

#[derive(Debug, Clone, Copy)]
struct Track {
    /// Where the blob was last measured; while it is lost, where it is estimated to be (moved
    /// along with the blobs still tracked).
    last_seen: Vector2<f64>,
    /// Pixels per frame at the last measurement.
    velocity: Vector2<f64>,
    /// Frames since the last measurement (0 = measured in the latest frame).
    lost_frames: usize,
    area: f64,
    elongation: f64,
}

impl Track {
    fn predicted(&self) -> Vector2<f64> {
        if self.lost_frames == 0 {
            self.last_seen + self.velocity
        } else {
            self.last_seen
        }
    }
}

/// Follows a fixed set of blobs (ids 0..n) through an image sequence.
#[derive(Debug, Clone)]
pub struct BlobTracker {
    params: BlobTrackerParams,
    tracks: Vec<Track>,
    scratch: Scratch,
    predicted: Vec<Vector2<f64>>,
    taken: Vec<Vector2<f64>>,
    order: Vec<usize>,
    /// (previous, current) centres of the blobs measured in both of the last two frames.
    pairs: Vec<(Vector2<f64>, Vector2<f64>)>,
}

impl BlobTracker {
    /// Starts tracking the blob nearest to each seed (pixel), as a user clicking on each dot in
    /// the initial image; the blob must lie within the search window of its seed.
    pub fn new(
        image: &GrayImage,
        seeds: &[Vector2<f64>],
        params: BlobTrackerParams,
    ) -> Result<Self, TrackError> {
        params.validate()?;
        let mut tracker = BlobTracker {
            params,
            tracks: Vec::with_capacity(seeds.len()),
            scratch: Scratch::default(),
            predicted: Vec::with_capacity(seeds.len()),
            taken: Vec::with_capacity(seeds.len()),
            order: Vec::with_capacity(seeds.len()),
            pairs: Vec::with_capacity(seeds.len()),
        };
        let (w, h) = (image.width() as usize, image.height() as usize);
        for (id, seed) in seeds.iter().enumerate() {
            let not_found = TrackError::NoBlobNearSeed {
                id,
                u: seed.x,
                v: seed.y,
            };
            let win = Window::around(seed, params.search_half_px as f64, w, h)
                .ok_or(not_found.clone())?;
            let best = tracker
                .scratch
                .components(image, win, &params)
                .iter()
                .filter(|c| !c.touches_window && !c.touches_image)
                .min_by(|a, b| {
                    let da = (a.blob.centre - seed).norm();
                    let db = (b.blob.centre - seed).norm();
                    da.total_cmp(&db)
                })
                .map(|c| c.blob)
                .ok_or(not_found)?;
            if let Some(a) = tracker
                .tracks
                .iter()
                .position(|t| (t.last_seen - best.centre).norm() < 0.5)
            {
                return Err(TrackError::SameBlob { a, b: id });
            }
            tracker.tracks.push(Track {
                last_seen: best.centre,
                velocity: Vector2::zeros(),
                lost_frames: 0,
                area: best.area,
                elongation: best.elongation,
            });
        }
        Ok(tracker)
    }

    /// Starts tracking blobs already measured (their ids are their indices).
    pub fn from_blobs(blobs: &[Blob], params: BlobTrackerParams) -> Result<Self, TrackError> {
        params.validate()?;
        Ok(BlobTracker {
            params,
            tracks: blobs
                .iter()
                .map(|b| Track {
                    last_seen: b.centre,
                    velocity: Vector2::zeros(),
                    lost_frames: 0,
                    area: b.area,
                    elongation: b.elongation,
                })
                .collect(),
            scratch: Scratch::default(),
            predicted: Vec::with_capacity(blobs.len()),
            taken: Vec::with_capacity(blobs.len()),
            order: Vec::with_capacity(blobs.len()),
            pairs: Vec::with_capacity(blobs.len()),
        })
    }

    /// The number of tracked ids.
    pub fn len(&self) -> usize {
        self.tracks.len()
    }

    /// Whether it tracks no blob.
    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// The latest measured centre of each id (None while lost).
    pub fn positions(&self) -> impl Iterator<Item = Option<Vector2<f64>>> + '_ {
        self.tracks
            .iter()
            .map(|t| (t.lost_frames == 0).then_some(t.last_seen))
    }

    /// Measures every tracked blob in the next image; `out[id]` is its centre or None when it
    /// was not found. `out` must have [`BlobTracker::len`] entries.
    ///
    /// ```
    /// use geometry::{Camera, Pose, Vec3};
    /// use vision::{BlobTracker, BlobTrackerParams, DiskRenderer, RenderSettings};
    ///
    /// // Four black disks 0.8 m in front of the camera, rendered, then tracked after a small motion.
    /// let camera = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
    /// let points = [
    ///     Vec3::new(-0.1, -0.1, 0.8),
    ///     Vec3::new(0.1, -0.1, 0.8),
    ///     Vec3::new(-0.1, 0.1, 0.8),
    ///     Vec3::new(0.1, 0.1, 0.8),
    /// ];
    /// let mut renderer = DiskRenderer::target(camera, &points, RenderSettings::default());
    /// let mut image = renderer.blank_image();
    /// renderer.render(&Pose::identity(), 0, &mut image);
    /// let seeds: Vec<_> = points.iter().map(|x| camera.project(x).unwrap()).collect();
    /// let mut tracker = BlobTracker::new(&image, &seeds, BlobTrackerParams::default()).unwrap();
    /// let moved = Pose::new(Default::default(), Vec3::new(0.01, 0.0, 0.0));
    /// renderer.render(&moved, 1, &mut image);
    /// let mut tracked = vec![None; 4];
    /// tracker.track(&image, &mut tracked);
    /// // Each blob is where its disk now projects (to a fraction of a pixel).
    /// for (x, t) in points.iter().zip(&tracked) {
    ///     let truth = camera.project(&moved.inverse().transform(x)).unwrap();
    ///     assert!((t.unwrap() - truth).norm() < 0.1);
    /// }
    /// ```
    pub fn track(&mut self, image: &GrayImage, out: &mut [Option<Vector2<f64>>]) {
        debug_assert_eq!(out.len(), self.tracks.len());
        let (w, h) = (image.width() as usize, image.height() as usize);
        self.predicted.clear();
        self.predicted
            .extend(self.tracks.iter().map(Track::predicted));
        self.taken.clear();
        // Tracks measured in the previous frame first: they are the most reliable.
        self.order.clear();
        self.order.extend(0..self.tracks.len());
        let tracks = &self.tracks;
        self.order.sort_by_key(|&i| tracks[i].lost_frames);
        self.pairs.clear();
        for k in 0..self.order.len() {
            let id = self.order[k];
            let found = self.find(image, id, w, h);
            let track = &mut self.tracks[id];
            match found {
                Some(blob) => {
                    if track.lost_frames == 0 {
                        self.pairs.push((track.last_seen, blob.centre));
                        track.velocity = blob.centre - track.last_seen;
                    } else {
                        track.velocity = Vector2::zeros();
                    }
                    track.last_seen = blob.centre;
                    track.lost_frames = 0;
                    track.area = blob.area;
                    track.elongation = blob.elongation;
                    self.taken.push(blob.centre);
                    out[id] = Some(blob.centre);
                }
                None => {
                    if track.lost_frames == 0 {
                        track.last_seen += track.velocity;
                    }
                    track.lost_frames += 1;
                    out[id] = None;
                }
            }
        }
        // Lost blobs move with the image of the others: the affine map that best carries the
        // previous centres of the blobs measured twice to their new centres (least squares).
        if let Some(map) = fit_affine(&self.pairs) {
            for t in self.tracks.iter_mut() {
                if t.lost_frames > 1 {
                    t.last_seen = map(&t.last_seen);
                }
            }
        }
    }

    /// The blob of track `id` in `image`, if one passes every gate.
    fn find(&mut self, image: &GrayImage, id: usize, w: usize, h: usize) -> Option<Blob> {
        let track = self.tracks[id];
        let params = self.params;
        let predicted = self.predicted[id];
        let radius = (track.area / std::f64::consts::PI).sqrt();
        let mut half = (params.search_half_px as f64)
            .max(2.0 * radius + params.border_px as f64 + 4.0)
            * (1.0 + 0.25 * track.lost_frames.min(8) as f64);
        for _attempt in 0..2 {
            let win = Window::around(&predicted, half, w, h)?;
            let others = &self.predicted;
            let taken = &self.taken;
            let mut grow = false;
            let mut best: Option<(f64, Blob)> = None;
            for c in self.scratch.components(image, win, &params) {
                let b = &c.blob;
                if c.touches_image {
                    continue;
                }
                let area_ok = b.area <= track.area * params.area_ratio
                    && b.area * params.area_ratio >= track.area;
                let shape_ok = b.elongation <= track.elongation * params.shape_ratio
                    && b.elongation * params.shape_ratio >= track.elongation;
                if !(area_ok && shape_ok) {
                    continue;
                }
                let d = (b.centre - predicted).norm();
                let nearer_other = others
                    .iter()
                    .enumerate()
                    .any(|(j, p)| j != id && (b.centre - p).norm() < 0.5 * d);
                let already = taken
                    .iter()
                    .any(|t| (b.centre - t).norm() < radius.max(1.0));
                if nearer_other || already {
                    continue;
                }
                if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                    best = Some((d, *b));
                    grow = c.touches_window;
                }
            }
            match best {
                Some((_, blob)) if !grow => return Some(blob),
                Some(_) => half *= 2.0,
                None => return None,
            }
        }
        None
    }
}

/// The least-squares affine map p ↦ A p + b with A p_i + b ≈ q_i over `pairs` (p_i, q_i); the
/// mean translation alone with fewer than three pairs or a degenerate spread.
fn fit_affine(
    pairs: &[(Vector2<f64>, Vector2<f64>)],
) -> Option<impl Fn(&Vector2<f64>) -> Vector2<f64>> {
    if pairs.is_empty() {
        return None;
    }
    let n = pairs.len() as f64;
    let (mp, mq) = pairs
        .iter()
        .fold((Vector2::zeros(), Vector2::zeros()), |(a, b), (p, q)| {
            (a + p, b + q)
        });
    let (mp, mq) = (mp / n, mq / n);
    let mut spp = nalgebra::Matrix2::<f64>::zeros();
    let mut sqp = nalgebra::Matrix2::<f64>::zeros();
    for (p, q) in pairs {
        let (dp, dq) = (p - mp, q - mq);
        spp += dp * dp.transpose();
        sqp += dq * dp.transpose();
    }
    let a = if pairs.len() >= 3 && spp.determinant() > 1e-6 * spp.trace().powi(2).max(1e-12) {
        spp.try_inverse().map(|inv| sqp * inv)
    } else {
        None
    }
    .unwrap_or_else(nalgebra::Matrix2::identity);
    Some(move |p: &Vector2<f64>| a * (p - mp) + mq)
}

#[cfg(test)]
mod tests;
