//! What the commands read besides their flags: the scenario (a file or a built-in) and the noise
//! settings of `simulate` and `compare`, with the flags overriding the scenario's `[noise]`
//! table; the image sequence of `track` and `replay`; users' text files (points, poses).

use crate::Failure;
use anyhow::anyhow;
use nalgebra::Vector2;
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

/// The image sequence flags `track` and `replay` share.
#[derive(Debug, clap::Args)]
pub struct SequenceArgs {
    /// The images: files in order, globs (quoted: 'frames/*.png') or a printf pattern
    /// (image.%04d.pgm, with --first/--last).
    #[arg(required = true, value_name = "IMAGES")]
    pub images: Vec<String>,
    /// First number of a printf pattern (default: 0, or 1 when there is no image 0).
    #[arg(long, value_name = "N")]
    pub first: Option<u64>,
    /// Last number of a printf pattern (default: the last before a missing number).
    #[arg(long, value_name = "N")]
    pub last: Option<u64>,
}

impl SequenceArgs {
    /// The sequence the flags name; a bad pattern or a missing file is bad input.
    pub fn open(&self) -> Result<vision::ImageSequence, Failure> {
        vision::ImageSequence::from_inputs(&self.images, self.first, self.last)
            .map_err(|e| Failure::Input(e.into()))
    }
}

/// `u,v` (or `u v`) per line; `#` starts a comment; a first line that is not numbers is a header.
pub(crate) fn read_points(file: &Path) -> Result<Vec<Vector2<f64>>, Failure> {
    let text = read_text(file)?;
    let mut points = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .collect();
        let numbers: Option<Vec<f64>> = fields
            .iter()
            .map(|f| f.parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect();
        match numbers.as_deref() {
            Some([u, v]) => points.push(Vector2::new(*u, *v)),
            None if points.is_empty() && i == 0 => {} // a header
            _ => {
                return Err(Failure::Input(anyhow!(
                    "{}: line {}: expected two numbers `u,v` (got `{line}`)",
                    file.display(),
                    i + 1
                )))
            }
        }
    }
    if points.is_empty() {
        return Err(Failure::Input(anyhow!("{}: no points", file.display())));
    }
    Ok(points)
}
