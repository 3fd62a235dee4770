//! One simulated run of one method, as `trifocal-servo simulate` and the Python module's
//! `simulate` make it: with exact (or noisy) projections, or closed through rendered images and
//! the blob or the corner tracker; and several methods on one scenario, as `compare` makes them.
//!
//! The front ends differ only in what they do with the result (files, figures, Python objects);
//! the runs, and the one-line errors of their set-up, are made here once.

use crate::{
    blob_session, corner_setup, tag_setup, FrameView, ImageError, MeasurementSource,
    ReferenceImages, RunOptions, Scenario, Session,
};
use rayon::prelude::*;
use results::RunResult;
use servo::{Method, SetupError};
use thiserror::Error;

/// How the controller sees the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Imaging {
    /// The true projections (with the run's pixel noise).
    Projections,
    /// Black dots rendered and found by the blob tracker (§6.1).
    Blobs,
    /// Textured boxes rendered and followed by the corner tracker (§6.3; the scene's points are
    /// replaced by the corners found on the boxes).
    Corners,
    /// AprilTags (`[[render.tags]]`) rendered and detected in every image (the scene's points
    /// are replaced by the tags' corners).
    Apriltag,
}

impl Imaging {
    /// The loops closed through images, by the names `--images` takes.
    pub const TRACKED: [(&'static str, Imaging); 3] = [
        ("blobs", Imaging::Blobs),
        ("corners", Imaging::Corners),
        ("apriltag", Imaging::Apriltag),
    ];

    /// The loop through images of that name (`blobs`, `corners`).
    pub fn from_name(name: &str) -> Option<Imaging> {
        Imaging::TRACKED
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, i)| *i)
    }

    /// The tracker, as the set-up errors name it (`blob`, `corner`).
    fn tracker(self) -> &'static str {
        match self {
            Imaging::Projections => "",
            Imaging::Blobs => "blob",
            Imaging::Corners => "corner",
            Imaging::Apriltag => "AprilTag",
        }
    }
}

/// Why a run could not start (each message one line, naming the scenario).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimulateError {
    /// The method's controller cannot be built from the reference images.
    #[error("{scenario}: cannot set up the {method} controller: {reason}")]
    Setup {
        /// The scenario's name.
        scenario: String,
        /// The method.
        method: Method,
        /// Why.
        reason: SetupError,
    },
    /// The tracker cannot start on the rendered reference images.
    #[error("{scenario}: cannot start the {tracker} tracker: {reason}")]
    Tracker {
        /// The scenario's name.
        scenario: String,
        /// `blob` or `corner`.
        tracker: &'static str,
        /// Why (boxed: an image error is large and the run's result is returned by value).
        reason: Box<ImageError>,
    },
}

/// A finished run, with the scenario it ran on when that is not the one given (a corner run
/// replaces the scene's points by the corners' 3-D points: its figures show those).
#[derive(Debug, Clone)]
pub struct Simulated {
    /// The trajectory and summary.
    pub result: RunResult,
    /// The scenario as run, when it differs from the one given.
    pub scenario: Option<Scenario>,
}

/// Runs `method` on `scenario` with the noise of `opts`, seeing the scene as `imaging` says;
/// every rendered image is shown to `sink` (nothing is rendered for
/// [`Imaging::Projections`]).
pub fn simulate(
    scenario: &Scenario,
    opts: RunOptions,
    method: Method,
    imaging: Imaging,
    sink: &mut dyn FnMut(&FrameView),
) -> Result<Simulated, SimulateError> {
    let setup_error = |reason| SimulateError::Setup {
        scenario: scenario.name.clone(),
        method,
        reason,
    };
    let tracker_error = |reason: ImageError| SimulateError::Tracker {
        scenario: scenario.name.clone(),
        tracker: imaging.tracker(),
        reason: Box::new(reason),
    };
    match imaging {
        Imaging::Projections => {
            let session = Session::new(scenario, opts);
            let mut controller = session.build_controller(method).map_err(setup_error)?;
            Ok(Simulated {
                result: session.run(controller.as_mut()),
                scenario: None,
            })
        }
        Imaging::Blobs => {
            let (session, source) = blob_session(scenario, opts).map_err(tracker_error)?;
            let mut controller = session.build_controller(method).map_err(setup_error)?;
            let mut source = source.with_frame_sink(sink);
            Ok(Simulated {
                result: session.run_with(controller.as_mut(), &mut source),
                scenario: None,
            })
        }
        Imaging::Corners => {
            let (scene, reference, source) = corner_setup(scenario).map_err(tracker_error)?;
            on_scene(scene, reference, source.with_frame_sink(sink), opts, method)
                .map_err(setup_error)
        }
        Imaging::Apriltag => {
            let (scene, reference, source) = tag_setup(scenario).map_err(tracker_error)?;
            on_scene(scene, reference, source.with_frame_sink(sink), opts, method)
                .map_err(setup_error)
        }
    }
}

/// A run on a scene the images made (the corners found on the boxes, the tags' corners): the
/// scenario with those points, the reference images as measured, and the source.
fn on_scene(
    scene: Scenario,
    reference: ReferenceImages,
    mut source: impl MeasurementSource,
    opts: RunOptions,
    method: Method,
) -> Result<Simulated, servo::SetupError> {
    let session = Session::with_reference(&scene, opts, reference);
    let mut controller = session.build_controller(method)?;
    let result = session.run_with(controller.as_mut(), &mut source);
    Ok(Simulated {
        result,
        scenario: Some(scene),
    })
}

/// The methods a comparison runs, in order, each once: every method of the registry when none
/// is named.
pub fn compared_methods(methods: &[Method]) -> Vec<Method> {
    if methods.is_empty() {
        return Method::ALL.to_vec();
    }
    let mut out: Vec<Method> = Vec::with_capacity(methods.len());
    for &m in methods {
        if !out.contains(&m) {
            out.push(m);
        }
    }
    out
}

/// Runs every method of `methods` on `scenario` with the same noise draws (each run owns its
/// session and noise stream: a compared run is exactly that method's [`simulate`] run, whatever
/// the threads), in parallel on the current rayon pool; `progress` is called after each run. A
/// method whose controller cannot be set up gets its error; the others still run.
pub fn compare_methods(
    scenario: &Scenario,
    opts: RunOptions,
    methods: &[Method],
    progress: &(dyn Fn() + Sync),
) -> Vec<Result<RunResult, SetupError>> {
    methods
        .par_iter()
        .map(|&m| {
            let session = Session::new(scenario, opts);
            let run = session
                .build_controller(m)
                .map(|mut controller| session.run(controller.as_mut()));
            progress();
            run
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_method_named_means_all_and_repeats_are_dropped() {
        assert_eq!(compared_methods(&[]), Method::ALL.to_vec());
        let m = Method::ALL[0];
        assert_eq!(compared_methods(&[m, m]), vec![m]);
    }

    #[test]
    fn a_compared_run_is_the_simulated_run() {
        let scenario = Scenario::builtin("pure-translation").unwrap();
        let opts = RunOptions::from_scenario(&scenario);
        let runs = compare_methods(&scenario, opts, &[Method::Trifocal, Method::Ibvs], &|| {});
        let alone = simulate(
            &scenario,
            opts,
            Method::Ibvs,
            Imaging::Projections,
            &mut |_| {},
        )
        .unwrap();
        assert_eq!(runs[1].as_ref().unwrap(), &alone.result);
    }
}
