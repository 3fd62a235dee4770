//! Figures and reports of trifocal-servo runs and studies: the paper's figures (Zhang, Chaumette
//! and Chen, IJRR 2019, Figures 3–10: camera path in 3-D, image trajectories of the points,
//! control inputs and errors over time) as SVG and PNG, the comparison of several methods on one
//! scenario (`comparison.json` entries and their table), the studies' charts and pages, and
//! self-contained `report.html` pages.
//!
//! The only crate that draws or writes HTML. It takes results (`results::RunResult`,
//! `results::StudyPage`) and never runs the simulator. Text is drawn with a bundled font, so
//! figures render the same on a machine without fonts. Long trajectories are decimated for
//! plotting ([`MAX_PLOTTED_SAMPLES`]). Every item is exported here, at the crate root; the
//! modules are private.

#![deny(missing_docs)]

mod chart;
mod comparison;
mod figure;
mod fonts;
mod html;
mod plots;
mod raster;
mod replay;
mod run;
mod steps;
mod study;

pub use chart::chart_svg;
pub use comparison::{comparison_table, significant, ComparisonEntry, MethodOutcome, SetupFailure};
pub use figure::Figure;
pub use replay::{replay_figures, write_replay_report};
pub use run::{comparison_figures, run_figures, write_comparison_report, write_run_report};
pub use steps::MAX_PLOTTED_SAMPLES;
pub use study::{study_markdown, write_study_report, STUDY_MARKDOWN_FILE};

use std::path::{Path, PathBuf};

/// The name of the HTML report in an output directory.
pub const REPORT_FILE: &str = "report.html";

/// Why a figure or a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The bundled font does not load (a broken build).
    #[error("the bundled font does not load")]
    Font,
    /// plotters failed to draw a figure.
    #[error("cannot draw the {figure} figure: {reason}")]
    Draw {
        /// The figure's file stem.
        figure: String,
        /// plotters' message.
        reason: String,
    },
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    std::fs::write(path, bytes).map_err(|source| ReportError::Write {
        path: path.to_path_buf(),
        source,
    })
}

pub(crate) fn create_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Write {
        path: dir.to_path_buf(),
        source,
    })
}
