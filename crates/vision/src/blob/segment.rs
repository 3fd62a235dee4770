//! One blob's pixels and measures: a scan-line flood fill of the pixels beyond a grey-level
//! threshold from a start pixel, bounded by a window; the blob's grey level and its
//! surroundings' from their histograms; the sub-pixel centroid and second moments with each
//! pixel weighted by its coverage; and vpDot2's ellipse test (the blob fills its moment
//! ellipse and is surrounded by background, so a blob merged with another region fails).

use super::params::{Blob, Polarity};
use image::GrayImage;
use nalgebra::Vector2;

/// An axis-aligned pixel window [x0, x1) × [y0, y1), inside the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Window {
    pub x0: usize,
    pub y0: usize,
    pub x1: usize,
    pub y1: usize,
}

impl Window {
    /// The window of half sizes (`hx`, `hy`) around `c`, cut to a `w` × `h` image; None when
    /// nothing of it is inside.
    pub fn around(c: &Vector2<f64>, hx: f64, hy: f64, w: usize, h: usize) -> Option<Window> {
        let lo = |x: f64, half: f64| (x - 0.5 - half).floor().max(0.0);
        let hi = |x: f64, half: f64, n: usize| (x + 0.5 + half).ceil().min(n as f64).max(0.0);
        let win = Window {
            x0: lo(c.x, hx) as usize,
            y0: lo(c.y, hy) as usize,
            x1: hi(c.x, hx, w) as usize,
            y1: hi(c.y, hy, h) as usize,
        };
        (win.x0 < win.x1 && win.y0 < win.y1).then_some(win)
    }

    /// The whole `w` × `h` image.
    pub fn image(w: usize, h: usize) -> Window {
        Window {
            x0: 0,
            y0: 0,
            x1: w,
            y1: h,
        }
    }

    pub fn contains(&self, x: usize, y: usize) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }
}

/// Which pixels belong to a blob: beyond `threshold` on the side of `polarity`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Level {
    pub bright: bool,
    pub threshold: u8,
}

impl Level {
    /// The level halfway between a blob's grey level and its surroundings'.
    pub fn between(blob: f64, surround: f64, polarity: Polarity) -> Level {
        let bright = matches!(polarity, Polarity::Bright);
        let mid = 0.5 * (blob + surround);
        // a strict comparison against a whole grey level on each side of the midpoint
        let threshold = if bright { mid.floor() } else { mid.ceil() };
        Level {
            bright,
            threshold: threshold.clamp(0.0, 255.0) as u8,
        }
    }

    #[inline(always)]
    pub fn is_in(&self, v: u8) -> bool {
        // branch-free: (v − t)·(+1 bright, −1 dark) > 0
        let sign = if self.bright { 1 } else { -1 };
        (v as i32 - self.threshold as i32) * sign > 0
    }
}

/// A flood-filled component, before it is measured.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fill {
    /// Its label in the stamp buffer.
    pub label: u16,
    /// Bounding box, inclusive.
    pub x0: usize,
    pub y0: usize,
    pub x1: usize,
    pub y1: usize,
    /// Pixels in the component.
    pub pixels: usize,
    /// A blob pixel lies just outside the window next to the component: it goes on beyond.
    pub touches_window: bool,
}

/// A measured blob.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Measure {
    pub centre: Vector2<f64>,
    /// Coverage-weighted area (pixels).
    pub area: f64,
    /// Central second moments (weighted) cxx, cyy, cxy.
    pub cov: (f64, f64, f64),
    /// Bounding box size of the component (pixels).
    pub width: f64,
    pub height: f64,
    pub pixels: usize,
    /// Grey level of the blob's interior and of its surroundings.
    pub level: f64,
    pub surround: f64,
    /// The component or its moment border reaches the image edge.
    pub clipped: bool,
}

impl Measure {
    /// Eigenvalues λ₁ ≥ λ₂ of the second moments.
    pub fn eigen(&self) -> (f64, f64) {
        let (cxx, cyy, cxy) = self.cov;
        let half_trace = 0.5 * (cxx + cyy);
        let disc = (0.25 * (cxx - cyy).powi(2) + cxy * cxy).sqrt();
        (half_trace + disc, (half_trace - disc).max(1e-12))
    }

    /// √(λ₁/λ₂): 1 for a circle.
    pub fn elongation(&self) -> f64 {
        let (l1, l2) = self.eigen();
        (l1 / l2).max(1.0).sqrt()
    }

    /// |blob − surroundings| grey levels.
    pub fn contrast(&self) -> f64 {
        (self.level - self.surround).abs()
    }

    /// The blob it measures.
    pub fn blob(&self) -> Blob {
        Blob {
            centre: self.centre,
            area: self.area,
            elongation: self.elongation(),
            pixels: self.pixels,
            width: self.width,
            height: self.height,
            level: self.level,
            background: self.surround,
            clipped: self.clipped,
        }
    }
}

/// Reused buffers of the segmentation: a stamp per image pixel (the label of the fill that
/// last visited it, so that nothing is cleared between fills), the fill's stack and row
/// extents, two histograms. No allocation once grown to the image size.
#[derive(Debug, Clone, Default)]
pub(crate) struct Segmenter {
    stamp: Vec<u16>,
    label: u16,
    size: (usize, usize),
    stack: Vec<(u32, u32)>,
    /// Per row of the component's bounding box: (min x, max x), or (MAX, 0) for none.
    rows: Vec<(u32, u32)>,
    spans: Vec<Span>,
    hist_in: Vec<u32>,
    hist_out: Vec<u32>,
    lut_ours: Vec<f64>,
    lut_other: Vec<f64>,
}

impl Segmenter {
    /// Makes the buffers fit a `w` × `h` image.
    pub fn prepare(&mut self, w: usize, h: usize) {
        if self.size != (w, h) {
            self.size = (w, h);
            self.stamp.clear();
            self.stamp.resize(w * h, 0);
            self.label = 0;
        }
        if self.hist_in.len() != 256 {
            self.hist_in = vec![0; 256];
            self.hist_out = vec![0; 256];
            self.lut_ours = vec![0.0; 256];
            self.lut_other = vec![0.0; 256];
        }
    }

    /// A fresh label (labels below it belong to earlier fills).
    pub fn next_label(&mut self) -> u16 {
        if self.label == u16::MAX {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.label = 0;
        }
        self.label += 1;
        self.label
    }

    /// The first label of a search of several fills: stamps ≥ it were visited by the search.
    /// (Labels are 16-bit to keep the stamps small in the cache; they start over, stamps
    /// cleared, when fewer than 4096 are left: a search that uses more only fills some pixels
    /// twice.)
    pub fn begin_search(&mut self) -> u16 {
        if self.label > u16::MAX - 4096 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.label = 0;
        }
        self.label + 1
    }

    /// The label of the fill that last visited pixel (`x`, `y`).
    pub fn stamp_at(&self, x: usize, y: usize) -> u16 {
        self.stamp[y * self.size.0 + x]
    }

    /// The image size the buffers fit (width, height).
    pub fn size(&self) -> (usize, usize) {
        self.size
    }

    /// The 4-connected component of `level` pixels containing (`sx`, `sy`), within `win`
    /// (scan-line fill). None when the start pixel is not a blob pixel.
    pub fn fill(
        &mut self,
        image: &GrayImage,
        sx: usize,
        sy: usize,
        win: Window,
        level: Level,
    ) -> Option<Fill> {
        let (w, h) = self.size;
        let buf: &[u8] = image;
        if !win.contains(sx, sy) || !level.is_in(buf[sy * w + sx]) {
            return None;
        }
        let label = self.next_label();
        self.rows.clear();
        let rows_base = win.y0;
        self.rows.resize(win.y1 - win.y0, (u32::MAX, 0));
        self.stack.clear();
        self.stack.push((sx as u32, sy as u32));
        let mut pixels = 0usize;
        let (mut bx0, mut by0, mut bx1, mut by1) = (sx, sy, sx, sy);
        let mut touches = false;
        while let Some((x, y)) = self.stack.pop() {
            let (x, y) = (x as usize, y as usize);
            let row = y * w;
            if self.stamp[row + x] == label {
                continue;
            }
            // extend the run left and right (within the window)
            let (brow, srow) = (&buf[row..row + w], &self.stamp[row..row + w]);
            let free = |(&v, &st): (&u8, &u16)| st != label && level.is_in(v);
            let l = x - brow[win.x0..x]
                .iter()
                .zip(&srow[win.x0..x])
                .rev()
                .take_while(|p| free(*p))
                .count();
            let r = x + brow[x + 1..win.x1]
                .iter()
                .zip(&srow[x + 1..win.x1])
                .take_while(|p| free(*p))
                .count();
            self.stamp[row + l..=row + r].fill(label);
            pixels += r - l + 1;
            // the component goes on beyond the window when a blob pixel lies just outside it
            if (l == win.x0 && l > 0 && level.is_in(buf[row + l - 1]))
                || (r + 1 == win.x1 && r + 1 < w && level.is_in(buf[row + r + 1]))
            {
                touches = true;
            }
            let e = &mut self.rows[y - rows_base];
            e.0 = e.0.min(l as u32);
            e.1 = e.1.max(r as u32);
            bx0 = bx0.min(l);
            bx1 = bx1.max(r);
            by0 = by0.min(y);
            by1 = by1.max(y);
            // seeds in the rows above and below: the start of each run of blob pixels
            for ny in [y.wrapping_sub(1), y + 1] {
                if ny < win.y0 || ny >= win.y1 {
                    if ny < h && !touches {
                        let nrow = ny * w;
                        touches = buf[nrow + l..=nrow + r].iter().any(|&v| level.is_in(v));
                    }
                    continue;
                }
                let nrow = ny * w;
                let mut in_run = false;
                let (nb, ns) = (&buf[nrow + l..=nrow + r], &self.stamp[nrow + l..=nrow + r]);
                for (i, (&v, &st)) in nb.iter().zip(ns).enumerate() {
                    let ok = st != label && level.is_in(v);
                    if ok && !in_run {
                        self.stack.push(((l + i) as u32, ny as u32));
                    }
                    in_run = ok;
                }
            }
        }
        // only the rows of the component
        let first = by0 - rows_base;
        self.rows.truncate(by1 - rows_base + 1);
        self.rows.drain(..first);
        Some(Fill {
            label,
            x0: bx0,
            y0: by0,
            x1: bx1,
            y1: by1,
            pixels,
            touches_window: touches,
        })
    }

    /// Measures the component of the latest [`Segmenter::fill`]: its grey level (a robust
    /// percentile of its pixels), its surroundings' (the median of a ring `border`+1 to
    /// `border`+3 pixels outside it; the `weights` surround when that ring is outside the
    /// image), and the centroid and second moments over the component and a `border`-pixel
    /// ring, each pixel weighted by its coverage clamp((I − s) / (l − s), 0, 1) with (l, s) =
    /// `weights` (the levels expected from the previous frame: one pass over the pixels), or
    /// the levels just measured when `weights` is None (two passes). The anti-aliased edge
    /// counts with its share, clutter beyond the ring not at all; pixels of other blobs in the
    /// ring do not count.
    pub fn measure(
        &mut self,
        image: &GrayImage,
        fill: &Fill,
        level: Level,
        border: usize,
        weights: Option<(f64, f64)>,
    ) -> Measure {
        let (w, h) = self.size;
        let buf: &[u8] = image;
        let outer = border + 3;
        let n_rows = fill.y1 - fill.y0 + 1;
        // row extents of the component dilated by k (the union of the rows within k), for
        // the rows fill.y0 − outer ..= fill.y1 + outer: inner k = border, outer k = border + 3
        let extents = |rows: &[(u32, u32)], y: i64, k: i64| -> (i64, i64) {
            let (mut lo, mut hi) = (i64::MAX, i64::MIN);
            let from = (y - k).max(0);
            let to = (y + k).min(n_rows as i64 - 1);
            for j in from..=to {
                let (a, b) = rows[j as usize];
                if a != u32::MAX {
                    lo = lo.min(a as i64 - k);
                    hi = hi.max(b as i64 + k);
                }
            }
            (lo, hi)
        };
        self.hist_in.iter_mut().for_each(|v| *v = 0);
        self.hist_out.iter_mut().for_each(|v| *v = 0);
        let mut clipped = fill.x0 == 0 || fill.y0 == 0 || fill.x1 + 1 == w || fill.y1 + 1 == h;
        let label = fill.label;
        // per row: the image row (None outside the image), the inner and outer spans in it
        self.spans.clear();
        let oy0 = fill.y0 as i64 - outer as i64;
        for y in oy0..=fill.y1 as i64 + outer as i64 {
            let ry = y - fill.y0 as i64;
            let (olo, ohi) = extents(&self.rows, ry, outer as i64);
            let (ilo, ihi) = extents(&self.rows, ry, border as i64);
            if ilo <= ihi && (y < 0 || y >= h as i64 || ilo < 0 || ihi >= w as i64) {
                clipped = true;
            }
            if y < 0 || y >= h as i64 {
                continue;
            }
            // the pixels whose 4 neighbours lie within the component's row extents (or
            // beyond the image): its interior, for a blob without concavities
            let core = if (0..n_rows as i64).contains(&ry) {
                let (lo, hi) = self.rows[ry as usize];
                let (mut a, mut b) = (
                    if lo == 0 { 0 } else { lo as i64 + 1 },
                    if hi as usize + 1 == w {
                        hi as i64
                    } else {
                        hi as i64 - 1
                    },
                );
                for ny in [ry - 1, ry + 1] {
                    let edge =
                        (ny == -1 && fill.y0 == 0) || (ny == n_rows as i64 && fill.y1 + 1 == h);
                    if edge {
                        continue;
                    }
                    match self.rows.get(ny as usize).filter(|_| ny >= 0) {
                        Some(&(l2, h2)) if l2 != u32::MAX => {
                            a = a.max(l2 as i64);
                            b = b.min(h2 as i64);
                        }
                        _ => b = a - 1,
                    }
                }
                (a, b)
            } else {
                (1, 0)
            };
            let clip = |a: i64, b: i64| (a.max(0), b.min(w as i64 - 1));
            let (ilo, ihi) = clip(ilo, ihi);
            let (olo, ohi) = clip(olo, ohi);
            self.spans.push(Span {
                y: y as usize,
                inner: (ilo, ihi),
                outer: (olo, ohi),
                core,
            });
        }
        // the surroundings: the ring between the inner and outer spans, blob pixels excluded
        for span in &self.spans {
            let row = span.y * w;
            let (ilo, ihi) = if span.inner.0 <= span.inner.1 {
                span.inner
            } else {
                (span.outer.1 + 1, span.outer.1)
            };
            let left = span.outer.0..ilo.min(span.outer.1 + 1);
            let right = (ihi + 1).max(span.outer.0)..span.outer.1 + 1;
            for x in left.chain(right) {
                let v = buf[row + x as usize];
                if !level.is_in(v) {
                    self.hist_out[v as usize] += 1;
                }
            }
        }
        let measured_surround = percentile(&self.hist_out, 0.5);
        let quantile = if level.bright { 0.7 } else { 0.3 };
        let (l, sl) = match weights {
            Some(levels) => levels,
            None => {
                for span in &self.spans {
                    let row = span.y * w;
                    for x in span.inner.0.max(fill.x0 as i64)..=span.inner.1.min(fill.x1 as i64) {
                        if self.stamp[row + x as usize] == label {
                            self.hist_in[buf[row + x as usize] as usize] += 1;
                        }
                    }
                }
                let l = percentile(&self.hist_in, quantile).unwrap_or(level.threshold as f64);
                self.hist_in.iter_mut().for_each(|v| *v = 0);
                (l, measured_surround.unwrap_or(level.threshold as f64))
            }
        };
        // coverage weight of a grey level, for our pixels and for the others (0 for another
        // blob's pixels)
        let span_l = l - sl;
        let inv = if span_l.abs() > 1e-9 {
            1.0 / span_l
        } else {
            0.0
        };
        for v in 0..256 {
            let wgt = ((v as f64 - sl) * inv).clamp(0.0, 1.0);
            self.lut_ours[v] = wgt;
            self.lut_other[v] = if level.is_in(v as u8) { 0.0 } else { wgt };
        }
        // weighted moments, relative to the bounding box corner for precision
        let (ox, oy) = (fill.x0 as f64, fill.y0 as f64);
        let (mut m0, mut mx, mut my, mut mxx, mut myy, mut mxy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for span in &self.spans {
            if span.inner.0 > span.inner.1 {
                continue;
            }
            let row = span.y * w;
            let py = span.y as f64 - oy;
            let (mut r0, mut rx, mut rxx) = (0.0, 0.0, 0.0);
            let (a, b) = (row + span.inner.0 as usize, row + span.inner.1 as usize + 1);
            let mut px = span.inner.0 as f64 - ox;
            let core = (span.core.0 - span.inner.0, span.core.1 - span.inner.0);
            for (i, (&v, &st)) in buf[a..b].iter().zip(&self.stamp[a..b]).enumerate() {
                let v = v as usize;
                let wgt = if st == label {
                    self.hist_in[v] += 1;
                    // an interior pixel is wholly covered, whatever the shading across the
                    // blob: only the edge pixels count by their grey level
                    let i = i as i64;
                    if i >= core.0 && i <= core.1 {
                        1.0
                    } else {
                        self.lut_ours[v]
                    }
                } else {
                    self.lut_other[v]
                };
                r0 += wgt;
                rx += wgt * px;
                rxx += wgt * px * px;
                px += 1.0;
            }
            m0 += r0;
            mx += rx;
            mxx += rxx;
            my += r0 * py;
            myy += r0 * py * py;
            mxy += rx * py;
        }
        let blob_level = percentile(&self.hist_in, quantile).unwrap_or(l);
        let surround = measured_surround.unwrap_or(sl);
        let (cx, cy, cov) = if m0 > 0.0 {
            let (cx, cy) = (mx / m0, my / m0);
            (
                cx,
                cy,
                (mxx / m0 - cx * cx, myy / m0 - cy * cy, mxy / m0 - cx * cy),
            )
        } else {
            let (cx, cy) = (
                0.5 * (fill.x1 - fill.x0) as f64,
                0.5 * (fill.y1 - fill.y0) as f64,
            );
            (cx, cy, (0.0, 0.0, 0.0))
        };
        Measure {
            centre: Vector2::new(cx + ox, cy + oy),
            area: m0,
            cov,
            width: (fill.x1 - fill.x0 + 1) as f64,
            height: (fill.y1 - fill.y0 + 1) as f64,
            pixels: fill.pixels,
            level: blob_level,
            surround,
            clipped,
        }
    }
}

/// One image row of a measured blob: its inner (moments) and outer (surroundings) spans.
#[derive(Debug, Clone, Copy)]
struct Span {
    y: usize,
    inner: (i64, i64),
    outer: (i64, i64),
    /// The component's interior pixels in this row (see `measure`).
    core: (i64, i64),
}

/// The `q` quantile of a 256-bin histogram (None when empty).
fn percentile(hist: &[u32], q: f64) -> Option<f64> {
    let total: u32 = hist.iter().sum();
    if total == 0 {
        return None;
    }
    let target = (q * (total - 1) as f64).round() as u32;
    let mut seen = 0u32;
    for (v, &c) in hist.iter().enumerate() {
        seen += c;
        if seen > target {
            return Some(v as f64);
        }
    }
    Some(255.0)
}
