//! The measures of a filled component: its grey level and its surroundings' (from their
//! histograms) and its sub-pixel centroid and second moments, each pixel weighted by its
//! coverage. Interior pixels weigh 1 whatever their grey level, so their moments come in
//! closed form from the row runs: only the pixels near the edge are read for their weight.

use super::segment::{Fill, Level, Measure, RowExtent, Segmenter, Span, Window, HISTOGRAM_LANES};
use image::GrayImage;
use nalgebra::Vector2;

/// Components of at least this many pixels are histogrammed several pixels at a time.
const WIDE_HISTOGRAM_PIXELS: usize = 1024;

/// Coverage-weighted moments of pixels: Σw, Σw·x, Σw·x² along a row.
type RowSums = (f64, f64, f64);

impl Segmenter {
    /// Measures the component of the latest [`Segmenter::fill`]: its grey level (a robust
    /// percentile of its pixels), its surroundings' (the median of a ring `border`+1 to
    /// `border`+3 pixels outside it; the `weights` surround when that ring is outside the
    /// image), and the centroid and second moments over the component and a `border`-pixel
    /// ring, each pixel weighted by its coverage clamp((I − s) / (l − s), 0, 1) with (l, s) =
    /// `weights` (the levels expected from the previous frame), or the levels just measured
    /// when `weights` is None. The anti-aliased edge counts with its share, clutter beyond the
    /// ring not at all; pixels of other blobs in the ring do not count.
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
        let extents = |rows: &[RowExtent], y: i64, k: i64| -> (i64, i64) {
            let (mut lo, mut hi) = (i64::MAX, i64::MIN);
            let from = (y - k).max(0);
            let to = (y + k).min(n_rows as i64 - 1);
            for j in from..=to {
                let r = rows[j as usize];
                if !r.is_empty() {
                    lo = lo.min(r.lo as i64 - k);
                    hi = hi.max(r.hi as i64 + k);
                }
            }
            (lo, hi)
        };
        self.hist_in.iter_mut().for_each(|v| *v = 0);
        self.hist_out.iter_mut().for_each(|v| *v = 0);
        let mut clipped = fill.x0 == 0 || fill.y0 == 0 || fill.x1 + 1 == w || fill.y1 + 1 == h;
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
            let this = (0..n_rows as i64)
                .contains(&ry)
                .then(|| self.rows[ry as usize]);
            let core = self.core(fill, ry, this);
            let clip = |a: i64, b: i64| (a.max(0), b.min(w as i64 - 1));
            self.spans.push(Span {
                y: y as usize,
                inner: clip(ilo, ihi),
                outer: clip(olo, ohi),
                core,
                whole: this.is_some_and(|r| r.is_one_run()),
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
        self.histogram_component(buf, fill);
        let quantile = if level.bright { 0.7 } else { 0.3 };
        let measured_level = percentile(&self.hist_in, quantile);
        let (l, sl) = weights.unwrap_or((
            measured_level.unwrap_or(level.threshold as f64),
            measured_surround.unwrap_or(level.threshold as f64),
        ));
        // coverage weight of a grey level, for our pixels and for the others (0 for another
        // blob's pixels)
        let span_l = l - sl;
        let inv = if span_l.abs() > 1e-9 {
            1.0 / span_l
        } else {
            0.0
        };
        let ours = |v: u8| ((v as f64 - sl) * inv).clamp(0.0, 1.0);
        let other = |v: u8| if level.is_in(v) { 0.0 } else { ours(v) };
        // weighted moments, relative to the bounding box corner for precision
        let (ox, oy) = (fill.x0 as f64, fill.y0 as f64);
        let (label, stamp) = (fill.label, &self.stamp);
        // Σ over pixels a..=b of a row, by grey level (those of `core`, ours, weigh 1)
        let pixels = |row: usize, a: i64, b: i64, core: (i64, i64), sums: &mut RowSums| {
            for x in a..=b {
                let i = row + x as usize;
                let v = buf[i];
                let wgt = if stamp[i] != label {
                    other(v)
                } else if x >= core.0 && x <= core.1 {
                    // an interior pixel is wholly covered, whatever the shading across the
                    // blob: only the edge pixels count by their grey level
                    1.0
                } else {
                    ours(v)
                };
                let px = x as f64 - ox;
                sums.0 += wgt;
                sums.1 += wgt * px;
                sums.2 += wgt * px * px;
            }
        };
        let (mut m0, mut mx, mut my, mut mxx, mut myy, mut mxy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for span in &self.spans {
            let (a, b) = span.inner;
            if a > b {
                continue;
            }
            let row = span.y * w;
            let py = span.y as f64 - oy;
            let mut sums = (0.0, 0.0, 0.0);
            let (c0, c1) = span.core;
            if span.whole && c0 <= c1 {
                // the core's pixels are all ours: weight 1, sums in closed form
                let none = (1, 0);
                pixels(row, a, c0 - 1, none, &mut sums);
                let (p0, p1) = (c0 as f64 - ox, c1 as f64 - ox);
                let n = p1 - p0 + 1.0;
                let squares = |p: f64| p * (p + 1.0) * (2.0 * p + 1.0) / 6.0;
                sums.0 += n;
                sums.1 += 0.5 * n * (p0 + p1);
                sums.2 += squares(p1) - squares(p0 - 1.0);
                pixels(row, c1 + 1, b, none, &mut sums);
            } else {
                pixels(row, a, b, span.core, &mut sums);
            }
            let (r0, rx, rxx) = sums;
            m0 += r0;
            mx += rx;
            mxx += rxx;
            my += r0 * py;
            myy += r0 * py * py;
            mxy += rx * py;
        }
        let blob_level = measured_level.unwrap_or(l);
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

    /// The component of `level` pixels at (`x`, `y`) whole within `win`, measured with its
    /// own grey levels (`border` as for [`Segmenter::measure`]); None when (`x`, `y`) is not a
    /// blob pixel or the component goes on beyond the window.
    pub fn fill_measured(
        &mut self,
        image: &GrayImage,
        (x, y): (usize, usize),
        win: Window,
        level: Level,
        border: usize,
    ) -> Option<(Fill, Measure)> {
        let fill = self
            .fill(image, x, y, win, level)
            .filter(|f| !f.touches_window)?;
        let m = self.measure(image, &fill, level, border, None);
        Some((fill, m))
    }

    /// The pixels of component row `ry` (`this`, None outside the component) whose 4
    /// neighbours lie within the component's row extents (or beyond the image): its
    /// interior, for a blob without concavities. Empty (a > b) when none.
    fn core(&self, fill: &Fill, ry: i64, this: Option<RowExtent>) -> (i64, i64) {
        let Some(r) = this.filter(|r| !r.is_empty()) else {
            return (1, 0);
        };
        let w = self.size.0;
        let n_rows = self.rows.len() as i64;
        let (lo, hi) = (r.lo as i64, r.hi as i64);
        let mut a = if lo == 0 { 0 } else { lo + 1 };
        let mut b = if hi as usize + 1 == w { hi } else { hi - 1 };
        for ny in [ry - 1, ry + 1] {
            let edge = (ny == -1 && fill.y0 == 0) || (ny == n_rows && fill.y1 + 1 == self.size.1);
            if edge {
                continue;
            }
            match self.rows.get(ny as usize).filter(|_| ny >= 0) {
                Some(n) if !n.is_empty() => {
                    a = a.max(n.lo as i64);
                    b = b.min(n.hi as i64);
                }
                _ => b = a - 1,
            }
        }
        (a, b)
    }

    /// The histogram of the component's grey levels into `hist_in`: a row of one run read
    /// straight through (into several histograms in turn for a large component, whose flat
    /// interior would otherwise wait on one counter), the others pixel by pixel.
    fn histogram_component(&mut self, buf: &[u8], fill: &Fill) {
        let w = self.size.0;
        let wide = &mut *self.hist_wide.0;
        // below this many pixels, summing and clearing the histograms costs more
        let used = fill.pixels >= WIDE_HISTOGRAM_PIXELS;
        for (j, r) in self.rows.iter().enumerate() {
            if r.is_empty() {
                continue;
            }
            let row = (fill.y0 + j) * w;
            let (lo, hi) = (row + r.lo as usize, row + r.hi as usize);
            if r.is_one_run() && used {
                let run = &buf[lo..=hi];
                let mut blocks = run.chunks_exact(HISTOGRAM_LANES);
                for block in &mut blocks {
                    for (h, &v) in wide.iter_mut().zip(block) {
                        h[v as usize] += 1;
                    }
                }
                for &v in blocks.remainder() {
                    self.hist_in[v as usize] += 1;
                }
            } else if r.is_one_run() {
                for &v in &buf[lo..=hi] {
                    self.hist_in[v as usize] += 1;
                }
            } else {
                for (&v, &st) in buf[lo..=hi].iter().zip(&self.stamp[lo..=hi]) {
                    if st == fill.label {
                        self.hist_in[v as usize] += 1;
                    }
                }
            }
        }
        if used {
            for (v, total) in self.hist_in.iter_mut().enumerate() {
                *total += wide.iter().map(|h| h[v]).sum::<u32>();
            }
            wide.iter_mut().for_each(|h| h.fill(0));
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_moments_of_a_flat_rectangle_are_exact() {
        // a 40 × 10 bright rectangle (columns 7..47, rows 20..30) on a dark background: its
        // interior in closed form, its edge pixel by pixel, all of weight 1
        let image = GrayImage::from_fn(64, 64, |x, y| {
            image::Luma([if (7..47).contains(&x) && (20..30).contains(&y) {
                200
            } else {
                20
            }])
        });
        let mut seg = Segmenter::default();
        seg.prepare(64, 64);
        let level = Level::between(200.0, 20.0, crate::blob::Polarity::Bright);
        let (fill, m) = seg
            .fill_measured(&image, (30, 25), Window::image(64, 64), level, 2)
            .unwrap();
        assert_eq!(fill.pixels, 400);
        assert_eq!((m.area, m.level, m.surround), (400.0, 200.0, 20.0));
        assert!((m.centre.x - 26.5).abs() < 1e-12 && (m.centre.y - 24.5).abs() < 1e-12);
        let (cxx, cyy, cxy) = m.cov;
        let uniform = |n: f64| (n * n - 1.0) / 12.0;
        assert!((cxx - uniform(40.0)).abs() < 1e-9, "{cxx}");
        assert!(
            (cyy - uniform(10.0)).abs() < 1e-9 && cxy.abs() < 1e-9,
            "{cyy} {cxy}"
        );
    }
}
