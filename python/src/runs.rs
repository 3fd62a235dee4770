//! Scenarios and what runs on them: `simulate` (one run, as `trifocal-servo simulate`),
//! `compare` (several methods, as `compare`), `study` (§6.2 and the basin, as `study KIND`) and
//! `methods()`. Every run releases the GIL; the dicts are the JSON files the command line writes.

use crate::camera::{Camera, Pose, SimulatedCamera};
use crate::convert::{pixel_array, points_array, to_python, value_error};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use report::MethodOutcome;
use servo::Method;
use sim::{
    run_study, summarize, Imaging, PixelSigma, RunOptions, Shard, StudyError, StudyKind,
    StudyRequest,
};
use std::path::PathBuf;

/// A validated scenario: camera, initial pose, scene, timing, noise and every method's
/// parameters (the TOML files of `scenarios/`).
///
/// Scenario(path_or_name): a scenario file, or a built-in name ("general-motion",
/// "pure-translation", "large-rotation"; `Scenario.builtins()`). An existing file of that name
/// wins. Errors (ValueError) name the file, the table and the field.
#[pyclass(module = "trifocal_servo", frozen)]
#[derive(Clone)]
pub struct Scenario {
    pub inner: sim::Scenario,
}

#[pymethods]
impl Scenario {
    #[new]
    fn new(path_or_name: PathBuf) -> PyResult<Self> {
        let inner = sim::Scenario::from_path_or_builtin(&path_or_name).map_err(value_error)?;
        Ok(Scenario { inner })
    }

    /// The names of the built-in scenarios (the cases of Table 1), the default first.
    #[staticmethod]
    fn builtins() -> Vec<&'static str> {
        sim::Scenario::builtin_names().to_vec()
    }

    /// A scenario from its TOML text; `file` names it in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, file="<string>"))]
    fn from_toml(text: &str, file: &str) -> PyResult<Self> {
        let inner = sim::Scenario::from_toml_str(text, file).map_err(value_error)?;
        Ok(Scenario { inner })
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }
    #[getter]
    fn description(&self) -> String {
        self.inner.description.clone()
    }
    #[getter]
    fn camera(&self) -> Camera {
        Camera {
            inner: geometry::CalibratedCamera::pinhole(self.inner.camera),
        }
    }
    /// The scene points (N, 3) in the desired camera frame (metres).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_array(py, self.inner.points.iter().map(|p| Some([p.x, p.y, p.z])))
    }
    /// ᵈM_i: the initial camera's pose in the desired frame.
    #[getter]
    fn initial(&self) -> Pose {
        Pose {
            inner: self.inner.desired_from_initial,
        }
    }
    /// The control period (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.servo.dt
    }
    #[getter]
    fn max_iterations(&self) -> usize {
        self.inner.servo.max_iterations
    }
    #[getter]
    fn stop_on_leave(&self) -> bool {
        self.inner.servo.stop_on_leave
    }
    /// The [noise] pixel_sigma (pixels).
    #[getter]
    fn noise_px(&self) -> f64 {
        self.inner.noise.pixel_sigma.px()
    }
    /// The [noise] seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.noise.seed
    }

    /// The scenario's table of one method (its [trifocal], [ibvs], … table with every default
    /// filled in), as a dict that LiveSession(params=…) takes.
    #[pyo3(signature = (method="trifocal"))]
    fn params(&self, py: Python<'_>, method: &str) -> PyResult<Py<PyAny>> {
        let method = parse_method(method)?;
        let all = serde_json::to_value(&self.inner.methods).map_err(value_error)?;
        to_python(py, &all[method.name()])
    }

    /// The true pixels (N, 2) of the points in the initial image.
    fn initial_pixels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.pixels_from(py, &self.inner.desired_from_initial)
    }

    /// The true pixels (N, 2) of the points in the desired image.
    fn desired_pixels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.pixels_from(py, &geometry::Pose::identity())
    }

    /// The scenario's camera and scene as a SimulatedCamera at the initial pose.
    fn simulated_camera(&self) -> SimulatedCamera {
        SimulatedCamera {
            inner: sim::Simulator::from_scenario(&self.inner),
        }
    }

    /// The scenario's TOML text, when it is a built-in.
    #[staticmethod]
    fn builtin_text(name: &str) -> Option<&'static str> {
        sim::Scenario::builtin_text(name)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, {} points, dt={}, max_iterations={})",
            self.inner.name,
            self.inner.points.len(),
            self.inner.servo.dt,
            self.inner.servo.max_iterations
        )
    }
}

impl Scenario {
    fn pixels_from<'py>(
        &self,
        py: Python<'py>,
        desired_from_camera: &geometry::Pose,
    ) -> Bound<'py, PyArray2<f64>> {
        let sim = sim::Simulator::from_scenario(&self.inner);
        let mut views = Vec::new();
        sim.project_from(desired_from_camera, &mut views);
        pixel_array(py, views.iter().map(|v| v.visible_pixel()))
    }
}

/// A scenario argument: a Scenario, a file path or a built-in name.
fn scenario_of(obj: &Bound<'_, PyAny>) -> PyResult<sim::Scenario> {
    if let Ok(s) = obj.cast::<Scenario>() {
        return Ok(s.get().inner.clone());
    }
    let path: PathBuf = obj.extract().map_err(|_| {
        value_error("scenario: expected a Scenario, a file path or a built-in name")
    })?;
    sim::Scenario::from_path_or_builtin(&path).map_err(value_error)
}

fn parse_method(name: &str) -> PyResult<Method> {
    Method::from_name(name).map_err(|e| value_error(format!("method: {e}")))
}

/// The run options: the scenario's [noise] unless `noise_px` or `seed` override it.
fn run_options(
    scenario: &sim::Scenario,
    noise_px: Option<f64>,
    seed: Option<u64>,
) -> PyResult<RunOptions> {
    let sigma = match noise_px {
        Some(px) => PixelSigma::new(px).map_err(|e| value_error(format!("noise_px: {e}")))?,
        None => scenario.noise.pixel_sigma,
    };
    Ok(RunOptions::new(sigma, seed.unwrap_or(scenario.noise.seed)))
}

/// Runs `f` without the GIL on a pool of `threads` workers (the global pool when None).
fn detached<T: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    match threads {
        None => Ok(py.detach(f)),
        Some(0) => Err(value_error("threads: must be at least 1")),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| value_error(format!("cannot start the worker threads: {e}")))?;
            Ok(py.detach(|| pool.install(f)))
        }
    }
}

/// One run: its summary (the dict of summary.json), its trajectory (one row per iteration, the
/// columns of trajectory.csv, NaN for an empty cell) and the desired pixels.
#[pyclass(module = "trifocal_servo", frozen)]
pub struct Simulation {
    /// The fields of summary.json.
    #[pyo3(get)]
    summary: Py<PyAny>,
    /// The trajectory (iterations + 1, len(columns)).
    #[pyo3(get)]
    trajectory: Py<PyArray2<f64>>,
    /// The trajectory's column names (those of trajectory.csv).
    #[pyo3(get)]
    columns: Vec<String>,
    /// The true pixels (N, 2) of the points in the desired image.
    #[pyo3(get)]
    desired_pixels: Py<PyArray2<f64>>,
    /// The controller's task error vector at each iteration (empty where the step failed).
    #[pyo3(get)]
    task_errors: Vec<Vec<f64>>,
}

#[pymethods]
impl Simulation {
    /// One column of the trajectory by name (e.g. "tx", "error_norm", "u3").
    fn __getitem__<'py>(&self, py: Python<'py>, column: &str) -> PyResult<Bound<'py, PyAny>> {
        let j = self
            .columns
            .iter()
            .position(|c| c == column)
            .ok_or_else(|| {
                pyo3::exceptions::PyKeyError::new_err(format!(
                    "no column {column:?} (columns: {})",
                    self.columns.join(", ")
                ))
            })?;
        let numpy = py.import("numpy")?;
        let column = self
            .trajectory
            .bind(py)
            .call_method1("__getitem__", ((py.Ellipsis(), j),))?;
        numpy.call_method1("ascontiguousarray", (column,))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let s = self.summary.bind(py);
        Ok(format!(
            "Simulation(scenario={}, method={}, converged={}, iterations={})",
            s.get_item("scenario")?.repr()?,
            s.get_item("method")?.repr()?,
            s.get_item("converged")?.repr()?,
            s.get_item("iterations")?
        ))
    }
}

impl Simulation {
    fn new(py: Python<'_>, result: &results::RunResult) -> PyResult<Self> {
        let points = result.rows.first().map_or(0, |r| r.pixels.len());
        let columns = results::trajectory_columns(points);
        let mut flat = Vec::with_capacity(result.rows.len() * columns.len());
        let mut cells = Vec::with_capacity(columns.len());
        for row in &result.rows {
            cells.clear();
            row.cells(&mut cells);
            flat.extend(cells.iter().map(|c| c.unwrap_or(f64::NAN)));
        }
        let trajectory = PyArray1::from_vec(py, flat)
            .reshape([result.rows.len(), columns.len()])?
            .unbind();
        Ok(Simulation {
            summary: to_python(py, &result.summary)?,
            trajectory,
            columns,
            desired_pixels: pixel_array(py, result.desired_pixels.iter().map(|p| Some(*p)))
                .unbind(),
            task_errors: result.rows.iter().map(|r| r.error.clone()).collect(),
        })
    }
}

/// One closed-loop run of `method` on `scenario`, as `trifocal-servo simulate`.
///
/// scenario: a Scenario, a scenario file or a built-in name (default: "general-motion"). noise_px,
/// seed: the pixel noise (None: the scenario's [noise] table, 0 px and seed 1 for the
/// built-ins). images: None (exact or noisy projections), "blobs" (rendered black dots and the
/// blob tracker) or "corners" (rendered textured boxes and the corner tracker). Returns a
/// Simulation: `summary` (the dict of summary.json), `trajectory` (numpy, with `columns`).
#[pyfunction]
#[pyo3(signature = (scenario=None, method="trifocal", noise_px=None, seed=None, images=None))]
pub fn simulate(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    method: &str,
    noise_px: Option<f64>,
    seed: Option<u64>,
    images: Option<&str>,
) -> PyResult<Simulation> {
    let scenario = match scenario {
        Some(s) => scenario_of(s)?,
        None => sim::Scenario::default_builtin().map_err(value_error)?,
    };
    let method = parse_method(method)?;
    let opts = run_options(&scenario, noise_px, seed)?;
    let imaging = match images {
        None => Imaging::Projections,
        Some(name) => Imaging::from_name(name).ok_or_else(|| {
            let known: Vec<&str> = Imaging::TRACKED.iter().map(|(n, _)| *n).collect();
            value_error(format!(
                "images: unknown {name:?} (known: {}, or None)",
                known.join(", ")
            ))
        })?,
    };
    let run = py
        .detach(|| sim::simulate(&scenario, opts, method, imaging, &mut |_| {}))
        .map_err(value_error)?;
    Simulation::new(py, &run.result)
}

/// Several methods on one scenario with the same noise draws, as `trifocal-servo compare`:
/// the list of comparison.json (one dict per method: the summary's fields, peak speeds,
/// convergence iteration, path straightness; or `setup_error` for a method that could not be
/// set up). methods: names (default: every method); threads: worker threads (default: all
/// cores; the numbers do not depend on it).
#[pyfunction]
#[pyo3(signature = (scenario, methods=None, noise_px=None, seed=None, threads=None))]
pub fn compare(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    methods: Option<Vec<String>>,
    noise_px: Option<f64>,
    seed: Option<u64>,
    threads: Option<usize>,
) -> PyResult<Py<PyAny>> {
    let scenario = scenario_of(scenario)?;
    let opts = run_options(&scenario, noise_px, seed)?;
    let named = methods
        .unwrap_or_default()
        .iter()
        .map(|m| Method::from_name(m.trim()).map_err(|e| value_error(format!("methods: {e}"))))
        .collect::<PyResult<Vec<Method>>>()?;
    let methods = sim::compared_methods(&named);
    let runs = detached(py, threads, || {
        sim::compare_methods(&scenario, opts, &methods, &|| {})
    })?;
    let outcomes: Vec<MethodOutcome> = methods
        .iter()
        .zip(&runs)
        .map(|(m, run)| MethodOutcome::of_run(&scenario.name, m.name(), run))
        .collect();
    to_python(py, &outcomes)
}

/// The `--flag` of a study setting as this module's keyword (`--noise-px` → `noise_px`).
fn keyword(flag: &str) -> String {
    flag.split('/')
        .map(|f| f.trim_start_matches("--").replace('-', "_"))
        .collect::<Vec<_>>()
        .join("/")
}

fn study_error(e: StudyError) -> PyErr {
    match e {
        StudyError::Config { flag, reason } => {
            let reason = ["--runs", "--samples"]
                .iter()
                .fold(reason, |r, f| r.replace(f, &keyword(f)));
            value_error(format!("{}: {reason}", keyword(flag)))
        }
        other => value_error(other),
    }
}

/// A robustness study of §6.2 or the convergence domain, as `trifocal-servo study KIND`: the
/// dict of study.json ({"kind", "methods": {name: {…}}, "config", "notes"}).
///
/// kind: "noise", "equilibrium", "coarse-pose", "coarse-calibration" or "basin". Settings left
/// at None take the command line's defaults (`trifocal-servo study KIND --help`): scenario (the
/// shipped study-motion case for noise and the coarse studies, general-motion otherwise),
/// methods, seed (1), runs (noise: 50), samples (basin: 2000), noise_px (noise: 1), iterations,
/// noise_current_only, average_frames, twist_filter (s), radius (m), max_angle (deg), goal_m,
/// goal_deg, divergence_m, threads and shard ("K/N"). The GIL is released while it runs; the
/// numbers depend only on the settings, not on the threads.
#[pyfunction]
#[pyo3(signature = (kind, scenario=None, methods=None, seed=None, runs=None, samples=None,
    noise_px=None, noise_current_only=None, average_frames=None, twist_filter=None,
    iterations=None, radius=None, max_angle=None, goal_m=None, goal_deg=None,
    divergence_m=None, threads=None, shard=None))]
#[allow(clippy::too_many_arguments)]
pub fn study(
    py: Python<'_>,
    kind: &str,
    scenario: Option<&Bound<'_, PyAny>>,
    methods: Option<Vec<String>>,
    seed: Option<u64>,
    runs: Option<usize>,
    samples: Option<usize>,
    noise_px: Option<f64>,
    noise_current_only: Option<bool>,
    average_frames: Option<usize>,
    twist_filter: Option<f64>,
    iterations: Option<usize>,
    radius: Option<f64>,
    max_angle: Option<f64>,
    goal_m: Option<f64>,
    goal_deg: Option<f64>,
    divergence_m: Option<f64>,
    threads: Option<usize>,
    shard: Option<&str>,
) -> PyResult<Py<PyAny>> {
    let kind = StudyKind::ALL
        .iter()
        .copied()
        .find(|k| k.name() == kind)
        .ok_or_else(|| {
            let known: Vec<&str> = StudyKind::ALL.iter().map(|k| k.name()).collect();
            value_error(format!(
                "kind: unknown study {kind:?} (known: {})",
                known.join(", ")
            ))
        })?;
    let scenario = match scenario {
        Some(s) => scenario_of(s)?,
        None => kind.scenario(None).map_err(value_error)?,
    };
    let d = StudyRequest::default();
    let request = StudyRequest {
        methods,
        seed: seed.unwrap_or(d.seed),
        runs,
        samples,
        noise_px,
        noise_current_only: noise_current_only.unwrap_or(d.noise_current_only),
        average_frames: average_frames.unwrap_or(d.average_frames),
        twist_filter_s: twist_filter.unwrap_or(d.twist_filter_s),
        iterations,
        radius_m: radius.unwrap_or(d.radius_m),
        max_angle_deg: max_angle.unwrap_or(d.max_angle_deg),
        goal_m: goal_m.unwrap_or(d.goal_m),
        goal_deg: goal_deg.unwrap_or(d.goal_deg),
        divergence_m: divergence_m.unwrap_or(d.divergence_m),
    };
    let config = request.config(kind, &scenario).map_err(study_error)?;
    config.validate().map_err(study_error)?;
    let shard = match shard {
        None => Shard::WHOLE,
        Some(s) => Shard::parse(s).map_err(|e| value_error(format!("shard: {e}")))?,
    };
    let file = detached(py, threads, || run_study(&config, &scenario, shard, &|| {}))?
        .map_err(study_error)?;
    let report = summarize(&file);
    to_python(py, &report.to_json())
}

/// The names of the control laws of the registry, the paper's first.
#[pyfunction]
pub fn methods() -> Vec<&'static str> {
    Method::ALL.iter().map(|m| m.name()).collect()
}
