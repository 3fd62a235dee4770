//! Pyramidal Lucas–Kanade (Bouguet's formulation of Lucas & Kanade 1981): at each level, from
//! the coarsest, iterate ν ← ν + G⁻¹ Σ_w (I(x) − J(x + g + ν) − β) ∇I(x), then g ← 2 (g + ν) on
//! the next finer level. G = Σ_w (∇I − ∇̄I)(∇I − ∇̄I)ᵀ is the window's spatial gradient
//! matrix, fixed over the iterations, and β the mean difference of the two windows: a change
//! of brightness between the frames does not move the track (the constant is projected out, as
//! in Baker & Matthews' "project out" algorithm).

use super::pyramid::{Level, Pyramid};
use nalgebra::{Matrix2, Vector2};

/// Reused buffers (no allocation per track once running).
#[derive(Debug, Clone, Default)]
pub(super) struct LkScratch {
    patch: Vec<f32>,
    grad: Vec<(f32, f32, f32)>,
    moving: Vec<f32>,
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
    s.grad.clear();
    let (mut mx, mut my) = (0.0f64, 0.0f64);
    let (mut gxx, mut gxy, mut gyy) = (0.0f64, 0.0f64, 0.0f64);
    for y in 1..=n {
        let row = &s.patch[y * stride..(y + 1) * stride];
        let up = &s.patch[(y - 1) * stride..y * stride];
        let down = &s.patch[(y + 1) * stride..(y + 2) * stride];
        let (mut rx, mut ry, mut rxx, mut rxy, mut ryy) = (0.0f32, 0.0f32, 0.0f32, 0.0f32, 0.0f32);
        for x in 1..=n {
            let ix = 0.5 * (row[x + 1] - row[x - 1]);
            let iy = 0.5 * (down[x] - up[x]);
            rx += ix;
            ry += iy;
            rxx += ix * ix;
            rxy += ix * iy;
            ryy += iy * iy;
            s.grad.push((row[x], ix, iy));
        }
        mx += rx as f64;
        my += ry as f64;
        gxx += rxx as f64;
        gxy += rxy as f64;
        gyy += ryy as f64;
    }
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
        let (mut bx, mut by, mut sum) = (0.0f64, 0.0f64, 0.0f64);
        for row in 0..n {
            let (mut rx, mut ry, mut rs) = (0.0f32, 0.0f32, 0.0f32);
            let grads = &s.grad[row * n..(row + 1) * n];
            let moving = &s.moving[row * n..(row + 1) * n];
            for ((i, ix, iy), j) in grads.iter().zip(moving) {
                let d = i - j;
                rx += d * ix;
                ry += d * iy;
                rs += d;
            }
            bx += rx as f64;
            by += ry as f64;
            sum += rs as f64;
        }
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
