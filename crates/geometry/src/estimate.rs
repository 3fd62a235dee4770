//! What every estimator of the online tensor T(t) shares, below all of them: the trait the
//! M-estimator of [`crate::RobustTensorEstimator`] iterates, and the checks of the inputs (the
//! two fixed views, the measured points of the moving one, the weights), written once.
//!
//! The estimators: the paper's linear estimate of eq. (3) ([`crate::TensorEstimator`]) and the
//! pose-constrained one ([`crate::ConstrainedTensorEstimator`]); each implements
//! [`WeightedTensorEstimator`] in its own file.

use crate::{GeometryError, Pose, TrifocalTensor, Vec3};

/// An estimator of the online tensor with per-point weights: what the M-estimator iterates.
///
/// The first and third views (F* and Fd) are fixed when the estimator is built; each estimate
/// takes the points of the second view (Fc) by index, `None` for a point not measured.
pub trait WeightedTensorEstimator {
    /// Fewest points of one estimate.
    const MIN_POINTS: usize;
    /// How many points the fixed views have (the length of every `second` given).
    fn len(&self) -> usize;
    /// Whether the fixed views have no point.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Whether a measured point must lie in front of the camera (z > 0: a pose estimate) rather
    /// than only off the plane at infinity (z ≠ 0: a projective estimate).
    const IN_FRONT: bool;
    /// The estimate from checked points of the second view ([`estimate`](Self::estimate) and
    /// [`estimate_weighted`](Self::estimate_weighted) check them, then call this).
    fn estimate_checked(&mut self, points: CheckedPoints) -> Result<TrifocalTensor, GeometryError>;
    /// The fewest measured points this estimator takes: [`Self::MIN_POINTS`] unless its model
    /// needs fewer (the constrained estimator on a planar model takes four).
    fn required_points(&self) -> usize {
        Self::MIN_POINTS
    }
    /// The plain estimate: every measured point weighs the same.
    fn estimate(&mut self, second: &[Option<Vec3>]) -> Result<TrifocalTensor, GeometryError> {
        let (n, min) = (self.len(), self.required_points());
        let points = CheckedPoints::new(second, None, n, Self::IN_FRONT, min)?;
        self.estimate_checked(points)
    }
    /// The estimate with point k weighing `weights[k]` (≥ 0, finite; zero = not measured): the
    /// step of an M-estimator ([`crate::RobustTensorEstimator`]).
    fn estimate_weighted(
        &mut self,
        second: &[Option<Vec3>],
        weights: &[f64],
    ) -> Result<TrifocalTensor, GeometryError> {
        check_weights(weights, self.len())?;
        let (n, min) = (self.len(), self.required_points());
        let points = CheckedPoints::new(second, Some(weights), n, Self::IN_FRONT, min)?;
        self.estimate_checked(points)
    }
    /// Forget any warm start.
    fn reset(&mut self);
    /// What a local refinement starts from (the previous solution): the least-median search
    /// starts every subset from the same one and leaves the best subset's for the reweighted
    /// estimates. `()` for estimators whose solution does not depend on the start.
    type Start: Clone;
    /// The current start.
    fn start(&self) -> Self::Start;
    /// Sets the start of the next estimate.
    fn set_start(&mut self, start: Self::Start);
}

/// The points of the moving view (by index, `None` = not measured) and their weights, checked:
/// one per point of the fixed views, finite, at a valid depth, at least the estimator's
/// `MIN_POINTS` of them weighing more than zero. Only the checks build one.
#[derive(Debug, Clone, Copy)]
pub struct CheckedPoints<'a> {
    second: &'a [Option<Vec3>],
    weights: Option<&'a [f64]>,
}

impl<'a> CheckedPoints<'a> {
    /// `second` checked for an estimator of `expected` points (`weights` were checked first).
    pub(crate) fn new(
        second: &'a [Option<Vec3>],
        weights: Option<&'a [f64]>,
        expected: usize,
        in_front: bool,
        min: usize,
    ) -> Result<Self, GeometryError> {
        check_measured(second, expected, weights, Depth::of(in_front), min)?;
        Ok(CheckedPoints { second, weights })
    }

    /// The measured points of the moving view, by index.
    pub fn second(&self) -> &'a [Option<Vec3>] {
        self.second
    }

    /// The weight of each point, when the estimate is weighted.
    pub fn weights(&self) -> Option<&'a [f64]> {
        self.weights
    }
}

/// Two point lists that must pair up (`what` names the second one), with at least `min` pairs.
pub(crate) fn check_pairs(
    first: usize,
    other: usize,
    what: &'static str,
    min: usize,
) -> Result<(), GeometryError> {
    if other != first {
        return Err(GeometryError::CountMismatch {
            what,
            expected: first,
            got: other,
        });
    }
    if first < min {
        return Err(GeometryError::TooFewPoints {
            needed: min,
            got: first,
        });
    }
    Ok(())
}

/// The points of the first and third views: as many in one as in the other, at least `min`.
pub(crate) fn check_third_view(
    first: &[Vec3],
    third: &[Vec3],
    min: usize,
) -> Result<(), GeometryError> {
    check_pairs(first.len(), third.len(), "points in the third view", min)
}

/// Points of a fixed view: finite, and not at infinity (z ≠ 0).
pub(crate) fn check_finite(points: &[Vec3], what: &'static str) -> Result<(), GeometryError> {
    if points
        .iter()
        .any(|p| !(p.iter().all(|x| x.is_finite()) && p.z != 0.0))
    {
        return Err(GeometryError::NonFinite { what });
    }
    Ok(())
}

/// Where a measured point must lie.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Depth {
    /// Anywhere but at infinity (a projective estimate).
    NonZero,
    /// In front of the camera (a pose estimate).
    Positive,
}

impl Depth {
    /// `Positive` for an estimator whose points must lie in front of the camera.
    fn of(in_front: bool) -> Depth {
        if in_front {
            Depth::Positive
        } else {
            Depth::NonZero
        }
    }
}

/// The weights of a weighted estimate: one per point, each ≥ 0 and finite.
pub(crate) fn check_weights(weights: &[f64], points: usize) -> Result<(), GeometryError> {
    if weights.len() != points {
        return Err(GeometryError::CountMismatch {
            what: "weights",
            expected: points,
            got: weights.len(),
        });
    }
    if !weights.iter().all(|w| *w >= 0.0 && w.is_finite()) {
        return Err(GeometryError::Degenerate {
            reason: "a weight is negative or not finite".into(),
        });
    }
    Ok(())
}

/// The measured points of the moving view, one per reference point (`expected`), each finite
/// and at a valid depth; at least `min` of them measured with a positive weight. Returns how
/// many are.
pub(crate) fn check_measured(
    second: &[Option<Vec3>],
    expected: usize,
    weights: Option<&[f64]>,
    depth: Depth,
    min: usize,
) -> Result<usize, GeometryError> {
    if second.len() != expected {
        return Err(GeometryError::CountMismatch {
            what: "measured points",
            expected,
            got: second.len(),
        });
    }
    let mut used = 0;
    for (k, m) in second.iter().enumerate() {
        let Some(m) = m else { continue };
        if !m.iter().all(|x| x.is_finite()) {
            return Err(GeometryError::NonFinite {
                what: "measured points",
            });
        }
        match depth {
            Depth::NonZero if m.z == 0.0 => {
                return Err(GeometryError::NonFinite {
                    what: "measured points",
                })
            }
            Depth::Positive if m.z <= 0.0 => {
                return Err(GeometryError::Degenerate {
                    reason: format!("measured point {k} is not in front of the camera (z ≤ 0)"),
                })
            }
            _ => {}
        }
        if weights.is_none_or(|w| w[k] > 0.0) {
            used += 1;
        }
    }
    if used < min {
        return Err(GeometryError::TooFewPoints {
            needed: min,
            got: used,
        });
    }
    Ok(used)
}

/// Step 1 of the pose-constrained estimators ([`crate::ConstrainedTensorEstimator`],
/// [`crate::PlanarTensorEstimator`]): X*_p of every point in F* from (m*, m_d) and (dR*, dt*), in units
/// of ‖dt*‖ (m_d × (Z dR* m* + dt*) = 0 in the least-squares sense), with (dR*, dt*/‖dt*‖) and
/// ‖dt*‖. At least `min_points` pairs.
pub(crate) fn reconstruct_first_view(
    first: &[Vec3],
    third: &[Vec3],
    third_from_first: &Pose,
    min_points: usize,
) -> Result<(Vec<Vec3>, Pose, f64), GeometryError> {
    check_pairs(
        first.len(),
        third.len(),
        "points in the third view",
        min_points,
    )?;
    let dr_star = third_from_first.rotation_matrix();
    let dt_star = third_from_first.translation;
    if !(dt_star.iter().chain(dr_star.iter()).all(|x| x.is_finite()))
        || first
            .iter()
            .chain(third)
            .any(|p| !p.iter().all(|x| x.is_finite()))
    {
        return Err(GeometryError::NonFinite {
            what: "constrained estimator inputs",
        });
    }
    let dt_norm = dt_star.norm();
    if dt_norm < 1e-12 {
        return Err(GeometryError::Degenerate {
            reason: "the first and third views share their centre: no depth, no tensor".into(),
        });
    }
    let dt_unit = dt_star / dt_norm;
    let mut points = Vec::with_capacity(first.len());
    for (k, (ms, md)) in first.iter().zip(third).enumerate() {
        // m_d × (Z dR* m* + dt*) = 0 in the least-squares sense: Z = −(a·b)/(a·a).
        let a = md.cross(&(dr_star * ms));
        let b = md.cross(&dt_unit);
        let z = -a.dot(&b) / a.norm_squared();
        if !(z.is_finite() && a.norm_squared() > 1e-24 * ms.norm_squared() * md.norm_squared()) {
            return Err(GeometryError::Degenerate {
                reason: format!("point {k} has no parallax between the first and third views"),
            });
        }
        points.push(ms * z);
    }
    Ok((
        points,
        Pose::new(third_from_first.rotation, dt_unit),
        dt_norm,
    ))
}

/// The measured pairs of `first[k]` and `second[k]` with their weights (1 without weights):
/// what a weighted DLT sums over (a point not measured, or of weight 0, is left out).
pub(crate) fn weighted_pairs<'a, T>(
    first: &'a [T],
    second: &'a [Option<Vec3>],
    weights: Option<&'a [f64]>,
) -> impl Iterator<Item = (&'a T, &'a Vec3, f64)> + Clone + 'a {
    let weight = move |k: usize| weights.map_or(1.0, |w| w[k]);
    first
        .iter()
        .zip(second)
        .enumerate()
        .filter(move |(k, _)| weight(*k) > 0.0)
        .filter_map(move |(k, (a, b))| b.as_ref().map(|b| (a, b, weight(k))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_checks_name_what_is_wrong() {
        let p = Vec3::new(0.1, 0.2, 1.0);
        assert_eq!(
            check_pairs(7, 6, "points in the third view", 7),
            Err(GeometryError::CountMismatch {
                what: "points in the third view",
                expected: 7,
                got: 6
            })
        );
        assert!(matches!(
            check_pairs(6, 6, "x", 7),
            Err(GeometryError::TooFewPoints { needed: 7, got: 6 })
        ));
        assert!(check_finite(&[p, Vec3::new(1.0, 0.0, 0.0)], "x").is_err());
        assert!(check_weights(&[1.0, -1.0], 2).is_err());
        assert!(check_weights(&[1.0], 2).is_err());
        let second = [Some(p), None, Some(-p)];
        assert_eq!(check_measured(&second, 3, None, Depth::NonZero, 2), Ok(2));
        assert!(check_measured(&second, 3, None, Depth::Positive, 2).is_err());
        let w = [1.0, 1.0, 0.0];
        assert!(matches!(
            check_measured(&second, 3, Some(&w), Depth::NonZero, 2),
            Err(GeometryError::TooFewPoints { needed: 2, got: 1 })
        ));
    }
}
