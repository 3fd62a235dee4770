//! Measurement noise: independent zero-mean Gaussian noise on each pixel coordinate (the
//! robustness study of §6.3 adds such noise to the image points), drawn from a seeded ChaCha8
//! generator so that a run is reproducible from its seed.

use crate::run::RunOptions;
use crate::simulator::Projection;
use geometry::{Camera, Vec3};
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// A stream of pixel noise. Two normal draws (u, then v) are consumed per point per image,
/// whether or not the point is visible, so the noise of a point does not depend on the others.
#[derive(Debug, Clone)]
pub struct PixelNoise {
    normal: Option<Normal<f64>>,
    rng: ChaCha8Rng,
}

impl PixelNoise {
    /// Noise of standard deviation `sigma` pixels (0 = exact measurements) from `seed`.
    /// Errors (with the reason) when `sigma` is negative or not finite.
    pub fn new(sigma: f64, seed: u64) -> Result<Self, String> {
        RunOptions::new(sigma, seed).map(|opts| PixelNoise::from_options(&opts))
    }

    /// The noise of validated run options.
    pub fn from_options(opts: &RunOptions) -> Self {
        let sigma = opts.pixel_sigma();
        PixelNoise {
            normal: (sigma > 0.0)
                .then(|| Normal::new(0.0, sigma).ok())
                .flatten(),
            rng: ChaCha8Rng::seed_from_u64(opts.seed()),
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

    /// Measures an image: the noisy normalized coordinates (eq. 2) of every point that is in
    /// front of the camera and inside the image, `None` for the others. `out` is overwritten
    /// and must have the length of `views`.
    pub fn measure(&mut self, camera: &Camera, views: &[Projection], out: &mut [Option<Vec3>]) {
        debug_assert_eq!(views.len(), out.len());
        for (view, m) in views.iter().zip(out.iter_mut()) {
            let pixel = self.perturb(&view.pixel);
            *m = view.in_image.then(|| camera.normalize(&pixel));
        }
    }

    /// Measures a reference image (initial or desired) in which every point is kept, even one
    /// outside the image; a point behind the camera has a meaningless pixel (scenario validation
    /// rules that out).
    pub fn measure_all(&mut self, camera: &Camera, views: &[Projection]) -> Vec<Vec3> {
        views
            .iter()
            .map(|v| camera.normalize(&self.perturb(&v.pixel)))
            .collect()
    }
}
