//! Image pyramids for Lucas–Kanade (Burt & Adelson 1983): grey levels as f32, level 0 the image
//! itself, each coarser level half the size after a [1 4 6 4 1]/16 smoothing in each direction.
//! Levels are built on demand (the depth a frame needs is chosen from the motion) into buffers
//! reused from frame to frame, so tracking allocates nothing once running.

use image::GrayImage;
use nalgebra::Vector2;

/// One level of a pyramid: `w × h` grey levels, row by row.
#[derive(Debug, Clone, Default)]
pub(super) struct Level {
    pub w: usize,
    pub h: usize,
    pub i: Vec<f32>,
}

/// The [1 4 6 4 1] binomial kernel (divided by 16 per pass).
const KERNEL: [f32; 5] = [1.0, 4.0, 6.0, 4.0, 1.0];

impl Level {
    /// `out` = this level halved, after the 5-tap smoothing (separable: a horizontal pass on the
    /// even columns into `rows`, then a vertical pass on the even rows; the image is extended by
    /// its border pixels).
    fn down_into(&self, out: &mut Level, rows: &mut Vec<f32>) {
        let (w, h) = (self.w, self.h);
        let (w2, h2) = (w.div_ceil(2), h.div_ceil(2));
        let clamp = |x: isize, n: usize| x.clamp(0, n as isize - 1) as usize;
        rows.clear();
        rows.resize(w2 * h, 0.0);
        for y in 0..h {
            let src = &self.i[y * w..(y + 1) * w];
            let dst = &mut rows[y * w2..(y + 1) * w2];
            for (x, d) in dst.iter_mut().enumerate() {
                let c = 2 * x;
                *d = if c >= 2 && c + 2 < w {
                    let s = &src[c - 2..c + 3];
                    s[0] + s[4] + 4.0 * (s[1] + s[3]) + 6.0 * s[2]
                } else {
                    (0..5)
                        .map(|j| KERNEL[j] * src[clamp(c as isize + j as isize - 2, w)])
                        .sum()
                };
            }
        }
        out.w = w2;
        out.h = h2;
        out.i.clear();
        out.i.resize(w2 * h2, 0.0);
        for y in 0..h2 {
            let c = 2 * y as isize;
            let taps: [usize; 5] = std::array::from_fn(|j| clamp(c + j as isize - 2, h));
            let dst = &mut out.i[y * w2..(y + 1) * w2];
            for (j, kj) in KERNEL.iter().enumerate() {
                let src = &rows[taps[j] * w2..(taps[j] + 1) * w2];
                for (d, s) in dst.iter_mut().zip(src) {
                    *d += kj * s;
                }
            }
            dst.iter_mut().for_each(|d| *d *= 1.0 / 256.0);
        }
    }

    /// The bilinear sample at (x, y), which the caller has checked to be inside: 0 ≤ x < w − 1
    /// and 0 ≤ y < h − 1.
    #[inline]
    pub fn sample_inside(&self, x: f64, y: f64) -> f32 {
        // x, y ≥ 0: truncation is the floor (through i32: f64 ↔ i32 conversions are single
        // instructions, f64 ↔ usize are not)
        let (x0, y0) = (x as i32, y as i32);
        let (ax, ay) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
        let k = y0 as usize * self.w + x0 as usize;
        let v = &self.i;
        let top = v[k] + ax * (v[k + 1] - v[k]);
        let bottom = v[k + self.w] + ax * (v[k + self.w + 1] - v[k + self.w]);
        top + ay * (bottom - top)
    }

    /// Whether the (2r+1)² patch of integer offsets around `c` can be sampled.
    #[inline]
    pub fn holds(&self, c: &Vector2<f64>, r: usize) -> bool {
        let r = r as f64;
        c.x - r >= 0.0
            && c.y - r >= 0.0
            && c.x + r < (self.w - 1) as f64
            && c.y + r < (self.h - 1) as f64
    }

    /// The (2r+1)² bilinear samples at `c` + (dx, dy), dx, dy ∈ [−r, r], row by row, into
    /// `out`; false (and `out` untouched) when the patch leaves the image. Every sample of a
    /// patch at integer offsets shares its bilinear weights, so this costs four multiply-adds
    /// a sample.
    pub fn patch(&self, c: &Vector2<f64>, r: usize, out: &mut Vec<f32>) -> bool {
        if !self.holds(c, r) {
            return false;
        }
        let (fx, fy) = (c.x.floor(), c.y.floor());
        let (ax, ay) = ((c.x - fx) as f32, (c.y - fy) as f32);
        let (w00, w01, w10, w11) = (
            (1.0 - ax) * (1.0 - ay),
            ax * (1.0 - ay),
            (1.0 - ax) * ay,
            ax * ay,
        );
        let (x0, y0) = (fx as usize - r, fy as usize - r);
        let n = 2 * r + 1;
        out.clear();
        for y in y0..y0 + n {
            let top = &self.i[y * self.w + x0..y * self.w + x0 + n + 1];
            let bottom = &self.i[(y + 1) * self.w + x0..(y + 1) * self.w + x0 + n + 1];
            out.extend(
                (0..n).map(|x| {
                    w00 * top[x] + w01 * top[x + 1] + w10 * bottom[x] + w11 * bottom[x + 1]
                }),
            );
        }
        true
    }
}

/// An image pyramid, level 0 at full resolution; only the first [`Pyramid::built`] levels
/// are valid.
#[derive(Debug, Clone, Default)]
pub(super) struct Pyramid {
    levels: Vec<Level>,
    built: usize,
    rows: Vec<f32>,
}

/// Levels smaller than this (either side, pixels) are not built.
const SMALLEST_LEVEL: usize = 16;

impl Pyramid {
    /// Level 0 := `image` (the coarser levels are dropped until [`Self::ensure`] builds them).
    pub fn set(&mut self, image: &GrayImage) {
        if self.levels.is_empty() {
            self.levels.push(Level::default());
        }
        let base = &mut self.levels[0];
        base.w = image.width() as usize;
        base.h = image.height() as usize;
        base.i.clear();
        base.i.extend(image.iter().map(|&p| p as f32));
        self.built = 1;
    }

    /// Builds levels until there are `n` (or the next would be smaller than 16 pixels).
    pub fn ensure(&mut self, n: usize) {
        while self.built < n {
            let last = &self.levels[self.built - 1];
            if last.w < 2 * SMALLEST_LEVEL || last.h < 2 * SMALLEST_LEVEL {
                return;
            }
            if self.levels.len() == self.built {
                self.levels.push(Level::default());
            }
            let (done, rest) = self.levels.split_at_mut(self.built);
            done[self.built - 1].down_into(&mut rest[0], &mut self.rows);
            self.built += 1;
        }
    }

    /// The number of valid levels.
    pub fn built(&self) -> usize {
        self.built
    }

    /// Level `l` (< [`Self::built`]).
    pub fn level(&self, l: usize) -> &Level {
        debug_assert!(l < self.built);
        &self.levels[l]
    }
}
