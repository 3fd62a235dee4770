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

/// A text file the user gave (points, poses): a file that cannot be opened is [`Failure::Io`]
/// unless it does not exist; a file that is not UTF-8 is bad input ([`Failure::Input`], exit
/// code 2), like a scenario that is not.
pub fn read_text(file: &Path) -> Result<String, Failure> {
    let bytes = std::fs::read(file).map_err(|e| {
        let failure = anyhow!("cannot read {}: {}", file.display(), io_reason(&e));
        if matches!(
            e.kind(),
            std::io::ErrorKind::NotFound | std::io::ErrorKind::IsADirectory
        ) {
            Failure::Input(failure)
        } else {
            Failure::Io(failure)
        }
    })?;
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..offset]
            .iter()
            .filter(|b| **b == b'\n')
            .count();
        Failure::Input(anyhow!(
            "{}: not UTF-8 text (line {line}, byte {offset})",
            file.display()
        ))
    })
}

/// Why a file could not be read, in words and once (not "Is a directory (os error 21)").
pub fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "file not found".into(),
        std::io::ErrorKind::PermissionDenied => "permission denied".into(),
        std::io::ErrorKind::IsADirectory => "is a directory".into(),
        kind => kind.to_string(),
    }
}
