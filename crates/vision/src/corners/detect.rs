//! Shi–Tomasi corners (Shi & Tomasi 1994, as OpenCV's goodFeaturesToTrack): keep the pixels
//! whose structure tensor M = Σ_w [Ix² IxIy; IxIy Iy²] (a 5×5 window, central differences)
//! has a large smaller eigenvalue λ_min, at least `quality` times the strongest, locally
//! maximal, strongest first and at least `min_distance` apart. Also the flatness of a window
//! around any point, from which each track's window size is chosen.

use super::pyramid::Level;
use nalgebra::Vector2;

/// Half size of the structure tensor's window of the detector.
const R: usize = 2;

/// The detector's reused buffers.
#[derive(Debug, Clone, Default)]
pub(super) struct DetectScratch {
    products: [Vec<f32>; 3],
    rows: [Vec<f32>; 3],
    score: Vec<f32>,
    candidates: Vec<(f32, usize, usize)>,
}

/// Corners of `level` (see the module's doc), at least `margin` pixels from the border and
/// `min_distance` from every point of `taken` and from each other, strongest first, at most
/// `max_corners`.
#[allow(clippy::too_many_arguments)]
pub(super) fn shi_tomasi_level(
    level: &Level,
    max_corners: usize,
    quality: f64,
    min_distance: f64,
    margin: usize,
    taken: &[Vector2<f64>],
    s: &mut DetectScratch,
    out: &mut Vec<Vector2<f64>>,
) {
    out.clear();
    let (w, h) = (level.w, level.h);
    let margin = margin.max(R + 1);
    if w <= 2 * margin || h <= 2 * margin || max_corners == 0 {
        return;
    }
    let i = &level.i;
    // gradient products (central differences) inside a one-pixel border
    for p in s.products.iter_mut() {
        p.clear();
        p.resize(w * h, 0.0);
    }
    let [pxx, pxy, pyy] = &mut s.products;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let k = y * w + x;
            let gx = 0.5 * (i[k + 1] - i[k - 1]);
            let gy = 0.5 * (i[k + w] - i[k - w]);
            pxx[k] = gx * gx;
            pxy[k] = gx * gy;
            pyy[k] = gy * gy;
        }
    }
    // 5×5 box sums, separable: rows, then columns. The products are multiples of 1/4 below
    // 2^14, so every partial sum is exact in f32 and the order of summation does not matter.
    for (src, rows) in s.products.iter().zip(s.rows.iter_mut()) {
        rows.clear();
        rows.resize(w * h, 0.0);
        for y in 0..h {
            let line = &src[y * w..(y + 1) * w];
            let dst = &mut rows[y * w..(y + 1) * w];
            for x in R..w - R {
                dst[x] = line[x - R..=x + R].iter().sum();
            }
        }
    }
    s.score.clear();
    s.score.resize(w * h, 0.0);
    let mut best = 0.0f32;
    let [rxx, rxy, ryy] = &s.rows;
    for y in margin..h - margin {
        for x in margin..w - margin {
            let (mut a, mut b, mut c) = (0.0f32, 0.0f32, 0.0f32);
            for yy in y - R..=y + R {
                let k = yy * w + x;
                a += rxx[k];
                b += rxy[k];
                c += ryy[k];
            }
            let lambda_min = 0.5 * ((a + c) - ((a - c).powi(2) + 4.0 * b * b).sqrt());
            s.score[y * w + x] = lambda_min;
            best = best.max(lambda_min);
        }
    }
    let floor = best * quality as f32;
    s.candidates.clear();
    for y in margin..h - margin {
        for x in margin..w - margin {
            let v = s.score[y * w + x];
            if v <= floor || v <= 0.0 {
                continue;
            }
            let local_max =
                (y - 1..=y + 1).all(|yy| (x - 1..=x + 1).all(|xx| s.score[yy * w + xx] <= v));
            if local_max {
                s.candidates.push((v, x, y));
            }
        }
    }
    s.candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    let d2 = min_distance * min_distance;
    for &(_, x, y) in &s.candidates {
        let p = Vector2::new(x as f64, y as f64);
        let far = |q: &Vector2<f64>| (q - p).norm_squared() >= d2;
        if out.iter().all(far) && taken.iter().all(far) {
            out.push(p);
            if out.len() == max_corners {
                break;
            }
        }
    }
}

/// The smaller eigenvalue, per window pixel, of the spatial gradient matrix of the (2h+1)²
/// window around `c` with the mean gradient removed (what Lucas–Kanade inverts; (grey levels
/// / pixel)²); None when the window leaves the image.
pub(super) fn flatness(
    level: &Level,
    c: &Vector2<f64>,
    half: usize,
    patch: &mut Vec<f32>,
) -> Option<f64> {
    if !level.patch(c, half + 1, patch) {
        return None;
    }
    let n = 2 * half + 1;
    let stride = n + 2;
    let (mut mx, mut my, mut gxx, mut gxy, mut gyy) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
    for y in 1..=n {
        for x in 1..=n {
            let k = y * stride + x;
            let ix = 0.5 * (patch[k + 1] - patch[k - 1]) as f64;
            let iy = 0.5 * (patch[k + stride] - patch[k - stride]) as f64;
            mx += ix;
            my += iy;
            gxx += ix * ix;
            gxy += ix * iy;
            gyy += iy * iy;
        }
    }
    let count = (n * n) as f64;
    let (a, b, c) = (
        gxx - mx * mx / count,
        gxy - mx * my / count,
        gyy - my * my / count,
    );
    Some(0.5 * ((a + c) - ((a - c).powi(2) + 4.0 * b * b).sqrt()) / count)
}
