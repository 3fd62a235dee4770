//! The adaptive trifocal-tensor law of Zhang, Chaumette and Chen (2019, §5.1):
//!
//! ω = −k2 LQ⁺ eQ                                  (eq. 35, LQ of eq. 34)
//! v = (1 / dR*(l1)) (−k1 eT − d̂* [T(1l)]× ω)       (eq. 35)
//! d̂*' = k3 eTᵀ [T(1l)]× ω                          (eq. 36, integrated over each period)
//!
//! with eT, eQ the errors of Algorithm 2 (eq. 31) on the normalized tensors (eq. 25) estimated
//! each step from the current, desired and reference images (eq. 3).

use crate::features::{ErrorSelection, TensorFeatures};
use crate::reference::{ReferenceView, ReferenceViewParams};
use crate::{Controller, Measurement, SetupError, Status, Step, StepError};
use geometry::{skew, Camera, RobustParams, RobustTensorEstimator, Twist, Vec3};
use serde::{Deserialize, Serialize};

/// Gains and options of the trifocal law: the `[trifocal]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrifocalParams {
    /// Translation gain k1 (eq. 35), m/s per unit of eT.
    pub k1: f64,
    /// Rotation gain k2 (eq. 35), 1/s.
    pub k2: f64,
    /// Adaptation gain k3 (eq. 36).
    pub k3: f64,
    /// Initial estimate d̂*(0) of the distance d* = ‖dt*‖ (metres).
    pub d_hat0: f64,
    /// The task is converged when ‖[eT; eQ]‖ falls below this.
    pub stop_error: f64,
    /// Warm-start the tensor estimation with the previous step's tensor.
    pub warm_start: bool,
    /// Estimate the tensor with the M-estimator of `geometry::robust` (IRLS warm-started at the
    /// previous tensor), which ignores mismatched or swapped points; off, the plain linear
    /// estimate of eq. (3).
    pub robust: bool,
    /// Placement of the reference view (Algorithm 1).
    pub reference: ReferenceViewParams,
}

impl Default for TrifocalParams {
    fn default() -> Self {
        TrifocalParams {
            k1: 0.15,
            k2: 0.5,
            k3: 1.0,
            d_hat0: 0.4,
            stop_error: 2e-5,
            warm_start: true,
            robust: true,
            reference: Default::default(),
        }
    }
}

impl TrifocalParams {
    pub fn validate(&self) -> Result<(), SetupError> {
        let positive = |name: &'static str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(SetupError::Parameter {
                    name,
                    reason: format!("must be positive and finite (got {x})"),
                })
            }
        };
        positive("k1", self.k1)?;
        positive("k2", self.k2)?;
        positive("stop_error", self.stop_error)?;
        if !(self.k3.is_finite() && self.k3 >= 0.0) {
            return Err(SetupError::Parameter {
                name: "k3",
                reason: format!("must be non-negative (got {})", self.k3),
            });
        }
        if !self.d_hat0.is_finite() {
            return Err(SetupError::Parameter {
                name: "d_hat0",
                reason: "must be finite".into(),
            });
        }
        Ok(())
    }
}

/// The paper's controller: tensor estimation, features, Algorithm 2 and the adaptive law.
#[derive(Debug, Clone)]
pub struct AdaptiveTrifocalLaw {
    params: TrifocalParams,
    reference: ReferenceView,
    estimator: RobustTensorEstimator,
    selection: ErrorSelection,
    d_hat: f64,
    error: [f64; 9],
    last: Option<TensorFeatures>,
    notes: Vec<String>,
}

impl AdaptiveTrifocalLaw {
    /// Builds the reference view (Algorithm 1) from the initial and desired images (normalized
    /// coordinates, eq. 2) and chooses the errors (Algorithm 2).
    pub fn new(
        camera: &Camera,
        initial: &[Vec3],
        desired: &[Vec3],
        params: &TrifocalParams,
    ) -> Result<Self, SetupError> {
        params.validate()?;
        let reference = ReferenceView::generate(camera, initial, desired, &params.reference)?;
        Self::with_reference(reference, params)
    }

    /// The law on a reference view built elsewhere (e.g. from real points, §6.2.1).
    pub fn with_reference(
        reference: ReferenceView,
        params: &TrifocalParams,
    ) -> Result<Self, SetupError> {
        params.validate()?;
        let selection = ErrorSelection::choose(&reference.desired_features, &reference.dr_star())?;
        let mut estimator = RobustTensorEstimator::new(
            &reference.reference,
            &reference.desired,
            RobustParams::default(),
        )?;
        estimator.estimator_mut().warm_start = params.warm_start;
        // At the first step the current view is the initial one, where T(0) = T* (eq. 15).
        estimator.set_prior(&reference.initial_tensor);
        let mut notes = reference.report.notes.clone();
        notes.push(format!(
            "Algorithm 2: eT from T(1{}), eQ from Q(1{}) and Q(2{})",
            selection.l + 1,
            selection.l1 + 1,
            selection.l2 + 1
        ));
        Ok(AdaptiveTrifocalLaw {
            params: params.clone(),
            reference,
            estimator,
            selection,
            d_hat: params.d_hat0,
            error: [0.0; 9],
            last: None,
            notes,
        })
    }

    pub fn reference(&self) -> &ReferenceView {
        &self.reference
    }

    pub fn selection(&self) -> ErrorSelection {
        self.selection
    }

    /// The normalized features of the last successful step.
    pub fn last_features(&self) -> Option<&TensorFeatures> {
        self.last.as_ref()
    }

    pub fn params(&self) -> &TrifocalParams {
        &self.params
    }
}

impl Controller for AdaptiveTrifocalLaw {
    fn name(&self) -> &'static str {
        "trifocal"
    }

    fn step(&mut self, m: &Measurement, dt: f64) -> Result<Step, StepError> {
        if m.points.len() != self.estimator.len() {
            return Err(StepError::WrongCount {
                expected: self.estimator.len(),
                got: m.points.len(),
            });
        }
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(StepError::NonFinite("dt"));
        }
        // Eq. (3) on (m*, m_c, m_d), then sign, eq. (18) and eq. (25).
        let raw = if self.params.robust {
            self.estimator.estimate_robust(m.points)?
        } else {
            self.estimator.estimate(m.points)?
        };
        let dr_star = self.reference.dr_star();
        let f = TensorFeatures::from_estimate(
            &raw,
            &dr_star,
            &self.reference.sign_test,
            m.points,
            self.last.as_ref(),
        )?;
        let sel = self.selection;
        let (et, eq) = sel.errors(&f, &self.reference.desired_features);
        // ω = −k2 (LQᵀLQ)⁻¹ LQᵀ eQ; LQᵀLQ is positive definite (Property 1).
        let lq = sel.interaction_q(&f);
        let chol = (lq.transpose() * lq).cholesky().ok_or_else(|| {
            StepError::Degenerate("LQᵀLQ is not positive definite (Property 1 violated)".into())
        })?;
        let w = -self.params.k2 * chol.solve(&(lq.transpose() * eq));
        let t1l = f.t_col(0, sel.l);
        let t_cross_w = skew(&t1l) * w;
        let v = (-self.params.k1 * et - self.d_hat * t_cross_w) / dr_star[(sel.l, 0)];
        let twist = Twist::new(v, w);
        if !twist.is_finite() {
            return Err(StepError::NonFinite("twist"));
        }
        // Eq. (36), integrated over the control period.
        self.d_hat += dt * self.params.k3 * et.dot(&t_cross_w);
        self.error[..3].copy_from_slice(et.as_slice());
        self.error[3..].copy_from_slice(eq.as_slice());
        self.last = Some(f);
        let error_norm = (et.norm_squared() + eq.norm_squared()).sqrt();
        let status = if error_norm < self.params.stop_error {
            Status::Converged
        } else {
            Status::Running
        };
        Ok(Step {
            twist,
            error_norm,
            status,
        })
    }

    fn error(&self) -> &[f64] {
        &self.error
    }

    fn distance_estimate(&self) -> Option<f64> {
        Some(self.d_hat)
    }

    fn notes(&self) -> &[String] {
        &self.notes
    }

    fn point_weights(&self) -> Option<&[f64]> {
        self.params.robust.then(|| self.estimator.weights())
    }
}
