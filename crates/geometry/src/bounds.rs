//! Bounds on numeric inputs, and numbers printed so that a huge one stays short.
//!
//! Every number a user gives (a scenario, a calibration file, a `serve` line, a study flag) is
//! checked against an [`Interval`] before it is used, so that a typo such as `fx = 1e308` is a
//! one-line error naming the field instead of an overflow, an infinite loop or NaN in a result.
//! The bounds are generous: they only exclude values no camera or robot has.

use std::fmt;

/// Largest image side (pixels) a camera, a renderer or a tracker accepts (16384, as the image
/// buffers of 16384² bytes still fit in memory).
pub const MAX_IMAGE_SIDE: u32 = 16384;
/// Largest focal length (pixels): 1e6 px is a 1,000× telephoto on a 16384-pixel sensor.
pub const MAX_FOCAL_PX: f64 = 1e6;
/// Largest magnitude of a lens-distortion coefficient (normalized units).
pub const MAX_DISTORTION_COEFFICIENT: f64 = 1e3;
/// Largest distance (metres) of a scene point, a camera position or a translation from the
/// origin of its frame.
pub const MAX_DISTANCE_M: f64 = 1e4;
/// Largest control gain, threshold or rate of a control law (SI units).
pub const MAX_PARAMETER: f64 = 1e6;

/// A range of admissible values: closed or open at each end.
///
/// ```
/// use geometry::Interval;
///
/// let gain = Interval::positive(1e6);
/// assert!(gain.check(0.5).is_ok());
/// assert_eq!(gain.check(0.0).unwrap_err(), "must be in (0, 1000000] (got 0)");
/// assert_eq!(gain.check(1e308).unwrap_err(), "must be in (0, 1000000] (got 1e308)");
/// assert_eq!(gain.check(f64::NAN).unwrap_err(), "must be in (0, 1000000] (got NaN)");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// The lower end.
    pub min: f64,
    /// The upper end.
    pub max: f64,
    /// Whether `min` itself is admissible.
    pub min_included: bool,
    /// Whether `max` itself is admissible.
    pub max_included: bool,
}

impl Interval {
    /// [min, max].
    pub const fn closed(min: f64, max: f64) -> Self {
        Interval {
            min,
            max,
            min_included: true,
            max_included: true,
        }
    }

    /// (0, max]: a positive value up to `max`.
    pub const fn positive(max: f64) -> Self {
        Interval {
            min: 0.0,
            max,
            min_included: false,
            max_included: true,
        }
    }

    /// [0, max].
    pub const fn non_negative(max: f64) -> Self {
        Interval::closed(0.0, max)
    }

    /// [−bound, bound].
    pub const fn symmetric(bound: f64) -> Self {
        Interval::closed(-bound, bound)
    }

    /// Whether `x` lies in the interval (NaN never does).
    pub fn contains(&self, x: f64) -> bool {
        let above = if self.min_included {
            x >= self.min
        } else {
            x > self.min
        };
        let below = if self.max_included {
            x <= self.max
        } else {
            x < self.max
        };
        above && below
    }

    /// `Ok` if `x` lies in the interval, else the reason: `must be in (0, 1e6] (got 1e308)`.
    pub fn check(&self, x: f64) -> Result<(), String> {
        if self.contains(x) {
            Ok(())
        } else {
            Err(format!("must be in {self} (got {})", Num(x)))
        }
    }
}

impl fmt::Display for Interval {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}{}, {}{}",
            if self.min_included { '[' } else { '(' },
            Num(self.min),
            Num(self.max),
            if self.max_included { ']' } else { ')' }
        )
    }
}

/// A number for a message: as Rust prints it when that is short, in `{:e}` form when it is huge
/// or tiny (`1e308` rather than 309 digits).
///
/// ```
/// use geometry::Num;
///
/// assert_eq!(Num(0.25).to_string(), "0.25");
/// assert_eq!(Num(1e308).to_string(), "1e308");
/// assert_eq!(Num(-4e-300).to_string(), "-4e-300");
/// assert_eq!(Num(f64::INFINITY).to_string(), "inf");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let a = x.abs();
        if x == 0.0 || !x.is_finite() || (1e-4..1e9).contains(&a) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// `text` with every number longer than 16 characters rewritten by [`Num`]: messages from
/// parsers that print a float in full (`floating point -0.0000…0049`, 300 digits of 1e308) stay
/// one short line.
///
/// ```
/// use geometry::short_numbers;
///
/// let long = format!("invalid type: floating point {}, expected u32", 1e300);
/// assert_eq!(short_numbers(&long), "invalid type: floating point 1e300, expected u32");
/// assert_eq!(short_numbers("line 12, column 3: 0.25"), "line 12, column 3: 0.25");
/// ```
pub fn short_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit() || c == '-' || c == '.') {
        out.push_str(&rest[..start]);
        let token = &rest[start..];
        let len = token
            .find(|c: char| !(c.is_ascii_digit() || "-.eE+".contains(c)))
            .unwrap_or(token.len());
        let (number, tail) = token.split_at(len.max(1));
        match number.parse::<f64>() {
            Ok(x) if number.len() > 16 => out.push_str(&Num(x).to_string()),
            _ => out.push_str(number),
        }
        rest = tail;
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn short_for_every_number(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            prop_assert!(Num(x).to_string().len() <= 24, "{}", Num(x));
            let parsed: f64 = Num(x).to_string().parse().unwrap();
            prop_assert!(parsed == x || (x.is_nan() && parsed.is_nan()));
        }

        #[test]
        fn short_numbers_keeps_text_and_shortens_numbers(x in any::<f64>(), word in "[a-df-z ,:]{0,12}") {
            let text = format!("{word}{x}{word}");
            let short = short_numbers(&text);
            prop_assert!(short.len() <= 2 * word.len() + 24, "{}", short);
            prop_assert!(short.starts_with(&word) && short.ends_with(&word));
        }

        #[test]
        fn check_agrees_with_contains(x in any::<f64>()) {
            let i = Interval::positive(MAX_PARAMETER);
            prop_assert_eq!(i.check(x).is_ok(), x > 0.0 && x <= MAX_PARAMETER);
        }
    }
}
