//! Affine alignment of a feature's window (the feature monitoring of Shi & Tomasi 1994) by the
//! inverse compositional algorithm with the brightness projected out (Baker & Matthews 2004,
//! "Lucas–Kanade 20 years on", §3 and part 3's "project out"): find p and A minimizing
//! Σ_x ‖T(x) + a + b T(x) − I(p + A x)‖² over the window offsets x, for any gain (1 + b) and
//! offset a. The steepest-descent images ∇T ∂W/∂Δ and their Gauss–Newton matrix depend on
//! the template only, so they are computed once per template and each iteration costs one
//! bilinear sample and six multiply-adds per window pixel. The update composes the inverse of
//! the incremental warp: W ← W ∘ W(Δ)⁻¹, i.e. A ← A (I + ΔA)⁻¹, p ← p − A Δt.
//!
//! The zero-mean normalized cross-correlation (ZNCC) of the template with the aligned window
//! is the appearance check: gain and offset leave it unchanged, a window that now shows
//! something else does not pass it.

use super::pyramid::{self, Level};
use super::sums;
use nalgebra::{Matrix2, Matrix6, Vector2, Vector6};

/// A feature's window: its grey levels and what the alignment needs of them.
#[derive(Debug, Clone, Default)]
pub(super) struct Template {
    half: usize,
    /// (2h+1)² grey levels, row by row.
    pixels: Vec<f32>,
    /// Steepest-descent images [Tx, Ty, Tx·x, Tx·y, Ty·x, Ty·y] with span{1, T} projected out,
    /// each a (2h+1)² image (one slice each, so the sums against them vectorize).
    descent: [Vec<f32>; 6],
    /// Inverse of Σ descentᵀ descent.
    hessian_inv: Matrix6<f64>,
    /// Σ (T − T̄)² (for the ZNCC).
    centred_norm2: f64,
    mean: f64,
}

/// Reused buffers.
#[derive(Debug, Clone, Default)]
pub(super) struct AlignScratch {
    patch: Vec<f32>,
    warped: Vec<f32>,
    residual: Vec<f32>,
    /// A template's steepest-descent images in f64, while it is built.
    descent: Vec<[f64; 6]>,
}

/// The result of an alignment.
#[derive(Debug, Clone, Copy)]
pub(super) struct Aligned {
    pub position: Vector2<f64>,
    pub affine: Matrix2<f64>,
    /// ZNCC of the template with the aligned window (1 = identical up to gain and offset).
    pub ncc: f64,
}

/// Why an alignment failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum AlignError {
    /// The warped window left the image.
    LeftImage,
    /// The iterations did not settle, or the affine map degenerated.
    Unsettled,
}

/// How an alignment runs.
#[derive(Debug, Clone, Copy)]
pub(super) struct AlignSettings {
    /// Most Gauss–Newton iterations.
    pub iterations: usize,
    /// Iterations stop when no window pixel moves more than this (pixels).
    pub epsilon_px: f64,
}

/// The affine block of the Gauss–Newton matrix is damped by this fraction of its mean
/// diagonal.
const AFFINE_DAMPING: f64 = 0.02;

/// An alignment whose last update still moved the window's centre by more than this (pixels)
/// has not settled, and fails.
const SETTLED_PX: f64 = 0.05;

/// The ZNCC of the template with a warped window, and the normalization of the residual
/// e = α (I − Ī) − (T − T̄): α = ‖T − T̄‖ / ‖I − Ī‖ and Ī (None for a flat window), so that
/// gain and offset are normalized out and Σ e² = 2 ‖T − T̄‖² (1 − ZNCC).
struct Correlation {
    /// The ZNCC (0 for a flat window).
    ncc: f64,
    /// α and Ī (None for a flat window: no gradient).
    gain: Option<(f32, f32)>,
}

/// An iterate of the alignment: its warp (p, A), ZNCC and Gauss–Newton step.
type Iterate = (Vector2<f64>, Matrix2<f64>, f64, Vector6<f64>);

/// The warp (`p`, `a`) composed with the inverse of the incremental warp `step` = (Δt, ΔA):
/// A ← A (I + ΔA)⁻¹, p ← p − A Δt; None when I + ΔA is singular.
fn compose(
    p: &Vector2<f64>,
    a: &Matrix2<f64>,
    step: &Vector6<f64>,
) -> Option<(Vector2<f64>, Matrix2<f64>)> {
    let da = Matrix2::new(step[2], step[3], step[4], step[5]);
    let a = a * (Matrix2::identity() + da).try_inverse()?;
    Some((p - a * Vector2::new(step[0], step[1]), a))
}

impl Template {
    /// The window of half size `half` around `c` in `level`; None when it leaves the image or
    /// its Gauss–Newton matrix is singular (a flat window).
    pub fn new(
        level: &Level,
        c: &Vector2<f64>,
        half: usize,
        scratch: &mut AlignScratch,
    ) -> Option<Template> {
        let mut t = Template::default();
        t.rebuild(level, c, half, scratch).then_some(t)
    }

    /// [`Template::new`] into this template's buffers (no allocation once they are large
    /// enough); false when that would be None, and the template is then unusable until rebuilt.
    pub fn rebuild(
        &mut self,
        level: &Level,
        c: &Vector2<f64>,
        half: usize,
        scratch: &mut AlignScratch,
    ) -> bool {
        if !level.patch(c, half + 1, &mut scratch.patch) {
            return false;
        }
        let n = 2 * half + 1;
        let stride = n + 2;
        let p = &scratch.patch;
        let count = (n * n) as f64;
        let pixels = &mut self.pixels;
        let descent = &mut scratch.descent;
        pixels.clear();
        descent.clear();
        let h = half as f64;
        for y in 1..=n {
            for x in 1..=n {
                let k = y * stride + x;
                let tx = 0.5 * (p[k + 1] - p[k - 1]) as f64;
                let ty = 0.5 * (p[k + stride] - p[k - stride]) as f64;
                let (dx, dy) = (x as f64 - 1.0 - h, y as f64 - 1.0 - h);
                pixels.push(p[k]);
                descent.push([tx, ty, tx * dx, tx * dy, ty * dx, ty * dy]);
            }
        }
        let mean = pixels.iter().map(|&t| t as f64).sum::<f64>() / count;
        let centred_norm2: f64 = pixels.iter().map(|&t| (t as f64 - mean).powi(2)).sum();
        if centred_norm2 <= 1e-9 {
            return false;
        }
        // the brightness offset: remove each steepest-descent image's mean (the gain is
        // normalized out of the residual, see `correlate`)
        for k in 0..6 {
            let mean_k = descent.iter().map(|d| d[k]).sum::<f64>() / count;
            for d in descent.iter_mut() {
                d[k] -= mean_k;
            }
        }
        let mut hessian = Matrix6::<f64>::zeros();
        for d in descent.iter() {
            let v = Vector6::from_row_slice(d);
            hessian += v * v.transpose();
        }
        // Damp the affine block (Levenberg–Marquardt style) by a fraction of its mean diagonal:
        // a round dot's rotation, say, is undetermined, and undamped steps along it would never
        // settle. Damping changes the steps, not the fixed point (the gradient vanishes there).
        let damping = AFFINE_DAMPING * (2..6).map(|k| hessian[(k, k)]).sum::<f64>() / 4.0;
        for k in 2..6 {
            hessian[(k, k)] += damping;
        }
        let Some(cholesky) = hessian.cholesky() else {
            return false;
        };
        for (k, out) in self.descent.iter_mut().enumerate() {
            out.clear();
            out.extend(descent.iter().map(|d| d[k] as f32));
        }
        self.half = half;
        self.hessian_inv = cholesky.inverse();
        self.centred_norm2 = centred_norm2;
        self.mean = mean;
        true
    }

    /// Aligns the template with `image` from the warp (`p`, `a`); fails when the window leaves
    /// the image, the warp degenerates (det A outside [1/4, 4]) or the iterations do not settle.
    pub fn align(
        &self,
        image: &Level,
        p: &Vector2<f64>,
        a: &Matrix2<f64>,
        settings: &AlignSettings,
        scratch: &mut AlignScratch,
    ) -> Result<Aligned, AlignError> {
        let (mut p, mut a) = (*p, *a);
        let h = self.half as f64;
        // the best iterate so far: its warp, ZNCC and Gauss–Newton step
        let mut best: Option<Iterate> = None;
        let mut scale = 1.0;
        let mut last_dt = f64::INFINITY;
        for _ in 0..settings.iterations.max(1) {
            let evaluated = self.correlate(image, &p, &a, scratch);
            let better = match (&evaluated, &best) {
                (Some(_), None) => true,
                (Some(c), Some(b)) => c.ncc >= b.2,
                (None, None) => return Err(AlignError::LeftImage),
                (None, Some(_)) => false,
            };
            if !better {
                // the step overshot (the image's gradients are stronger than the template's,
                // say, a sharp frame after a blurred one): back to the best, half as far
                let (bp, ba, _, bstep) = best.expect("a best iterate");
                scale *= 0.5;
                // a trial step below epsilon (centre and every window pixel) could not change
                // the result by more than the iterations resolve: the best stands
                let tiny = scale * bstep.fixed_rows::<2>(0).norm() < settings.epsilon_px
                    && h * scale * bstep.fixed_rows::<4>(2).norm() < settings.epsilon_px;
                if scale < 1.0 / 64.0 || tiny {
                    (p, a, last_dt) = (bp, ba, 0.0);
                    break;
                }
                (p, a) = compose(&bp, &ba, &(bstep * scale)).ok_or(AlignError::Unsettled)?;
                last_dt = scale * bstep.fixed_rows::<2>(0).norm();
                continue;
            }
            // the gradient only for an iterate that is kept (most rejected ones are not)
            let c = evaluated.expect("evaluated");
            let (g, ncc) = (self.gradient(&c, scratch), c.ncc);
            let step = self.hessian_inv * g;
            if !step.iter().all(|x| x.is_finite()) {
                return Err(AlignError::Unsettled);
            }
            best = Some((p, a, ncc, step));
            scale = (2.0 * scale).min(1.0);
            (p, a) = compose(&p, &a, &(step * scale)).ok_or(AlignError::Unsettled)?;
            let dt = scale * step.fixed_rows::<2>(0).norm();
            let da = scale * step.fixed_rows::<4>(2).norm();
            last_dt = dt;
            // settled: the centre moves less than a tenth of epsilon (the convergence is linear
            // where the damping acts, so the remaining error is a few steps' worth) and no window
            // pixel more than epsilon
            if dt < 0.1 * settings.epsilon_px && h * da < settings.epsilon_px {
                break;
            }
        }
        let ncc = best.map_or(0.0, |b| b.2);
        let det = a.determinant();
        let ok = det.is_finite() && (0.25..4.0).contains(&det) && last_dt < SETTLED_PX;
        if !ok {
            return Err(AlignError::Unsettled);
        }
        Ok(Aligned {
            position: p,
            affine: a,
            ncc,
        })
    }

    /// At the warp (`p`, `a`): the window's samples (left in `scratch`), the ZNCC and the
    /// normalization of the residual (see [`Correlation`]); None when the warped window leaves
    /// the image.
    fn correlate(
        &self,
        image: &Level,
        p: &Vector2<f64>,
        a: &Matrix2<f64>,
        scratch: &mut AlignScratch,
    ) -> Option<Correlation> {
        if !self.warp(image, p, a, &mut scratch.warped) {
            return None;
        }
        let n = 2 * self.half + 1;
        let count = (n * n) as f64;
        let (sum_i, sum_ii, sum_it) = sums::moments(&scratch.warped, &self.pixels);
        let var_i = sum_ii - sum_i * sum_i / count;
        if var_i <= 1e-9 {
            return Some(Correlation {
                ncc: 0.0,
                gain: None,
            });
        }
        // Σ I (T − T̄): the covariance of the window with the template
        let cov = sum_it - sum_i * self.mean;
        Some(Correlation {
            ncc: cov / (var_i * self.centred_norm2).sqrt(),
            gain: Some((
                (self.centred_norm2 / var_i).sqrt() as f32,
                (sum_i / count) as f32,
            )),
        })
    }

    /// The Gauss–Newton gradient Σ descent · e of the normalized residual
    /// e = α (I(p + A x) − Ī) − (T(x) − T̄) at the warp [`Self::correlate`] just sampled.
    fn gradient(&self, c: &Correlation, scratch: &mut AlignScratch) -> Vector6<f64> {
        let Some((alpha, mean_i)) = c.gain else {
            return Vector6::zeros();
        };
        let mean_t = self.mean as f32;
        let e = &mut scratch.residual;
        e.clear();
        e.extend(
            scratch
                .warped
                .iter()
                .zip(&self.pixels)
                .map(|(&i, &t)| alpha * (i - mean_i) - (t - mean_t)),
        );
        Vector6::from_fn(|k, _| sums::dot(&self.descent[k], e))
    }

    /// The bilinear samples of `image` at p + A x for the window offsets x, row by row; false
    /// when the warped window leaves the image.
    fn warp(&self, image: &Level, p: &Vector2<f64>, a: &Matrix2<f64>, out: &mut Vec<f32>) -> bool {
        let h = self.half as f64;
        // the warped window is the parallelogram of its four corners
        let corners = [(-h, -h), (h, -h), (-h, h), (h, h)];
        // (a margin for the rounding of the incremental positions below)
        let (xmax, ymax) = ((image.w - 1) as f64 - 1e-6, (image.h - 1) as f64 - 1e-6);
        for (dx, dy) in corners {
            let q = p + a * Vector2::new(dx, dy);
            if !(q.x >= 0.0 && q.y >= 0.0 && q.x < xmax && q.y < ymax) {
                return false;
            }
        }
        let n = 2 * self.half + 1;
        pyramid::resize(out, n * n);
        let (across, down) = (a.column(0).into_owned(), a.column(1).into_owned());
        image.sample_grid(&(p + a * Vector2::new(-h, -h)), &across, &down, n, out);
        true
    }
}
