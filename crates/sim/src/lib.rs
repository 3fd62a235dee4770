//! Simulation for trifocal-servo: scenario files (serde, validation with field-named errors),
//! a free-flying eye-in-hand camera integrated exactly on SE(3) (as ViSP's
//! `vpSimulatorCamera`), Gaussian pixel noise, the closed-loop run of a [`servo::Controller`]
//! that records a trajectory and a summary (`results::RunResult`), the loop closed through
//! rendered images and trackers (`vision`), and the studies of §6.2.
//!
//! The three built-in scenarios are the cases of Table 1 of Zhang, Chaumette and Chen (IJRR 2019).
//! This crate knows nothing of terminals, figures or file formats for the outputs: the report
//! crate draws the results and the binary writes them.
//!
//! The order inside: `noise` ← `measure` ← `run` ← `images` ← `simulate` (one run or a
//! comparison, as the front ends make them); the studies on top. Every item is
//! exported here, at the crate root; the modules are private.

#![deny(missing_docs)]

mod images;
mod measure;
mod noise;
mod replay;
mod run;
mod scenario;
mod simulate;
mod simulator;
mod study;

pub use images::{
    blob_session, corner_setup, drink_boxes, tag_setup, BlobSource, CornerSource, FaceSource,
    FaceTracker, FrameView, ImageError, TagSource, TagTracker, INSIDE_MARGIN_PX,
};
pub use measure::{Frame, MeasurementSource};
pub use noise::{NoiseSettings, PixelNoise, PixelSigma, PixelSigmaError, MAX_PIXEL_SIGMA};
pub use replay::{replay, ReplayError, ReplayInput, MIN_TRANSLATION_FRACTION};
pub use run::{reference_images, run, Belief, ReferenceImages, RunOptions, Session};
pub use scenario::{
    Scenario, ScenarioError, ServoSettings, COINCIDENT_M, MAX_ITERATIONS, MIN_POINTS,
};
pub use simulate::{
    compare_methods, compared_methods, simulate, Imaging, SimulateError, Simulated,
};
pub use simulator::{Projection, Simulator};
pub use study::{
    default_study_scenario, describe_gaps, run_study, shard_len, summarize, total_episodes,
    ArrayTask, ArrayTaskError, Episode, EpisodeFile, Gap, Outcome, Shard, ShardError, StudyConfig,
    StudyError, StudyKind, StudyReport, StudyRequest, EPISODE_FORMAT, PAPER_ESTIMATOR,
    PAPER_SELECTION, PAPER_TABLE_2, REAL_POINTS,
};
