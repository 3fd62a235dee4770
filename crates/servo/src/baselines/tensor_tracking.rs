//! What Methods 2 and 3 share with the trifocal law: the reference view of Algorithm 1, the
//! online estimation of T(t) among F*, Fc and Fd (eq. 3; on a planar target, where eq. 3 is
//! degenerate, the homography-synthesised tensor of [`PlanarTensorEstimator`]), its sign
//! (cheirality) and its normalization (eq. 18, 24–25).

use crate::{
    ReferenceView, ReferenceViewParams, Route, SetupContext, SetupError, StepError, TensorFeatures,
};
use geometry::{
    GeometryError, Mat3, PlanarTensorEstimator, TensorEstimator, TrifocalTensor, Vec3,
    WeightedTensorEstimator,
};

/// The reference view and the tensor estimator, with the last normalized tensor.
#[derive(Debug, Clone)]
pub(crate) struct TensorTracker {
    pub reference: ReferenceView,
    estimator: Estimator,
    last: Option<TensorFeatures>,
}

/// Eq. (3), or the homography-synthesised tensor on the planar route.
#[derive(Debug, Clone)]
enum Estimator {
    Linear(TensorEstimator),
    Planar(PlanarTensorEstimator),
}

impl Estimator {
    fn len(&self) -> usize {
        match self {
            Estimator::Linear(e) => e.len(),
            Estimator::Planar(e) => e.len(),
        }
    }

    fn estimate(&mut self, current: &[Option<Vec3>]) -> Result<TrifocalTensor, GeometryError> {
        match self {
            Estimator::Linear(e) => e.estimate(current),
            Estimator::Planar(e) => e.estimate(current),
        }
    }
}

impl TensorTracker {
    /// Algorithm 1 on the images of `ctx`, then the estimator of T(t) for that reference view.
    pub fn new(
        ctx: &SetupContext,
        params: &ReferenceViewParams,
        warm_start: bool,
    ) -> Result<Self, SetupError> {
        let reference = ReferenceView::generate(ctx.camera, ctx.initial, ctx.desired, params)?;
        let estimator = if reference.report.route == Route::Planar {
            // Exact with either solution of the planar decomposition: no third view needed.
            Estimator::Planar(PlanarTensorEstimator::new(
                &reference.reference,
                &reference.desired,
                &reference.desired_from_reference,
            )?)
        } else {
            let mut e = TensorEstimator::new(&reference.reference, &reference.desired)?;
            e.warm_start = warm_start;
            // At the first step the current view is the initial one, where T(0) = T* (eq. 15).
            e.set_prior(&reference.initial_tensor);
            Estimator::Linear(e)
        };
        Ok(TensorTracker {
            reference,
            estimator,
            last: None,
        })
    }

    pub fn len(&self) -> usize {
        self.estimator.len()
    }

    /// dR*, the rotation of F* in Fd.
    pub fn dr_star(&self) -> Mat3 {
        self.reference.dr_star()
    }

    /// The normalized tensors T and Q (eq. 25) from the current image.
    pub fn features(&mut self, current: &[Option<Vec3>]) -> Result<TensorFeatures, StepError> {
        let raw = self.estimator.estimate(current)?;
        let f = TensorFeatures::from_estimate(
            &raw,
            &self.reference.dr_star(),
            &self.reference.sign_test,
            current,
            self.last.as_ref(),
        )?;
        self.last = Some(f);
        Ok(f)
    }
}
