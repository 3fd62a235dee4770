//! Scenario files: the simulated set-up of one visual servoing run (§6 and Table 1 of the paper).
//!
//! A scenario is a TOML document with the tables `[camera]`, `[initial]`, `[scene]`, `[servo]`
//! and the optional `[noise]`, `[trifocal]` (the latter is [`servo::TrifocalParams`]) and one
//! table per comparison method (`[ibvs]`, `[pbvs]`, `[all-tensor]`, `[tensor-pbvs]`, `["2.5d"]`,
//! `[homography]`; see [`servo::baselines`]).
//! Every table denies unknown fields so that typos are caught, and every problem is reported as
//! one line that names the file and the field: `general-motion.toml: [camera] fx: must be
//! in (0, 1000000] (got 0)`.
//!
//! Frames: the scene points are given in the desired camera frame Fd; `[initial]` is the pose
//! of the initial camera frame Fi in Fd, `X_d = R X_i + t` with `R = exp(θu)`, θu in degrees.

mod builtin;
mod error;
mod raw;

pub use error::ScenarioError;

use crate::{NoiseSettings, PixelSigma};
use error::{field_error, io_reason, line_column, syntax_error};
use geometry::{Camera, Interval, Num, Pose, Vec3};
use raw::RawScenario;
use servo::MethodParams;
use std::path::Path;
use vision::{BlobTrackerParams, RenderSettings};

/// Fewest scene points a scenario may have (the trifocal tensor estimate needs 7).
pub const MIN_POINTS: usize = 7;
/// Fewest scene points of a planar scene (the planar route of Algorithm 1 needs a homography:
/// one AprilTag's four corners).
pub const MIN_PLANAR_POINTS: usize = 4;
/// Points whose RMS distance to their plane is below this fraction of their spread are coplanar.
pub const COPLANAR_FLATNESS: f64 = 1e-9;
/// Two scene points closer than this (metres) are coincident.
pub const COINCIDENT_M: f64 = 1e-9;
/// Longest control period (seconds) a scenario may ask for.
pub const MAX_DT_S: f64 = 10.0;
/// Most control iterations a scenario may ask for (each one records a trajectory row).
pub const MAX_ITERATIONS: usize = 1_000_000;

/// The `[servo]` table: the control loop's timing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoSettings {
    /// Control period (seconds).
    pub dt: f64,
    /// The run stops after this many control iterations if it has not converged.
    pub max_iterations: usize,
    /// A point that leaves the image (or goes behind the camera) ends the run as a failure.
    pub stop_on_leave: bool,
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The scenario's name (in summaries and reports).
    pub name: String,
    /// What the scenario is, in words.
    pub description: String,
    /// The simulated camera (`[camera]`): an ideal pinhole.
    pub camera: Camera,
    /// ᵈM_i: the pose of the initial camera frame in the desired frame (`X_d = R X_i + t`).
    pub desired_from_initial: Pose,
    /// The scene points in the desired camera frame Fd (metres), by point id.
    pub points: Vec<Vec3>,
    /// The control loop's timing (`[servo]`).
    pub servo: ServoSettings,
    /// The pixel noise (`[noise]`).
    pub noise: NoiseSettings,
    /// Every method's parameters (the `[trifocal]`, `[ibvs]`, … tables).
    pub methods: MethodParams,
    /// What the camera images when the loop is closed through images (`[render]`).
    pub render: RenderSettings,
    /// The blob tracker's settings (`[tracker]`).
    pub tracker: BlobTrackerParams,
}

impl Scenario {
    /// Reads and validates a scenario file; errors name the file as `path` is written.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| ScenarioError::Read {
            file: file.clone(),
            reason: io_reason(&e),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let offset = e.utf8_error().valid_up_to();
            let line = line_column(e.as_bytes(), offset).0;
            ScenarioError::NotUtf8 {
                file: file.clone(),
                offset,
                line,
            }
        })?;
        Scenario::from_toml_str(&text, &file)
    }

    /// Parses and validates a scenario from TOML text; `file` labels the errors.
    ///
    /// ```
    /// use sim::Scenario;
    ///
    /// let text = Scenario::builtin_text("general-motion").unwrap();
    /// let s = Scenario::from_toml_str(text, "general-motion.toml").unwrap();
    /// assert_eq!((s.points.len(), s.camera.width, s.servo.max_iterations), (9, 640, 1500));
    /// // Every problem is one line naming the file and the field.
    /// let bad = text.replace("fx = 700.0", "fx = 0.0");
    /// let e = Scenario::from_toml_str(&bad, "mine.toml").unwrap_err();
    /// assert_eq!(e.to_string(), "mine.toml: [camera] fx: must be in (0, 1000000] (got 0)");
    /// let e = Scenario::from_toml_str(&format!("{text}\n[ibvs]\nlamda = 1\n"), "mine.toml").unwrap_err();
    /// assert!(e.to_string().starts_with("mine.toml: [ibvs] lamda: unknown field"), "{e}");
    /// ```
    pub fn from_toml_str(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        let de = toml::Deserializer::parse(text).map_err(|e| syntax_error(file, text, &e))?;
        let raw: RawScenario =
            serde_path_to_error::deserialize(de).map_err(|e| field_error(file, text, &e))?;
        let scenario = Scenario::from_raw(raw, file)?;
        scenario.validate(file)?;
        Ok(scenario)
    }

    /// A built-in scenario by name (see [`Scenario::builtin_names`]).
    ///
    /// ```
    /// use sim::Scenario;
    ///
    /// for name in Scenario::builtin_names() {
    ///     let s = Scenario::builtin(name).unwrap();
    ///     assert_eq!(s.name, name);
    /// }
    /// assert!(Scenario::builtin("table-2").is_err());
    /// ```
    pub fn builtin(name: &str) -> Result<Scenario, ScenarioError> {
        let (label, text) = builtin::BUILTINS
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| ScenarioError::UnknownBuiltin {
                name: name.to_string(),
            })?;
        Scenario::from_toml_str(text, &format!("{label}.toml"))
    }

    /// The names of the built-in scenarios, the default first.
    pub fn builtin_names() -> [&'static str; builtin::COUNT] {
        builtin::names()
    }

    /// The names of the built-ins that are the three cases of Table 1 (the others follow them in
    /// [`Scenario::builtin_names`]).
    pub fn table1_names() -> [&'static str; builtin::TABLE1] {
        std::array::from_fn(|k| builtin::BUILTINS[k].0)
    }

    /// The default scenario: built-in `general-motion`.
    pub fn default_builtin() -> Result<Scenario, ScenarioError> {
        Scenario::builtin(builtin::BUILTINS[0].0)
    }

    /// The TOML text of a built-in scenario.
    pub fn builtin_text(name: &str) -> Option<&'static str> {
        builtin::BUILTINS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
    }

    /// A command-line argument: an existing file is loaded, otherwise a built-in name is looked
    /// up, otherwise the error says there is neither.
    pub fn from_path_or_builtin(arg: &Path) -> Result<Scenario, ScenarioError> {
        if arg.exists() {
            return Scenario::load(arg);
        }
        match arg.to_str() {
            Some(name) if Scenario::builtin_text(name).is_some() => Scenario::builtin(name),
            _ if arg.extension().is_some() || arg.components().count() > 1 => Scenario::load(arg),
            _ => Err(ScenarioError::UnknownBuiltin {
                name: arg.display().to_string(),
            }),
        }
    }

    /// What the figures and reports say about this set-up.
    pub fn setup(&self) -> results::Setup {
        results::Setup {
            scenario: self.name.clone(),
            description: self.description.clone(),
            points: self.points.clone(),
            image_size: (self.camera.width, self.camera.height),
            dt: self.servo.dt,
        }
    }

    /// ᵈM_i as `(t, θu in degrees)`.
    pub fn initial_t_thetau_deg(&self) -> (Vec3, Vec3) {
        (
            self.desired_from_initial.translation,
            self.desired_from_initial.thetau().map(f64::to_degrees),
        )
    }

    fn from_raw(raw: RawScenario, file: &str) -> Result<Scenario, ScenarioError> {
        let err = |field: String, reason: String| ScenarioError::Field {
            file: file.to_string(),
            field,
            reason,
        };
        let three = |field: &str, xs: &[f64]| match xs {
            [x, y, z] => Ok(Vec3::new(*x, *y, *z)),
            _ => Err(err(
                field.to_string(),
                format!("must be 3 numbers [x, y, z] (got {})", xs.len()),
            )),
        };
        let t = three("[initial] t", &raw.initial.t)?;
        let thetau_deg = three("[initial] thetau_deg", &raw.initial.thetau_deg)?;
        bounded3(file, "[initial] t", &t, DISTANCE)?;
        bounded3(file, "[initial] thetau_deg", &thetau_deg, ANGLE_DEG)?;
        let points = raw
            .scene
            .points
            .iter()
            .enumerate()
            .map(|(i, p)| three(&format!("[scene] points[{i}]"), p))
            .collect::<Result<Vec<_>, _>>()?;
        let camera = raw.camera.resolve(file)?;
        Ok(Scenario {
            name: raw.name,
            description: raw.description,
            camera,
            desired_from_initial: Pose::from_thetau(t, thetau_deg.map(f64::to_radians)),
            points,
            servo: ServoSettings {
                dt: raw.servo.dt,
                max_iterations: raw.servo.max_iterations,
                stop_on_leave: raw.servo.stop_on_leave,
            },
            noise: NoiseSettings {
                pixel_sigma: PixelSigma::new(raw.noise.pixel_sigma)
                    .map_err(|e| err("[noise] pixel_sigma".into(), e.to_string()))?,
                seed: raw.noise.seed,
            },
            methods: MethodParams {
                trifocal: raw.trifocal,
                trifocal_fov: raw.trifocal_fov,
                homography: raw.homography,
                all_tensor: raw.all_tensor,
                tensor_pbvs: raw.tensor_pbvs,
                two_half_d: raw.two_half_d,
                ibvs: raw.ibvs,
                pbvs: raw.pbvs,
            },
            render: raw.render,
            tracker: raw.tracker,
        })
    }

    /// Checks every value of the scenario; `file` labels the errors.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        let err = |field: &str, reason: String| ScenarioError::Field {
            file: file.to_string(),
            field: field.to_string(),
            reason,
        };
        if self.name.trim().is_empty() {
            return Err(err("name", "must not be empty".into()));
        }
        self.camera
            .validate()
            .map_err(|e| err(&format!("[camera] {}", e.field), e.reason))?;
        let (t, _) = self.initial_t_thetau_deg();
        bounded3(file, "[initial] t", &t, DISTANCE)?;
        if !self.desired_from_initial.is_finite() {
            return Err(err("[initial] thetau_deg", "must be finite".into()));
        }
        Interval::positive(MAX_DT_S)
            .check(self.servo.dt)
            .map_err(|reason| err("[servo] dt", reason))?;
        let n = self.servo.max_iterations;
        if !(1..=MAX_ITERATIONS).contains(&n) {
            return Err(err(
                "[servo] max_iterations",
                format!("must be between 1 and {MAX_ITERATIONS} (got {n})"),
            ));
        }
        self.validate_points(file)?;
        self.render
            .validate()
            .map_err(|e| err(&format!("[render] {}", e.field), e.reason))?;
        if let Some(o) = self
            .render
            .occlusions
            .iter()
            .find(|o| o.point >= self.points.len())
        {
            return Err(err(
                "[render] occlusions",
                format!(
                    "point {} does not exist (the scene has {} points)",
                    o.point,
                    self.points.len()
                ),
            ));
        }
        self.tracker
            .validate()
            .map_err(|e| err(&format!("[tracker] {}", e.field), e.reason))?;
        self.methods.validate().map_err(|e| err(&e.field, e.reason))
    }

    fn validate_points(&self, file: &str) -> Result<(), ScenarioError> {
        let err = |field: String, reason: String| ScenarioError::Field {
            file: file.to_string(),
            field,
            reason,
        };
        let coplanar =
            geometry::PlaneFit::of(&self.points).is_some_and(|p| p.flatness() < COPLANAR_FLATNESS);
        if self.points.len() < MIN_POINTS && !(coplanar && self.points.len() >= MIN_PLANAR_POINTS) {
            return Err(err(
                "[scene] points".into(),
                format!(
                    "need at least {MIN_POINTS} points, or {MIN_PLANAR_POINTS} on one plane (got {})",
                    self.points.len()
                ),
            ));
        }
        let initial_from_desired = self.desired_from_initial.inverse();
        for (i, p) in self.points.iter().enumerate() {
            let field = format!("[scene] points[{i}]");
            bounded3(file, &field, p, DISTANCE)?;
            if p.z <= 0.0 {
                return Err(err(
                    field,
                    format!(
                        "behind the desired camera (z = {} m, must be > 0)",
                        Num(p.z)
                    ),
                ));
            }
            if let Some(j) = self.points[..i]
                .iter()
                .position(|q| (p - q).norm() < COINCIDENT_M)
            {
                return Err(err(
                    field,
                    format!(
                        "coincides with points[{j}] (closer than {} m)",
                        Num(COINCIDENT_M)
                    ),
                ));
            }
            let z_i = initial_from_desired.transform(p).z;
            if z_i <= 0.0 {
                return Err(err(
                    "[initial]".into(),
                    format!(
                        "puts points[{i}] behind the initial camera (depth {} m, must be > 0)",
                        Num(z_i)
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Scene points and the initial translation: metres from the desired camera.
const DISTANCE: Interval = Interval::symmetric(geometry::MAX_DISTANCE_M);
/// θu components in degrees (one turn either way).
const ANGLE_DEG: Interval = Interval::symmetric(360.0);

/// Each of the three numbers in `interval`, else an error naming the field and the numbers.
fn bounded3(file: &str, field: &str, v: &Vec3, interval: Interval) -> Result<(), ScenarioError> {
    if v.iter().all(|x| interval.contains(*x)) {
        return Ok(());
    }
    Err(ScenarioError::Field {
        file: file.to_string(),
        field: field.to_string(),
        reason: format!(
            "each number must be in {interval} (got [{}, {}, {}])",
            Num(v.x),
            Num(v.y),
            Num(v.z)
        ),
    })
}

#[cfg(test)]
mod tests;
