//! The closed loop of a simulated visual servoing run (§6 of the paper): project the scene,
//! measure the image (with noise), step the controller, check visibility, move the camera; a row
//! of the trajectory is recorded at each iteration and a [`Summary`] at the end.

use crate::measure::{measure_reference, ReferenceMeasurement};
use crate::{Frame, MeasurementSource, PixelNoise, PixelSigma, Projection, Scenario, Simulator};
use geometry::{Camera, Pose, Twist, Vec3};
use results::{Row, RunResult, Summary};
use servo::{
    Controller, Measurement, Method, MethodParams, SetupContext, SetupError, Status, StepError,
};

/// Rows reserved up front at most (a longer run grows the trajectory as it goes).
const MAX_RESERVED_ROWS: usize = 100_000;

/// Settings of a run that the command line may override (valid by construction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    pixel_sigma: PixelSigma,
    seed: u64,
    noise_on_reference: bool,
    reference_frames: usize,
    fixed_iterations: Option<usize>,
    record_rows: bool,
    divergence_distance_m: Option<f64>,
    goal_tolerance: Option<(f64, f64)>,
}

impl RunOptions {
    /// Pixel noise of standard deviation `pixel_sigma` drawn from `seed`.
    pub fn new(pixel_sigma: PixelSigma, seed: u64) -> Self {
        RunOptions {
            pixel_sigma,
            seed,
            noise_on_reference: true,
            reference_frames: 1,
            fixed_iterations: None,
            record_rows: true,
            divergence_distance_m: None,
            goal_tolerance: None,
        }
    }

    /// Noise on the initial and desired images too (the default) or, with `false`, on the
    /// current images only. The reference noise is still drawn (and discarded), so the current
    /// images get the same noise either way.
    pub fn with_noise_on_reference(mut self, on: bool) -> Self {
        self.noise_on_reference = on;
        self
    }

    /// Measures the static initial and desired views `frames` times (≥ 1, independent noise)
    /// and averages the pixels: the noise of m_i and m_d, which Algorithm 1 passes into m*, Td
    /// and Qd, shrinks as 1/√frames.
    pub fn with_reference_frames(mut self, frames: usize) -> Self {
        self.reference_frames = frames.max(1);
        self
    }

    /// Runs exactly `iterations` iterations, whether or not the controller reports convergence
    /// (a point leaving the image still stops the run when the scenario says so).
    pub fn with_fixed_iterations(mut self, iterations: usize) -> Self {
        self.fixed_iterations = Some(iterations);
        self
    }

    /// Keeps (the default) or drops the trajectory rows; the summary is the same either way.
    pub fn with_rows(mut self, record: bool) -> Self {
        self.record_rows = record;
        self
    }

    /// Stops the run as diverged when the camera centre is farther than `metres` from the
    /// desired one (a non-finite pose always counts as diverged when this is set).
    pub fn with_divergence_distance(mut self, metres: f64) -> Self {
        self.divergence_distance_m = Some(metres);
        self
    }

    /// Stops the run as converged as soon as the true pose is within `metres` and `radians` of
    /// the desired one, whatever the controller reports (a fast mode for convergence-domain
    /// studies: every law is locally stable, so reaching this ball is what decides success).
    pub fn with_goal_tolerance(mut self, metres: f64, radians: f64) -> Self {
        self.goal_tolerance = Some((metres, radians));
        self
    }

    /// Whether the initial and desired images are noisy.
    pub fn noise_on_reference(&self) -> bool {
        self.noise_on_reference
    }

    /// How many frames of the initial and desired views are averaged.
    pub fn reference_frames(&self) -> usize {
        self.reference_frames
    }

    /// The scenario's own `[noise]` settings.
    pub fn from_scenario(scenario: &Scenario) -> Self {
        RunOptions::new(scenario.noise.pixel_sigma, scenario.noise.seed)
    }

    /// Standard deviation of the pixel noise.
    pub fn pixel_sigma(&self) -> PixelSigma {
        self.pixel_sigma
    }

    /// The pixel noise of these options, from its seed.
    pub fn noise(&self) -> PixelNoise {
        PixelNoise::new(self.pixel_sigma, self.seed)
    }

    pub(crate) fn reference_measurement(&self) -> ReferenceMeasurement {
        ReferenceMeasurement {
            frames: self.reference_frames,
            noisy: self.noise_on_reference,
        }
    }

    /// Seed of the noise generator.
    pub fn seed(&self) -> u64 {
        self.seed
    }
}

/// The images a controller is built from: normalized coordinates (eq. 2), by point id.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceImages {
    /// The image at the initial pose ᵈM_i.
    pub initial: Vec<Vec3>,
    /// The image at the desired pose (the identity).
    pub desired: Vec<Vec3>,
}

/// What the controller is told about the set-up, where it may differ from the simulated truth
/// (the coarse studies, §6.2.3–6.2.4): the camera model it normalizes the measured pixels with
/// and is built with, and the method parameters. The simulator keeps the true camera.
#[derive(Debug, Clone, PartialEq)]
pub struct Belief {
    /// The camera model of the controller.
    pub camera: Camera,
    /// The parameters of every method (`[trifocal]`, `[ibvs]`, …).
    pub methods: MethodParams,
}

impl Belief {
    /// The truth: the scenario's own camera and parameters.
    pub fn of(scenario: &Scenario) -> Belief {
        Belief {
            camera: scenario.camera,
            methods: scenario.methods.clone(),
        }
    }
}

/// A run being set up: the simulator at the initial pose, what the controller is told (its
/// [`Belief`]), the noise stream and the reference images already measured from it (build the
/// controller with [`Session::build_controller`]).
#[derive(Debug, Clone)]
pub struct Session<'a> {
    scenario: &'a Scenario,
    belief: Belief,
    opts: RunOptions,
    sim: Simulator,
    noise: PixelNoise,
    reference: ReferenceImages,
}

impl<'a> Session<'a> {
    /// Measures the initial and desired images (in that order, with the noise of `opts`); the
    /// controller is told the truth.
    pub fn new(scenario: &'a Scenario, opts: RunOptions) -> Self {
        Session::believing(scenario, Belief::of(scenario), opts)
    }

    /// [`Session::new`] with the controller told `belief`: its camera normalizes the measured
    /// pixels (of the reference images and of the loop) and builds the controller.
    ///
    /// ```
    /// use servo::Method;
    /// use sim::{Belief, PixelSigma, RunOptions, Scenario, Session};
    ///
    /// // The controller believes in focal lengths 10 % too long; the simulator keeps the truth.
    /// let scenario = Scenario::builtin("general-motion").unwrap();
    /// let mut belief = Belief::of(&scenario);
    /// belief.camera.fx *= 1.1;
    /// belief.camera.fy *= 1.1;
    /// let opts = RunOptions::new(PixelSigma::ZERO, 1);
    /// let exact = Session::new(&scenario, opts);
    /// let coarse = Session::believing(&scenario, belief, opts);
    /// let (m, c) = (exact.reference().desired[0], coarse.reference().desired[0]);
    /// assert!((c.x * 1.1 - m.x).abs() < 1e-12);
    /// assert!(coarse.build_controller(Method::Trifocal).is_ok());
    /// ```
    pub fn believing(scenario: &'a Scenario, belief: Belief, opts: RunOptions) -> Self {
        let mut noise = opts.noise();
        let sim = Simulator::from_scenario(scenario);
        let how = opts.reference_measurement();
        let mut views = Vec::with_capacity(sim.points.len());
        sim.project_from(&scenario.desired_from_initial, &mut views);
        let initial = measure_reference(&mut noise, &belief.camera, &views, how);
        sim.project_from(&Pose::identity(), &mut views);
        let desired = measure_reference(&mut noise, &belief.camera, &views, how);
        Session {
            scenario,
            belief,
            opts,
            sim,
            noise,
            reference: ReferenceImages { initial, desired },
        }
    }

    /// A session whose reference images were measured elsewhere (e.g. from rendered images by
    /// a tracker); the noise stream of `opts` is still the one [`Session::run`] uses.
    pub fn with_reference(
        scenario: &'a Scenario,
        opts: RunOptions,
        reference: ReferenceImages,
    ) -> Self {
        Session {
            scenario,
            belief: Belief::of(scenario),
            opts,
            sim: Simulator::from_scenario(scenario),
            noise: opts.noise(),
            reference,
        }
    }

    /// The images to build the controller from.
    pub fn reference(&self) -> &ReferenceImages {
        &self.reference
    }

    /// What the controller is told.
    pub fn belief(&self) -> &Belief {
        &self.belief
    }

    /// Builds `method` from the reference images and the belief, with the scene's desired
    /// depths and 3-D model available to the laws that use them (IBVS, PBVS, 2.5-D).
    pub fn build_controller(&self, method: Method) -> Result<Box<dyn Controller>, SetupError> {
        let points = &self.scenario.points;
        let desired_depths: Vec<f64> = points.iter().map(|p| p.z).collect();
        let ctx = SetupContext {
            camera: &self.belief.camera,
            initial: &self.reference.initial,
            desired: &self.reference.desired,
            desired_depths: Some(&desired_depths),
            model_points: Some(points),
        };
        method.build(&ctx, &self.belief.methods)
    }

    /// Runs the closed loop until convergence, a point leaving the image (when
    /// `stop_on_leave`), or `max_iterations`.
    ///
    /// ```
    /// use servo::Method;
    /// use sim::{RunOptions, Scenario, Session};
    ///
    /// let scenario = Scenario::builtin("pure-translation").unwrap();
    /// let session = Session::new(&scenario, RunOptions::from_scenario(&scenario));
    /// let mut law = session.build_controller(Method::Trifocal).unwrap();
    /// let result = session.run(law.as_mut());
    /// assert!(result.summary.converged, "{:?}", result.summary.failure);
    /// assert!(result.summary.final_translation_error_m < 1e-4);
    /// assert_eq!(result.rows.len(), result.summary.iterations + 1);
    /// ```
    pub fn run(self, controller: &mut dyn Controller) -> RunResult {
        let mut noise = self.noise.clone();
        self.run_with(controller, &mut noise)
    }

    /// [`Session::run`] with the points measured by `source` instead of the pixel noise.
    pub fn run_with(
        self,
        controller: &mut dyn Controller,
        source: &mut dyn MeasurementSource,
    ) -> RunResult {
        let Session {
            scenario,
            belief,
            opts,
            mut sim,
            ..
        } = self;
        let n = sim.points.len();
        let dt = scenario.servo.dt;
        let max_iterations = opts
            .fixed_iterations
            .unwrap_or(scenario.servo.max_iterations);
        let camera = belief.camera;
        let mut desired_views = Vec::with_capacity(n);
        sim.project_from(&Pose::identity(), &mut desired_views);
        let mut views: Vec<Projection> = Vec::with_capacity(n);
        let mut measured: Vec<Option<Vec3>> = vec![None; n];
        let mut depths = vec![0.0; n];
        let mut rows = if opts.record_rows {
            Vec::with_capacity((max_iterations + 1).min(MAX_RESERVED_ROWS))
        } else {
            Vec::new()
        };
        let mut diverged: Option<String> = None;

        let mut reported_converged = false;
        let mut left: Option<String> = None;
        let mut failed_steps = 0;
        let mut last_error: Option<StepError> = None;
        let mut path_length = 0.0;
        let mut k = 0;
        loop {
            sim.project_into(&mut views);
            let frame = Frame {
                index: k,
                camera: &camera,
                desired_from_camera: &sim.desired_from_current,
                views: &views,
            };
            source.measure(&frame, &mut measured);
            for (d, v) in depths.iter_mut().zip(&views) {
                *d = v.depth;
            }
            let measurement = Measurement {
                points: &measured,
                depths: Some(&depths),
            };
            let step = controller.step(&measurement, dt).and_then(|step| {
                if !step.twist.is_finite() {
                    Err(StepError::NonFinite {
                        what: "the commanded twist",
                    })
                } else if !step.error_norm.is_finite()
                    || !controller.error().iter().all(|x| x.is_finite())
                {
                    Err(StepError::NonFinite {
                        what: "the task error",
                    })
                } else {
                    Ok(step)
                }
            });
            let stepped = step.is_ok();
            let (twist, error_norm, status) = match step {
                Ok(step) => (step.twist, Some(step.error_norm), step.status),
                Err(e) => {
                    failed_steps += 1;
                    last_error = Some(e);
                    (Twist::ZERO, None, Status::Running)
                }
            };
            let pose = sim.desired_from_current;
            // A run that blows up stops here, before a non-finite number reaches a row.
            if let Some(reason) = divergence(&pose, controller.distance_estimate(), opts, k) {
                diverged = Some(reason);
                break;
            }
            if opts.record_rows {
                rows.push(Row {
                    iteration: k,
                    time_s: k as f64 * dt,
                    translation: pose.translation,
                    thetau_deg: pose.thetau().map(f64::to_degrees),
                    twist,
                    error_norm,
                    d_hat: controller.distance_estimate(),
                    error: if stepped {
                        controller.error().to_vec()
                    } else {
                        Vec::new()
                    },
                    pixels: views.iter().map(Projection::visible_pixel).collect(),
                });
            }
            if left.is_none() {
                left = leave_message(&views, k);
                if left.is_some() && scenario.servo.stop_on_leave {
                    break;
                }
            }
            reported_converged = status == Status::Converged;
            if let Some((metres, radians)) = opts.goal_tolerance {
                reported_converged =
                    pose.translation.norm() <= metres && pose.thetau().norm() <= radians;
            }
            if reported_converged && opts.fixed_iterations.is_none() {
                break;
            }
            if k == max_iterations {
                break;
            }
            let before = sim.camera_centre();
            sim.apply(&twist, dt);
            path_length += (sim.camera_centre() - before).norm();
            k += 1;
        }

        let final_pose = sim.desired_from_current;
        let converged = reported_converged && left.is_none();
        let last_step_error = last_error.map(|e| e.to_string());
        let failure = match (&left, converged) {
            (Some(msg), _) => Some(msg.clone()),
            (None, _) if diverged.is_some() => diverged.clone(),
            (None, true) => None,
            (None, false) => Some(match &last_step_error {
                Some(e) => format!(
                    "not converged after {max_iterations} iterations (last step error: {e})"
                ),
                None => format!("not converged after {max_iterations} iterations"),
            }),
        };
        let summary = Summary {
            scenario: scenario.name.clone(),
            method: controller.name().to_string(),
            converged,
            iterations: k,
            time_s: k as f64 * dt,
            final_translation_error_m: final_pose.translation.norm(),
            final_rotation_error_deg: final_pose.thetau().norm().to_degrees(),
            final_feature_error_px: mean_pixel_distance(&views, &desired_views),
            path_length_m: path_length,
            left_image: left.is_some(),
            diverged: diverged.is_some(),
            failure,
            noise_px: opts.pixel_sigma.px(),
            seed: opts.seed,
            failed_steps,
            last_step_error,
            notes: controller.notes().to_vec(),
            tracker: source.tracker_stats(),
        };
        RunResult {
            summary,
            rows,
            desired_pixels: desired_views.iter().map(|v| v.pixel).collect(),
        }
    }
}

/// The reference images of a scenario under `opts` (the same as [`Session::reference`]).
pub fn reference_images(scenario: &Scenario, opts: RunOptions) -> ReferenceImages {
    Session::new(scenario, opts).reference
}

/// Runs a controller built from [`reference_images`]`(scenario, opts)` in closed loop (the
/// controller is told the truth).
pub fn run(scenario: &Scenario, controller: &mut dyn Controller, opts: RunOptions) -> RunResult {
    Session::new(scenario, opts).run(controller)
}

/// Farthest the camera may get from the desired pose (metres) before a run is stopped as
/// diverged, unless [`RunOptions::with_divergence_distance`] sets a nearer limit.
pub const DIVERGENCE_DISTANCE_M: f64 = 1e6;

/// Why the run must stop as diverged at iteration `k`, if it must: the camera is farther than
/// the limit, or its pose or the law's distance estimate is no longer finite.
fn divergence(pose: &Pose, d_hat: Option<f64>, opts: RunOptions, k: usize) -> Option<String> {
    let limit = opts
        .divergence_distance_m
        .map_or(DIVERGENCE_DISTANCE_M, |m| m.min(DIVERGENCE_DISTANCE_M));
    let distance = pose.translation.norm();
    if !pose.is_finite() {
        Some(format!(
            "diverged: the camera pose is no longer finite at iteration {k}"
        ))
    } else if distance > limit {
        Some(format!(
            "diverged: the camera is {} m from the desired pose at iteration {k}",
            geometry::Num(distance)
        ))
    } else if d_hat.is_some_and(|d| !d.is_finite()) {
        Some(format!(
            "diverged: the distance estimate d̂* is no longer finite at iteration {k}"
        ))
    } else {
        None
    }
}

/// The failure message for the first point (by id) behind the camera or out of the image.
fn leave_message(views: &[Projection], iteration: usize) -> Option<String> {
    views.iter().position(|v| !v.in_image).map(|id| {
        let what = if views[id].in_front {
            "left the image"
        } else {
            "went behind the camera"
        };
        format!("point {id} {what} at iteration {iteration}")
    })
}

/// Mean pixel distance between the current and desired projections of the points in front of
/// the current camera; NaN if none is.
fn mean_pixel_distance(current: &[Projection], desired: &[Projection]) -> f64 {
    let (sum, count) = current
        .iter()
        .zip(desired)
        .filter_map(|(c, d)| c.visible_pixel().map(|p| (p - d.pixel).norm()))
        .fold((0.0, 0usize), |(s, n), e| (s + e, n + 1));
    if count == 0 {
        f64::NAN
    } else {
        sum / count as f64
    }
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod options_tests;
