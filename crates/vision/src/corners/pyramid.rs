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
        resize(rows, w2 * h);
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
        resize(&mut out.i, w2 * h2);
        for y in 0..h2 {
            let c = 2 * y as isize;
            let taps: [usize; 5] = std::array::from_fn(|j| clamp(c + j as isize - 2, h));
            let dst = &mut out.i[y * w2..(y + 1) * w2];
            // the first tap sets (0 + x is x: the same sums as from zero)
            let first = &rows[taps[0] * w2..(taps[0] + 1) * w2];
            for (d, s) in dst.iter_mut().zip(first) {
                *d = KERNEL[0] * s;
            }
            for (j, kj) in KERNEL.iter().enumerate().skip(1) {
                let src = &rows[taps[j] * w2..(taps[j] + 1) * w2];
                for (d, s) in dst.iter_mut().zip(src) {
                    *d += kj * s;
                }
            }
            dst.iter_mut().for_each(|d| *d *= 1.0 / 256.0);
        }
    }

    /// The bilinear samples at `start` + j `across` + k `down` for j, k in 0..n, row by row
    /// (k the row), into `out` (n² of them); the caller has checked every one to be inside:
    /// 0 ≤ x < w − 1 and 0 ≤ y < h − 1. The positions advance in 32.32 fixed point: the
    /// integer part is the pixel and the fraction the weight, with no float-to-integer
    /// conversion per sample (the steps' rounding, 2⁻³³ px each, adds up to nothing a window
    /// could show).
    pub fn sample_grid(
        &self,
        start: &Vector2<f64>,
        across: &Vector2<f64>,
        down: &Vector2<f64>,
        n: usize,
        out: &mut [f32],
    ) {
        const ONE: f64 = (1u64 << 32) as f64;
        // rounded to nearest (f64::round is a library call here)
        let fixed = |v: f64| (v * ONE + 0.5f64.copysign(v)) as i64;
        let (mut row_x, mut row_y) = (fixed(start.x), fixed(start.y));
        let (dx, dy) = (fixed(across.x), fixed(across.y));
        let (down_x, down_y) = (fixed(down.x), fixed(down.y));
        let w = self.w;
        for line in out.chunks_exact_mut(n) {
            let (mut x, mut y) = (row_x, row_y);
            for o in line {
                let (x0, y0) = ((x >> 32) as usize, (y >> 32) as usize);
                let ax = (x as u32) as f32 * (1.0 / ONE as f32);
                let ay = (y as u32) as f32 * (1.0 / ONE as f32);
                let k = y0 * w + x0;
                // one bounds check for the four taps
                let v = &self.i[k..k + w + 2];
                let top = v[0] + ax * (v[1] - v[0]);
                let bottom = v[w] + ax * (v[w + 1] - v[w]);
                *o = top + ay * (bottom - top);
                x += dx;
                y += dy;
            }
            row_x += down_x;
            row_y += down_y;
        }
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
        resize(out, n * n);
        for (y, dst) in (y0..).zip(out.chunks_exact_mut(n)) {
            // four slices of exactly n samples: no bounds checks, so the loop vectorizes
            let top = &self.i[y * self.w + x0..y * self.w + x0 + n + 1];
            let bottom = &self.i[(y + 1) * self.w + x0..(y + 1) * self.w + x0 + n + 1];
            let (t0, t1, b0, b1) = (&top[..n], &top[1..], &bottom[..n], &bottom[1..]);
            for ((((d, &a), &b), &c), &e) in dst.iter_mut().zip(t0).zip(t1).zip(b0).zip(b1) {
                *d = w00 * a + w01 * b + w10 * c + w11 * e;
            }
        }
        true
    }
}

/// Makes `v` `len` long; what it held is overwritten by the caller, so the kept part is not
/// cleared (a buffer reused at the same length costs nothing).
pub(super) fn resize(v: &mut Vec<f32>, len: usize) {
    v.truncate(len);
    v.resize(len, 0.0);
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
