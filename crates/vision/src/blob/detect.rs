//! The search for dark components in a window: the threshold, the 4-connected components and
//! their intensity-weighted moments (see the tracker's module doc), and the detection of every
//! blob of an image.

use super::{Blob, BlobTrackerParams};
use image::GrayImage;
use nalgebra::Vector2;

/// An axis-aligned pixel window [x0, x1) × [y0, y1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Window {
    pub x0: usize,
    pub y0: usize,
    pub x1: usize,
    pub y1: usize,
}

impl Window {
    pub fn around(c: &Vector2<f64>, half: f64, w: usize, h: usize) -> Option<Window> {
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
pub(super) struct Candidate {
    pub blob: Blob,
    pub touches_window: bool,
    pub touches_image: bool,
}

/// Scratch buffers of the component search (reused across frames: no allocation once grown).
#[derive(Debug, Clone, Default)]
pub(super) struct Scratch {
    labels: Vec<u32>,
    stamp: Vec<u32>,
    stack: Vec<u32>,
    members: Vec<u32>,
    candidates: Vec<Candidate>,
    outline: Vec<u8>,
}

impl Scratch {
    /// Every dark component of `win` whose area is at least `min_area`.
    pub fn components(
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
