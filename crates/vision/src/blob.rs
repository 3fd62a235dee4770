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

use image::GrayImage;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Tracker settings (the `[tracker]` table of a scenario).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BlobTrackerParams {
    /// Half size of the search window around the predicted position (pixels); the window grows
    /// with the blob (at least its diameter plus margins) and while the blob is lost.
    pub search_half_px: u32,
    /// Width of the border added around a blob's pixels for the moments (pixels).
    pub border_px: u32,
    /// Smallest blob area (pixels).
    pub min_area_px: f64,
    /// The area may change by at most this factor from one measurement to the next.
    pub area_ratio: f64,
    /// The elongation √(λ₁/λ₂) of the second moments may change by at most this factor.
    pub shape_ratio: f64,
    /// Least difference between the window's background and darkest grey levels.
    pub min_contrast: f64,
}

impl Default for BlobTrackerParams {
    fn default() -> Self {
        BlobTrackerParams {
            search_half_px: 20,
            border_px: 2,
            min_area_px: 4.0,
            area_ratio: 2.0,
            shape_ratio: 2.0,
            min_contrast: 30.0,
        }
    }
}

impl BlobTrackerParams {
    /// Checks every value; the error is `(field, reason)`.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(2..=500).contains(&self.search_half_px) {
            return Err((
                "search_half_px",
                format!("must be between 2 and 500 (got {})", self.search_half_px),
            ));
        }
        if self.border_px > 10 {
            return Err((
                "border_px",
                format!("must be at most 10 (got {})", self.border_px),
            ));
        }
        let at_least = |name: &'static str, x: f64, lo: f64| {
            if x.is_finite() && x >= lo {
                Ok(())
            } else {
                Err((name, format!("must be a finite number ≥ {lo} (got {x})")))
            }
        };
        at_least("min_area_px", self.min_area_px, 1.0)?;
        at_least("area_ratio", self.area_ratio, 1.0)?;
        at_least("shape_ratio", self.shape_ratio, 1.0)?;
        at_least("min_contrast", self.min_contrast, 1.0)
    }
}

/// One dark blob measured in an image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Sub-pixel centre (pixel (i, j) has its centre at (i, j)).
    pub centre: Vector2<f64>,
    /// Area (pixels): the total weight divided by the contrast, so partial pixels count partly.
    pub area: f64,
    /// Elongation √(λ₁/λ₂) of the weighted second moments (1 for a circle).
    pub elongation: f64,
    /// Pixels darker than the threshold.
    pub pixels: usize,
}

/// Why a tracker could not be initialised.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrackError {
    #[error("no dark blob found near seed {id} at ({u:.1}, {v:.1})")]
    NoBlobNearSeed { id: usize, u: f64, v: f64 },
    #[error("seeds {a} and {b} select the same blob")]
    SameBlob { a: usize, b: usize },
    #[error("invalid tracker setting {0}: {1}")]
    Parameter(&'static str, String),
}

/// An axis-aligned pixel window [x0, x1) × [y0, y1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Window {
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
}

impl Window {
    fn around(c: &Vector2<f64>, half: f64, w: usize, h: usize) -> Option<Window> {
        let lo = |x: f64| (x - half).floor().max(0.0);
        let hi = |x: f64, n: usize| ((x + half).ceil() + 1.0).min(n as f64);
        let win = Window {
            x0: lo(c.x) as usize,
            y0: lo(c.y) as usize,
            x1: hi(c.x, w).max(0.0) as usize,
            y1: hi(c.y, h).max(0.0) as usize,
        };
        (win.x0 < win.x1 && win.y0 < win.y1).then_some(win)
    }

    fn width(&self) -> usize {
        self.x1 - self.x0
    }

    fn height(&self) -> usize {
        self.y1 - self.y0
    }
}

/// A component found in a window, before the gates.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    blob: Blob,
    touches_window: bool,
    touches_image: bool,
}

/// Scratch buffers of the component search (reused across frames: no allocation once grown).
#[derive(Debug, Clone, Default)]
struct Scratch {
    labels: Vec<u32>,
    stamp: Vec<u32>,
    stack: Vec<u32>,
    members: Vec<u32>,
    candidates: Vec<Candidate>,
    outline: Vec<u8>,
}

impl Scratch {
    /// Every dark component of `win` whose area is at least `min_area`.
    fn components(
        &mut self,
        image: &GrayImage,
        win: Window,
        params: &BlobTrackerParams,
    ) -> &[Candidate] {
        self.candidates.clear();
        let (w, h) = (image.width() as usize, image.height() as usize);
        let buf: &[u8] = image;
        let (mut lo, mut hi) = (255u8, 0u8);
        for y in win.y0..win.y1 {
            for &p in &buf[y * w + win.x0..y * w + win.x1] {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        if (hi as f64 - lo as f64) < params.min_contrast {
            return &self.candidates;
        }
        // Background level: the median of the window's outline (background unless a blob is
        // cut by the window, which then grows), so that it does not depend on how much of the
        // window the blob's anti-aliased edge fills: the centre of a blob is then the same
        // whatever window it is measured in.
        self.outline.clear();
        for x in win.x0..win.x1 {
            self.outline.push(buf[win.y0 * w + x]);
            self.outline.push(buf[(win.y1 - 1) * w + x]);
        }
        for y in win.y0 + 1..win.y1.saturating_sub(1) {
            self.outline.push(buf[y * w + win.x0]);
            self.outline.push(buf[y * w + win.x1 - 1]);
        }
        let mid = self.outline.len() / 2;
        let background = *self.outline.select_nth_unstable(mid).1 as f64;
        if background - (lo as f64) < params.min_contrast {
            return &self.candidates;
        }
        let threshold = ((background + lo as f64) / 2.0).round() as u8;
        let (ww, wh) = (win.width(), win.height());
        let n = ww * wh;
        self.labels.clear();
        self.labels.resize(n, 0);
        self.stamp.clear();
        self.stamp.resize(n, 0);
        let dark = |i: usize| buf[(win.y0 + i / ww) * w + win.x0 + i % ww] < threshold;
        let border = params.border_px as i64;
        let mut label = 0u32;
        for start in 0..n {
            if self.labels[start] != 0 || !dark(start) {
                continue;
            }
            label += 1;
            self.members.clear();
            self.stack.clear();
            self.stack.push(start as u32);
            self.labels[start] = label;
            let mut touches_window = false;
            while let Some(i) = self.stack.pop() {
                let i = i as usize;
                self.members.push(i as u32);
                let (x, y) = (i % ww, i / ww);
                let visit = |j: usize, labels: &mut Vec<u32>, stack: &mut Vec<u32>| {
                    if labels[j] == 0 && dark(j) {
                        labels[j] = label;
                        stack.push(j as u32);
                    }
                };
                if x > 0 {
                    visit(i - 1, &mut self.labels, &mut self.stack);
                }
                if x + 1 < ww {
                    visit(i + 1, &mut self.labels, &mut self.stack);
                }
                if y > 0 {
                    visit(i - ww, &mut self.labels, &mut self.stack);
                }
                if y + 1 < wh {
                    visit(i + ww, &mut self.labels, &mut self.stack);
                }
            }
            let pixels = self.members.len();
            // Weighted moments over the component and its border (stamped to count each once).
            let (mut m0, mut mx, mut my, mut mxx, mut myy, mut mxy) =
                (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
            let mut touches_image = false;
            let mut darkest = 255u8;
            for k in 0..self.members.len() {
                let i = self.members[k] as usize;
                let (cx, cy) = ((i % ww) as i64, (i / ww) as i64);
                for dy in -border..=border {
                    for dx in -border..=border {
                        let (x, y) = (cx + dx, cy + dy);
                        if x < 0 || y < 0 || x >= ww as i64 || y >= wh as i64 {
                            continue;
                        }
                        let j = y as usize * ww + x as usize;
                        if self.stamp[j] == label {
                            continue;
                        }
                        // the border must fit in the window, or the moments are cut
                        if x == 0 || y == 0 || x as usize + 1 == ww || y as usize + 1 == wh {
                            touches_window = true;
                        }
                        self.stamp[j] = label;
                        let (gx, gy) = (win.x0 + x as usize, win.y0 + y as usize);
                        if gx == 0 || gy == 0 || gx + 1 == w || gy + 1 == h {
                            touches_image = true;
                        }
                        let value = buf[gy * w + gx];
                        darkest = darkest.min(value);
                        let weight = background - value as f64;
                        let (px, py) = (gx as f64, gy as f64);
                        m0 += weight;
                        mx += weight * px;
                        my += weight * py;
                        mxx += weight * px * px;
                        myy += weight * py * py;
                        mxy += weight * px * py;
                    }
                }
            }
            let contrast = background - darkest as f64;
            if m0 <= 0.0 || contrast < params.min_contrast {
                continue;
            }
            let (cx, cy) = (mx / m0, my / m0);
            let (cxx, cyy, cxy) = (mxx / m0 - cx * cx, myy / m0 - cy * cy, mxy / m0 - cx * cy);
            let half_trace = 0.5 * (cxx + cyy);
            let disc = (0.25 * (cxx - cyy).powi(2) + cxy * cxy).sqrt();
            let (l1, l2) = (half_trace + disc, (half_trace - disc).max(1e-12));
            let blob = Blob {
                centre: Vector2::new(cx, cy),
                area: m0 / contrast,
                elongation: (l1 / l2).max(1.0).sqrt(),
                pixels,
            };
            if blob.area >= params.min_area_px {
                self.candidates.push(Candidate {
                    blob,
                    touches_window,
                    touches_image,
                });
            }
        }
        &self.candidates
    }
}

/// Every dark blob of `image` that does not touch the image border, in raster order of their
/// centres (by row, then column, rounded to whole pixels): the `--detect-blobs` initialisation.
pub fn detect_blobs(image: &GrayImage, params: &BlobTrackerParams) -> Vec<Blob> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    if w == 0 || h == 0 {
        return Vec::new();
    }
    let mut scratch = Scratch::default();
    let win = Window {
        x0: 0,
        y0: 0,
        x1: w,
        y1: h,
    };
    let mut blobs: Vec<Blob> = scratch
        .components(image, win, params)
        .iter()
        .filter(|c| !c.touches_image)
        .map(|c| c.blob)
        .collect();
    blobs.sort_by(|a, b| {
        let key = |b: &Blob| (b.centre.y.round() as i64, b.centre.x.round() as i64);
        key(a).cmp(&key(b))
    });
    blobs
}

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
        params
            .validate()
            .map_err(|(f, r)| TrackError::Parameter(f, r))?;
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
        params
            .validate()
            .map_err(|(f, r)| TrackError::Parameter(f, r))?;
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
