//! The registry of control laws, by name: what `--method NAME`, a scenario's per-method tables,
//! the studies and the live `serve` interface all build controllers from.
//!
//! Adding a method: a variant of [`Method`] (with its name in [`Method::ALL`] and
//! [`Method::name`]), its parameter table in [`MethodParams`], and an arm in [`Method::build`].

use crate::{AdaptiveTrifocalLaw, Controller, SetupError, TrifocalParams};
use geometry::{Camera, Vec3};
use serde::{Deserialize, Serialize};

/// A control law selectable by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The adaptive trifocal-tensor law of Zhang, Chaumette and Chen (IJRR 2019, eq. 34–36).
    Trifocal,
}

impl Method {
    /// Every method, in the order comparisons list them.
    pub const ALL: &'static [Method] = &[Method::Trifocal];

    /// The method's name on the command line, in scenario tables and in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Method::Trifocal => "trifocal",
        }
    }

    /// The method of that name, or an error listing the known names.
    pub fn from_name(name: &str) -> Result<Method, String> {
        Method::ALL
            .iter()
            .copied()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
                format!("unknown method {name:?} (known: {})", names.join(", "))
            })
    }

    /// Builds the controller from what the caller knows at the start.
    pub fn build(
        self,
        ctx: &SetupContext,
        params: &MethodParams,
    ) -> Result<Box<dyn Controller>, SetupError> {
        Ok(match self {
            Method::Trifocal => Box::new(AdaptiveTrifocalLaw::new(
                ctx.camera,
                ctx.initial,
                ctx.desired,
                &params.trifocal,
            )?),
        })
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::from_name(s)
    }
}

/// What a controller is built from: the camera, the initial and desired images (normalized
/// coordinates, eq. 2, by point id) and, for the laws that need them, what a simulator or a
/// calibrated set-up knows besides.
#[derive(Debug, Clone, Copy)]
pub struct SetupContext<'a> {
    pub camera: &'a Camera,
    /// The image at the initial pose.
    pub initial: &'a [Vec3],
    /// The image at the desired pose.
    pub desired: &'a [Vec3],
    /// Depth of each point in the desired camera frame, when known (IBVS with desired depths).
    pub desired_depths: Option<&'a [f64]>,
    /// The 3-D model of the points in the desired camera frame, when known (PBVS).
    pub model_points: Option<&'a [Vec3]>,
}

/// Every method's parameters, one table per method (`[trifocal]`, `[ibvs]`, …), with defaults.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MethodParams {
    pub trifocal: TrifocalParams,
}

impl MethodParams {
    /// Checks every table; the error names the table and the field (`[trifocal] k1`).
    pub fn validate(&self) -> Result<(), (String, String)> {
        let field = |table: &str, e: SetupError| match e {
            SetupError::Parameter { name, reason } => (format!("[{table}] {name}"), reason),
            other => (format!("[{table}]"), other.to_string()),
        };
        self.trifocal.validate().map_err(|e| field("trifocal", e))?;
        Ok(())
    }
}
