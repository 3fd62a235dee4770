//! Robust estimation of the online tensor of eq. (3) against mismatched points (a tracker that
//! swaps two features, or locks onto the wrong one): an M-estimator solved by iteratively
//! reweighted least squares (IRLS) on a weighted estimator of the tensor: the linear estimate of
//! [`TensorEstimator`] (eq. 3), or the pose-constrained one of [`ConstrainedTensorEstimator`].
//!
//! Each iteration measures how well every triplet fits the current tensor by point transfer
//! (Hartley and Zisserman 2003, §15.1.1, point–line–point): for any line l through the third
//! view's point m₃ (other than the epipolar line), (Σ_j m₁(j) T(j)) l ∝ m₂. The residual r_k is
//! the distance (normalized image units) between the transferred and the measured m₂; it is
//! scale- and sign-free, unlike the algebraic residual of eq. (3). The weights are Cauchy's,
//! w_k = 1 / (1 + (r_k / (c σ))²), with c = 2.385 (95 % efficiency on Gaussian noise) and σ the
//! robust scale 1.4826 · median(r) (floored, so that exact data keeps unit weights). A point a
//! few σ away keeps most of its weight; a mismatched point, tens of σ away, gets almost none.
//! Cauchy weights never reach zero, so the iterations never run out of points; a last estimate
//! then gives zero weight to the points beyond `reject_sigma` σ (when at least eight remain), so
//! that a persistent mismatch leaves no bias at all in the tensor and the task error can reach
//! the convergence threshold.
//!
//! IRLS needs a start that the outliers have not dragged away (a plain linear estimate with two
//! mismatched points out of twelve can be anywhere). In a servo loop the start is the previous
//! step's robust tensor (or T* of eq. 15 before the first step); without one, or when the
//! previous tensor explains fewer than two thirds of the points, the start is a least-median-of-
//! squares search (Rousseeuw 1984) over random subsets of one point more than the minimal
//! sample (eight for eq. 3, seven for the constrained form): the subset tensor with the smallest median transfer residual over all points wins.

use crate::estimate::check_pairs;
use crate::{GeometryError, TensorEstimator, TrifocalTensor, Vec3, WeightedTensorEstimator};

/// Settings of the M-estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustParams {
    /// Reweighting iterations after the first (unweighted) estimate.
    pub iterations: usize,
    /// Cauchy's constant c (in units of the robust scale σ).
    pub cauchy_c: f64,
    /// Floor of σ (normalized image units: 1e-4 ≈ 0.1 px at f = 1000 px).
    pub min_scale: f64,
    /// Points with a residual beyond this many σ get zero weight in the last estimate (0: off).
    pub reject_sigma: f64,
    /// Random subsets drawn by the least-median search.
    pub lmeds_samples: usize,
    /// Seed of the subset draws (the search is deterministic).
    pub seed: u64,
}

impl Default for RobustParams {
    fn default() -> Self {
        RobustParams {
            iterations: 3,
            cauchy_c: 2.385,
            min_scale: 1e-4,
            reject_sigma: 8.0,
            // two outliers in twelve points: a 9-point subset is clean with probability 4.5 %,
            // so 64 draws miss every clean one in 5 % of the searches, 256 in 7e-6
            lmeds_samples: 256,
            seed: 0x7269_666f_6361_6c00,
        }
    }
}

/// The transfer residual of one triplet (see the module doc): the distance between the measured
/// second-view point and its transfer from (m₁, m₃), using the better conditioned of the lines
/// through m₃ parallel to the image axes. Infinite when the transfer is undefined.
pub fn transfer_residual(t: &TrifocalTensor, m1: &Vec3, m2: &Vec3, m3: &Vec3) -> f64 {
    let c = t.contract(m1);
    // Lines through m₃: m₃ × e_x and m₃ × e_y.
    let la = Vec3::new(0.0, m3.z, -m3.y);
    let lb = Vec3::new(-m3.z, 0.0, m3.x);
    let (pa, pb) = (c * la, c * lb);
    let p = if pa.norm_squared() >= pb.norm_squared() {
        pa
    } else {
        pb
    };
    if !(p.z.abs() > 1e-12 * p.norm()) {
        return f64::INFINITY;
    }
    let r = ((p.x / p.z - m2.x / m2.z).powi(2) + (p.y / p.z - m2.y / m2.z).powi(2)).sqrt();
    if r.is_nan() {
        f64::INFINITY
    } else {
        r
    }
}

/// [`TensorEstimator`] with an optional IRLS robust mode; buffers are kept between steps, so a
/// step allocates nothing.
#[derive(Debug, Clone)]
pub struct RobustTensorEstimator<E = TensorEstimator> {
    estimator: E,
    first: Vec<Vec3>,
    third: Vec<Vec3>,
    /// The M-estimator's settings.
    pub params: RobustParams,
    weights: Vec<f64>,
    residuals: Vec<f64>,
    scratch: Vec<f64>,
    subset_weights: Vec<f64>,
    indices: Vec<usize>,
    scale: f64,
    previous: Option<TrifocalTensor>,
    rng: u64,
}

impl RobustTensorEstimator<TensorEstimator> {
    /// The estimator of the tensor of (first, second, third) with the first and third views fixed.
    pub fn new(
        first: &[Vec3],
        third: &[Vec3],
        params: RobustParams,
    ) -> Result<Self, GeometryError> {
        let estimator = TensorEstimator::new(first, third)?;
        Self::with_estimator(estimator, first, third, params)
    }

    /// A prior guess of the next tensor (T* before the first step): the start of the next IRLS,
    /// and the warm start of the plain estimator.
    pub fn set_prior(&mut self, tensor: &TrifocalTensor) {
        self.estimator.set_prior(tensor);
        self.previous = Some(*tensor);
    }
}

impl<E: WeightedTensorEstimator> RobustTensorEstimator<E> {
    /// The M-estimator around `estimator`, whose first and third views are `first` and `third`.
    pub fn with_estimator(
        estimator: E,
        first: &[Vec3],
        third: &[Vec3],
        params: RobustParams,
    ) -> Result<Self, GeometryError> {
        let n = first.len();
        check_pairs(n, third.len(), "points in the third view", 0)?;
        Ok(RobustTensorEstimator {
            estimator,
            first: first.to_vec(),
            third: third.to_vec(),
            params,
            weights: vec![1.0; n],
            residuals: vec![0.0; n],
            scratch: Vec::with_capacity(n),
            subset_weights: vec![0.0; n],
            indices: Vec::with_capacity(n),
            scale: 0.0,
            previous: None,
            rng: params.seed,
        })
    }

    /// The plain estimator (warm start, prior).
    pub fn estimator_mut(&mut self) -> &mut E {
        &mut self.estimator
    }

    /// How many points the estimator was built with.
    pub fn len(&self) -> usize {
        self.first.len()
    }

    /// Whether it was built with no point.
    pub fn is_empty(&self) -> bool {
        self.first.is_empty()
    }

    /// The plain linear estimate (the fast path).
    pub fn estimate(&mut self, second: &[Option<Vec3>]) -> Result<TrifocalTensor, GeometryError> {
        self.estimator.estimate(second)
    }

    /// The start of the next IRLS (the plain estimator's warm start is set on it directly).
    pub fn set_previous(&mut self, tensor: &TrifocalTensor) {
        self.previous = Some(*tensor);
    }

    /// Forget the previous solution (the next robust estimate starts with the least-median search).
    pub fn reset(&mut self) {
        self.estimator.reset();
        self.previous = None;
    }

    /// The M-estimate (module doc): IRLS from the previous robust tensor, or from the
    /// least-median search when there is none or it explains too few points.
    ///
    /// ```
    /// use geometry::{Pose, RobustParams, RobustTensorEstimator, TrifocalTensor, Vec3};
    ///
    /// let points: Vec<Vec3> = (0..12)
    ///     .map(|k| Vec3::new(0.1 * (k % 4) as f64 - 0.15, 0.12 * (k / 4) as f64 - 0.12, 0.9 + 0.1 * ((k * 7) % 5) as f64 / 4.0))
    ///     .collect();
    /// let image = |p: &Pose| -> Vec<Vec3> {
    ///     points.iter().map(|x| { let c = p.transform(x); c / c.z }).collect()
    /// };
    /// let d_from_star = Pose::from_thetau(Vec3::new(-0.3, 0.2, 0.1), Vec3::new(0.1, 0.2, 0.0));
    /// let c_from_star = Pose::from_thetau(Vec3::new(0.2, 0.1, -0.1), Vec3::new(-0.1, 0.1, 0.1));
    /// let mut est =
    ///     RobustTensorEstimator::new(&image(&Pose::identity()), &image(&d_from_star), RobustParams::default()).unwrap();
    /// let mut current: Vec<Option<Vec3>> = image(&c_from_star).into_iter().map(Some).collect();
    /// current.swap(1, 10); // the tracker swapped two points
    /// let t = est.estimate_robust(&current).unwrap();
    /// assert!(t.distance_up_to_scale(&TrifocalTensor::from_poses(&c_from_star, &d_from_star)) < 1e-6);
    /// assert!(est.weights()[1] < 0.05 && est.weights()[10] < 0.05);
    /// ```
    pub fn estimate_robust(
        &mut self,
        second: &[Option<Vec3>],
    ) -> Result<TrifocalTensor, GeometryError> {
        let t = match self.previous {
            Some(start) => {
                let t = self.irls(start, second)?;
                let present = second.iter().flatten().count();
                if 3 * self.outliers(3.0) > present {
                    let start = self.least_median(second)?;
                    self.irls(start, second)?
                } else {
                    t
                }
            }
            None => {
                let start = self.least_median(second)?;
                self.irls(start, second)?
            }
        };
        self.previous = Some(t);
        Ok(t)
    }

    /// `params.iterations` reweighted estimates from `start`; the weights and residuals are left
    /// at those of the result.
    fn irls(
        &mut self,
        start: TrifocalTensor,
        second: &[Option<Vec3>],
    ) -> Result<TrifocalTensor, GeometryError> {
        let mut t = start;
        for _ in 0..self.params.iterations.max(1) {
            self.reweight(&t, second);
            t = self.estimator.estimate_weighted(second, &self.weights)?;
        }
        self.reweight(&t, second);
        if self.params.reject_sigma > 0.0 {
            let limit = self.params.reject_sigma * self.scale;
            let kept = self
                .residuals
                .iter()
                .zip(&self.weights)
                .filter(|(r, w)| **w > 0.0 && **r <= limit)
                .count();
            let rejected = self.weights.iter().filter(|w| **w > 0.0).count() - kept;
            if rejected > 0 && kept > E::MIN_POINTS {
                for (w, r) in self.weights.iter_mut().zip(&self.residuals) {
                    if *r > limit {
                        *w = 0.0;
                    }
                }
                t = self.estimator.estimate_weighted(second, &self.weights)?;
            }
        }
        Ok(t)
    }

    /// The subset tensor with the least median transfer residual over all measured points.
    fn least_median(&mut self, second: &[Option<Vec3>]) -> Result<TrifocalTensor, GeometryError> {
        // Two more than the minimum (nine for eq. 3): the normal equations square the
        // conditioning, and near-minimal solves are too sensitive to noise to rank the subsets
        // (with eight points, some clean subsets of a nearly pure translation rank below ones
        // holding a swapped point).
        let subset = E::MIN_POINTS + 2;
        self.indices.clear();
        self.indices.extend(
            second
                .iter()
                .enumerate()
                .filter(|(_, m)| m.is_some())
                .map(|(k, _)| k),
        );
        let n = self.indices.len();
        if n < subset {
            return Err(GeometryError::TooFewPoints {
                needed: subset,
                got: n,
            });
        }
        let mut best: Option<(f64, TrifocalTensor, E::Start)> = None;
        let start = self.estimator.start();
        let samples = if n == subset {
            1
        } else {
            self.params.lmeds_samples.max(1)
        };
        for _ in 0..samples {
            // Partial Fisher–Yates: the first subset indices become the sample.
            for i in 0..subset {
                let j = i + (splitmix(&mut self.rng) % (n - i) as u64) as usize;
                self.indices.swap(i, j);
            }
            self.subset_weights.iter_mut().for_each(|w| *w = 0.0);
            self.estimator.set_start(start.clone());
            for &k in &self.indices[..subset] {
                self.subset_weights[k] = 1.0;
            }
            let Ok(t) = self
                .estimator
                .estimate_weighted(second, &self.subset_weights)
            else {
                continue;
            };
            self.scratch.clear();
            for &k in &self.indices {
                if let Some(m2) = &second[k] {
                    self.scratch
                        .push(transfer_residual(&t, &self.first[k], m2, &self.third[k]));
                }
            }
            let med = median_in_place(&mut self.scratch);
            if best.as_ref().is_none_or(|(b, _, _)| med < *b) {
                best = Some((med, t, self.estimator.start()));
            }
        }
        best.map(|(_, t, start)| {
            self.estimator.set_start(start);
            t
        })
        .ok_or_else(|| GeometryError::Degenerate {
            reason: format!("no {subset}-point subset gives a tensor"),
        })
    }

    /// The weights of the last robust estimate (0 for points not measured).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The transfer residuals of the last robust estimate (normalized units; 0 when not measured).
    pub fn residuals(&self) -> &[f64] {
        &self.residuals
    }

    /// The robust scale σ of the last robust estimate.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Points of the last robust estimate whose residual exceeds `k` σ.
    pub fn outliers(&self, k: f64) -> usize {
        self.residuals
            .iter()
            .filter(|r| **r > k * self.scale)
            .count()
    }

    fn reweight(&mut self, t: &TrifocalTensor, second: &[Option<Vec3>]) {
        self.scratch.clear();
        for (k, m2) in second.iter().enumerate() {
            self.residuals[k] = match m2 {
                Some(m2) => {
                    let r = transfer_residual(t, &self.first[k], m2, &self.third[k]);
                    self.scratch.push(r);
                    r
                }
                None => 0.0,
            };
        }
        let median = median_in_place(&mut self.scratch);
        self.scale = (1.4826 * median).max(self.params.min_scale);
        let cs = self.params.cauchy_c * self.scale;
        for (k, m2) in second.iter().enumerate() {
            self.weights[k] = if m2.is_some() {
                let u = self.residuals[k] / cs;
                if u.is_finite() {
                    1.0 / (1.0 + u * u)
                } else {
                    0.0
                }
            } else {
                0.0
            };
        }
    }
}

/// SplitMix64 (Steele, Lea and Flood 2014): a tiny deterministic generator for the subset draws.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The median of finite-or-infinite values (NaN-free), reordering the slice; 0 when empty.
fn median_in_place(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let upper = *m;
    if v.len() % 2 == 1 {
        upper
    } else {
        let lower = v[..mid].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lower + upper)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::*;
    use proptest::prelude::*;

    proptest! {
        /// The transfer residual vanishes on true triplets and the tensor of eq. (1).
        #[test]
        fn transfer_residual_vanishes_on_true_triplets(seed in any::<u64>()) {
            let Some((f3, s3, pts)) = setup(seed, 8) else { return Ok(()) };
            prop_assume!(s3.translation.norm() > 0.05 && f3.translation.norm() > 0.05);
            let t = tensor_of(&f3, &s3);
            for x in &pts {
                let r = transfer_residual(&t.scaled(-3.0), &project(&f3, x), &project(&s3, x), &(x / x.z));
                prop_assert!(r < 1e-9, "residual {r}");
            }
        }

        /// With two of twelve points replaced by other points' images (a swap), the robust
        /// estimate finds the true tensor, flags exactly those two, and the plain one does not.
        #[test]
        fn irls_ignores_swapped_points(seed in any::<u64>()) {
            let Some((f3, s3, pts)) = setup(seed, 12) else { return Ok(()) };
            let truth = tensor_of(&f3, &s3);
            let [m1, _, m3] = images(&f3, &s3, &pts);
            let mut g = Gen(seed ^ 0x5eed);
            let mut m2: Vec<Option<Vec3>> = pts.iter().map(|x| {
                Some(project(&s3, x) + Vec3::new(g.uniform(-2e-4, 2e-4), g.uniform(-2e-4, 2e-4), 0.0))
            }).collect();
            m2.swap(2, 9);
            // A swap of two points that happen to be close is not a fault worth the name.
            prop_assume!((m2[2].unwrap() - m2[9].unwrap()).norm() > 0.05);
            let mut est = RobustTensorEstimator::new(&m1, &m3, RobustParams::default()).unwrap();
            // The M-estimator cannot beat the estimate from the ten good points alone: when
            // their geometry leaves eq. (3) ill-conditioned (nearly pure translation between two
            // views, say) the subsets cannot be ranked either.
            let mut clean_weights = vec![1.0; 12];
            clean_weights[2] = 0.0;
            clean_weights[9] = 0.0;
            let clean = est.estimator_mut().estimate_weighted(&m2, &clean_weights).unwrap();
            prop_assume!(clean.distance_up_to_scale(&truth) < 0.05);
            est.estimator_mut().reset();
            let robust = est.estimate_robust(&m2).unwrap();
            let plain = est.estimate(&m2).unwrap();
            let (dr, dp) = (robust.distance_up_to_scale(&truth), plain.distance_up_to_scale(&truth));
            // (the robust estimate is then limited by the noise on the ten or so points it keeps:
            // eq. 3 with few points is noise-sensitive, 0.29 against 1.28 in the worst case found)
            prop_assert!(dr < 0.5 * dp || dr < 1e-3, "robust {dr} vs plain {dp}");
            prop_assert!(est.weights()[2] < 0.05 && est.weights()[9] < 0.05, "{:?}", est.weights());
        }
    }

    #[test]
    fn median_of_even_and_odd() {
        assert_eq!(median_in_place(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median_in_place(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median_in_place(&mut []), 0.0);
    }
}
