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

/// `x` is positive and finite.
pub(crate) fn positive(field: &'static str, x: f64) -> Result<(), SettingError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        invalid(field, format!("must be positive and finite (got {x})"))
    }
}

/// `x` is non-negative and finite.
pub(crate) fn non_negative(field: &'static str, x: f64) -> Result<(), SettingError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        invalid(field, format!("must be non-negative and finite (got {x})"))
    }
}

/// `x` is in [lo, hi].
pub(crate) fn within(field: &'static str, x: f64, lo: f64, hi: f64) -> Result<(), SettingError> {
    if (lo..=hi).contains(&x) {
        Ok(())
    } else {
        invalid(
            field,
            format!("must be in [{lo}, {hi}] (got {})", geometry::Num(x)),
        )
    }
}

/// `x` is in `interval` (open or closed at either end).
pub(crate) fn in_interval(
    field: &'static str,
    x: f64,
    interval: geometry::Interval,
) -> Result<(), SettingError> {
    interval.check(x).or_else(|reason| invalid(field, reason))
}

/// The count `n` is in lo..=hi.
pub(crate) fn count(
    field: &'static str,
    n: usize,
    lo: usize,
    hi: usize,
) -> Result<(), SettingError> {
    if (lo..=hi).contains(&n) {
        Ok(())
    } else {
        invalid(field, format!("must be {lo} to {hi} (got {n})"))
    }
}
