//! What `simulate` and `compare` both read: the scenario (a file or a built-in) and the noise
//! settings, with the flags overriding the scenario's `[noise]` table.

use crate::Failure;
use anyhow::anyhow;
use sim::{PixelSigma, RunOptions, Scenario};
use std::path::Path;

/// Loads the scenario (the default built-in when None) and the run options; bad input is
/// [`Failure::Input`].
pub fn scenario_and_options(
    scenario: Option<&Path>,
    noise_px: Option<f64>,
    seed: Option<u64>,
) -> Result<(Scenario, RunOptions), Failure> {
    let scenario = match scenario {
        Some(arg) => Scenario::from_path_or_builtin(arg),
        None => Scenario::default_builtin(),
    }
    .map_err(|e| Failure::Input(e.into()))?;
    let pixel_sigma = match noise_px {
        Some(px) => PixelSigma::new(px).map_err(|e| Failure::Input(anyhow!("--noise-px: {e}")))?,
        None => scenario.noise.pixel_sigma,
    };
    let seed = seed.unwrap_or(scenario.noise.seed);
    Ok((scenario, RunOptions::new(pixel_sigma, seed)))
}
