//! The third view of the planar route: which of the decomposition's two solutions is the scene.

use crate::{Measurement, ReferenceView, ReferenceViewParams, SetupError};
use geometry::{ConstrainedTensorEstimator, WeightedTensorEstimator};

/// The third view of the planar route ([`crate::Resolution::Unresolved`]): two views of
/// a plane leave two solutions (normal, motion) that explain them equally; a third one tells
/// them apart, since only the true plane explains every image of it by one pose. Each step, the
/// current image is fitted by the maximum-likelihood pose on the points of F* of each solution
/// ([`ConstrainedTensorEstimator`], warm-started); once one solution's mean squared reprojection
/// error is [`PLANE_CHECK_RATIO`] times the other's (and above the floor
/// [`PLANE_CHECK_FLOOR`]) for [`PLANE_CHECK_FRAMES`] frames in a row, the other one is the
/// scene: the law is rebuilt on it (d̂* kept) with the configured estimator. Until then T(t)
/// comes from the homography-synthesised estimator ([`PlanarTensorEstimator`]), which is exact
/// with either solution (the current image is an exact homography of the virtual one, m* being a
/// homography of m_d), so the servo converges whichever solution it started with.
#[derive(Debug, Clone)]
pub(super) struct PlaneCheck {
    /// The reference view of the other solution.
    pub(super) alternative: ReferenceView,
    /// The pose fits on the solution in use and on the other one.
    fits: [ConstrainedTensorEstimator; 2],
    /// Consecutive frames in which each solution explained the image clearly better.
    streak: [usize; 2],
    frames: usize,
}

/// How much smaller (mean squared reprojection error) the better solution must be.
pub const PLANE_CHECK_RATIO: f64 = 4.0;
/// The worse solution's RMS reprojection error must exceed this (normalized image units, about
/// 0.01 px at 700 px focal length): exact data leave both at rounding level at first.
pub const PLANE_CHECK_FLOOR: f64 = 1.5e-5;
/// Consecutive frames the test must hold (noise makes single frames unreliable).
pub const PLANE_CHECK_FRAMES: usize = 10;

/// The third view's decision: which solution (0 the one in use, 1 the other), after how many
/// frames, and both RMS reprojection errors (normalized image units).
pub(super) struct PlaneVerdict {
    pub(super) winner: usize,
    pub(super) frames: usize,
    pub(super) rms_winner: f64,
    pub(super) rms_other: f64,
}

impl PlaneCheck {
    /// The test for an unresolved planar reference view (none otherwise): the pose fits on both
    /// solutions, started from the initial pose of each.
    pub(super) fn new(
        reference: &ReferenceView,
        params: &ReferenceViewParams,
    ) -> Result<Option<Box<Self>>, SetupError> {
        if reference.alternative.is_none() {
            return Ok(None);
        }
        let alternative = reference.with_alternative(params).map(|mut a| {
            a.alternative = None;
            a
        })?;
        let fit = |r: &ReferenceView| {
            let mut e = ConstrainedTensorEstimator::new(
                &r.reference,
                &r.desired,
                &r.desired_from_reference,
            )?;
            e.set_prior(
                &r.desired_from_initial
                    .inverse()
                    .compose(&r.desired_from_reference),
            );
            Ok::<_, SetupError>(e)
        };
        Ok(Some(Box::new(PlaneCheck {
            fits: [fit(reference)?, fit(&alternative)?],
            alternative,
            streak: [0, 0],
            frames: 0,
        })))
    }

    /// One frame of the test: the verdict once one solution has explained the image clearly
    /// better for [`PLANE_CHECK_FRAMES`] frames in a row.
    pub(super) fn observe(&mut self, m: &Measurement) -> Option<PlaneVerdict> {
        let mut mse = [f64::NAN; 2];
        for (fit, e) in self.fits.iter_mut().zip(&mut mse) {
            if fit.estimate(m.points).is_ok() {
                *e = fit.rms().powi(2);
            } else {
                fit.reset();
            }
        }
        self.frames += 1;
        let floor = PLANE_CHECK_FLOOR * PLANE_CHECK_FLOOR;
        for k in 0..2 {
            let (mine, other) = (mse[k], mse[1 - k]);
            let clear = other > floor && other > PLANE_CHECK_RATIO * mine;
            self.streak[k] = if clear { self.streak[k] + 1 } else { 0 };
        }
        let winner = (0..2).find(|&k| self.streak[k] >= PLANE_CHECK_FRAMES)?;
        Some(PlaneVerdict {
            winner,
            frames: self.frames,
            rms_winner: mse[winner].sqrt(),
            rms_other: mse[1 - winner].sqrt(),
        })
    }
}
