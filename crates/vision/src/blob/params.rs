//! The blob tracker's settings, what it measures, and why it cannot start.

use crate::error::{invalid, SettingError};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Which blobs to track: brighter or darker than their surroundings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Polarity {
    /// From each seed: the seed pixel's grey level against its surroundings (dark for
    /// detection without seeds).
    #[default]
    Auto,
    /// Bright blobs on a darker background (ViSP's white dots).
    Bright,
    /// Dark blobs on a brighter background (the paper's black dots).
    Dark,
}

/// Tracker settings (the `[tracker]` table of a scenario).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BlobTrackerParams {
    /// Least half size of the window in which a dot is searched when it is not where it was
    /// predicted, or lost (pixels); the window is at least 2.5 times the dot's extent and grows
    /// while the dot stays lost.
    pub search_half_px: u32,
    /// Width of the border added around a blob's pixels for the moments (pixels).
    pub border_px: u32,
    /// Smallest blob area (pixels).
    pub min_area_px: f64,
    /// The area may change by at most this factor from one measurement to the next.
    pub area_ratio: f64,
    /// The elongation √(λ₁/λ₂) of the second moments may change by at most this factor.
    pub shape_ratio: f64,
    /// Least difference between a blob's grey level and its surroundings'.
    pub min_contrast: f64,
    /// The blob's contrast to its surroundings may change by at most this factor from one
    /// measurement to the next.
    pub contrast_ratio: f64,
    /// Bright or dark blobs, or from each seed.
    pub polarity: Polarity,
}

impl Default for BlobTrackerParams {
    fn default() -> Self {
        BlobTrackerParams {
            search_half_px: 20,
            border_px: 2,
            min_area_px: 4.0,
            area_ratio: 2.0,
            shape_ratio: 2.0,
            min_contrast: 30.0,
            contrast_ratio: 2.0,
            polarity: Polarity::Auto,
        }
    }
}

impl BlobTrackerParams {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), SettingError> {
        if !(2..=500).contains(&self.search_half_px) {
            return invalid(
                "search_half_px",
                format!("must be between 2 and 500 (got {})", self.search_half_px),
            );
        }
        if self.border_px > 10 {
            return invalid(
                "border_px",
                format!("must be at most 10 (got {})", self.border_px),
            );
        }
        let at_least = |name: &'static str, x: f64, lo: f64| {
            if x.is_finite() && x >= lo {
                Ok(())
            } else {
                invalid(name, format!("must be a finite number ≥ {lo} (got {x})"))
            }
        };
        at_least("min_area_px", self.min_area_px, 1.0)?;
        at_least("area_ratio", self.area_ratio, 1.0)?;
        at_least("shape_ratio", self.shape_ratio, 1.0)?;
        at_least("min_contrast", self.min_contrast, 1.0)?;
        at_least("contrast_ratio", self.contrast_ratio, 1.0)
    }
}

/// One blob measured in an image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Sub-pixel centre (pixel (i, j) has its centre at (i, j)).
    pub centre: Vector2<f64>,
    /// Area (pixels): the total coverage weight, so partial pixels count partly.
    pub area: f64,
    /// Elongation √(λ₁/λ₂) of the weighted second moments (1 for a circle).
    pub elongation: f64,
    /// Pixels beyond the threshold.
    pub pixels: usize,
    /// Width and height of the bounding box of those pixels.
    pub width: f64,
    /// See `width`.
    pub height: f64,
    /// Grey level of the blob's interior.
    pub level: f64,
    /// Grey level of its surroundings.
    pub background: f64,
    /// The blob touches the image border (its centre is that of the visible part).
    pub clipped: bool,
}

impl Blob {
    /// Bright when its grey level is above its surroundings', else dark.
    pub(super) fn polarity(&self) -> Polarity {
        if self.level > self.background {
            Polarity::Bright
        } else {
            Polarity::Dark
        }
    }
}

/// Why a tracker could not be initialised.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrackError {
    /// No blob could be started from a seed.
    #[error("seed {id} at pixel ({u:.1}, {v:.1}): {reason} in the window x {x0}..{x1}, y {y0}..{y1}", x0 = window[0], y0 = window[1], x1 = window[2], y1 = window[3])]
    NoBlobNearSeed {
        /// The seed's index.
        id: usize,
        /// Its column.
        u: f64,
        /// Its row.
        v: f64,
        /// The largest window searched: x0, y0, x1, y1 (pixels, end excluded).
        window: [usize; 4],
        /// What was wrong.
        reason: String,
    },
    /// Two seeds select the same blob.
    #[error("seeds {a} and {b} select the same blob")]
    SameBlob {
        /// The first seed.
        a: usize,
        /// The second.
        b: usize,
    },
    /// A setting out of range.
    #[error("invalid tracker setting {0}")]
    Parameter(#[from] SettingError),
}
