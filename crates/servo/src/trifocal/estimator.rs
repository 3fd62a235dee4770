//! The estimators of T(t) a law runs, each inside the M-estimator of `geometry::robust`.

use crate::{ReferenceView, SetupError, StepError};
use geometry::{
    ConstrainedTensorEstimator, PlanarTensorEstimator, RobustParams, RobustTensorEstimator,
    TrifocalTensor, Vec3, WeightedTensorEstimator,
};

/// The estimator a law runs.
#[derive(Debug, Clone)]
pub(super) enum Estimator {
    /// Eq. (3), plain or with the M-estimator of `geometry::robust`.
    Linear(RobustTensorEstimator),
    /// Eq. (3) restricted to eq. (1), plain or with the same M-estimator.
    Constrained(RobustTensorEstimator<ConstrainedTensorEstimator>),
    /// `linear` on a planar target: the homography-synthesised tensor (eq. 3 is degenerate there).
    Planar(RobustTensorEstimator<PlanarTensorEstimator>),
}

/// `body` with `e` bound to the estimator inside whichever variant `estimator` is.
macro_rules! on_each {
    ($estimator:expr, $e:ident => $body:expr) => {
        match $estimator {
            Estimator::Linear($e) => $body,
            Estimator::Constrained($e) => $body,
            Estimator::Planar($e) => $body,
        }
    };
}

impl Estimator {
    pub(super) fn len(&self) -> usize {
        on_each!(self, e => e.len())
    }

    pub(super) fn estimate(
        &mut self,
        points: &[Option<Vec3>],
        robust: bool,
    ) -> Result<TrifocalTensor, StepError> {
        Ok(on_each!(self, e => if robust {
            e.estimate_robust(points)?
        } else {
            e.estimate(points)?
        }))
    }

    /// The weights of the robust estimate, if it ran.
    pub(super) fn weights(&self) -> Option<&[f64]> {
        on_each!(self, e => Some(e.weights()))
    }
}

/// The M-estimator around an estimator of T(t) on the points of `reference`, started from T*
/// (eq. 15: the current view is the initial one at the first step).
pub(super) fn robust<E: WeightedTensorEstimator>(
    estimator: E,
    reference: &ReferenceView,
) -> Result<RobustTensorEstimator<E>, SetupError> {
    let mut e = RobustTensorEstimator::with_estimator(
        estimator,
        &reference.reference,
        &reference.desired,
        RobustParams::default(),
    )?;
    e.set_previous(&reference.initial_tensor);
    Ok(e)
}
