//! The blob tracker's settings, what it measures, and why it cannot start.

use crate::error::{invalid, SettingError};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Tracker settings (the `[tracker]` table of a scenario).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BlobTrackerParams {
    /// Half size of the search window around the predicted position (pixels); the window grows
    /// with the blob (at least its diameter plus margins) and while the blob is lost.
    pub search_half_px: u32,
    /// Width of the border added around a blob's pixels for the moments (pixels).
    pub border_px: u32,
    /// Smallest blob area (pixels).
    pub min_area_px: f64,
    /// The area may change by at most this factor from one measurement to the next.
    pub area_ratio: f64,
    /// The elongation √(λ₁/λ₂) of the second moments may change by at most this factor.
    pub shape_ratio: f64,
    /// Least difference between the window's background and darkest grey levels.
    pub min_contrast: f64,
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
        at_least("min_contrast", self.min_contrast, 1.0)
    }
}

/// One dark blob measured in an image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Sub-pixel centre (pixel (i, j) has its centre at (i, j)).
    pub centre: Vector2<f64>,
    /// Area (pixels): the total weight divided by the contrast, so partial pixels count partly.
    pub area: f64,
    /// Elongation √(λ₁/λ₂) of the weighted second moments (1 for a circle).
    pub elongation: f64,
    /// Pixels darker than the threshold.
    pub pixels: usize,
}

/// Why a tracker could not be initialised.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrackError {
    /// No dark blob in the search window of a seed.
    #[error("no dark blob found near seed {id} at ({u:.1}, {v:.1})")]
    NoBlobNearSeed {
        /// The seed's index.
        id: usize,
        /// Its pixel, u.
        u: f64,
        /// Its pixel, v.
        v: f64,
    },
    /// Two seeds select the same blob.
    #[error("seeds {a} and {b} select the same blob")]
    SameBlob {
        /// The first seed.
        a: usize,
        /// The second seed.
        b: usize,
    },
    /// A tracker setting is out of range.
    #[error("invalid tracker setting {0}")]
    Parameter(#[from] SettingError),
}
