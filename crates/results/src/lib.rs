//! What trifocal-servo's runs and studies produce, as data: the trajectory and summary of one
//! closed-loop run ([`RunResult`]), what a report says about its set-up ([`Setup`]), and the
//! tables and charts of a study ([`StudyPage`]), and a dry run on recorded footage
//! ([`ReplayResult`]).
//!
//! The simulator (`sim`) writes these; the report crate (`report`) reads them and draws every
//! figure and page. Neither depends on the other: both depend on this crate.

#![deny(missing_docs)]

mod replay;
mod run;
mod study;

pub use replay::{FrameStatus, ReferenceRow, ReplayResult, ReplayRow, ReplaySummary};
pub use run::{
    trajectory_columns, NoiseLabel, Row, RunResult, Setup, Summary, TrackerStats,
    TRAJECTORY_COLUMNS,
};
pub use study::{Chart, Curve, StudyPage, Table};
