//! The scenario file as written: the tables and fields serde reads (every table denies unknown
//! fields), before they are checked and turned into a [`super::Scenario`].

use super::error::ScenarioError;
use geometry::Camera;
use serde::Deserialize;
use servo::{
    AllTensorParams, GainParams, HomographyParams, IbvsParams, TensorPbvsParams, TrifocalFovParams,
    TrifocalParams,
};
use std::path::Path;
use vision::{BlobTrackerParams, RenderSettings};

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a scenario document")]
pub(super) struct RawScenario {
    pub(super) name: String,
    pub(super) description: String,
    #[serde(deserialize_with = "servo::table")]
    pub(super) camera: RawCamera,
    #[serde(deserialize_with = "servo::table")]
    pub(super) initial: RawInitial,
    #[serde(deserialize_with = "servo::table")]
    pub(super) scene: RawScene,
    #[serde(deserialize_with = "servo::table")]
    pub(super) servo: RawServo,
    #[serde(default)]
    #[serde(deserialize_with = "servo::table")]
    pub(super) noise: RawNoise,
    #[serde(default)]
    #[serde(deserialize_with = "servo::table")]
    pub(super) trifocal: TrifocalParams,
    #[serde(default, rename = "trifocal-fov")]
    #[serde(deserialize_with = "servo::table")]
    pub(super) trifocal_fov: TrifocalFovParams,
    #[serde(default)]
    #[serde(deserialize_with = "servo::table")]
    pub(super) homography: HomographyParams,
    #[serde(default, rename = "all-tensor")]
    #[serde(deserialize_with = "servo::table")]
    pub(super) all_tensor: AllTensorParams,
    #[serde(default, rename = "tensor-pbvs")]
    #[serde(deserialize_with = "servo::table")]
    pub(super) tensor_pbvs: TensorPbvsParams,
    #[serde(default, rename = "2.5d")]
    #[serde(deserialize_with = "servo::table")]
    pub(super) two_half_d: GainParams,
    #[serde(default)]
    #[serde(deserialize_with = "servo::table")]
    pub(super) ibvs: IbvsParams,
    #[serde(default)]
    #[serde(deserialize_with = "servo::table")]
    pub(super) pbvs: GainParams,
    #[serde(default)]
    #[serde(deserialize_with = "servo::table")]
    pub(super) render: RenderSettings,
    #[serde(default)]
    #[serde(deserialize_with = "servo::table")]
    pub(super) tracker: BlobTrackerParams,
}

/// Either the six intrinsics or `file`, a calibration file (ROS camera_info YAML or ViSP XML)
/// relative to the scenario file. The simulated camera is an ideal pinhole: a file's distortion
/// coefficients are not simulated.
#[derive(Deserialize, Default)]
#[serde(default, deny_unknown_fields, expecting = "a [camera] table")]
pub(super) struct RawCamera {
    pub(super) file: Option<String>,
    pub(super) width: Option<u32>,
    pub(super) height: Option<u32>,
    pub(super) fx: Option<f64>,
    pub(super) fy: Option<f64>,
    pub(super) cx: Option<f64>,
    pub(super) cy: Option<f64>,
}

impl RawCamera {
    /// The camera, from the file (resolved beside `scenario_file`) or from the six fields.
    pub(super) fn resolve(&self, scenario_file: &str) -> Result<Camera, ScenarioError> {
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
pub(super) struct RawInitial {
    pub(super) t: Vec<f64>,
    pub(super) thetau_deg: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [scene] table")]
pub(super) struct RawScene {
    pub(super) points: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [servo] table")]
pub(super) struct RawServo {
    pub(super) dt: f64,
    pub(super) max_iterations: usize,
    #[serde(default = "default_stop_on_leave")]
    pub(super) stop_on_leave: bool,
}

fn default_stop_on_leave() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(default, deny_unknown_fields, expecting = "a [noise] table")]
pub(super) struct RawNoise {
    pub(super) pixel_sigma: f64,
    pub(super) seed: u64,
}

impl Default for RawNoise {
    fn default() -> Self {
        let d = crate::NoiseSettings::default();
        RawNoise {
            pixel_sigma: d.pixel_sigma.px(),
            seed: d.seed,
        }
    }
}
