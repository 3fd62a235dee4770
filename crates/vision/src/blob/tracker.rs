//! The tracker: each dot's model and track, the start from seeds, the frame loop (dots
//! measured in the previous frame first, merged dots both lost, lost dots carried along by the
//! affine motion of the others) and what it reports.

use super::params::{Blob, BlobTrackerParams, Polarity, TrackError};
use super::segment::{Level, Segmenter};
use crate::PointStatus;
use image::GrayImage;
use nalgebra::Vector2;

/// What a dot is expected to look like: its last accepted measurement.
#[derive(Debug, Clone, Copy)]
pub(super) struct Model {
    pub(super) area: f64,
    pub(super) width: f64,
    pub(super) height: f64,
    pub(super) elongation: f64,
    pub(super) level: f64,
    pub(super) surround: f64,
    pub(super) polarity: Polarity,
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

    /// The threshold halfway between the dot's grey level and its surroundings'.
    pub(super) fn threshold(&self) -> Level {
        Level::between(self.level, self.surround, self.polarity)
    }

    /// |dot − surroundings| grey levels.
    pub(super) fn contrast(&self) -> f64 {
        (self.level - self.surround).abs()
    }
}

#[derive(Debug, Clone, Copy)]
pub(super) struct Track {
    /// Where the blob was last measured; while it is lost, where it is estimated to be (moved
    /// along with the blobs still tracked). For a seed that could not start, the seed.
    pub(super) centre: Vector2<f64>,
    /// Pixels per frame: the last motion, measured or estimated.
    pub(super) velocity: Vector2<f64>,
    /// The centre in the previous frame (estimated while lost).
    pub(super) previous: Vector2<f64>,
    /// Frames since the last measurement (0 = measured in the latest frame).
    pub(super) lost_frames: usize,
    pub(super) model: Model,
    pub(super) status: PointStatus,
    /// False for a seed that could not be started (reported lost in every frame).
    pub(super) started: bool,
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
/// Follows a fixed set of blobs (ids 0..n) through an image sequence.
#[derive(Debug, Clone)]
pub struct BlobTracker {
    pub(super) params: BlobTrackerParams,
    pub(super) tracks: Vec<Track>,
    pub(super) seg: Segmenter,
    pub(super) predicted: Vec<Vector2<f64>>,
    /// Centres taken in the current frame, with their track.
    pub(super) taken: Vec<(usize, Vector2<f64>)>,
    /// Tracks found on a blob another track already took (they merged).
    pub(super) merged: Vec<usize>,
    order: Vec<usize>,
    /// (previous, current) centres of the blobs measured in both of the last two frames.
    pairs: Vec<(Vector2<f64>, Vector2<f64>)>,
}

impl BlobTracker {
    fn empty(params: BlobTrackerParams, n: usize) -> Result<Self, TrackError> {
        params.validate()?;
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
    ///
    /// ```
    /// use geometry::{Camera, Pose, Vec3};
    /// use vision::{BlobTracker, BlobTrackerParams, DiskRenderer, PointStatus, RenderSettings};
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
    /// // Each blob is where its disk now projects (to a fraction of a pixel), and says so.
    /// for (x, t) in points.iter().zip(&tracked) {
    ///     let truth = camera.project(&moved.inverse().transform(x)).unwrap();
    ///     assert!((t.unwrap() - truth).norm() < 0.1);
    /// }
    /// assert!(tracker.measurements().all(|(s, _)| s == PointStatus::Tracked));
    /// ```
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
                    let blob = m.blob();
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
