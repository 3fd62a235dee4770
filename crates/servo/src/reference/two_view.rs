//! `[trifocal.reference] two_view`: how Algorithm 1's step 2 gets dRi and the unit dti from the
//! initial and desired images on the general route: the paper's linear estimate of the
//! essential matrix (eq. 65) and its decomposition, or that decomposition refined by
//! Levenberg–Marquardt on the Sampson distance ([`geometry::refine_two_view`]; not in the paper).

use crate::SetupError;
use geometry::{refine_two_view, EssentialDecomposition, Vec3};
use serde::{Deserialize, Serialize};

/// The two-view estimator of Algorithm 1, step 2 (general route): `[trifocal.reference]
/// two_view`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TwoViewEstimator {
    /// The paper's: the linear estimate of eq. (65) and its decomposition.
    #[default]
    Linear,
    /// The linear decomposition refined by Levenberg–Marquardt on the Sampson distance (the
    /// first-order geometric error) over dRi ∈ SO(3) and the direction of dti.
    Refined,
}

impl TwoViewEstimator {
    /// The name in scenarios, summaries and notes (`linear`, `refined`).
    pub fn name(self) -> &'static str {
        match self {
            TwoViewEstimator::Linear => "linear",
            TwoViewEstimator::Refined => "refined",
        }
    }

    /// dRi and the unit dti by this estimator from the linear decomposition `linear`; with
    /// `refined`, a note gives the RMS Sampson distance (pixels, `pixel_scale` px per normalized
    /// unit) before and after.
    pub(super) fn apply(
        self,
        linear: EssentialDecomposition,
        initial: &[Vec3],
        desired: &[Vec3],
        pixel_scale: f64,
        notes: &mut Vec<String>,
    ) -> Result<EssentialDecomposition, SetupError> {
        if self == TwoViewEstimator::Linear {
            return Ok(linear);
        }
        let fit = refine_two_view(&linear, initial, desired)?;
        let turn = geometry::thetau_of(&(linear.rotation.inverse() * fit.pose.rotation)).norm();
        notes.push(format!(
            "two_view = \"refined\" (not the paper's linear eq. 65): dRi and dti refined by Levenberg–Marquardt \
             on the Sampson distance, RMS {:.3} px → {:.3} px (the lowest of {} descents, {}: {} iterations{}); \
             dRi turned by {:.2}°, dti by {:.2}°",
            pixel_scale * fit.rms_before,
            pixel_scale * fit.rms_after,
            geometry::REFINE_STARTS + 1,
            match fit.start {
                0 => "from the linear estimate".to_string(),
                k => format!("from start {k}, dRi with another dti"),
            },
            fit.iterations,
            if fit.converged { "" } else { " (iteration cap)" },
            turn.to_degrees(),
            linear.translation.angle(&fit.pose.translation).to_degrees()
        ));
        Ok(fit.pose)
    }
}
