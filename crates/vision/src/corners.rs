//! Corner features and their tracking (§6.3 of the paper follows box corners and KLT features):
//! Shi–Tomasi corners (Shi & Tomasi 1994: keep the pixels whose structure tensor
//! M = Σ_w [Ix² IxIy; IxIy Iy²] has a large smaller eigenvalue λ_min, locally maximal, at least
//! `min_distance` apart) and pyramidal Lucas–Kanade tracking (Bouguet's formulation: at each
//! level, from the coarsest, iterate ν ← ν + M⁻¹ Σ_w (I(x) − J(x + g + ν)) ∇I(x), then
//! g ← 2 (g + ν) on the next finer level), with a forward–backward check (Kalal et al. 2010:
//! track the result back to the previous image and drop the track when it does not come back
//! within `max_fb_error_px`). A dropped track stays dropped (None).
//!
//! Frame-to-frame tracking drifts (the small errors of each step add up), so each tracked
//! position is then refined against the corner's window in the *first* image with an affine
//! warp (the feature monitoring of Shi & Tomasi 1994): Gauss–Newton on
//! Σ_x (T(x₀ + x) − J(p + A x))² over p and A, started from the frame-to-frame result and the
//! previous A. Its residual also drops tracks whose window no longer looks like the first one.
//!
//! Visual servoing teaches by showing: the desired image is known, and each point's goal is
//! where its corner sits in it. Given that image ([`CornerTracker::set_goal`]), each track is also
//! refined against its corner's window in the *desired* image; once that refinement lands within
//! `goal_lock_px` of the frame-to-frame track with a residual below `max_residual`, its result is
//! the measurement. Near the goal the current image approaches the desired one, so the
//! measurements converge to the desired points themselves: the drift the tracker accumulated on
//! the way (a few hundredths of a pixel, enough to leave the trifocal law millimetres off) no
//! longer biases the equilibrium.

use image::GrayImage;
use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

/// Detector and tracker settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CornerParams {
    /// Most corners detected.
    pub max_corners: usize,
    /// A corner's λ_min must be at least this fraction of the strongest one.
    pub quality: f64,
    /// Least distance between two corners (pixels).
    pub min_distance: f64,
    /// Half size of the Lucas–Kanade window (pixels; the window is 2h+1 square).
    pub window_half: usize,
    /// Pyramid levels (1 = no pyramid).
    pub levels: usize,
    /// Most Lucas–Kanade iterations per level.
    pub iterations: usize,
    /// Iterations stop when the update is below this (pixels).
    pub epsilon_px: f64,
    /// Forward–backward error above which a track is dropped (pixels).
    pub max_fb_error_px: f64,
    /// RMS grey-level residual of the affine refinement above which a track is dropped.
    pub max_residual: f64,
    /// When the affine map has moved this far from the identity (Frobenius norm of A − I), the
    /// reference window is taken anew from the current image (long runs with large changes of
    /// viewpoint; each renewal may add a little drift).
    pub renew_affine: f64,
    /// Largest distance (pixels) between the frame-to-frame track and its refinement against
    /// the desired image's window for the latter to be taken (see [`CornerTracker::set_goal`]).
    pub goal_lock_px: f64,
}

impl Default for CornerParams {
    fn default() -> Self {
        CornerParams {
            max_corners: 100,
            quality: 0.05,
            min_distance: 10.0,
            window_half: 7,
            levels: 3,
            iterations: 30,
            epsilon_px: 1e-3,
            max_fb_error_px: 0.3,
            max_residual: 12.0,
            renew_affine: 0.15,
            goal_lock_px: 0.5,
        }
    }
}

/// A grey image as f32, with its gradients (central differences).
#[derive(Debug, Clone)]
struct Level {
    w: usize,
    h: usize,
    i: Vec<f32>,
    gx: Vec<f32>,
    gy: Vec<f32>,
}

impl Level {
    fn from_pixels(w: usize, h: usize, i: Vec<f32>) -> Level {
        let mut gx = vec![0.0; w * h];
        let mut gy = vec![0.0; w * h];
        for y in 1..h.saturating_sub(1) {
            for x in 1..w.saturating_sub(1) {
                let k = y * w + x;
                gx[k] = 0.5 * (i[k + 1] - i[k - 1]);
                gy[k] = 0.5 * (i[k + w] - i[k - w]);
            }
        }
        Level { w, h, i, gx, gy }
    }

    /// Half the size, after a [1 4 6 4 1]/16 smoothing in each direction (separable: a
    /// horizontal pass on the even columns, then a vertical pass on the even rows; the image
    /// is extended by its border pixels).
    fn down(&self) -> Level {
        let (w, h) = (self.w, self.h);
        let (w2, h2) = (w.div_ceil(2), h.div_ceil(2));
        let k = [1.0f32, 4.0, 6.0, 4.0, 1.0];
        let clamp = |x: isize, n: usize| x.clamp(0, n as isize - 1) as usize;
        // horizontal: every row, the even columns
        let mut rows = vec![0.0f32; w2 * h];
        for y in 0..h {
            let src = &self.i[y * w..(y + 1) * w];
            let dst = &mut rows[y * w2..(y + 1) * w2];
            for (x, d) in dst.iter_mut().enumerate() {
                let c = 2 * x as isize;
                let mut acc = 0.0;
                if c >= 2 && (c as usize) + 2 < w {
                    let c = c as usize;
                    for (j, kj) in k.iter().enumerate() {
                        acc += kj * src[c + j - 2];
                    }
                } else {
                    for (j, kj) in k.iter().enumerate() {
                        acc += kj * src[clamp(c + j as isize - 2, w)];
                    }
                }
                *d = acc;
            }
        }
        // vertical: the even rows
        let mut out = vec![0.0f32; w2 * h2];
        for y in 0..h2 {
            let c = 2 * y as isize;
            let taps: [usize; 5] = std::array::from_fn(|j| clamp(c + j as isize - 2, h));
            let dst = &mut out[y * w2..(y + 1) * w2];
            for (j, kj) in k.iter().enumerate() {
                let src = &rows[taps[j] * w2..(taps[j] + 1) * w2];
                for (d, s) in dst.iter_mut().zip(src) {
                    *d += kj * s;
                }
            }
            dst.iter_mut().for_each(|d| *d /= 256.0);
        }
        Level::from_pixels(w2, h2, out)
    }

    /// The top-left index of the bilinear cell holding (x, y) and the fractions within it;
    /// None outside the interior.
    #[inline]
    fn cell(&self, x: f64, y: f64) -> Option<(usize, f32, f32)> {
        if !(x >= 1.0 && y >= 1.0 && x < (self.w - 2) as f64 && y < (self.h - 2) as f64) {
            return None;
        }
        // x, y ≥ 1: truncation is the floor
        let (x0, y0) = (x as usize, y as usize);
        let (ax, ay) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
        Some((y0 * self.w + x0, ax, ay))
    }

    /// The bilinear interpolation of `v` in the cell `(k, ax, ay)` of [`Self::cell`].
    #[inline]
    fn lerp(&self, v: &[f32], (k, ax, ay): (usize, f32, f32)) -> f32 {
        let top = v[k] + ax * (v[k + 1] - v[k]);
        let bottom = v[k + self.w] + ax * (v[k + self.w + 1] - v[k + self.w]);
        top + ay * (bottom - top)
    }

    /// The bilinear sample of I alone at (x, y); None outside the interior.
    #[inline]
    fn sample_intensity(&self, x: f64, y: f64) -> Option<f32> {
        self.cell(x, y).map(|c| self.lerp(&self.i, c))
    }

    /// Bilinear samples of (I, Ix, Iy) at (x, y); None outside the interior.
    #[inline]
    fn sample(&self, x: f64, y: f64) -> Option<(f32, f32, f32)> {
        let c = self.cell(x, y)?;
        Some((
            self.lerp(&self.i, c),
            self.lerp(&self.gx, c),
            self.lerp(&self.gy, c),
        ))
    }
}

/// An image pyramid (level 0 = full resolution).
#[derive(Debug, Clone)]
struct Pyramid(Vec<Level>);

impl Pyramid {
    fn new(image: &GrayImage, levels: usize) -> Pyramid {
        let (w, h) = (image.width() as usize, image.height() as usize);
        let base = Level::from_pixels(w, h, image.iter().map(|&p| p as f32).collect());
        let mut out = vec![base];
        while out.len() < levels.max(1) {
            let last = out.last().expect("non-empty");
            if last.w < 16 || last.h < 16 {
                break;
            }
            out.push(last.down());
        }
        Pyramid(out)
    }
}

/// Shi–Tomasi corners of `image`, strongest first.
pub fn shi_tomasi(image: &GrayImage, params: &CornerParams) -> Vec<Vector2<f64>> {
    let level = Pyramid::new(image, 1).0.remove(0);
    let (w, h) = (level.w, level.h);
    let r = 2usize; // 5×5 structure-tensor window
    let margin = r + 2 + params.window_half;
    if w <= 2 * margin || h <= 2 * margin {
        return Vec::new();
    }
    let mut score = vec![0.0f32; w * h];
    let mut best = 0.0f32;
    for y in margin..h - margin {
        for x in margin..w - margin {
            let (mut a, mut b, mut c) = (0.0f32, 0.0f32, 0.0f32);
            for yy in y - r..=y + r {
                for xx in x - r..=x + r {
                    let k = yy * w + xx;
                    let (gx, gy) = (level.gx[k], level.gy[k]);
                    a += gx * gx;
                    b += gx * gy;
                    c += gy * gy;
                }
            }
            let lambda_min = 0.5 * ((a + c) - ((a - c).powi(2) + 4.0 * b * b).sqrt());
            score[y * w + x] = lambda_min;
            best = best.max(lambda_min);
        }
    }
    let floor = best * params.quality as f32;
    let mut candidates: Vec<(f32, usize, usize)> = Vec::new();
    for y in margin..h - margin {
        for x in margin..w - margin {
            let s = score[y * w + x];
            if s <= floor || s <= 0.0 {
                continue;
            }
            let local_max =
                (y - 1..=y + 1).all(|yy| (x - 1..=x + 1).all(|xx| score[yy * w + xx] <= s));
            if local_max {
                candidates.push((s, x, y));
            }
        }
    }
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut corners: Vec<Vector2<f64>> = Vec::new();
    let d2 = params.min_distance * params.min_distance;
    for (_, x, y) in candidates {
        let p = Vector2::new(x as f64, y as f64);
        if corners.iter().all(|q| (q - p).norm_squared() >= d2) {
            corners.push(p);
            if corners.len() == params.max_corners {
                break;
            }
        }
    }
    corners
}

/// Follows a set of points (ids 0..n) through an image sequence with pyramidal Lucas–Kanade.
#[derive(Debug, Clone)]
pub struct CornerTracker {
    params: CornerParams,
    previous: Pyramid,
    points: Vec<Option<Vector2<f64>>>,
    /// Each track's reference window (grey levels at integer offsets from its centre, row by
    /// row) and the affine map from it to the current image.
    templates: Vec<Vec<f32>>,
    affine: Vec<Matrix2<f64>>,
    /// Each track's window in the desired image (empty when it has none) and the affine map from
    /// it to the current image.
    goal_templates: Vec<Vec<f32>>,
    goal_affine: Vec<Matrix2<f64>>,
    /// Whether each track's last measurement came from the desired image's window.
    locked: Vec<bool>,
}

/// The (2h+1)² grey levels of `level` around `c`, None if the window leaves the image.
fn window(level: &Level, c: &Vector2<f64>, half: usize) -> Option<Vec<f32>> {
    let half = half as isize;
    let mut out = Vec::with_capacity(((2 * half + 1) * (2 * half + 1)) as usize);
    for dy in -half..=half {
        for dx in -half..=half {
            out.push(level.sample_intensity(c.x + dx as f64, c.y + dy as f64)?);
        }
    }
    Some(out)
}

impl CornerTracker {
    /// Tracks the Shi–Tomasi corners of the first image.
    pub fn detect(image: &GrayImage, params: CornerParams) -> Self {
        let corners = shi_tomasi(image, &params);
        CornerTracker::with_points(image, &corners, params)
    }

    /// Tracks the given points of the first image.
    pub fn with_points(image: &GrayImage, points: &[Vector2<f64>], params: CornerParams) -> Self {
        let previous = Pyramid::new(image, params.levels);
        let templates: Vec<Option<Vec<f32>>> = points
            .iter()
            .map(|p| window(&previous.0[0], p, params.window_half))
            .collect();
        CornerTracker {
            points: points
                .iter()
                .zip(&templates)
                .map(|(p, t)| t.as_ref().map(|_| *p))
                .collect(),
            templates: templates
                .into_iter()
                .map(Option::unwrap_or_default)
                .collect(),
            affine: vec![Matrix2::identity(); points.len()],
            goal_templates: vec![Vec::new(); points.len()],
            goal_affine: vec![Matrix2::identity(); points.len()],
            locked: vec![false; points.len()],
            previous,
            params,
        }
    }

    /// The desired image and each id's position in it (None: no goal for that id): from now on
    /// a track is measured against its window there whenever that refinement agrees with the
    /// frame-to-frame track (within `goal_lock_px`). Errors when the lists differ in length.
    pub fn set_goal(
        &mut self,
        image: &GrayImage,
        points: &[Option<Vector2<f64>>],
    ) -> Result<(), String> {
        if points.len() != self.points.len() {
            return Err(format!(
                "{} goal points for {} tracks",
                points.len(),
                self.points.len()
            ));
        }
        let level = &Pyramid::new(image, 1).0[0];
        for (id, p) in points.iter().enumerate() {
            self.goal_templates[id] = p
                .and_then(|p| window(level, &p, self.params.window_half))
                .unwrap_or_default();
            self.goal_affine[id] = Matrix2::identity();
            self.locked[id] = false;
        }
        Ok(())
    }

    /// Whether each id's last measurement came from its window in the desired image.
    pub fn locked_to_goal(&self) -> &[bool] {
        &self.locked
    }

    /// How many points are tracked (lost ones included).
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether it tracks no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The current position of each id (None once dropped).
    pub fn positions(&self) -> &[Option<Vector2<f64>>] {
        &self.points
    }

    /// Tracks every live point into `image`; `out[id]` is its new position or None (dropped:
    /// lost, left the image or failed the forward–backward check).
    pub fn track(&mut self, image: &GrayImage, out: &mut [Option<Vector2<f64>>]) {
        let next = Pyramid::new(image, self.params.levels);
        for (id, (p, o)) in self.points.iter_mut().zip(out.iter_mut()).enumerate() {
            self.locked[id] = false;
            let tracked = p.and_then(|p0| {
                let fwd = lucas_kanade(&self.previous, &next, &p0, &self.params)?;
                let back = lucas_kanade(&next, &self.previous, &fwd, &self.params)?;
                if (back - p0).norm() > self.params.max_fb_error_px {
                    return None;
                }
                let (refined, a) = refine_affine(
                    &self.templates[id],
                    &next.0[0],
                    &fwd,
                    &self.affine[id],
                    &self.params,
                )?;
                self.affine[id] = a;
                if (a - Matrix2::identity()).norm() > self.params.renew_affine {
                    self.templates[id] = window(&next.0[0], &refined, self.params.window_half)?;
                    self.affine[id] = Matrix2::identity();
                }
                if !self.goal_templates[id].is_empty() {
                    let start = self.goal_affine[id];
                    match refine_affine(
                        &self.goal_templates[id],
                        &next.0[0],
                        &refined,
                        &start,
                        &self.params,
                    ) {
                        Some((goal, a)) if (goal - refined).norm() <= self.params.goal_lock_px => {
                            self.goal_affine[id] = a;
                            self.locked[id] = true;
                            return Some(goal);
                        }
                        // not (or no longer) near the goal's appearance: start afresh next time
                        _ => self.goal_affine[id] = Matrix2::identity(),
                    }
                }
                Some(refined)
            });
            *p = tracked;
            *o = tracked;
        }
        self.previous = next;
    }
}

/// The position in `to` of the point `p` of `from` (pyramidal Lucas–Kanade), None when the
/// window leaves the image or the system is singular.
fn lucas_kanade(
    from: &Pyramid,
    to: &Pyramid,
    p: &Vector2<f64>,
    params: &CornerParams,
) -> Option<Vector2<f64>> {
    let levels = from.0.len().min(to.0.len());
    let mut g = Vector2::zeros();
    for level in (0..levels).rev() {
        // near the border a coarse level may not hold the window: skip it (level 0 must)
        match lk_level(&from.0[level], &to.0[level], p, g, level, params) {
            Some(nu) => g = if level > 0 { 2.0 * (g + nu) } else { g + nu },
            None if level > 0 => g *= 2.0,
            None => return None,
        }
    }
    let out = p + g;
    out.iter().all(|x| x.is_finite()).then_some(out)
}

/// The Lucas–Kanade update ν at one pyramid level, from the guess `g` (that level's pixels).
fn lk_level(
    a: &Level,
    b: &Level,
    p: &Vector2<f64>,
    g: Vector2<f64>,
    level: usize,
    params: &CornerParams,
) -> Option<Vector2<f64>> {
    let half = params.window_half as isize;
    let scale = (1u32 << level) as f64;
    let pl = p / scale;
    // The spatial gradient matrix of the window in `from` (fixed over the iterations).
    let mut m = Matrix2::<f64>::zeros();
    let n = (2 * half + 1) as usize;
    let mut patch: Vec<(f32, f32, f32)> = Vec::with_capacity(n * n);
    for dy in -half..=half {
        for dx in -half..=half {
            let s = a.sample(pl.x + dx as f64, pl.y + dy as f64)?;
            m[(0, 0)] += (s.1 * s.1) as f64;
            m[(0, 1)] += (s.1 * s.2) as f64;
            m[(1, 1)] += (s.2 * s.2) as f64;
            patch.push(s);
        }
    }
    m[(1, 0)] = m[(0, 1)];
    let m_inv = m.try_inverse()?;
    let mut nu = Vector2::zeros();
    for _ in 0..params.iterations {
        let mut mismatch = Vector2::<f64>::zeros();
        let mut k = 0;
        for dy in -half..=half {
            for dx in -half..=half {
                let (i, ix, iy) = patch[k];
                k += 1;
                let q = pl + g + nu + Vector2::new(dx as f64, dy as f64);
                let j = b.sample_intensity(q.x, q.y)?;
                let d = (i - j) as f64;
                mismatch.x += d * ix as f64;
                mismatch.y += d * iy as f64;
            }
        }
        let step = m_inv * mismatch;
        nu += step;
        if step.norm() < params.epsilon_px / scale {
            break;
        }
    }
    Some(nu)
}

/// Gauss–Newton refinement of (p, A) minimizing Σ_x (T(x) − J(p + A x))² over the window
/// (T = `template`, J = `image`); None when the window leaves the image, the system is
/// singular, the warp degenerates or the RMS residual exceeds `max_residual`.
fn refine_affine(
    template: &[f32],
    image: &Level,
    start: &Vector2<f64>,
    a_start: &Matrix2<f64>,
    params: &CornerParams,
) -> Option<(Vector2<f64>, Matrix2<f64>)> {
    let half = params.window_half as isize;
    let (mut p, mut a) = (*start, *a_start);
    let mut rms = f64::INFINITY;
    for _ in 0..params.iterations.max(1) {
        let mut h = nalgebra::Matrix6::<f64>::zeros();
        let mut g = nalgebra::Vector6::<f64>::zeros();
        let mut sse = 0.0;
        let mut n = 0.0;
        let mut k = 0;
        for dy in -half..=half {
            for dx in -half..=half {
                let x = Vector2::new(dx as f64, dy as f64);
                let t = template[k];
                k += 1;
                let q = p + a * x;
                let (j, jx, jy) = image.sample(q.x, q.y)?;
                let r = (t - j) as f64;
                let (jx, jy) = (jx as f64, jy as f64);
                // ∂J(p + A x)/∂(p_x, p_y, a11, a12, a21, a22)
                let d = nalgebra::Vector6::new(jx, jy, jx * x.x, jx * x.y, jy * x.x, jy * x.y);
                h += d * d.transpose();
                g += d * r;
                sse += r * r;
                n += 1.0;
            }
        }
        rms = (sse / n).sqrt();
        let step = h.cholesky()?.solve(&g);
        p += Vector2::new(step[0], step[1]);
        a += Matrix2::new(step[2], step[3], step[4], step[5]);
        if Vector2::new(step[0], step[1]).norm() < params.epsilon_px {
            break;
        }
    }
    let det = a.determinant();
    let ok = rms <= params.max_residual && det.is_finite() && (0.25..4.0).contains(&det);
    ok.then_some((p, a))
}

#[cfg(test)]
mod tests;
