//! Why a controller could not be built, why a step could not be computed, and why a method or
//! a parameter table is not valid.

use geometry::GeometryError;
use thiserror::Error;

/// Why a step could not be computed. The caller must then command a zero twist.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StepError {
    /// Fewer measured points than the law needs.
    #[error("{got} points measured, the method needs at least {needed}")]
    TooFewPoints {
        /// The fewest the law needs.
        needed: usize,
        /// How many were measured.
        got: usize,
    },
    /// The measurement does not have one entry per point of the set-up.
    #[error("expected {expected} points, got {got}")]
    WrongCount {
        /// Points of the set-up.
        expected: usize,
        /// Entries in the measurement.
        got: usize,
    },
    /// The law's own computation is degenerate at this step.
    #[error("{reason}")]
    Degenerate {
        /// What is degenerate.
        reason: String,
    },
    /// A value of the step is not finite.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Where.
        what: &'static str,
    },
    /// The estimate the law depends on failed (as a step reports it: `5 points measured, the
    /// method needs at least 6`).
    #[error("{}", step_message(.0))]
    Geometry(#[from] GeometryError),
}

/// A geometric failure in the words of a control step.
fn step_message(e: &GeometryError) -> String {
    match e {
        GeometryError::TooFewPoints { needed, got } => {
            format!("{got} points measured, the method needs at least {needed}")
        }
        GeometryError::Degenerate { reason } => reason.clone(),
        GeometryError::NonFinite { what } => format!("non-finite value in {what}"),
        other => other.to_string(),
    }
}

/// Why a controller could not be built from the initial and desired images.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SetupError {
    /// A geometric estimate of the set-up failed.
    #[error("{0}")]
    Geometry(#[from] GeometryError),
    /// A parameter of the method is out of range.
    #[error("invalid parameter {name}: {reason}")]
    Parameter {
        /// The parameter's field name.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// The images or the set-up do not allow the method.
    #[error("{reason}")]
    Degenerate {
        /// Why.
        reason: String,
    },
}

/// A name that is not in the method registry.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown method {name:?} (known: {known})")]
pub struct UnknownMethod {
    /// The name asked for.
    pub name: String,
    /// The registered names, comma-separated.
    pub known: String,
}

/// An invalid field of a method's parameter table.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {reason}")]
pub struct ParamError {
    /// The table and the field, as a scenario names them (`[trifocal] k1`).
    pub field: String,
    /// Why the value is invalid.
    pub reason: String,
}

/// A positive parameter up to [`geometry::MAX_PARAMETER`], else a parameter error naming it.
pub(crate) fn positive(name: &'static str, x: f64) -> Result<(), SetupError> {
    bounded(
        name,
        x,
        geometry::Interval::positive(geometry::MAX_PARAMETER),
    )
}

/// A parameter in `interval`, else a parameter error naming it.
pub(crate) fn bounded(
    name: &'static str,
    x: f64,
    interval: geometry::Interval,
) -> Result<(), SetupError> {
    interval
        .check(x)
        .map_err(|reason| SetupError::Parameter { name, reason })
}
