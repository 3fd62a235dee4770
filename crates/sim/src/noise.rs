//! Measurement noise: independent zero-mean Gaussian noise on each pixel coordinate (the
//! robustness study of §6.2.1 adds such noise to the image points), drawn from a seeded ChaCha8
//! generator so that a run is reproducible from its seed. Its standard deviation is a
//! [`PixelSigma`], checked once where it is read.

use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use std::fmt;
use thiserror::Error;

/// The standard deviation of the pixel noise (pixels): finite and ≥ 0 by construction.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Default, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct PixelSigma(f64);

/// A pixel noise standard deviation that is negative or not finite.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[error("must be in [0, {MAX_PIXEL_SIGMA}] (got {})", geometry::Num(*got))]
pub struct PixelSigmaError {
    /// The value given.
    pub got: f64,
}

/// Largest pixel noise (standard deviation, pixels) a scenario or a study may ask for.
pub const MAX_PIXEL_SIGMA: f64 = 1000.0;

impl PixelSigma {
    /// Exact measurements.
    pub const ZERO: PixelSigma = PixelSigma(0.0);

    /// `px` pixels, if it lies in [0, [`MAX_PIXEL_SIGMA`]].
    ///
    /// ```
    /// use sim::{PixelNoise, PixelSigma};
    ///
    /// let sigma = PixelSigma::new(0.5).unwrap();
    /// assert_eq!(sigma.to_string(), "0.5");
    /// assert_eq!(
    ///     PixelSigma::new(-1.0).unwrap_err().to_string(),
    ///     "must be in [0, 1000] (got -1)"
    /// );
    /// // Seeded: the same seed draws the same noise.
    /// let p = nalgebra::Vector2::new(100.0, 200.0);
    /// let (mut a, mut b) = (PixelNoise::new(sigma, 7), PixelNoise::new(sigma, 7));
    /// assert_eq!(a.perturb(&p), b.perturb(&p));
    /// ```
    pub const fn new(px: f64) -> Result<PixelSigma, PixelSigmaError> {
        if px >= 0.0 && px <= MAX_PIXEL_SIGMA {
            Ok(PixelSigma(px))
        } else {
            Err(PixelSigmaError { got: px })
        }
    }

    /// The standard deviation in pixels.
    pub fn px(self) -> f64 {
        self.0
    }
}

impl TryFrom<f64> for PixelSigma {
    type Error = PixelSigmaError;
    fn try_from(px: f64) -> Result<Self, Self::Error> {
        PixelSigma::new(px)
    }
}

impl From<PixelSigma> for f64 {
    fn from(s: PixelSigma) -> f64 {
        s.0
    }
}

impl fmt::Display for PixelSigma {
    /// The number of pixels, as `f64` displays it.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

/// The `[noise]` table of a scenario: Gaussian noise added to every measured pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseSettings {
    /// Standard deviation of the noise on each pixel coordinate; 0 = exact.
    pub pixel_sigma: PixelSigma,
    /// Seed of the noise generator (ChaCha8).
    pub seed: u64,
}

impl Default for NoiseSettings {
    fn default() -> Self {
        NoiseSettings {
            pixel_sigma: PixelSigma::ZERO,
            seed: 1,
        }
    }
}

/// A stream of pixel noise. Two normal draws (u, then v) are consumed per point per image,
/// whether or not the point is visible, so the noise of a point does not depend on the others.
#[derive(Debug, Clone)]
pub struct PixelNoise {
    normal: Option<Normal<f64>>,
    rng: ChaCha8Rng,
}

impl PixelNoise {
    /// Noise of standard deviation `sigma` (zero: exact measurements) from `seed`.
    pub fn new(sigma: PixelSigma, seed: u64) -> Self {
        PixelNoise {
            normal: (sigma.px() > 0.0)
                .then(|| Normal::new(0.0, sigma.px()).ok())
                .flatten(),
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The standard deviation (pixels).
    pub fn sigma(&self) -> f64 {
        self.normal.as_ref().map_or(0.0, |n| n.std_dev())
    }

    /// A measured pixel: the true pixel plus noise.
    #[inline]
    pub fn perturb(&mut self, pixel: &Vector2<f64>) -> Vector2<f64> {
        match &self.normal {
            Some(n) => Vector2::new(
                pixel.x + n.sample(&mut self.rng),
                pixel.y + n.sample(&mut self.rng),
            ),
            None => *pixel,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sigma_is_checked_once_and_prints_as_its_pixels() {
        assert_eq!(PixelSigma::new(0.5).unwrap().px(), 0.5);
        assert_eq!(PixelSigma::new(0.5).unwrap().to_string(), "0.5");
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let e = PixelSigma::new(bad).unwrap_err();
            assert!(e.to_string().starts_with("must be in [0, 1000]"), "{e}");
        }
        let json = serde_json::to_string(&PixelSigma::new(1.0).unwrap()).unwrap();
        assert_eq!(json, "1.0");
        assert!(serde_json::from_str::<PixelSigma>("-1.0").is_err());
    }
}
