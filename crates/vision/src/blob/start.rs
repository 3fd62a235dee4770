//! The start of a track at a seed pixel, as a user clicking on a dot: the blob containing the
//! seed (its polarity from the seed unless the settings fix it), else the nearest blob around.

use super::detect::{outline_median, plausible, window_level};
use super::params::{Blob, Polarity, TrackError};
use super::segment::{Level, Window};
use super::tracker::BlobTracker;
use image::GrayImage;
use nalgebra::Vector2;

impl BlobTracker {
    /// Starts a track at `seed`: the blob containing it (growing windows until one holds it
    /// whole), else the nearest blob around it.
    pub(super) fn start(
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
                let border = params.border_px as usize;
                let Some((fill, m)) = self.seg.fill_measured(image, (sx, sy), win, level, border)
                else {
                    break;
                };
                found = Some((m, fill));
                level = Level::between(m.level, m.surround, polarity);
            }
            if let Some((m, fill)) = found {
                if plausible(&self.seg, &fill, &m, &params) {
                    return Ok(m.blob());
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
    pub(super) fn nearest_blob(&mut self, image: &GrayImage, seed: &Vector2<f64>) -> Option<Blob> {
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
                    let border = params.border_px as usize;
                    let Some((fill, m)) = self.seg.fill_measured(image, (x, y), win, level, border)
                    else {
                        continue;
                    };
                    if m.clipped || !plausible(&self.seg, &fill, &m, &params) {
                        continue;
                    }
                    let d = (m.centre - seed).norm();
                    if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                        best = Some((d, m.blob()));
                    }
                }
            }
        }
        best.map(|(_, b)| b)
    }
}
