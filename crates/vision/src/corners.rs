//! Corner features and their tracking (§6.3 of the paper follows box corners and KLT features),
//! built to hold on real footage and to say when it does not.
//!
//! - **Corners**: Shi–Tomasi (Shi & Tomasi 1994, as OpenCV's `goodFeaturesToTrack`): pixels
//!   whose 5×5 structure tensor has a large smaller eigenvalue, locally maximal, at least
//!   `min_distance` apart ([`shi_tomasi`]).
//! - **A window per track, chosen from the image**: of the windows from half size
//!   `window_half` up to `max_window_half` (each about 1.4 times the last), a track gets the
//!   smallest whose spatial gradient matrix has a smaller eigenvalue per pixel of at least
//!   `min_eigen` and at least half the best of them: a corner keeps a small window, a seed on a
//!   flat spot (the centre of a large dot) gets one that holds the whole dot and its outline in
//!   every direction, not one that barely reaches its edges and slides along them.
//! - **Pyramid depth chosen from the motion**: each track predicts its position from its last
//!   displacement (constant velocity) and keeps a bound on how far the prediction has been off;
//!   the frame's pyramid has the fewest levels whose Lucas–Kanade range, about
//!   ½·h·(2^L − 1) pixels for a half window h, covers every track's bound (at most `max_levels`,
//!   and no level under 16 pixels). A result farther than twice the bound from the prediction
//!   is suspect. A track that fails is tried once more from no motion with
//!   the deepest pyramid, under checks twice as strict, before it is declared lost.
//! - **Frame to frame**: pyramidal Lucas–Kanade with the brightness offset projected out
//!   (`lk`), and a forward–backward check (Kalal et al. 2010): the result tracked back must
//!   land within `max_fb_error_px` of where it started.
//! - **No drift**: each position is then aligned (affine warp, gain and offset projected out;
//!   inverse compositional, `align`) with the track's own window as first seen, the feature
//!   monitoring of Shi & Tomasi 1994; that alignment is the measurement, so the small errors of
//!   frame-to-frame tracking do not add up. The window is taken anew from the current image only
//!   when the affine map has moved `renew_affine` from the identity (large changes of
//!   viewpoint). The alignment's ZNCC with the window is the track's appearance check.
//! - **Honest loss**: a track whose window leaves the image or goes flat, fails the
//!   forward–backward check, no longer looks like its window (ZNCC below `min_ncc`), or whose
//!   aligned position disagrees with Lucas–Kanade by more than `max_jump_px`, is reported lost
//!   with that reason ([`LossReason`]) and stays lost: it is never moved to the nearest thing
//!   that looks similar. [`CornerTracker::replenish`] adds new corners in its place (new ids).
//!
//! Visual servoing teaches by showing: the desired image is known, and each point's goal is
//! where its corner sits in it. Given that image ([`CornerTracker::set_goal`]), each track is
//! also aligned with its corner's window in the *desired* image; once that alignment lands
//! within `goal_lock_px` of the track and looks like it (ZNCC ≥ `min_ncc`), it is the
//! measurement (the track is *locked*), and while locked a frame costs one Lucas–Kanade search
//! and that alignment (no backward search, no alignment with the track's own window). Near the goal the current image approaches the desired one, so the measurements
//! converge to the desired points themselves: the drift the tracker accumulated on the way no
//! longer biases the servo's equilibrium.

mod align;
mod detect;
mod lk;
mod params;
mod pyramid;
mod sums;

use crate::status::PointStatus;
use align::{AlignError, AlignScratch, AlignSettings, Template};
use detect::DetectScratch;
use image::GrayImage;
use lk::{LkError, LkScratch, LkSettings};
use nalgebra::{Matrix2, Vector2};
pub use params::{CornerParams, LossReason, TrackInfo};
use pyramid::{Level, Pyramid};

/// One track's state.
#[derive(Debug, Clone)]
struct Track {
    info: TrackInfo,
    /// Last displacement (the prediction of the next one).
    velocity: Vector2<f64>,
    /// Bound on how far the prediction may be off (pixels).
    motion_px: f64,
    /// The track's window and the affine map from it to the current image.
    anchor: Template,
    anchor_affine: Matrix2<f64>,
    /// Its window in the desired image and its position there, and the affine map from it.
    goal: Option<(Template, Vector2<f64>)>,
    goal_affine: Matrix2<f64>,
}

/// Reused buffers of one tracker.
#[derive(Debug, Clone, Default)]
struct Scratch {
    lk: LkScratch,
    align: AlignScratch,
    detect: DetectScratch,
    patch: Vec<f32>,
    retry: Vec<(usize, LossReason)>,
    corners: Vec<Vector2<f64>>,
    taken: Vec<Vector2<f64>>,
    ladder: Vec<(usize, f64)>,
    /// A template whose buffers the next renewed window reuses.
    spare: Template,
}

/// Follows a set of points (ids 0..n, more with [`CornerTracker::replenish`]) through an image
/// sequence (see the module's documentation).
#[derive(Debug, Clone)]
pub struct CornerTracker {
    params: CornerParams,
    /// The last image's pyramid, and the buffers of the next one.
    previous: Pyramid,
    next: Pyramid,
    tracks: Vec<Track>,
    positions: Vec<Option<Vector2<f64>>>,
    locked: Vec<bool>,
    frame: usize,
    lost_since_detection: usize,
    scratch: Scratch,
}

/// Shi–Tomasi corners of `image`, strongest first (see the module's documentation).
pub fn shi_tomasi(image: &GrayImage, params: &CornerParams) -> Vec<Vector2<f64>> {
    let mut pyramid = Pyramid::default();
    pyramid.set(image);
    let mut out = Vec::new();
    detect::shi_tomasi_level(
        pyramid.level(0),
        params.max_corners,
        params.quality,
        params.min_distance,
        detect_margin(params),
        &[],
        &mut DetectScratch::default(),
        &mut out,
    );
    out
}

/// Corners are detected this far from the border (pixels): the structure tensor's window,
/// two pixels, and the smallest tracking window.
fn detect_margin(params: &CornerParams) -> usize {
    2 + 2 + params.window_half
}

impl CornerTracker {
    /// Tracks the Shi–Tomasi corners of the first image.
    pub fn detect(image: &GrayImage, params: CornerParams) -> Self {
        let corners = shi_tomasi(image, &params);
        CornerTracker::with_points(image, &corners, params)
    }

    /// Tracks the given points of the first image. A point that cannot be started (its window
    /// leaves the image, or no window up to `max_window_half` is textured enough) is a lost
    /// track from the start ([`CornerTracker::info`] says why).
    pub fn with_points(image: &GrayImage, points: &[Vector2<f64>], params: CornerParams) -> Self {
        let mut previous = Pyramid::default();
        previous.set(image);
        let mut tracker = CornerTracker {
            params,
            previous,
            next: Pyramid::default(),
            tracks: Vec::with_capacity(points.len()),
            positions: Vec::with_capacity(points.len()),
            locked: Vec::with_capacity(points.len()),
            frame: 0,
            lost_since_detection: 0,
            scratch: Scratch::default(),
        };
        for p in points {
            tracker.start(p);
        }
        tracker
    }

    /// Starts a track at `p` of the last image (status New, or Lost when it cannot start).
    fn start(&mut self, p: &Vector2<f64>) {
        let level = self.previous.level(0);
        let (w, h) = (level.w as f64, level.h as f64);
        let initial_motion = if self.params.initial_motion_px > 0.0 {
            self.params.initial_motion_px
        } else {
            (w * w + h * h).sqrt() / 40.0
        };
        // the flatness of each window that fits, then the smallest window that is at least
        // half as textured as the best of them
        let mut failure = LossReason::LeftImage;
        let mut ladder = std::mem::take(&mut self.scratch.ladder);
        ladder.clear();
        if p.iter().all(|x| x.is_finite()) {
            for half in self.params.window_ladder() {
                match detect::flatness(level, p, half, &mut self.scratch.patch) {
                    Some(eigen) => ladder.push((half, eigen)),
                    None => break, // larger windows leave the image too
                }
            }
        }
        let best = ladder.iter().map(|w| w.1).fold(0.0, f64::max);
        let floor = self.params.min_eigen.max(0.5 * best);
        let mut started = None;
        for &(half, eigen) in &ladder {
            failure = LossReason::Flat;
            if eigen < floor {
                continue;
            }
            if let Some(t) = Template::new(level, p, half, &mut self.scratch.align) {
                started = Some((half, eigen, t));
                break;
            }
        }
        self.scratch.ladder = ladder;
        let (half, eigen, anchor, lost) = match started {
            Some((half, eigen, t)) => (half, eigen, t, None),
            None => (
                self.params.window_half,
                0.0,
                Template::default(),
                Some((self.frame, failure)),
            ),
        };
        self.tracks.push(Track {
            info: TrackInfo {
                status: if lost.is_some() {
                    PointStatus::Lost
                } else {
                    PointStatus::New
                },
                born: self.frame,
                lost,
                window_half: half,
                eigen,
                fb_error_px: None,
                ncc: None,
                jump_px: None,
                locked: false,
            },
            velocity: Vector2::zeros(),
            motion_px: initial_motion,
            anchor,
            anchor_affine: Matrix2::identity(),
            goal: None,
            goal_affine: Matrix2::identity(),
        });
        self.positions.push(lost.is_none().then_some(*p));
        self.locked.push(false);
    }

    /// The desired image and each id's position in it (None: no goal for that id): from now on
    /// a track near its goal is measured against its window there whenever that alignment
    /// agrees with the track (within `goal_lock_px`). Errors when the lists differ in length.
    pub fn set_goal(
        &mut self,
        image: &GrayImage,
        points: &[Option<Vector2<f64>>],
    ) -> Result<(), String> {
        if points.len() != self.tracks.len() {
            return Err(format!(
                "{} goal points for {} tracks",
                points.len(),
                self.tracks.len()
            ));
        }
        let mut pyramid = Pyramid::default();
        pyramid.set(image);
        let level = pyramid.level(0);
        for (id, (track, p)) in self.tracks.iter_mut().zip(points).enumerate() {
            track.goal = p.and_then(|p| {
                Template::new(level, &p, track.info.window_half, &mut self.scratch.align)
                    .map(|t| (t, p))
            });
            track.goal_affine = Matrix2::identity();
            track.info.locked = false;
            self.locked[id] = false;
        }
        Ok(())
    }

    /// Whether each id's last measurement came from its window in the desired image.
    pub fn locked_to_goal(&self) -> &[bool] {
        &self.locked
    }

    /// The number of tracks (live or lost).
    pub fn len(&self) -> usize {
        self.tracks.len()
    }

    /// Whether there are no tracks.
    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// The current position of each id (None once lost).
    pub fn positions(&self) -> &[Option<Vector2<f64>>] {
        &self.positions
    }

    /// What the tracker knows of track `id` (panics if there is no such id).
    pub fn info(&self, id: usize) -> &TrackInfo {
        &self.tracks[id].info
    }

    /// Each track's status in the current frame.
    pub fn statuses(&self) -> impl ExactSizeIterator<Item = PointStatus> + '_ {
        self.tracks.iter().map(|t| t.info.status)
    }

    /// The number of live tracks.
    pub fn live(&self) -> usize {
        self.positions.iter().filter(|p| p.is_some()).count()
    }

    /// The frames tracked so far (0 after the first image).
    pub fn frame(&self) -> usize {
        self.frame
    }

    /// The settings.
    pub fn params(&self) -> &CornerParams {
        &self.params
    }

    /// Tracks every live point into `image` (the size of the first image); `out[id]` is its
    /// new position or None (lost: see [`CornerTracker::info`]), for the ids `out` holds.
    pub fn track(&mut self, image: &GrayImage, out: &mut [Option<Vector2<f64>>]) {
        self.frame += 1;
        self.next.set(image);
        let max_levels = self.params.max_levels;
        let levels = self
            .tracks
            .iter()
            .filter(|t| t.info.lost.is_none())
            .map(|t| levels_for(t.info.window_half, t.motion_px, max_levels))
            .max()
            .unwrap_or(1);
        self.previous.ensure(levels);
        self.next.ensure(levels);
        let mut retry = std::mem::take(&mut self.scratch.retry);
        retry.clear();
        for id in 0..self.tracks.len() {
            let track = &mut self.tracks[id];
            if track.info.lost.is_some() {
                track.info.status = PointStatus::Lost;
                continue;
            }
            let p0 = self.positions[id].expect("a live track has a position");
            let guess = track.velocity;
            let l = levels_for(track.info.window_half, track.motion_px, max_levels);
            match step(
                &self.previous,
                &self.next,
                track,
                &p0,
                &guess,
                l,
                Some(MOTION_SLACK * track.motion_px),
                &self.params,
                &mut self.scratch,
            ) {
                Ok(p) => self.moved(id, p0, guess, p),
                Err(reason) => retry.push((id, reason)),
            }
        }
        if !retry.is_empty() {
            // from no motion, with the deepest pyramid
            self.previous.ensure(max_levels);
            self.next.ensure(max_levels);
            for &(id, first) in &retry {
                let p0 = self.positions[id].expect("a live track has a position");
                let track = &mut self.tracks[id];
                let zero = Vector2::zeros();
                // the prediction failed: a suspicious frame, so the second attempt must pass
                // checks twice as strict (on ambiguous texture the deep pyramid can land on a
                // look-alike)
                let strict = CornerParams {
                    max_fb_error_px: 0.5 * self.params.max_fb_error_px,
                    max_jump_px: 0.5 * self.params.max_jump_px,
                    min_ncc: 0.5 * (1.0 + self.params.min_ncc),
                    ..self.params
                };
                let outcome = if matches!(first, LossReason::LeftImage) {
                    Err(first)
                } else {
                    step(
                        &self.previous,
                        &self.next,
                        track,
                        &p0,
                        &zero,
                        max_levels,
                        None,
                        &strict,
                        &mut self.scratch,
                    )
                };
                match outcome {
                    Ok(p) => self.moved(id, p0, zero, p),
                    // the first attempt's reason, unless the second one left the image
                    Err(LossReason::LeftImage) => self.lose(id, LossReason::LeftImage),
                    Err(_) => self.lose(id, first),
                }
            }
        }
        self.scratch.retry = retry;
        std::mem::swap(&mut self.previous, &mut self.next);
        for (o, p) in out.iter_mut().zip(&self.positions) {
            *o = *p;
        }
    }

    /// Track `id` moved from `p0` to `p` (its prediction was `p0 + guess`).
    fn moved(&mut self, id: usize, p0: Vector2<f64>, guess: Vector2<f64>, p: Vector2<f64>) {
        let track = &mut self.tracks[id];
        let innovation = (p - (p0 + guess)).norm();
        track.velocity = p - p0;
        track.motion_px = (2.0 * innovation)
            .max(MOTION_DECAY * track.motion_px)
            .max(MIN_MOTION_PX);
        track.info.status = PointStatus::Tracked;
        self.locked[id] = track.info.locked;
        self.positions[id] = Some(p);
    }

    fn lose(&mut self, id: usize, reason: LossReason) {
        let track = &mut self.tracks[id];
        track.info.status = PointStatus::Lost;
        track.info.lost = Some((self.frame, reason));
        track.info.locked = false;
        self.locked[id] = false;
        self.positions[id] = None;
        self.lost_since_detection += 1;
    }

    /// Adds Shi–Tomasi corners of the last image, at least `min_distance` from every live
    /// track, until `max_live` tracks are live; it looks only when tracks were lost since it
    /// last looked. New tracks get the next ids (status New); returns how many were added.
    pub fn replenish(&mut self, max_live: usize) -> usize {
        let live = self.live();
        if live >= max_live || self.lost_since_detection == 0 {
            return 0;
        }
        self.lost_since_detection = 0;
        let mut corners = std::mem::take(&mut self.scratch.corners);
        let mut taken = std::mem::take(&mut self.scratch.taken);
        taken.clear();
        taken.extend(self.positions.iter().flatten());
        detect::shi_tomasi_level(
            self.previous.level(0),
            max_live - live,
            self.params.quality,
            self.params.min_distance,
            detect_margin(&self.params),
            &taken,
            &mut self.scratch.detect,
            &mut corners,
        );
        let before = self.tracks.len();
        for p in &corners {
            self.start(p);
        }
        self.scratch.corners = corners;
        self.scratch.taken = taken;
        self.tracks.len() - before
    }
}

/// A first attempt that lands farther than this many motion bounds from its prediction is
/// suspect: it is tried again under the strict checks.
const MOTION_SLACK: f64 = 2.0;

/// The motion bound shrinks by this factor a frame when the predictions are good.
const MOTION_DECAY: f64 = 0.7;
/// The smallest motion bound (pixels).
const MIN_MOTION_PX: f64 = 1.0;

/// The fewest pyramid levels whose Lucas–Kanade range, ½·h·(2^L − 1) pixels, covers `motion`.
fn levels_for(half: usize, motion_px: f64, max_levels: usize) -> usize {
    (1..=max_levels)
        .find(|&l| 0.5 * half as f64 * ((1u64 << l) - 1) as f64 >= motion_px)
        .unwrap_or(max_levels)
}

/// One track from `p0` in `previous` into `next`, from the displacement `guess` with `levels`
/// pyramid levels: the new position, or why the track is lost.
#[allow(clippy::too_many_arguments)]
fn step(
    previous: &Pyramid,
    next: &Pyramid,
    track: &mut Track,
    p0: &Vector2<f64>,
    guess: &Vector2<f64>,
    levels: usize,
    max_innovation_px: Option<f64>,
    params: &CornerParams,
    s: &mut Scratch,
) -> Result<Vector2<f64>, LossReason> {
    let lk = LkSettings {
        half: track.info.window_half,
        levels,
        iterations: params.iterations,
        epsilon_px: params.epsilon_px,
        min_eigen: 0.25 * params.min_eigen,
    };
    let fwd = lk::track(previous, next, p0, guess, &lk, &mut s.lk).map_err(lk_loss)?;
    if let Some(bound_px) = max_innovation_px {
        let off_px = (fwd - (p0 + guess)).norm();
        if off_px > bound_px {
            return Err(LossReason::TooFast { off_px, bound_px });
        }
    }
    let full = next.level(0);
    let settings = AlignSettings {
        iterations: params.iterations,
        epsilon_px: params.epsilon_px,
    };
    // locked on the goal last frame: its window in the desired image, checked against the
    // frame-to-frame track, is the measurement
    if track.info.locked {
        if let Some(g) = goal_measure(track, full, &fwd, params, &settings, &mut s.align) {
            track.info.fb_error_px = None;
            return Ok(g);
        }
    }
    let back = lk::track(next, previous, &fwd, &(p0 - fwd), &lk, &mut s.lk);
    let fb = back.map_or(f64::INFINITY, |b| (b - p0).norm());
    track.info.fb_error_px = Some(fb);
    if fb.is_nan() || fb > params.max_fb_error_px {
        return Err(LossReason::ForwardBackward { error_px: fb });
    }
    let aligned = track
        .anchor
        .align(full, &fwd, &track.anchor_affine, &settings, &mut s.align)
        .map_err(|e| match e {
            AlignError::LeftImage => LossReason::LeftImage,
            AlignError::Unsettled => LossReason::Misaligned,
        })?;
    track.info.ncc = Some(aligned.ncc);
    if aligned.ncc.is_nan() || aligned.ncc < params.min_ncc {
        return Err(LossReason::Appearance { ncc: aligned.ncc });
    }
    let jump = (aligned.position - fwd).norm();
    track.info.jump_px = Some(jump);
    if jump > params.max_jump_px {
        return Err(LossReason::Inconsistent { distance_px: jump });
    }
    track.anchor_affine = aligned.affine;
    if (aligned.affine - Matrix2::identity()).norm() > params.renew_affine {
        let half = track.info.window_half;
        // built into the spare, which takes the old window's buffers: no allocation
        if s.spare.rebuild(full, &aligned.position, half, &mut s.align) {
            std::mem::swap(&mut track.anchor, &mut s.spare);
            track.anchor_affine = Matrix2::identity();
        }
    }
    track.info.locked = false;
    if let Some(g) = goal_measure(
        track,
        full,
        &aligned.position,
        params,
        &settings,
        &mut s.align,
    ) {
        return Ok(g);
    }
    Ok(aligned.position)
}

fn lk_loss(e: LkError) -> LossReason {
    match e {
        LkError::LeftImage => LossReason::LeftImage,
        LkError::Flat => LossReason::Flat,
    }
}

/// The alignment of the track's desired-image window from `from`, when it succeeds, looks like
/// it and lands within `goal_lock_px` of `from` (the track is then locked); else None (and the
/// next attempt starts from the identity).
fn goal_measure(
    track: &mut Track,
    image: &Level,
    from: &Vector2<f64>,
    params: &CornerParams,
    settings: &AlignSettings,
    scratch: &mut AlignScratch,
) -> Option<Vector2<f64>> {
    let (template, _) = track.goal.as_ref()?;
    match template.align(image, from, &track.goal_affine, settings, scratch) {
        Ok(a) if a.ncc >= params.min_ncc && (a.position - from).norm() <= params.goal_lock_px => {
            track.goal_affine = a.affine;
            track.info.locked = true;
            track.info.ncc = Some(a.ncc);
            Some(a.position)
        }
        _ => {
            track.goal_affine = Matrix2::identity();
            track.info.locked = false;
            None
        }
    }
}

#[cfg(test)]
mod tests;
