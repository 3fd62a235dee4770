//! Where a dot is in a new frame: the component at its prediction if it passes the checks
//! against the dot's model, else the valid blob nearest to the prediction in a search window
//! of five times the dot's size (vpDot2's), never another dot's blob.

use super::ellipse::{ELLIPSE_BAD, ELLIPSE_INNER};
use super::params::Polarity;
use super::segment::{Fill, Level, Measure, Window};
use super::tracker::BlobTracker;
use image::GrayImage;
use nalgebra::Vector2;

/// The grey level around a blob may move by at most this fraction of the blob's contrast
/// between measurements: a dot on its target does not turn into a blob of the clutter.
const SURROUND_SHIFT: f64 = 0.25;

impl BlobTracker {
    /// The blob of track `id` in `image`: the component at its prediction if it passes the
    /// checks, else the valid blob nearest to the prediction in the search window.
    pub(super) fn locate(&mut self, image: &GrayImage, id: usize) -> Option<Measure> {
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
    pub(super) fn consider(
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
