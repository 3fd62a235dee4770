//! A nonlinear refinement of the two-view pose (R, t) that the linear estimate of eq. (65) and
//! its decomposition give: Levenberg–Marquardt on the Sampson distance of every pair to the
//! epipolar constraint m₃ᵀ \[t\]× R m₁ = 0 (eq. 65 with E = \[t\]× R), over R ∈ SO(3) and t on
//! the unit sphere.
//!
//! Eq. (65) is solved linearly, which minimises an algebraic residual: with noise and a narrow
//! field of view it can be far from the geometric optimum. The Sampson distance is the
//! first-order approximation of the geometric (reprojection) error of a pair (Hartley and
//! Zisserman 2003, eq. 11.9), what [`crate::sampson_rms`] reports; `rms_before` and `rms_after`
//! are that of E = \[t\]× R. This is not the paper's Algorithm 1 (which uses the linear
//! estimate) but an option of its set-up.
//!
//! The parameters are 5: R ← exp(\[ω\]×) R (left-multiplicative, ω ∈ ℝ³) and t ← (t + B δ)/‖·‖
//! with B an orthonormal basis of the tangent plane of the sphere at t (δ ∈ ℝ²); the Jacobian
//! of the signed Sampson residual is analytic.

use crate::estimate::check_pairs;
use crate::pose::skew;
use crate::{decompose_essential, EssentialDecomposition, GeometryError, Mat3, Vec3};
use nalgebra::{Matrix5, Rotation3, Vector5};

/// The most Levenberg–Marquardt iterations (each one accepted or rejected step counts).
pub const REFINE_MAX_ITERATIONS: usize = 100;

/// The refinement stops when an accepted step lowers the sum of squared Sampson distances by
/// less than this fraction, or the step's norm is below it.
pub const REFINE_TOLERANCE: f64 = 1e-12;

/// Besides the linear estimate's, this many starts: its rotation with translations spread over
/// the sphere. The Sampson cost has local minima along the bas-relief valley of a narrow field
/// of view (on ViSP's mbt/cube, 8 cm at 0.5 m, the descent from the linear estimate stops at
/// 0.28 px with the rotation 29° off; the lowest minimum, 0.23 px, is 3° off), and the lowest
/// minimum of all the descents is kept.
pub const REFINE_STARTS: usize = 24;

/// What [`refine_two_view`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoViewRefinement {
    /// The refined rotation and unit translation (the start if no step lowered the error), and
    /// how many points they put in front of both cameras.
    pub pose: EssentialDecomposition,
    /// The RMS Sampson distance of the start (normalized image units).
    pub rms_before: f64,
    /// The RMS Sampson distance of the refined pose (≤ `rms_before`).
    pub rms_after: f64,
    /// Iterations run (accepted and rejected steps) by the descent kept.
    pub iterations: usize,
    /// Whether the tolerance stopped that descent (rather than the iteration cap).
    pub converged: bool,
    /// Which start that descent came from: 0 the linear estimate, k ≥ 1 its rotation with the
    /// k-th of the [`REFINE_STARTS`] translations.
    pub start: usize,
}

/// The signed Sampson residual m₃ᵀ E m₁ / √(‖(E m₁)₁,₂‖² + ‖(Eᵀ m₃)₁,₂‖²) of one pair and its
/// derivatives along the five directions `de` of E.
fn residual(e: &Mat3, de: &[Mat3; 5], p: &Vec3, q: &Vec3) -> (f64, [f64; 5]) {
    let (ep, etq) = (e * p, e.transpose() * q);
    let num = q.dot(&ep);
    let den = ep.x * ep.x + ep.y * ep.y + etq.x * etq.x + etq.y * etq.y;
    if den <= 1e-300 {
        return (0.0, [0.0; 5]);
    }
    let s = den.sqrt();
    let mut grad = [0.0; 5];
    for (g, d) in grad.iter_mut().zip(de) {
        let (dp, dtq) = (d * p, d.transpose() * q);
        let dnum = q.dot(&dp);
        let dden = 2.0 * (ep.x * dp.x + ep.y * dp.y + etq.x * dtq.x + etq.y * dtq.y);
        *g = dnum / s - 0.5 * num * dden / (den * s);
    }
    (num / s, grad)
}

/// Two unit vectors orthogonal to the unit `t` and to each other.
fn tangent_basis(t: &Vec3) -> [Vec3; 2] {
    let helper = if t.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let b1 = t.cross(&helper).normalize();
    [b1, t.cross(&b1)]
}

/// The normal equations JᵀJ, Jᵀr and the cost Σ r² at (R, t).
fn normal_equations(
    r: &Mat3,
    t: &Vec3,
    first: &[Vec3],
    third: &[Vec3],
) -> (Matrix5<f64>, Vector5<f64>, f64) {
    let e = skew(t) * r;
    let [b1, b2] = tangent_basis(t);
    // d/dω_i of [t]× exp([ω]×) R at ω = 0, and d/dδ_j of [t + B δ]× R.
    let de = [
        skew(t) * skew(&Vec3::x()) * r,
        skew(t) * skew(&Vec3::y()) * r,
        skew(t) * skew(&Vec3::z()) * r,
        skew(&b1) * r,
        skew(&b2) * r,
    ];
    let (mut jtj, mut jtr, mut cost) = (Matrix5::zeros(), Vector5::zeros(), 0.0);
    for (p, q) in first.iter().zip(third) {
        let (res, g) = residual(&e, &de, &(p / p.z), &(q / q.z));
        let g = Vector5::from(g);
        jtj += g * g.transpose();
        jtr += g * res;
        cost += res * res;
    }
    (jtj, jtr, cost)
}

/// One Levenberg–Marquardt descent of the Sampson cost from (R, t) (see [`refine_two_view`]).
#[derive(Debug, Clone, Copy)]
struct Descent {
    r: Mat3,
    t: Vec3,
    /// Σ r² at the start and at the end.
    start_cost: f64,
    cost: f64,
    iterations: usize,
    converged: bool,
    /// 0 for the linear estimate's translation, k + 1 for [`hemisphere`]`(k)`.
    start: usize,
}

fn descend(mut r: Mat3, mut t: Vec3, start: usize, first: &[Vec3], third: &[Vec3]) -> Descent {
    let (mut jtj, mut jtr, mut cost) = normal_equations(&r, &t, first, third);
    let start_cost = cost;
    let mut lambda = 1e-3;
    let (mut iterations, mut converged) = (0, false);
    while iterations < REFINE_MAX_ITERATIONS {
        iterations += 1;
        if jtr.norm() <= f64::MIN_POSITIVE || cost <= f64::MIN_POSITIVE {
            converged = true;
            break;
        }
        let mut a = jtj;
        for i in 0..5 {
            a[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
        }
        let Some(step) = a.cholesky().map(|c| -c.solve(&jtr)) else {
            lambda *= 10.0;
            continue;
        };
        if !step.iter().all(|x| x.is_finite()) {
            break;
        }
        let [b1, b2] = tangent_basis(&t);
        let r_new = Rotation3::new(Vec3::new(step[0], step[1], step[2])).matrix() * r;
        let t_new = (t + b1 * step[3] + b2 * step[4]).normalize();
        let (jtj_new, jtr_new, cost_new) = normal_equations(&r_new, &t_new, first, third);
        if cost_new.is_finite() && cost_new < cost {
            let decrease = (cost - cost_new) / cost;
            (r, t, jtj, jtr, cost) = (r_new, t_new, jtj_new, jtr_new, cost_new);
            lambda = (lambda / 10.0).max(1e-12);
            if decrease < REFINE_TOLERANCE || step.norm() < REFINE_TOLERANCE {
                converged = true;
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e12 || step.norm() < REFINE_TOLERANCE {
                // No step of any length helps: a (local) minimum.
                converged = true;
                break;
            }
        }
    }
    Descent {
        r,
        t,
        start_cost,
        cost,
        iterations,
        converged,
        start,
    }
}

/// The k-th of [`REFINE_STARTS`] directions spread evenly over the hemisphere z ≥ 0 (a
/// Fibonacci lattice; t and −t have the same Sampson cost).
fn hemisphere(k: usize) -> Vec3 {
    let z = (k as f64 + 0.5) / REFINE_STARTS as f64;
    let rho = (1.0 - z * z).sqrt();
    let phi = k as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
    Vec3::new(rho * phi.cos(), rho * phi.sin(), z)
}

/// Refines `start` (from [`crate::decompose_essential`] of [`crate::estimate_essential`], eq. 65)
/// by Levenberg–Marquardt on the Sampson distances of the pairs m₁ ↔ m₃ (normalized image
/// coordinates, eq. 2; see the module's documentation), at most [`REFINE_MAX_ITERATIONS`]
/// iterations, to the relative tolerance [`REFINE_TOLERANCE`], from `start` and from
/// [`REFINE_STARTS`] other translations with its rotation; the lowest minimum is kept. A step
/// is kept only if it lowers the error, so the result is never worse than the start and never
/// NaN; the start comes back unchanged if nothing lowers the error (e.g. when it is exact). Of the four solutions of the
/// refined E = \[t\]× R, which the Sampson distance cannot tell apart, the one that puts most
/// points in front of both cameras is returned (as [`crate::decompose_essential`] chooses).
///
/// ```
/// use geometry::{decompose_essential, estimate_essential, refine_two_view, Pose, Vec3};
///
/// let points: Vec<Vec3> = (0..12)
///     .map(|k| Vec3::new(0.1 * (k % 4) as f64 - 0.15, 0.12 * (k / 4) as f64 - 0.1, 1.0 + 0.08 * (k % 3) as f64))
///     .collect();
/// let third_from_first = Pose::from_thetau(Vec3::new(0.3, -0.1, 0.05), Vec3::new(0.05, 0.2, -0.1));
/// let first: Vec<Vec3> = points.iter().map(|x| x / x.z).collect();
/// // The third image with 1e-3 of noise (about a pixel at a focal of 800 px).
/// let third: Vec<Vec3> = points
///     .iter()
///     .enumerate()
///     .map(|(k, x)| {
///         let c = third_from_first.transform(x);
///         c / c.z + Vec3::new(1e-3 * ((k * 7 % 5) as f64 - 2.0), 1e-3 * ((k * 3 % 4) as f64 - 1.5), 0.0)
///     })
///     .collect();
/// let (e, _) = estimate_essential(&first, &third).unwrap();
/// let start = decompose_essential(&e, &first, &third).unwrap();
/// let refined = refine_two_view(&start, &first, &third).unwrap();
/// assert!(refined.rms_after <= refined.rms_before);
/// assert!((refined.pose.translation.norm() - 1.0).abs() < 1e-12);
/// ```
pub fn refine_two_view(
    start: &EssentialDecomposition,
    first: &[Vec3],
    third: &[Vec3],
) -> Result<TwoViewRefinement, GeometryError> {
    // Five parameters: five pairs at least.
    check_pairs(first.len(), third.len(), "points in the third view", 5)?;
    let finite = |v: &Vec3| v.iter().all(|x| x.is_finite()) && v.z != 0.0;
    if !first.iter().chain(third).all(finite) {
        return Err(GeometryError::NonFinite {
            what: "points of the two-view refinement",
        });
    }
    let t_norm = start.translation.norm();
    let finite_rotation = start.rotation.matrix().iter().all(|x| x.is_finite());
    if !(t_norm.is_finite() && t_norm > 0.0 && finite_rotation) {
        return Err(GeometryError::NonFinite {
            what: "start of the two-view refinement",
        });
    }
    let r0 = *start.rotation.matrix();
    let t0 = start.translation / t_norm;
    let linear = descend(r0, t0, 0, first, third);
    let mut best = linear;
    for k in 0..REFINE_STARTS {
        let run = descend(r0, hemisphere(k), k + 1, first, third);
        if run.cost < best.cost {
            best = run;
        }
    }
    let rms = |c: f64| (c / first.len() as f64).sqrt();
    // The Sampson distance is that of E = [t]× R, the same for the four solutions (R, ±t),
    // (R', ±t) of its decomposition (Hartley and Zisserman 2003, §9.6.2), and the steps can
    // cross from one to another (t through −t): cheirality chooses again, as for the start.
    let moved = best.cost < linear.start_cost;
    let (pose, cost) =
        match moved.then(|| decompose_essential(&(skew(&best.t) * best.r), first, third)) {
            Some(Ok(pose)) => (pose, best.cost),
            _ => (*start, linear.start_cost),
        };
    Ok(TwoViewRefinement {
        pose,
        rms_before: rms(linear.start_cost),
        rms_after: rms(cost),
        iterations: best.iterations,
        converged: best.converged,
        start: best.start,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::*;
    use crate::{decompose_essential, estimate_essential, sampson_rms, thetau_of, Pose};
    use proptest::prelude::*;

    /// A random motion X_d = R X_i + t with ‖t‖ > 0.05 and its images of `n` random points
    /// (normalized, eq. 2), uniform noise of standard deviation `sigma` (±√3 σ) added to each
    /// coordinate of both images; None if a point is behind a camera.
    fn views(seed: u64, n: usize, sigma: f64) -> Option<(Pose, Vec<Vec3>, Vec<Vec3>)> {
        let mut g = Gen(seed);
        let d_from_i = g.pose(0.5, 0.8);
        if d_from_i.translation.norm() < 0.05 {
            return None;
        }
        let pts = scene(&mut g, n); // in Fd
        let i_from_d = d_from_i.inverse();
        if !pts.iter().all(|x| i_from_d.transform(x).z > 0.2) {
            return None;
        }
        let a = sigma * 3f64.sqrt();
        let mut noisy = |m: Vec3| m + Vec3::new(g.uniform(-a, a), g.uniform(-a, a), 0.0);
        let mi: Vec<Vec3> = pts.iter().map(|x| noisy(project(&i_from_d, x))).collect();
        let md: Vec<Vec3> = pts.iter().map(|x| noisy(x / x.z)).collect();
        Some((d_from_i, mi, md))
    }

    fn rotation_error(a: &Rotation3<f64>, b: &Rotation3<f64>) -> f64 {
        thetau_of(&(a.inverse() * b)).norm()
    }

    fn linear(mi: &[Vec3], md: &[Vec3]) -> EssentialDecomposition {
        let (e, _) = estimate_essential(mi, md).unwrap();
        decompose_essential(&e, mi, md).unwrap()
    }

    /// 0.5 px at a focal of 800 px, in normalized coordinates.
    const HALF_PIXEL: f64 = 0.5 / 800.0;

    proptest! {
        /// Noise-free pairs: the exact pose is a fixed point, and the refinement of the linear
        /// estimate stays on it.
        #[test]
        fn exact_pose_is_a_fixed_point(seed in any::<u64>(), n in 8usize..25) {
            let views = views(seed, n, 0.0);
            prop_assume!(views.is_some());
            let (d_from_i, mi, md) = views.unwrap();
            let truth = EssentialDecomposition {
                rotation: d_from_i.rotation,
                translation: d_from_i.translation.normalize(),
                points_in_front: n,
            };
            let out = refine_two_view(&truth, &mi, &md).unwrap();
            prop_assert!(rotation_error(&out.pose.rotation, &truth.rotation) < 1e-9);
            prop_assert!((out.pose.translation - truth.translation).norm() < 1e-9);
            prop_assert!(out.rms_after < 1e-12, "{}", out.rms_after);
            let out = refine_two_view(&linear(&mi, &md), &mi, &md).unwrap();
            prop_assert!(rotation_error(&out.pose.rotation, &truth.rotation) < 1e-9);
            prop_assert!((out.pose.translation - truth.translation).norm() < 1e-9);
            prop_assert_eq!(out.pose.points_in_front, n);
            prop_assert!(out.rms_after <= out.rms_before);
        }

        /// Noise-free pairs from a start 3° and 0.1 rad of direction off: back to the exact pose
        /// (the Jacobian is that of the Sampson residual, and the steps descend).
        #[test]
        fn a_perturbed_start_converges_to_the_exact_pose(seed in any::<u64>(), n in 10usize..25) {
            let views = views(seed, n, 0.0);
            prop_assume!(views.is_some());
            let (d_from_i, mi, md) = views.unwrap();
            let mut g = Gen(seed ^ 0x5eed);
            let tdir = d_from_i.translation.normalize();
            let start = EssentialDecomposition {
                rotation: Rotation3::new(g.vec3(1.0).normalize() * 3f64.to_radians()) * d_from_i.rotation,
                translation: (tdir + tdir.cross(&g.vec3(1.0)).normalize() * 0.1).normalize(),
                points_in_front: n,
            };
            let out = refine_two_view(&start, &mi, &md).unwrap();
            prop_assert!(out.rms_before > 1e-4);
            prop_assert!(out.rms_after < 1e-10, "{} after {} iterations", out.rms_after, out.iterations);
            prop_assert!(rotation_error(&out.pose.rotation, &d_from_i.rotation) < 1e-8);
            prop_assert!((out.pose.translation - tdir).norm() < 1e-8);
            prop_assert!(out.converged);
        }

        /// Noisy pairs (0.5 px at 800 px): the refined Sampson RMS is never above the linear
        /// one, and what is reported is what `sampson_rms` measures.
        #[test]
        fn refinement_lowers_the_sampson_error(seed in any::<u64>(), n in 8usize..40) {
            let views = views(seed, n, HALF_PIXEL);
            prop_assume!(views.is_some());
            let (_, mi, md) = views.unwrap();
            let start = linear(&mi, &md);
            let out = refine_two_view(&start, &mi, &md).unwrap();
            let e = |d: &EssentialDecomposition| skew(&d.translation) * d.rotation.matrix();
            prop_assert!((out.rms_before - sampson_rms(&e(&start), &mi, &md)).abs() < 1e-12);
            prop_assert!((out.rms_after - sampson_rms(&e(&out.pose), &mi, &md)).abs() < 1e-12);
            prop_assert!(out.rms_after <= out.rms_before);
            prop_assert!(out.pose.points_in_front >= start.points_in_front.min(n - 1));
            prop_assert!(out.pose.rotation.matrix().iter().all(|x| x.is_finite()));
            prop_assert!((out.pose.translation.norm() - 1.0).abs() < 1e-12);
        }
    }

    /// Over 300 noisy scenes the refined rotation is on average nearer the truth than the
    /// linear one, and the Sampson RMS lower.
    #[test]
    fn refinement_does_not_worsen_the_rotation_on_average() {
        let (mut lin, mut refined, mut rms_lin, mut rms_ref, mut count) = (0.0, 0.0, 0.0, 0.0, 0);
        for seed in 0..600 {
            let Some((d_from_i, mi, md)) = views(seed, 12, HALF_PIXEL) else {
                continue;
            };
            let start = linear(&mi, &md);
            let out = refine_two_view(&start, &mi, &md).unwrap();
            lin += rotation_error(&start.rotation, &d_from_i.rotation);
            refined += rotation_error(&out.pose.rotation, &d_from_i.rotation);
            rms_lin += out.rms_before;
            rms_ref += out.rms_after;
            count += 1;
            if count == 300 {
                break;
            }
        }
        assert_eq!(count, 300);
        let deg = |x: f64| (x / count as f64).to_degrees();
        assert!(
            refined <= lin,
            "mean rotation error: refined {}°, linear {}°",
            deg(refined),
            deg(lin)
        );
        assert!(rms_ref < rms_lin, "{rms_ref} {rms_lin}");
        eprintln!(
            "mean rotation error: refined {}°, linear {}°",
            deg(refined),
            deg(lin)
        );
    }

    /// A narrow field of view like ViSP's mbt/cube (points in an 8 cm cube 0.5 m away, the
    /// camera orbiting it by 20–35°, 0.5 px of noise at 550 px): the Sampson cost has local
    /// minima, the other starts find a lower one (by more than 1 % in RMS) in some scenes, and
    /// the refined rotation is on average nearer the truth than the linear one. (Nearer than
    /// the descent from the linear estimate alone only in some scenes: over these 100, 7.54° vs
    /// 7.42° on average, linear 9.90°; on mbt/cube 2.7° vs 28.5°.)
    #[test]
    fn narrow_fields_of_view_have_local_minima() {
        let (mut lin, mut single, mut multi, mut lower) = (0.0, 0.0, 0.0, 0);
        let runs = 100;
        for seed in 0..runs {
            let mut g = Gen(1000 + seed);
            let centre = Vec3::new(0.0, 0.0, 0.5);
            let axis = Vec3::new(
                g.uniform(-1.0, 1.0),
                g.uniform(-1.0, 1.0),
                0.2 * g.uniform(-1.0, 1.0),
            );
            let orbit = Rotation3::new(axis.normalize() * g.uniform(20.0, 35.0).to_radians());
            let d_from_i = Pose::new(orbit, centre - orbit * centre);
            let i_from_d = d_from_i.inverse();
            let a = 3f64.sqrt() * 0.5 / 550.0;
            let mut noisy = |m: Vec3| m + Vec3::new(g.uniform(-a, a), g.uniform(-a, a), 0.0);
            let pts: Vec<Vec3> = (0..28)
                .map(|k| centre + Gen(seed * 100 + k).vec3(0.04))
                .collect();
            let mi: Vec<Vec3> = pts.iter().map(|x| noisy(project(&i_from_d, x))).collect();
            let md: Vec<Vec3> = pts.iter().map(|x| noisy(x / x.z)).collect();
            let start = linear(&mi, &md);
            let one = descend(*start.rotation.matrix(), start.translation, 0, &mi, &md);
            let out = refine_two_view(&start, &mi, &md).unwrap();
            let one_pose = decompose_essential(&(skew(&one.t) * one.r), &mi, &md).unwrap();
            lin += rotation_error(&start.rotation, &d_from_i.rotation);
            single += rotation_error(&one_pose.rotation, &d_from_i.rotation);
            multi += rotation_error(&out.pose.rotation, &d_from_i.rotation);
            assert!(out.rms_after <= (one.cost / 28.0).sqrt() + 1e-15);
            lower += usize::from(out.rms_after < 0.99 * (one.cost / 28.0).sqrt());
        }
        let deg = |x: f64| (x / runs as f64).to_degrees();
        let figures = format!(
            "mean rotation error: linear {:.2}°, one descent {:.2}°, all starts {:.2}°; another start 1 % lower in {lower} of {runs}",
            deg(lin), deg(single), deg(multi)
        );
        eprintln!("{figures}");
        assert!(multi < lin && single < lin, "{figures}");
        assert!(lower > 0, "{figures}");
    }

    /// The analytic Jacobian of the Sampson residuals matches central differences along the
    /// five update directions (R ← exp(\[ω\]×) R, t ← normalize(t + B δ)).
    #[test]
    fn the_jacobian_matches_finite_differences() {
        let mut checked = 0;
        for seed in 0..40 {
            let Some((d_from_i, mi, md)) = views(seed, 10, 10.0 * HALF_PIXEL) else {
                continue;
            };
            let (r, t) = (
                *d_from_i.rotation.matrix(),
                d_from_i.translation.normalize(),
            );
            let [b1, b2] = tangent_basis(&t);
            let e = skew(&t) * r;
            let de = [
                skew(&t) * skew(&Vec3::x()) * r,
                skew(&t) * skew(&Vec3::y()) * r,
                skew(&t) * skew(&Vec3::z()) * r,
                skew(&b1) * r,
                skew(&b2) * r,
            ];
            let moved = |i: usize, h: f64| {
                let mut x = [0.0; 5];
                x[i] = h;
                let r = Rotation3::new(Vec3::new(x[0], x[1], x[2])).matrix() * r;
                skew(&(t + b1 * x[3] + b2 * x[4]).normalize()) * r
            };
            for (p, q) in mi.iter().zip(&md) {
                let (_, g) = residual(&e, &de, p, q);
                for (i, gi) in g.iter().enumerate() {
                    let h = 1e-6;
                    let plus = residual(&moved(i, h), &de, p, q).0;
                    let minus = residual(&moved(i, -h), &de, p, q).0;
                    let fd = (plus - minus) / (2.0 * h);
                    assert!(
                        (gi - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                        "seed {seed}, d{i}: {gi} vs {fd}"
                    );
                }
            }
            checked += 1;
        }
        assert!(checked > 20, "{checked}");
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let (_, mi, md) = views(3, 10, 0.0).or_else(|| views(4, 10, 0.0)).unwrap();
        let start = linear(&mi, &md);
        assert!(matches!(
            refine_two_view(&start, &mi, &md[..9]),
            Err(GeometryError::CountMismatch {
                expected: 10,
                got: 9,
                ..
            })
        ));
        assert!(matches!(
            refine_two_view(&start, &mi[..4], &md[..4]),
            Err(GeometryError::TooFewPoints { needed: 5, got: 4 })
        ));
        let mut nan = mi.clone();
        nan[2].x = f64::NAN;
        assert!(matches!(
            refine_two_view(&start, &nan, &md),
            Err(GeometryError::NonFinite { .. })
        ));
        let zero = EssentialDecomposition {
            translation: Vec3::zeros(),
            ..start
        };
        assert!(matches!(
            refine_two_view(&zero, &mi, &md),
            Err(GeometryError::NonFinite { .. })
        ));
    }
}
