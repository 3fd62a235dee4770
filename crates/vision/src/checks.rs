//! Checks of settings fields: each returns the field's name and why it is wrong.

/// A field's error: its name and the reason.
pub(crate) type FieldError = (&'static str, String);

/// `x` is positive and finite.
pub(crate) fn positive(name: &'static str, x: f64) -> Result<(), FieldError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err((name, format!("must be positive and finite (got {x})")))
    }
}

/// `x` is non-negative and finite.
pub(crate) fn non_negative(name: &'static str, x: f64) -> Result<(), FieldError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err((name, format!("must be non-negative and finite (got {x})")))
    }
}

/// `x` is in [lo, hi].
pub(crate) fn within(name: &'static str, x: f64, lo: f64, hi: f64) -> Result<(), FieldError> {
    if (lo..=hi).contains(&x) {
        Ok(())
    } else {
        Err((name, format!("must be in [{lo}, {hi}] (got {x})")))
    }
}

/// The count `n` is in lo..=hi.
pub(crate) fn count(name: &'static str, n: usize, lo: usize, hi: usize) -> Result<(), FieldError> {
    if (lo..=hi).contains(&n) {
        Ok(())
    } else {
        Err((name, format!("must be {lo} to {hi} (got {n})")))
    }
}
