//! A setting out of range.

use thiserror::Error;

/// A setting out of range: the field (as a scenario table names it) and why.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {reason}")]
pub struct SettingError {
    /// The field (`search_half_px`, `blur_sigma_px`, …).
    pub field: &'static str,
    /// What is wrong with its value.
    pub reason: String,
}

/// `Err(SettingError)` for `field` with `reason`.
pub(crate) fn invalid<T>(field: &'static str, reason: String) -> Result<T, SettingError> {
    Err(SettingError { field, reason })
}
