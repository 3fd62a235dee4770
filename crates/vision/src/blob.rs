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

mod segment;

use crate::PointStatus;
use image::GrayImage;
use nalgebra::Vector2;
use segment::{Fill, Level, Measure, Segmenter, Window};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Which blobs to track: brighter or darker than their surroundings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Polarity {
    /// From each seed: the seed pixel's grey level against its surroundings (dark for
    /// detection without seeds).
    #[default]
    Auto,
    /// Bright blobs on a darker background (ViSP's white dots).
    Bright,
    /// Dark blobs on a brighter background (the paper's black dots).
    Dark,
}

/// Tracker settings (the `[tracker]` table of a scenario).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BlobTrackerParams {
    /// Least half size of the window in which a dot is searched when it is not where it was
    /// predicted, or lost (pixels); the window is at least 2.5 times the dot's extent and grows
    /// while the dot stays lost.
    pub search_half_px: u32,
    /// Width of the border added around a blob's pixels for the moments (pixels).
    pub border_px: u32,
    /// Smallest blob area (pixels).
    pub min_area_px: f64,
    /// The area may change by at most this factor from one measurement to the next.
    pub area_ratio: f64,
    /// The elongation √(λ₁/λ₂) of the second moments may change by at most this factor.
    pub shape_ratio: f64,
    /// Least difference between a blob's grey level and its surroundings'.
    pub min_contrast: f64,
    /// The blob's contrast to its surroundings may change by at most this factor from one
    /// measurement to the next.
    pub contrast_ratio: f64,
    /// Bright or dark blobs, or from each seed.
    pub polarity: Polarity,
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
            contrast_ratio: 2.0,
            polarity: Polarity::Auto,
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
        at_least("min_contrast", self.min_contrast, 1.0)?;
        at_least("contrast_ratio", self.contrast_ratio, 1.0)
    }
}

/// One blob measured in an image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Sub-pixel centre (pixel (i, j) has its centre at (i, j)).
    pub centre: Vector2<f64>,
    /// Area (pixels): the total coverage weight, so partial pixels count partly.
    pub area: f64,
    /// Elongation √(λ₁/λ₂) of the weighted second moments (1 for a circle).
    pub elongation: f64,
    /// Pixels beyond the threshold.
    pub pixels: usize,
    /// Width and height of the bounding box of those pixels.
    pub width: f64,
    /// See `width`.
    pub height: f64,
    /// Grey level of the blob's interior.
    pub level: f64,
    /// Grey level of its surroundings.
    pub background: f64,
    /// The blob touches the image border (its centre is that of the visible part).
    pub clipped: bool,
}

impl Blob {
    fn from_measure(m: &Measure) -> Blob {
        Blob {
            centre: m.centre,
            area: m.area,
            elongation: m.elongation(),
            pixels: m.pixels,
            width: m.width,
            height: m.height,
            level: m.level,
            background: m.surround,
            clipped: m.clipped,
        }
    }

    fn polarity(&self) -> Polarity {
        if self.level > self.background {
            Polarity::Bright
        } else {
            Polarity::Dark
        }
    }
}

/// Why a tracker could not be initialised.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrackError {
    /// No blob could be started from a seed.
    #[error("seed {id} at pixel ({u:.1}, {v:.1}): {reason} in the window x {x0}..{x1}, y {y0}..{y1}", x0 = window[0], y0 = window[1], x1 = window[2], y1 = window[3])]
    NoBlobNearSeed {
        /// The seed's index.
        id: usize,
        /// Its column.
        u: f64,
        /// Its row.
        v: f64,
        /// The largest window searched: x0, y0, x1, y1 (pixels, end excluded).
        window: [usize; 4],
        /// What was wrong.
        reason: String,
    },
    /// Two seeds select the same blob.
    #[error("seeds {a} and {b} select the same blob")]
    SameBlob {
        /// The first seed.
        a: usize,
        /// The second.
        b: usize,
    },
    /// A setting out of range.
    #[error("invalid tracker setting {0}: {1}")]
    Parameter(&'static str, String),
}

/// What a dot is expected to look like: its last accepted measurement.
#[derive(Debug, Clone, Copy)]
struct Model {
    area: f64,
    width: f64,
    height: f64,
    elongation: f64,
    level: f64,
    surround: f64,
    polarity: Polarity,
}

impl Model {
    fn of(b: &Blob) -> Model {
        Model {
            area: b.area,
            width: b.width,
            height: b.height,
            elongation: b.elongation,
            level: b.level,
            surround: b.background,
            polarity: b.polarity(),
        }
    }

    fn threshold(&self) -> Level {
        Level::between(self.level, self.surround, self.polarity)
    }

    fn contrast(&self) -> f64 {
        (self.level - self.surround).abs()
    }
}

#[derive(Debug, Clone, Copy)]
struct Track {
    /// Where the blob was last measured; while it is lost, where it is estimated to be (moved
    /// along with the blobs still tracked). For a seed that could not start, the seed.
    centre: Vector2<f64>,
    /// Pixels per frame: the last motion, measured or estimated.
    velocity: Vector2<f64>,
    /// The centre in the previous frame (estimated while lost).
    previous: Vector2<f64>,
    /// Frames since the last measurement (0 = measured in the latest frame).
    lost_frames: usize,
    model: Model,
    status: PointStatus,
    /// False for a seed that could not be started (reported lost in every frame).
    started: bool,
}

impl Track {
    fn predicted(&self) -> Vector2<f64> {
        self.centre + self.velocity
    }

    fn new(blob: &Blob) -> Track {
        Track {
            centre: blob.centre,
            velocity: Vector2::zeros(),
            previous: blob.centre,
            lost_frames: 0,
            model: Model::of(blob),
            status: if blob.clipped {
                PointStatus::Clipped
            } else {
                PointStatus::Tracked
            },
            started: true,
        }
    }
}

/// Every blob of `image` that does not touch the image border, in raster order of their
/// centres (by row, then column, rounded to whole pixels): the `--detect-blobs` initialisation.
/// Dark blobs unless `params.polarity` is `Bright`; one threshold for the whole image, halfway
/// between the median grey level of the image's outline and its darkest (brightest) pixel.
pub fn detect_blobs(image: &GrayImage, params: &BlobTrackerParams) -> Vec<Blob> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    if w == 0 || h == 0 {
        return Vec::new();
    }
    let polarity = match params.polarity {
        Polarity::Bright => Polarity::Bright,
        _ => Polarity::Dark,
    };
    let win = Window::image(w, h);
    let Some(level) = window_level(image, win, polarity, params.min_contrast) else {
        return Vec::new();
    };
    let mut seg = Segmenter::default();
    seg.prepare(w, h);
    let base = seg.begin_search();
    let buf: &[u8] = image;
    let mut blobs = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if !level.is_in(buf[y * w + x]) || seg.stamp_at(x, y) >= base {
                continue;
            }
            let Some(fill) = seg.fill(image, x, y, win, level) else {
                continue;
            };
            let m = seg.measure(image, &fill, level, params.border_px as usize, None);
            if !m.clipped && plausible(&seg, &fill, &m, params) {
                blobs.push(Blob::from_measure(&m));
            }
        }
    }
    blobs.sort_by(|a, b| {
        let key = |b: &Blob| (b.centre.y.round() as i64, b.centre.x.round() as i64);
        key(a).cmp(&key(b))
    });
    blobs
}

/// The threshold of `polarity` blobs in `win`: halfway between the median of the window's
/// outline (its background, unless a blob is cut by the window) and its extreme grey level;
/// None without `min_contrast` between them.
fn window_level(
    image: &GrayImage,
    win: Window,
    polarity: Polarity,
    min_contrast: f64,
) -> Option<Level> {
    let background = outline_median(image, win);
    let buf: &[u8] = image;
    let w = image.width() as usize;
    let (mut lo, mut hi) = (255u8, 0u8);
    for y in win.y0..win.y1 {
        for &p in &buf[y * w + win.x0..y * w + win.x1] {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    let extreme = if polarity == Polarity::Bright { hi } else { lo } as f64;
    ((extreme - background).abs() >= min_contrast)
        .then(|| Level::between(extreme, background, polarity))
}

/// The median grey level of a window's outline.
fn outline_median(image: &GrayImage, win: Window) -> f64 {
    let buf: &[u8] = image;
    let w = image.width() as usize;
    let mut hist = [0u32; 256];
    let mut n = 0u32;
    for x in win.x0..win.x1 {
        hist[buf[win.y0 * w + x] as usize] += 1;
        hist[buf[(win.y1 - 1) * w + x] as usize] += 1;
        n += 2;
    }
    for y in win.y0 + 1..win.y1.saturating_sub(1) {
        hist[buf[y * w + win.x0] as usize] += 1;
        hist[buf[y * w + win.x1 - 1] as usize] += 1;
        n += 2;
    }
    let mut seen = 0;
    for (v, &c) in hist.iter().enumerate() {
        seen += c;
        if 2 * seen > n {
            return v as f64;
        }
    }
    255.0
}

/// The checks that need no model: area, contrast, the ellipse test.
fn plausible(seg: &Segmenter, fill: &Fill, m: &Measure, params: &BlobTrackerParams) -> bool {
    m.area >= params.min_area_px
        && m.contrast() >= params.min_contrast
        && seg.ellipse_fits(fill, m, ELLIPSE_INNER, ELLIPSE_BAD)
}

/// The inner ellipse of the shape test at this fraction of the moment ellipse (vpDot2's
/// ellipsoid shape precision, 0.65), the outer one at 2 − this.
const ELLIPSE_INNER: f64 = 0.65;
/// Points of each ellipse (of 20) that may fail the shape test.
const ELLIPSE_BAD: usize = 1;

/// The grey level around a blob may move by at most this fraction of the blob's contrast
/// between measurements: a dot on its target does not turn into a blob of the clutter.
const SURROUND_SHIFT: f64 = 0.25;

/// Follows a fixed set of blobs (ids 0..n) through an image sequence.
#[derive(Debug, Clone)]
pub struct BlobTracker {
    params: BlobTrackerParams,
    tracks: Vec<Track>,
    seg: Segmenter,
    predicted: Vec<Vector2<f64>>,
    /// Centres taken in the current frame, with their track.
    taken: Vec<(usize, Vector2<f64>)>,
    /// Tracks found on a blob another track already took (they merged).
    merged: Vec<usize>,
    order: Vec<usize>,
    /// (previous, current) centres of the blobs measured in both of the last two frames.
    pairs: Vec<(Vector2<f64>, Vector2<f64>)>,
}

impl BlobTracker {
    fn empty(params: BlobTrackerParams, n: usize) -> Result<Self, TrackError> {
        params
            .validate()
            .map_err(|(f, r)| TrackError::Parameter(f, r))?;
        Ok(BlobTracker {
            params,
            tracks: Vec::with_capacity(n),
            seg: Segmenter::default(),
            predicted: Vec::with_capacity(n),
            taken: Vec::with_capacity(n),
            merged: Vec::with_capacity(n),
            order: Vec::with_capacity(n),
            pairs: Vec::with_capacity(n),
        })
    }

    /// Starts tracking the blob at each seed (pixel), as a user clicking on each dot in the
    /// initial image: the blob containing the seed (its polarity from the seed under
    /// `Polarity::Auto`), or else the nearest blob within `search_half_px` of it.
    pub fn new(
        image: &GrayImage,
        seeds: &[Vector2<f64>],
        params: BlobTrackerParams,
    ) -> Result<Self, TrackError> {
        let (tracker, mut errors) = Self::new_keep_going(image, seeds, params)?;
        match errors.is_empty() {
            true => Ok(tracker),
            false => Err(errors.swap_remove(0)),
        }
    }

    /// As [`BlobTracker::new`], but a seed that cannot be started does not stop the others:
    /// its id stays lost in every frame, and its error is returned beside the tracker (in
    /// seed order).
    pub fn new_keep_going(
        image: &GrayImage,
        seeds: &[Vector2<f64>],
        params: BlobTrackerParams,
    ) -> Result<(Self, Vec<TrackError>), TrackError> {
        let mut tracker = Self::empty(params, seeds.len())?;
        let (w, h) = (image.width() as usize, image.height() as usize);
        tracker.seg.prepare(w, h);
        let mut errors = Vec::new();
        for (id, seed) in seeds.iter().enumerate() {
            let started = tracker.start(image, id, seed).and_then(|blob| {
                match tracker
                    .tracks
                    .iter()
                    .position(|t| t.started && (t.centre - blob.centre).norm() < 0.5)
                {
                    Some(a) => Err(TrackError::SameBlob { a, b: id }),
                    None => Ok(blob),
                }
            });
            match started {
                Ok(blob) => tracker.tracks.push(Track::new(&blob)),
                Err(e) => {
                    errors.push(e);
                    let blob = Blob {
                        centre: *seed,
                        area: 1.0,
                        elongation: 1.0,
                        pixels: 0,
                        width: 1.0,
                        height: 1.0,
                        level: 0.0,
                        background: 0.0,
                        clipped: false,
                    };
                    tracker.tracks.push(Track {
                        status: PointStatus::Lost,
                        started: false,
                        ..Track::new(&blob)
                    });
                }
            }
        }
        Ok((tracker, errors))
    }

    /// Starts tracking blobs already measured (their ids are their indices).
    pub fn from_blobs(blobs: &[Blob], params: BlobTrackerParams) -> Result<Self, TrackError> {
        let mut tracker = Self::empty(params, blobs.len())?;
        tracker.tracks.extend(blobs.iter().map(Track::new));
        Ok(tracker)
    }

    /// The number of tracked ids.
    pub fn len(&self) -> usize {
        self.tracks.len()
    }

    /// Whether no id is tracked.
    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// The half extent of each id's blob as last measured (pixels): half its larger side.
    pub fn radii(&self) -> impl Iterator<Item = f64> + '_ {
        self.tracks
            .iter()
            .map(|t| 0.5 * t.model.width.max(t.model.height))
    }

    /// The latest measured centre of each id (None while lost or cut by the image border).
    pub fn positions(&self) -> impl Iterator<Item = Option<Vector2<f64>>> + '_ {
        self.tracks
            .iter()
            .map(|t| t.status.is_exact().then_some(t.centre))
    }

    /// The latest status of each id, and its centre when it was measured (clipped included).
    pub fn measurements(&self) -> impl Iterator<Item = (PointStatus, Option<Vector2<f64>>)> + '_ {
        self.tracks.iter().map(|t| {
            let measured = t.status != PointStatus::Lost;
            (t.status, measured.then_some(t.centre))
        })
    }

    /// Measures every tracked blob in the next image; `out[id]` is its centre, or None when it
    /// was lost or is cut by the image border ([`BlobTracker::measurements`] tells which).
    /// `out` must have [`BlobTracker::len`] entries.
    pub fn track(&mut self, image: &GrayImage, out: &mut [Option<Vector2<f64>>]) {
        debug_assert_eq!(out.len(), self.tracks.len());
        let (w, h) = (image.width() as usize, image.height() as usize);
        self.seg.prepare(w, h);
        self.predicted.clear();
        self.predicted
            .extend(self.tracks.iter().map(Track::predicted));
        self.taken.clear();
        self.merged.clear();
        // Tracks measured in the previous frame first: they are the most reliable.
        self.order.clear();
        self.order
            .extend((0..self.tracks.len()).filter(|&i| self.tracks[i].started));
        let tracks = &self.tracks;
        self.order.sort_by_key(|&i| tracks[i].lost_frames);
        self.pairs.clear();
        for k in 0..self.order.len() {
            let id = self.order[k];
            match self.locate(image, id) {
                Some(m) => {
                    let track = &mut self.tracks[id];
                    let blob = Blob::from_measure(&m);
                    track.previous = track.centre;
                    if track.lost_frames == 0 {
                        self.pairs.push((track.centre, blob.centre));
                        track.velocity = blob.centre - track.centre;
                    } else {
                        track.velocity = Vector2::zeros();
                    }
                    track.status = if track.lost_frames > 0 {
                        PointStatus::Reacquired
                    } else if blob.clipped {
                        PointStatus::Clipped
                    } else {
                        PointStatus::Tracked
                    };
                    track.centre = blob.centre;
                    track.lost_frames = 0;
                    track.model = Model::of(&blob);
                    self.taken.push((id, blob.centre));
                }
                None => self.lose(id),
            }
        }
        // Dots that found a blob another dot took have merged with it: both are lost.
        for k in 0..self.merged.len() {
            let other = self.merged[k];
            let track = &mut self.tracks[other];
            if track.lost_frames == 0 {
                // undo its measurement: it is estimated from its last motion instead
                let previous = track.previous;
                self.pairs.retain(|(p, _)| (p - previous).norm() > 1e-9);
                track.centre = previous;
                track.velocity = self.predicted[other] - previous;
                self.lose(other);
            }
        }
        for (o, t) in out.iter_mut().zip(&self.tracks) {
            *o = t.status.is_exact().then_some(t.centre);
        }
        // Lost blobs move with the image of the others: the affine map that best carries the
        // previous centres of the blobs measured twice to their new centres (least squares).
        // (Without such blobs they keep their last motion.)
        if let Some(map) = fit_affine(&self.pairs) {
            for t in self.tracks.iter_mut() {
                if t.lost_frames > 0 && t.started {
                    t.centre = map(&t.previous);
                    t.velocity = t.centre - t.previous;
                }
            }
        }
    }

    /// Marks track `id` lost in this frame: it is estimated where it was predicted.
    fn lose(&mut self, id: usize) {
        let track = &mut self.tracks[id];
        track.previous = track.centre;
        track.centre += track.velocity;
        track.lost_frames += 1;
        track.status = PointStatus::Lost;
    }

    /// The blob of track `id` in `image`: the component at its prediction if it passes the
    /// checks, else the valid blob nearest to the prediction in the search window.
    fn locate(&mut self, image: &GrayImage, id: usize) -> Option<Measure> {
        let track = self.tracks[id];
        let model = track.model;
        let level = model.threshold();
        let p = self.predicted[id];
        let (w, h) = (image.width() as usize, image.height() as usize);
        if track.lost_frames == 0 {
            // the fill window: the dot at its largest allowed size, anywhere within the
            // prediction's error (the last motion's size and a few pixels) of the prediction
            let grow = 0.5 * self.params.area_ratio.sqrt();
            let error = 3.0 + track.velocity.norm();
            let margin = error + self.params.border_px as f64 + 1.0;
            let win = Window::around(
                &p,
                grow * model.width + margin,
                grow * model.height + margin,
                w,
                h,
            )?;
            let reach = 0.3 * model.width.min(model.height) + 1.0;
            if let Some((sx, sy)) = nearest_in(image, &p, reach, level, win) {
                if let Some(fill) = self.seg.fill(image, sx, sy, win, level) {
                    if let Some(m) = self.consider(image, id, &fill, level, true) {
                        return Some(m.1);
                    }
                }
            }
        }
        // vpDot2 searches a window of five times the dot's size; a lost dot's grows slowly
        // (its prediction follows the other dots), to three times that
        let lost = track.lost_frames.min(8) as f64;
        let grow = 1.0 + 0.25 * lost;
        let least = self.params.search_half_px as f64;
        let hx = (2.5 * model.width).max(least) * grow;
        let hy = (2.5 * model.height).max(least) * grow;
        let win = Window::around(&p, hx, hy, w, h)?;
        let step = ((0.35 * model.width.min(model.height)).floor() as usize).max(1);
        let base = self.seg.begin_search();
        let buf: &[u8] = image;
        let mut best: Option<(f64, Measure)> = None;
        let mut y = win.y0;
        while y < win.y1 {
            let mut x = win.x0;
            while x < win.x1 {
                if level.is_in(buf[y * w + x]) && self.seg.stamp_at(x, y) < base {
                    if let Some(fill) = self.seg.fill(image, x, y, win, level) {
                        if let Some((d, m)) = self.consider(image, id, &fill, level, false) {
                            if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                                best = Some((d, m));
                            }
                        }
                    }
                }
                x += step;
            }
            y += step;
        }
        best.map(|(_, m)| m)
    }

    /// The component of `fill` as the blob of track `id`, with its distance to the prediction,
    /// if it passes every check against the model and is neither another track's blob nor
    /// nearer to another track's prediction. The blob `at_prediction` that another track took
    /// means the two merged: that track is lost too.
    fn consider(
        &mut self,
        image: &GrayImage,
        id: usize,
        fill: &Fill,
        level: Level,
        at_prediction: bool,
    ) -> Option<(f64, Measure)> {
        if fill.touches_window {
            return None;
        }
        let model = self.tracks[id].model;
        let params = self.params;
        let m = self.seg.measure(
            image,
            fill,
            level,
            params.border_px as usize,
            Some((model.level, model.surround)),
        );
        let within =
            |x: f64, reference: f64, ratio: f64| x <= reference * ratio && x * ratio >= reference;
        let polarity_ok = match model.polarity {
            Polarity::Dark => m.level < m.surround,
            _ => m.level > m.surround,
        };
        let contrast = m.contrast();
        // a lost dot comes back as it left: half the change allowed between frames (a dot
        // that merged with another, or a blob of the clutter, does not pass for it)
        let (area_ratio, shape_ratio) = if self.tracks[id].lost_frames > 0 {
            (params.area_ratio.sqrt(), params.shape_ratio.sqrt())
        } else {
            (params.area_ratio, params.shape_ratio)
        };
        let valid = polarity_ok
            && m.area >= params.min_area_px
            && within(m.area, model.area, area_ratio)
            && within(m.elongation(), model.elongation, shape_ratio)
            && contrast >= params.min_contrast
            && within(contrast, model.contrast(), params.contrast_ratio)
            && (m.level - model.level).abs() <= 0.5 * model.contrast()
            && (m.surround - model.surround).abs() <= SURROUND_SHIFT * model.contrast()
            && self.seg.ellipse_fits(fill, &m, ELLIPSE_INNER, ELLIPSE_BAD);
        if !valid {
            return None;
        }
        let p = self.predicted[id];
        let d = (m.centre - p).norm();
        // another track's blob: the two have merged
        let size = 0.25 * model.width.min(model.height);
        if let Some(&(other, _)) = self
            .taken
            .iter()
            .find(|(_, c)| (c - m.centre).norm() < size.max(1.0))
        {
            if at_prediction {
                self.merged.push(other);
            }
            return None;
        }
        let nearer_other = self
            .predicted
            .iter()
            .enumerate()
            .any(|(j, q)| j != id && self.tracks[j].started && (m.centre - q).norm() < 0.5 * d);
        (!nearer_other).then_some((d, m))
    }

    /// Starts a track at `seed`: the blob containing it (growing windows until one holds it
    /// whole), else the nearest blob around it.
    fn start(
        &mut self,
        image: &GrayImage,
        id: usize,
        seed: &Vector2<f64>,
    ) -> Result<Blob, TrackError> {
        let (w, h) = (image.width() as usize, image.height() as usize);
        let params = self.params;
        let error = |window: Option<Window>, reason: &str| TrackError::NoBlobNearSeed {
            id,
            u: seed.x,
            v: seed.y,
            window: window.map_or([0, 0, w, h], |b| [b.x0, b.y0, b.x1, b.y1]),
            reason: reason.to_string(),
        };
        let (sx, sy) = (seed.x.round(), seed.y.round());
        if !(sx >= 0.0 && sy >= 0.0 && sx < w as f64 && sy < h as f64) {
            return Err(error(None, "outside the image"));
        }
        let (sx, sy) = (sx as usize, sy as usize);
        let buf: &[u8] = image;
        // the seed's grey level: the mean of its 3×3 neighbourhood
        let (mut sum, mut n) = (0.0, 0.0);
        for y in sy.saturating_sub(1)..(sy + 2).min(h) {
            for x in sx.saturating_sub(1)..(sx + 2).min(w) {
                sum += buf[y * w + x] as f64;
                n += 1.0;
            }
        }
        let seed_level = sum / n;
        let mut last = None;
        let mut half = 6.0;
        while half < 2.0 * w.max(h) as f64 {
            let Some(win) = Window::around(seed, half, half, w, h) else {
                break;
            };
            if last == Some(win) {
                break;
            }
            last = Some(win);
            half *= 2.0;
            let background = outline_median(image, win);
            let polarity = match params.polarity {
                Polarity::Auto if seed_level > background => Polarity::Bright,
                Polarity::Auto => Polarity::Dark,
                p => p,
            };
            let signed = match polarity {
                Polarity::Bright => seed_level - background,
                _ => background - seed_level,
            };
            if signed < params.min_contrast {
                continue;
            }
            let mut level = Level::between(seed_level, background, polarity);
            // twice: the second time at the threshold halfway between the blob's measured
            // grey level and its surroundings'
            let mut found = None;
            for _ in 0..2 {
                let Some(fill) = self.seg.fill(image, sx, sy, win, level) else {
                    break;
                };
                if fill.touches_window {
                    break;
                }
                let m = self
                    .seg
                    .measure(image, &fill, level, params.border_px as usize, None);
                found = Some((m, fill));
                level = Level::between(m.level, m.surround, polarity);
            }
            if let Some((m, fill)) = found {
                if plausible(&self.seg, &fill, &m, &params) {
                    return Ok(Blob::from_measure(&m));
                }
            }
        }
        self.nearest_blob(image, seed).ok_or_else(|| {
            let what = match params.polarity {
                Polarity::Auto => "no bright or dark blob",
                Polarity::Bright => "no bright blob",
                Polarity::Dark => "no dark blob",
            };
            let half = params.search_half_px as f64;
            error(Window::around(seed, half, half, w, h), what)
        })
    }

    /// The blob nearest to `seed` within `search_half_px` of it (of the settings' polarity, or
    /// either).
    fn nearest_blob(&mut self, image: &GrayImage, seed: &Vector2<f64>) -> Option<Blob> {
        let (w, h) = (image.width() as usize, image.height() as usize);
        let params = self.params;
        let half = params.search_half_px as f64;
        let win = Window::around(seed, half, half, w, h)?;
        let polarities: &[Polarity] = match params.polarity {
            Polarity::Auto => &[Polarity::Dark, Polarity::Bright],
            Polarity::Bright => &[Polarity::Bright],
            Polarity::Dark => &[Polarity::Dark],
        };
        let buf: &[u8] = image;
        let mut best: Option<(f64, Blob)> = None;
        for &polarity in polarities {
            let Some(level) = window_level(image, win, polarity, params.min_contrast) else {
                continue;
            };
            let base = self.seg.begin_search();
            for y in win.y0..win.y1 {
                for x in win.x0..win.x1 {
                    if !level.is_in(buf[y * w + x]) || self.seg.stamp_at(x, y) >= base {
                        continue;
                    }
                    let Some(fill) = self.seg.fill(image, x, y, win, level) else {
                        continue;
                    };
                    if fill.touches_window {
                        continue;
                    }
                    let m = self
                        .seg
                        .measure(image, &fill, level, params.border_px as usize, None);
                    if m.clipped || !plausible(&self.seg, &fill, &m, &params) {
                        continue;
                    }
                    let d = (m.centre - seed).norm();
                    if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                        best = Some((d, Blob::from_measure(&m)));
                    }
                }
            }
        }
        best.map(|(_, b)| b)
    }
}

/// The blob pixel nearest to `p` (in rings of growing Chebyshev radius, up to `reach`) inside
/// `win`.
fn nearest_in(
    image: &GrayImage,
    p: &Vector2<f64>,
    reach: f64,
    level: Level,
    win: Window,
) -> Option<(usize, usize)> {
    let (cx, cy) = (p.x.round() as i64, p.y.round() as i64);
    let w = image.width() as usize;
    let buf: &[u8] = image;
    let at = |x: i64, y: i64| -> bool {
        x >= 0
            && y >= 0
            && win.contains(x as usize, y as usize)
            && level.is_in(buf[y as usize * w + x as usize])
    };
    if at(cx, cy) {
        return Some((cx as usize, cy as usize));
    }
    for r in 1..=reach.ceil() as i64 {
        for k in -r..=r {
            for (x, y) in [
                (cx + k, cy - r),
                (cx + k, cy + r),
                (cx - r, cy + k),
                (cx + r, cy + k),
            ] {
                if at(x, y) {
                    return Some((x as usize, y as usize));
                }
            }
        }
    }
    None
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
