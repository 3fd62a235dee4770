//! What Methods 2 and 3 share with the trifocal law: the reference view of Algorithm 1, the
//! online estimation of T(t) among F*, Fc and Fd (eq. 3), its sign (cheirality) and its
//! normalization (eq. 18, 24–25).

use crate::{
    ReferenceView, ReferenceViewParams, SetupContext, SetupError, StepError, TensorFeatures,
};
use geometry::{Mat3, TensorEstimator, Vec3};

/// The reference view and the tensor estimator, with the last normalized tensor.
#[derive(Debug, Clone)]
pub(crate) struct TensorTracker {
    pub reference: ReferenceView,
    estimator: TensorEstimator,
    last: Option<TensorFeatures>,
}

impl TensorTracker {
    /// Algorithm 1 on the images of `ctx`, then the estimator of T(t) for that reference view.
    pub fn new(
        ctx: &SetupContext,
        params: &ReferenceViewParams,
        warm_start: bool,
    ) -> Result<Self, SetupError> {
        let reference = ReferenceView::generate(ctx.camera, ctx.initial, ctx.desired, params)?;
        let mut estimator = TensorEstimator::new(&reference.reference, &reference.desired)?;
        estimator.warm_start = warm_start;
        // At the first step the current view is the initial one, where T(0) = T* (eq. 15).
        estimator.set_prior(&reference.initial_tensor);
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
