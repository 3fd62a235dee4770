//! Scenario files: the simulated set-up of one visual servoing run (§6 and Table 1 of the paper).
//!
//! A scenario is a TOML document with the tables `[camera]`, `[initial]`, `[scene]`, `[servo]`
//! and the optional `[noise]`, `[trifocal]` (the latter is [`servo::TrifocalParams`]) and one
//! table per comparison method (`[ibvs]`, `[pbvs]`, `[all-tensor]`, `[tensor-pbvs]`, `["2.5d"]`,
//! `[homography]`; see [`servo::baselines`]).
//! Every table denies unknown fields so that typos are caught, and every problem is reported as
//! one line that names the file and the field: `general-motion.toml: [camera] fx: must be
//! positive and finite (got 0)`.
//!
//! Frames: the scene points are given in the desired camera frame Fd; `[initial]` is the pose
//! of the initial camera frame Fi in Fd, `X_d = R X_i + t` with `R = exp(θu)`, θu in degrees.

use geometry::{Camera, Pose, Vec3};
use serde::Deserialize;
use serde_path_to_error::Segment;
use servo::baselines::{
    AllTensorParams, HomographyParams, IbvsParams, PbvsParams, TensorPbvsParams, TwoHalfDParams,
};
use servo::{MethodParams, TrifocalFovParams, TrifocalParams};
use std::path::Path;
use thiserror::Error;
use vision::{BlobTrackerParams, RenderSettings};

/// The built-in scenarios (Table 1 of the paper), by name; the first is the default.
const BUILTINS: [(&str, &str); 3] = [
    (
        "general-motion",
        include_str!("../../../scenarios/general-motion.toml"),
    ),
    (
        "pure-translation",
        include_str!("../../../scenarios/pure-translation.toml"),
    ),
    (
        "large-rotation",
        include_str!("../../../scenarios/large-rotation.toml"),
    ),
];

/// Fewest scene points a scenario may have (the trifocal tensor estimate needs 7).
pub const MIN_POINTS: usize = 7;
/// Two scene points closer than this (metres) are coincident.
pub const COINCIDENT_M: f64 = 1e-9;
/// Most control iterations a scenario may ask for (each one records a trajectory row).
pub const MAX_ITERATIONS: usize = 1_000_000;

/// Why a scenario could not be read. Every variant displays as one line naming the file.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScenarioError {
    /// The file could not be read (not found, permission denied, a directory…).
    #[error("{file}: {reason}")]
    Read { file: String, reason: String },
    /// The file is not UTF-8 text (binary data).
    #[error("{file}: not a UTF-8 text file (invalid byte at offset {offset}, line {line})")]
    NotUtf8 {
        file: String,
        offset: usize,
        line: usize,
    },
    /// The file is not valid TOML.
    #[error("{file}: TOML syntax error at line {line}, column {column}: {message}")]
    Syntax {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// A field is missing, unknown, of the wrong type or has an invalid value.
    #[error("{file}: {field}: {reason}")]
    Field {
        file: String,
        field: String,
        reason: String,
    },
    /// A name that is neither a file nor a built-in scenario.
    #[error("{name}: no such file, and not a built-in scenario (built-ins: {})", Scenario::builtin_names().join(", "))]
    UnknownBuiltin { name: String },
}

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

/// The `[noise]` table: Gaussian noise added to every measured pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseSettings {
    /// Standard deviation of the noise on each pixel coordinate (pixels); 0 = exact.
    pub pixel_sigma: f64,
    /// Seed of the noise generator (ChaCha8).
    pub seed: u64,
}

impl Default for NoiseSettings {
    fn default() -> Self {
        NoiseSettings {
            pixel_sigma: 0.0,
            seed: 1,
        }
    }
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    pub camera: Camera,
    /// ᵈM_i: the pose of the initial camera frame in the desired frame (`X_d = R X_i + t`).
    pub desired_from_initial: Pose,
    /// The scene points in the desired camera frame Fd (metres), by point id.
    pub points: Vec<Vec3>,
    pub servo: ServoSettings,
    pub noise: NoiseSettings,
    /// Every method's parameters (the `[trifocal]`, `[ibvs]`, … tables).
    pub methods: MethodParams,
    /// What the camera images when the loop is closed through images (`[render]`).
    pub render: RenderSettings,
    /// The blob tracker's settings (`[tracker]`).
    pub tracker: BlobTrackerParams,
}

// ---- the file as written -------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a scenario document")]
struct RawScenario {
    name: String,
    description: String,
    camera: RawCamera,
    initial: RawInitial,
    scene: RawScene,
    servo: RawServo,
    #[serde(default)]
    noise: RawNoise,
    #[serde(default)]
    trifocal: TrifocalParams,
    #[serde(default, rename = "trifocal-fov")]
    trifocal_fov: TrifocalFovParams,
    #[serde(default)]
    homography: HomographyParams,
    #[serde(default, rename = "all-tensor")]
    all_tensor: AllTensorParams,
    #[serde(default, rename = "tensor-pbvs")]
    tensor_pbvs: TensorPbvsParams,
    #[serde(default, rename = "2.5d")]
    two_half_d: TwoHalfDParams,
    #[serde(default)]
    ibvs: IbvsParams,
    #[serde(default)]
    pbvs: PbvsParams,
    #[serde(default)]
    render: RenderSettings,
    #[serde(default)]
    tracker: BlobTrackerParams,
}

/// Either the six intrinsics or `file`, a calibration file (ROS camera_info YAML or ViSP XML)
/// relative to the scenario file. The simulated camera is an ideal pinhole: a file's distortion
/// coefficients are not simulated.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [camera] table")]
struct RawCamera {
    #[serde(default)]
    file: Option<String>,
    #[serde(default)]
    width: Option<u32>,
    #[serde(default)]
    height: Option<u32>,
    #[serde(default)]
    fx: Option<f64>,
    #[serde(default)]
    fy: Option<f64>,
    #[serde(default)]
    cx: Option<f64>,
    #[serde(default)]
    cy: Option<f64>,
}

impl RawCamera {
    /// The camera, from the file (resolved beside `scenario_file`) or from the six fields.
    fn resolve(&self, scenario_file: &str) -> Result<Camera, ScenarioError> {
        let err = |field: &str, reason: String| ScenarioError::Field {
            file: scenario_file.to_string(),
            field: format!("[camera] {field}"),
            reason,
        };
        let fields = [
            ("width", self.width.is_some()),
            ("height", self.height.is_some()),
            ("fx", self.fx.is_some()),
            ("fy", self.fy.is_some()),
            ("cx", self.cx.is_some()),
            ("cy", self.cy.is_some()),
        ];
        match &self.file {
            Some(file) => {
                if let Some((name, _)) = fields.iter().find(|(_, given)| *given) {
                    return Err(err(
                        name,
                        "give either `file` or the intrinsics, not both".into(),
                    ));
                }
                let path = Path::new(scenario_file)
                    .parent()
                    .unwrap_or(Path::new(""))
                    .join(file);
                geometry::CalibratedCamera::load(&path)
                    .map(|c| c.camera)
                    .map_err(|e| err("file", e.to_string()))
            }
            None => {
                if let Some((name, _)) = fields.iter().find(|(_, given)| !*given) {
                    return Err(err(name, "missing (or give `file`)".into()));
                }
                Ok(Camera::new(
                    self.fx.unwrap_or_default(),
                    self.fy.unwrap_or_default(),
                    self.cx.unwrap_or_default(),
                    self.cy.unwrap_or_default(),
                    self.width.unwrap_or_default(),
                    self.height.unwrap_or_default(),
                ))
            }
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an [initial] table")]
struct RawInitial {
    t: Vec<f64>,
    thetau_deg: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [scene] table")]
struct RawScene {
    points: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [servo] table")]
struct RawServo {
    dt: f64,
    max_iterations: usize,
    #[serde(default = "default_stop_on_leave")]
    stop_on_leave: bool,
}

fn default_stop_on_leave() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(default, deny_unknown_fields, expecting = "a [noise] table")]
struct RawNoise {
    pixel_sigma: f64,
    seed: u64,
}

impl Default for RawNoise {
    fn default() -> Self {
        let d = NoiseSettings::default();
        RawNoise {
            pixel_sigma: d.pixel_sigma,
            seed: d.seed,
        }
    }
}

/// The paths of the keys that hold tables (shown as `[table]` in messages).
const TABLES: [&str; 18] = [
    "camera",
    "initial",
    "scene",
    "servo",
    "noise",
    "trifocal",
    "trifocal.reference",
    "trifocal-fov",
    "homography",
    "all-tensor",
    "all-tensor.reference",
    "tensor-pbvs",
    "tensor-pbvs.reference",
    "2.5d",
    "ibvs",
    "pbvs",
    "render",
    "tracker",
];

// ---- loading ---------------------------------------------------------------------------------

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
    pub fn from_toml_str(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        let de = toml::Deserializer::parse(text).map_err(|e| syntax_error(file, text, &e))?;
        let raw: RawScenario =
            serde_path_to_error::deserialize(de).map_err(|e| field_error(file, text, &e))?;
        let scenario = Scenario::from_raw(raw, file)?;
        scenario.validate(file)?;
        Ok(scenario)
    }

    /// A built-in scenario by name (see [`Scenario::builtin_names`]).
    pub fn builtin(name: &str) -> Result<Scenario, ScenarioError> {
        let (label, text) = BUILTINS.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            ScenarioError::UnknownBuiltin {
                name: name.to_string(),
            }
        })?;
        Scenario::from_toml_str(text, &format!("{label}.toml"))
    }

    /// The names of the built-in scenarios, the default first.
    pub fn builtin_names() -> [&'static str; 3] {
        BUILTINS.map(|(n, _)| n)
    }

    /// The default scenario: built-in `general-motion`.
    pub fn default_builtin() -> Result<Scenario, ScenarioError> {
        Scenario::builtin(BUILTINS[0].0)
    }

    /// The TOML text of a built-in scenario.
    pub fn builtin_text(name: &str) -> Option<&'static str> {
        BUILTINS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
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
        finite3(file, "[initial] t", &t)?;
        finite3(file, "[initial] thetau_deg", &thetau_deg)?;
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
                pixel_sigma: raw.noise.pixel_sigma,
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
        let cam = &self.camera;
        for (field, x) in [("[camera] fx", cam.fx), ("[camera] fy", cam.fy)] {
            if !(x.is_finite() && x > 0.0) {
                return Err(err(field, format!("must be positive and finite (got {x})")));
            }
        }
        for (field, x) in [("[camera] cx", cam.cx), ("[camera] cy", cam.cy)] {
            if !x.is_finite() {
                return Err(err(field, format!("must be finite (got {x})")));
            }
        }
        for (field, n) in [
            ("[camera] width", cam.width),
            ("[camera] height", cam.height),
        ] {
            if n == 0 {
                return Err(err(field, "must be a positive integer (got 0)".into()));
            }
        }
        let (t, _) = self.initial_t_thetau_deg();
        finite3(file, "[initial] t", &t)?;
        if !self.desired_from_initial.is_finite() {
            return Err(err("[initial] thetau_deg", "must be finite".into()));
        }
        let dt = self.servo.dt;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(err(
                "[servo] dt",
                format!("must be positive and finite (got {dt})"),
            ));
        }
        let n = self.servo.max_iterations;
        if !(1..=MAX_ITERATIONS).contains(&n) {
            return Err(err(
                "[servo] max_iterations",
                format!("must be between 1 and {MAX_ITERATIONS} (got {n})"),
            ));
        }
        check_pixel_sigma(self.noise.pixel_sigma).map_err(|r| err("[noise] pixel_sigma", r))?;
        self.validate_points(file)?;
        self.render
            .validate()
            .map_err(|(field, reason)| err(&format!("[render] {field}"), reason))?;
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
            .map_err(|(field, reason)| err(&format!("[tracker] {field}"), reason))?;
        self.methods
            .validate()
            .map_err(|(field, reason)| err(&field, reason))
    }

    fn validate_points(&self, file: &str) -> Result<(), ScenarioError> {
        let err = |field: String, reason: String| ScenarioError::Field {
            file: file.to_string(),
            field,
            reason,
        };
        if self.points.len() < MIN_POINTS {
            return Err(err(
                "[scene] points".into(),
                format!(
                    "need at least {MIN_POINTS} points (got {})",
                    self.points.len()
                ),
            ));
        }
        let initial_from_desired = self.desired_from_initial.inverse();
        for (i, p) in self.points.iter().enumerate() {
            let field = format!("[scene] points[{i}]");
            finite3(file, &field, p)?;
            if p.z <= 0.0 {
                return Err(err(
                    field,
                    format!("behind the desired camera (z = {} m, must be > 0)", p.z),
                ));
            }
            if let Some(j) = self.points[..i]
                .iter()
                .position(|q| (p - q).norm() < COINCIDENT_M)
            {
                return Err(err(
                    field,
                    format!("coincides with points[{j}] (closer than {COINCIDENT_M} m)"),
                ));
            }
            let z_i = initial_from_desired.transform(p).z;
            if z_i <= 0.0 {
                return Err(err(
                    "[initial]".into(),
                    format!(
                        "puts points[{i}] behind the initial camera (depth {z_i} m, must be > 0)"
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// `Ok` for a valid pixel noise standard deviation (finite, ≥ 0), else the reason.
pub fn check_pixel_sigma(sigma: f64) -> Result<(), String> {
    if sigma.is_finite() && sigma >= 0.0 {
        Ok(())
    } else {
        Err(format!("must be non-negative and finite (got {sigma})"))
    }
}

fn finite3(file: &str, field: &str, v: &Vec3) -> Result<(), ScenarioError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ScenarioError::Field {
            file: file.to_string(),
            field: field.to_string(),
            reason: format!("must be finite numbers (got [{}, {}, {}])", v.x, v.y, v.z),
        })
    }
}

// ---- error messages --------------------------------------------------------------------------

fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "file not found".into(),
        std::io::ErrorKind::PermissionDenied => "permission denied".into(),
        std::io::ErrorKind::IsADirectory => "is a directory, not a scenario file".into(),
        _ => format!("cannot read: {}", one_line(&e.to_string())),
    }
}

/// Collapses whitespace runs (including newlines) into single spaces.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// 1-based line and column (in characters) of a byte offset.
fn line_column(text: &[u8], offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    let column = String::from_utf8_lossy(&before[line_start..])
        .chars()
        .count()
        + 1;
    (line, column)
}

fn syntax_error(file: &str, text: &str, e: &toml::de::Error) -> ScenarioError {
    let (line, column) = e
        .span()
        .map_or((1, 1), |s| line_column(text.as_bytes(), s.start));
    ScenarioError::Syntax {
        file: file.to_string(),
        line,
        column,
        message: one_line(e.message()),
    }
}

fn field_error(
    file: &str,
    text: &str,
    e: &serde_path_to_error::Error<toml::de::Error>,
) -> ScenarioError {
    let mut keys: Vec<String> = Vec::new();
    for segment in e.path().iter() {
        match segment {
            Segment::Map { key } => keys.push(key.clone()),
            Segment::Seq { index } => match keys.last_mut() {
                Some(k) => k.push_str(&format!("[{index}]")),
                None => keys.push(format!("[{index}]")),
            },
            Segment::Enum { variant } => keys.push(variant.clone()),
            Segment::Unknown => keys.push("?".into()),
        }
    }
    let message = one_line(e.inner().message());
    let line = e
        .inner()
        .span()
        .map(|s| line_column(text.as_bytes(), s.start).0);
    let at_line = |reason: String| match line {
        Some(l) => format!("{reason} (line {l})"),
        None => reason,
    };
    let reason = if let Some(name) = quoted_after(&message, "missing field `") {
        keys.push(name.to_string());
        let what = if TABLES.contains(&keys.join(".").as_str()) {
            "table"
        } else {
            "field"
        };
        format!("missing {what} (required)")
    } else if let Some(name) = quoted_after(&message, "unknown field `") {
        if keys.last().map(String::as_str) != Some(name) {
            keys.push(name.to_string());
        }
        let rest = &message["unknown field `".len() + name.len() + 1..];
        at_line(format!("unknown field{rest}").replace('`', ""))
    } else {
        at_line(plain_expected(&message).replace('`', ""))
    };
    ScenarioError::Field {
        file: file.to_string(),
        field: field_label(&keys),
        reason,
    }
}

/// Replaces the Rust type names serde puts after `expected` with TOML words.
fn plain_expected(message: &str) -> String {
    let Some(at) = message.rfind("expected ") else {
        return message.to_string();
    };
    let (head, expected) = message.split_at(at + "expected ".len());
    let plain = match expected {
        "u8" | "u16" | "u32" | "u64" | "usize" => "a non-negative integer",
        "i8" | "i16" | "i32" | "i64" | "isize" => "an integer",
        "f32" | "f64" => "a number",
        "a sequence" => "an array",
        other => other,
    };
    format!("{head}{plain}")
}

/// `missing field `fx`` → `fx` for the prefix `missing field ``.
fn quoted_after<'a>(message: &'a str, prefix: &str) -> Option<&'a str> {
    let rest = message.strip_prefix(prefix)?;
    rest.find('`').map(|end| &rest[..end])
}

/// `["camera", "fx"]` → `[camera] fx`; `["scene", "points[3]"]` → `[scene] points[3]`;
/// `["camera"]` → `[camera]`; `["name"]` → `name`.
fn field_label(keys: &[String]) -> String {
    let bare: Vec<&str> = keys
        .iter()
        .map(|k| k.split('[').next().unwrap_or(k))
        .collect();
    if keys.is_empty() {
        return "(document)".into();
    }
    if keys.iter().all(|k| !k.contains('[')) && TABLES.contains(&bare.join(".").as_str()) {
        return format!("[{}]", keys.join("."));
    }
    match keys.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, tables)) => format!("[{}] {last}", tables.join(".")),
        None => "(document)".into(),
    }
}

#[cfg(test)]
mod tests;
