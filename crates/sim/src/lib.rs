//! Simulation for trifocal-servo: scenario files (serde, validation with field-named errors),
//! a free-flying eye-in-hand camera integrated exactly on SE(3) (as ViSP's
//! `vpSimulatorCamera`), Gaussian pixel noise, and the closed-loop run of a
//! [`servo::Controller`] that records a trajectory and a summary.
//!
//! The three built-in scenarios are the cases of Table 1 of Zhang, Chaumette and Chen (IJRR 2019).
//! This crate knows nothing of terminals or file formats for the outputs: the binary writes them.

pub mod corner_images;
pub mod images;
pub mod noise;
pub mod replay;
pub mod run;
pub mod scenario;
pub mod simulator;
pub mod study;

pub use corner_images::{corner_setup, drink_boxes, CornerSource};
pub use images::{image_session, FrameView, ImageError, ImageSource, TrackerStats};
pub use noise::PixelNoise;
pub use replay::{
    replay, FrameStatus, ReplayError, ReplayInput, ReplayResult, ReplayRow, ReplaySummary,
};
pub use run::{
    build_controller, reference_images, run, MeasurementSource, ReferenceImages, Row, RunOptions,
    RunResult, Session, Summary,
};
pub use scenario::{NoiseSettings, Scenario, ScenarioError, ServoSettings};
pub use simulator::{Projection, Simulator};
