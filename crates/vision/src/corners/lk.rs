//! Pyramidal Lucas–Kanade (Bouguet's formulation of Lucas & Kanade 1981): at each level, from
//! the coarsest, iterate ν ← ν + G⁻¹ Σ_w (I(x) − J(x + g + ν) − β) ∇I(x), then g ← 2 (g + ν) on
//! the next finer level. G = Σ_w (∇I − ∇̄I)(∇I − ∇̄I)ᵀ is the window's spatial gradient
//! matrix, fixed over the iterations, and β the mean difference of the two windows: a change
//! of brightness between the frames does not move the track (the constant is projected out, as
//! in Baker & Matthews' "project out" algorithm).

use super::pyramid::{Level, Pyramid};
use super::sums;
use nalgebra::{Matrix2, Vector2};

/// Reused buffers (no allocation per track once running).
#[derive(Debug, Clone, Default)]
pub(super) struct LkScratch {
    patch: Vec<f32>,
    /// The window's grey levels and gradients, one slice each (the sums vectorize).
    pixels: Vec<f32>,
    /// ∂I/∂x over the window.
    gx: Vec<f32>,
    /// ∂I/∂y over the window.
    gy: Vec<f32>,
    /// The other image's window at the current guess.
    moving: Vec<f32>,
    /// `pixels` − `moving`.
    diff: Vec<f32>,
}

/// Why a search failed at full resolution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum LkError {
    /// The window left the image.
    LeftImage,
    /// The window's gradient matrix is (nearly) singular, or the iterations blew up.
    Flat,
}

/// How a Lucas–Kanade search runs.
#[derive(Debug, Clone, Copy)]
pub(super) struct LkSettings {
    /// Half size of the window (pixels of each level).
    pub half: usize,
    /// Levels used (1 = full resolution only).
    pub levels: usize,
    /// Most iterations per level.
    pub iterations: usize,
    /// A level stops when the update is below this (pixels of that level).
    pub epsilon_px: f64,
    /// At full resolution, the smaller eigenvalue of G per window pixel below which the window
    /// is too flat to be tracked ((grey levels / pixel)²).
    pub min_eigen: f64,
}

/// The position in `to` of the point `p` of `from`, starting from the displacement `guess`
/// (full-resolution pixels); fails when the window leaves the full-resolution image or its
/// gradient matrix is (nearly) singular there.
pub(super) fn track(
    from: &Pyramid,
    to: &Pyramid,
    p: &Vector2<f64>,
    guess: &Vector2<f64>,
    settings: &LkSettings,
    scratch: &mut LkScratch,
) -> Result<Vector2<f64>, LkError> {
    let levels = settings.levels.min(from.built()).min(to.built()).max(1);
    let top = levels - 1;
    let mut g = guess / (1u32 << top) as f64;
    for level in (0..levels).rev() {
        let scale = (1u32 << level) as f64;
        let pl = p / scale;
        // near the border a coarse level may not hold the window: skip it (level 0 must)
        let (a, b) = (from.level(level), to.level(level));
        match lk_level(a, b, &pl, &g, level == 0, settings, scratch) {
            Ok(nu) if level > 0 => g = 2.0 * (g + nu),
            Ok(nu) => g += nu,
            Err(_) if level > 0 => g *= 2.0,
            Err(e) => return Err(e),
        }
    }
    let out = p + g;
    if out.iter().all(|x| x.is_finite()) {
        Ok(out)
    } else {
        Err(LkError::Flat)
    }
}

/// The update ν at one level, from the guess `g` (that level's pixels).
fn lk_level(
    a: &Level,
    b: &Level,
    p: &Vector2<f64>,
    g: &Vector2<f64>,
    level_zero: bool,
    settings: &LkSettings,
    s: &mut LkScratch,
) -> Result<Vector2<f64>, LkError> {
    let half = settings.half;
    let n = 2 * half + 1;
    // the window and a one-pixel border, for central-difference gradients
    if !a.patch(p, half + 1, &mut s.patch) {
        return Err(LkError::LeftImage);
    }
    let stride = n + 2;
    s.pixels.clear();
    s.gx.clear();
    s.gy.clear();
    for y in 1..=n {
        let row = &s.patch[y * stride..(y + 1) * stride];
        let up = &s.patch[(y - 1) * stride + 1..y * stride - 1];
        let down = &s.patch[(y + 1) * stride + 1..(y + 2) * stride - 1];
        let (left, right) = (&row[..n], &row[2..]);
        s.pixels.extend_from_slice(&row[1..=n]);
        s.gx.extend(left.iter().zip(right).map(|(l, r)| 0.5 * (r - l)));
        s.gy.extend(up.iter().zip(down).map(|(u, d)| 0.5 * (d - u)));
    }
    let (mx, my) = (sums::sum(&s.gx), sums::sum(&s.gy));
    let (gxx, gxy, gyy) = (
        sums::dot(&s.gx, &s.gx),
        sums::dot(&s.gx, &s.gy),
        sums::dot(&s.gy, &s.gy),
    );
    let count = (n * n) as f64;
    let (mx, my) = (mx / count, my / count);
    // G − count · m mᵀ: the gradients with their mean removed (brightness offset projected out)
    let m = Matrix2::new(
        gxx - count * mx * mx,
        gxy - count * mx * my,
        gxy - count * mx * my,
        gyy - count * my * my,
    );
    let lambda_min = 0.5
        * (m[(0, 0)] + m[(1, 1)]
            - ((m[(0, 0)] - m[(1, 1)]).powi(2) + 4.0 * m[(0, 1)].powi(2)).sqrt());
    let floor = if level_zero { settings.min_eigen } else { 1e-6 };
    if lambda_min.is_nan() || lambda_min / count < floor {
        return Err(LkError::Flat);
    }
    let m_inv = m.try_inverse().ok_or(LkError::Flat)?;
    let mut nu = Vector2::zeros();
    for _ in 0..settings.iterations {
        let q = p + g + nu;
        if !b.patch(&q, half, &mut s.moving) {
            return Err(LkError::LeftImage);
        }
        s.diff.clear();
        s.diff
            .extend(s.pixels.iter().zip(&s.moving).map(|(i, j)| i - j));
        let (bx, by) = (sums::dot(&s.gx, &s.diff), sums::dot(&s.gy, &s.diff));
        let sum = sums::sum(&s.diff);
        // Σ (d − β) ∇I with β = mean d
        let mismatch = Vector2::new(bx - sum * mx, by - sum * my);
        let step = m_inv * mismatch;
        if !step.iter().all(|x| x.is_finite()) {
            return Err(LkError::Flat);
        }
        nu += step;
        if step.norm() < settings.epsilon_px {
            break;
        }
    }
    Ok(nu)
}
