//! The detection of every blob of an image (the `--detect-blobs` initialisation) and the
//! checks and thresholds that need no model of a dot: shared by detection, by the start of a
//! track at its seed and by the search of a lost dot.

use super::ellipse::{ELLIPSE_BAD, ELLIPSE_INNER};
use super::params::{Blob, BlobTrackerParams, Polarity};
use super::segment::{Fill, Level, Measure, Segmenter, Window};
use image::GrayImage;

/// Every blob of `image` that does not touch the image border, in raster order of their
/// centres (by row, then column, rounded to whole pixels): the `--detect-blobs` initialisation.
/// Dark blobs unless `params.polarity` is `Bright`; one threshold for the whole image, halfway
/// between the median grey level of the image's outline and its darkest (brightest) pixel.
pub fn detect_blobs(image: &GrayImage, params: &BlobTrackerParams) -> Vec<Blob> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    if w == 0 || h == 0 {
        return Vec::new();
    }
    let polarity = match params.polarity {
        Polarity::Bright => Polarity::Bright,
        _ => Polarity::Dark,
    };
    let win = Window::image(w, h);
    let Some(level) = window_level(image, win, polarity, params.min_contrast) else {
        return Vec::new();
    };
    let mut seg = Segmenter::default();
    seg.prepare(w, h);
    let base = seg.begin_search();
    let buf: &[u8] = image;
    let mut blobs = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if !level.is_in(buf[y * w + x]) || seg.stamp_at(x, y) >= base {
                continue;
            }
            // (nothing lies beyond the whole image's window: every component is whole)
            let border = params.border_px as usize;
            let Some((fill, m)) = seg.fill_measured(image, (x, y), win, level, border) else {
                continue;
            };
            if !m.clipped && plausible(&seg, &fill, &m, params) {
                blobs.push(m.blob());
            }
        }
    }
    blobs.sort_by(|a, b| {
        let key = |b: &Blob| (b.centre.y.round() as i64, b.centre.x.round() as i64);
        key(a).cmp(&key(b))
    });
    blobs
}

/// The threshold of `polarity` blobs in `win`: halfway between the median of the window's
/// outline (its background, unless a blob is cut by the window) and its extreme grey level;
/// None without `min_contrast` between them.
pub(super) fn window_level(
    image: &GrayImage,
    win: Window,
    polarity: Polarity,
    min_contrast: f64,
) -> Option<Level> {
    let background = outline_median(image, win);
    let buf: &[u8] = image;
    let w = image.width() as usize;
    let (mut lo, mut hi) = (255u8, 0u8);
    for y in win.y0..win.y1 {
        for &p in &buf[y * w + win.x0..y * w + win.x1] {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    let extreme = if polarity == Polarity::Bright { hi } else { lo } as f64;
    ((extreme - background).abs() >= min_contrast)
        .then(|| Level::between(extreme, background, polarity))
}

/// The median grey level of a window's outline.
pub(super) fn outline_median(image: &GrayImage, win: Window) -> f64 {
    let buf: &[u8] = image;
    let w = image.width() as usize;
    let mut hist = [0u32; 256];
    let mut n = 0u32;
    for x in win.x0..win.x1 {
        hist[buf[win.y0 * w + x] as usize] += 1;
        hist[buf[(win.y1 - 1) * w + x] as usize] += 1;
        n += 2;
    }
    for y in win.y0 + 1..win.y1.saturating_sub(1) {
        hist[buf[y * w + win.x0] as usize] += 1;
        hist[buf[y * w + win.x1 - 1] as usize] += 1;
        n += 2;
    }
    let mut seen = 0;
    for (v, &c) in hist.iter().enumerate() {
        seen += c;
        if 2 * seen > n {
            return v as f64;
        }
    }
    255.0
}

/// The checks that need no model: area, contrast, the ellipse test.
pub(super) fn plausible(
    seg: &Segmenter,
    fill: &Fill,
    m: &Measure,
    params: &BlobTrackerParams,
) -> bool {
    m.area >= params.min_area_px
        && m.contrast() >= params.min_contrast
        && seg.ellipse_fits(fill, m, ELLIPSE_INNER, ELLIPSE_BAD)
}
