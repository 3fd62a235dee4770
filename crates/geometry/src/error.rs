//! Why a geometric estimate could not be computed.

use thiserror::Error;

/// Why a geometric estimate could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeometryError {
    /// Fewer point correspondences than the estimate needs.
    #[error("need at least {needed} point correspondences, got {got}")]
    TooFewPoints {
        /// The fewest the estimate needs.
        needed: usize,
        /// How many were given (measured, with a positive weight).
        got: usize,
    },
    /// Two lists that must pair up point by point do not have the same length.
    #[error("{got} {what}, expected {expected}")]
    CountMismatch {
        /// What the second list holds (`points in the third view`, `weights`, …).
        what: &'static str,
        /// The length of the list it must match.
        expected: usize,
        /// Its length.
        got: usize,
    },
    /// The configuration does not determine the estimate.
    #[error("degenerate configuration: {reason}")]
    Degenerate {
        /// What is degenerate.
        reason: String,
    },
    /// An input or a result is not finite.
    #[error("non-finite input or result in {what}")]
    NonFinite {
        /// Where.
        what: &'static str,
    },
}
