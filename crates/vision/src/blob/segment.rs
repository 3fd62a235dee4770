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

    /// Whether a grey level is a blob pixel (`blob` true) or not, as one comparison without a
    /// branch on the polarity (a dark blob's levels flipped, 255 − v), so that the scans of
    /// [`Segmenter::fill`] compare 16 pixels at once.
    #[inline(always)]
    fn test(&self, blob: bool) -> impl Fn(u8) -> bool + Copy {
        let flip = if self.bright { 0 } else { 0xff };
        let t = self.threshold ^ flip;
        move |v: u8| ((v ^ flip) > t) == blob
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

/// One row of a filled component: its leftmost and rightmost pixels and how many pixels it
/// has there (a row of one run has `hi − lo + 1`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct RowExtent {
    /// Leftmost pixel (u32::MAX for none).
    pub lo: u32,
    /// Rightmost pixel.
    pub hi: u32,
    /// Pixels of the component in the row.
    pub pixels: u32,
}

impl RowExtent {
    /// A row without pixels of the component.
    const EMPTY: RowExtent = RowExtent {
        lo: u32::MAX,
        hi: 0,
        pixels: 0,
    };

    /// Whether the row has pixels of the component.
    pub fn is_empty(&self) -> bool {
        self.lo == u32::MAX
    }

    /// Whether every pixel between `lo` and `hi` is the component's (one run).
    pub fn is_one_run(&self) -> bool {
        !self.is_empty() && self.pixels == self.hi - self.lo + 1
    }
}

/// One image row of a measured blob: its inner (moments) and outer (surroundings) spans.
#[derive(Debug, Clone, Copy)]
pub(super) struct Span {
    /// The image row.
    pub y: usize,
    /// The component and its moment border (the moments' pixels).
    pub inner: (i64, i64),
    /// The span out to the surroundings' ring.
    pub outer: (i64, i64),
    /// The component's interior pixels in this row (see `Segmenter::measure`).
    pub core: (i64, i64),
    /// The component's row is one run: every core pixel is the component's.
    pub whole: bool,
}

/// Histograms filled in turn, so that runs of equal grey levels (a blob's flat interior) do
/// not wait on the same counter; summed into one afterwards.
#[derive(Clone)]
pub(super) struct WideHistogram(pub Box<[[u32; 256]; HISTOGRAM_LANES]>);

/// How many histograms [`WideHistogram`] fills in turn.
pub(super) const HISTOGRAM_LANES: usize = 8;

impl Default for WideHistogram {
    fn default() -> Self {
        WideHistogram(Box::new([[0; 256]; HISTOGRAM_LANES]))
    }
}

impl std::fmt::Debug for WideHistogram {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("WideHistogram")
    }
}

/// Reused buffers of the segmentation: a stamp per image pixel (the label of the fill that
/// last visited it, so that nothing is cleared between fills), the fill's stack and row
/// extents, the histograms. No allocation once grown to the image size.
#[derive(Debug, Clone, Default)]
pub(crate) struct Segmenter {
    /// Per pixel, the label of the fill that last visited it.
    pub(super) stamp: Vec<u16>,
    label: u16,
    /// The image size (width, height).
    pub(super) size: (usize, usize),
    /// Seeds of the fill: (x, y, last x known to be a blob pixel right of x, inclusive).
    stack: Vec<(u32, u32, u32)>,
    /// Per row of the component's bounding box (the latest fill's).
    pub(super) rows: Vec<RowExtent>,
    /// Per image row of the latest measure: its spans.
    pub(super) spans: Vec<Span>,
    /// Grey levels of the component's pixels, and of its surroundings'.
    pub(super) hist_in: Vec<u32>,
    /// See `hist_in`.
    pub(super) hist_out: Vec<u32>,
    /// Scratch of `hist_in` for a large component.
    pub(super) hist_wide: WideHistogram,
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
    ///
    /// Each run of blob pixels is labelled whole (to the window's edges) when first reached,
    /// so a run is either wholly labelled or not at all: the scans test grey levels only (16
    /// pixels at a time), and the label once per run.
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
        self.rows.resize(win.y1 - win.y0, RowExtent::EMPTY);
        self.stack.clear();
        self.stack.push((sx as u32, sy as u32, sx as u32));
        let mut pixels = 0usize;
        let (mut bx0, mut by0, mut bx1, mut by1) = (sx, sy, sx, sy);
        let mut touches = false;
        while let Some((x, y, known)) = self.stack.pop() {
            let (x, y, known) = (x as usize, y as usize, known as usize);
            let row = y * w;
            if self.stamp[row + x] == label {
                continue;
            }
            // the run of (x, y), within the window
            let l = x - trailing(&buf[row + win.x0..row + x], level, true);
            let r = known + leading(&buf[row + known + 1..row + win.x1], level, true);
            self.stamp[row + l..=row + r].fill(label);
            pixels += r - l + 1;
            // the component goes on beyond the window when a blob pixel lies just outside it
            if (l == win.x0 && l > 0 && level.is_in(buf[row + l - 1]))
                || (r + 1 == win.x1 && r + 1 < w && level.is_in(buf[row + r + 1]))
            {
                touches = true;
            }
            let e = &mut self.rows[y - rows_base];
            e.lo = e.lo.min(l as u32);
            e.hi = e.hi.max(r as u32);
            e.pixels += (r - l + 1) as u32;
            bx0 = bx0.min(l);
            bx1 = bx1.max(r);
            by0 = by0.min(y);
            by1 = by1.max(y);
            // seeds in the rows above and below: the start of each run of blob pixels not
            // labelled yet
            for ny in [y.wrapping_sub(1), y + 1] {
                if ny < win.y0 || ny >= win.y1 {
                    if ny < h && !touches {
                        let nrow = ny * w;
                        let next = &buf[nrow + l..=nrow + r];
                        touches = leading(next, level, false) < next.len();
                    }
                    continue;
                }
                let nrow = ny * w;
                let next = &buf[nrow + l..=nrow + r];
                // a row labelled as one run so far (the parent's, mostly) has no seed in it:
                // scan only beyond it (its ends are not blob pixels: runs are maximal)
                let done = self.rows[ny - rows_base];
                let (skip_lo, skip_hi) = match done.is_one_run() {
                    true => (done.lo as usize, done.hi as usize),
                    false => (usize::MAX, 0),
                };
                let mut i = 0;
                while i < next.len() {
                    i += leading(&next[i..], level, false);
                    if i >= next.len() {
                        break;
                    }
                    if (skip_lo..=skip_hi).contains(&(l + i)) {
                        i = skip_hi + 1 - l;
                        continue;
                    }
                    let start = i;
                    i += leading(&next[i..], level, true);
                    if self.stamp[nrow + l + start] != label {
                        // the run is known up to where the scan left it
                        let known = (l + i - 1) as u32;
                        self.stack.push(((l + start) as u32, ny as u32, known));
                    }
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
}

/// How many leading pixels of `s` are blob pixels of `level` (`blob` true) or are not.
#[inline]
fn leading(s: &[u8], level: Level, blob: bool) -> usize {
    count_leading(s, level.test(blob))
}

/// How many trailing pixels of `s` are blob pixels of `level` (`blob` true) or are not.
#[inline]
fn trailing(s: &[u8], level: Level, blob: bool) -> usize {
    count_trailing(s, level.test(blob))
}

/// Pixels tested 16 at a time without a branch (the compiler makes it a vector compare), a
/// pixel at a time only in the block where the run ends.
const BLOCK: usize = 16;

/// Whether every pixel of a block passes `f` (an or of byte masks, without a branch).
#[inline(always)]
fn all_pass(c: &[u8], f: impl Fn(u8) -> bool + Copy) -> bool {
    let c: &[u8; BLOCK] = c.try_into().expect("a whole block");
    c.iter().fold(0u8, |fails, &v| fails | !f(v) as u8) == 0
}

/// The length of the longest prefix of `s` whose pixels all pass `f`.
#[inline(always)]
fn count_leading(s: &[u8], f: impl Fn(u8) -> bool + Copy) -> usize {
    let mut n = 0;
    for c in s.chunks_exact(BLOCK) {
        if !all_pass(c, f) {
            return n + c.iter().take_while(|&&v| f(v)).count();
        }
        n += BLOCK;
    }
    n + s[n..].iter().take_while(|&&v| f(v)).count()
}

/// The length of the longest suffix of `s` whose pixels all pass `f`.
#[inline(always)]
fn count_trailing(s: &[u8], f: impl Fn(u8) -> bool + Copy) -> usize {
    let mut n = 0;
    for c in s.rchunks_exact(BLOCK) {
        if !all_pass(c, f) {
            return n + c.iter().rev().take_while(|&&v| f(v)).count();
        }
        n += BLOCK;
    }
    n + s[..s.len() - n].iter().rev().take_while(|&&v| f(v)).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_are_counted_across_blocks() {
        let dark = Level {
            bright: false,
            threshold: 100,
        };
        for n in 0..40 {
            for run in 0..=n {
                // `run` blob pixels (50) at the start, then background (200)
                let s: Vec<u8> = (0..n).map(|i| if i < run { 50 } else { 200 }).collect();
                assert_eq!(leading(&s, dark, true), run, "{n} {run}");
                assert_eq!(
                    leading(&s, dark, false),
                    (run == 0) as usize * n,
                    "{n} {run}"
                );
                let r: Vec<u8> = s.iter().rev().copied().collect();
                assert_eq!(trailing(&r, dark, true), run, "{n} {run}");
            }
        }
    }
}
