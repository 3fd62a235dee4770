//! The registry of control laws, by name: what `--method NAME`, a scenario's per-method tables,
//! the studies and the live `serve` interface all build controllers from.
//!
//! Adding a method: a variant of [`Method`] (with its name in [`Method::ALL`] and
//! [`Method::name`]), its parameter table in [`MethodParams`], and an arm in [`Method::build`].

use crate::{
    AdaptiveTrifocalLaw, AllTensorLaw, AllTensorParams, Controller, GainParams, HomographyLaw,
    HomographyParams, Ibvs, IbvsParams, ParamError, Pbvs, SetupContext, SetupError, TensorPbvs,
    TensorPbvsParams, TrifocalFovLaw, TrifocalFovParams, TrifocalParams, TwoHalfD, UnknownMethod,
};
use serde::{Deserialize, Serialize};

/// A control law selectable by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The adaptive trifocal-tensor law of Zhang, Chaumette and Chen (IJRR 2019, eq. 34–36).
    Trifocal,
    /// The trifocal law following a planned path that keeps every point in the image
    /// ([`TrifocalFovLaw`](crate::TrifocalFovLaw)).
    TrifocalFov,
    /// Method 1 of §6.1: one point and homography elements (Silveira and Malis 2012).
    Homography,
    /// Method 2 of §6.1: all 27 normalized tensor elements (eq. 8–10).
    AllTensor,
    /// Method 3 of §6.1: the pose extracted from the tensor, then PBVS.
    TensorPbvs,
    /// Method 4 of §6.1: 2.5-D visual servoing (Malis and Chaumette 2000).
    #[serde(rename = "2.5d")]
    TwoHalfD,
    /// Image-based servoing on all points (ViSP's vpServo with vpFeaturePoint).
    Ibvs,
    /// Position-based servoing on (t, θu) from a pose estimated with the 3-D model.
    Pbvs,
}

impl Method {
    /// Every method, in the order comparisons list them.
    pub const ALL: &'static [Method] = &[
        Method::Trifocal,
        Method::TrifocalFov,
        Method::Homography,
        Method::AllTensor,
        Method::TensorPbvs,
        Method::TwoHalfD,
        Method::Ibvs,
        Method::Pbvs,
    ];

    /// The method's name on the command line, in scenario tables and in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Method::Trifocal => "trifocal",
            Method::TrifocalFov => "trifocal-fov",
            Method::Homography => "homography",
            Method::AllTensor => "all-tensor",
            Method::TensorPbvs => "tensor-pbvs",
            Method::TwoHalfD => "2.5d",
            Method::Ibvs => "ibvs",
            Method::Pbvs => "pbvs",
        }
    }

    /// The method of that name, or an error listing the known names.
    pub fn from_name(name: &str) -> Result<Method, UnknownMethod> {
        Method::ALL
            .iter()
            .copied()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
                UnknownMethod {
                    name: name.to_string(),
                    known: names.join(", "),
                }
            })
    }

    /// Builds the controller from what the caller knows at the start.
    ///
    /// ```
    /// use geometry::{Camera, Pose, Vec3};
    /// use servo::{Measurement, Method, MethodParams, SetupContext};
    ///
    /// let points: Vec<Vec3> = (0..9)
    ///     .map(|k| Vec3::new(0.15 * (k % 3) as f64 - 0.15, 0.15 * (k / 3) as f64 - 0.15, 0.8 + 0.1 * (k % 2) as f64))
    ///     .collect();
    /// let image = |d_from_c: &Pose| -> Vec<Vec3> {
    ///     points.iter().map(|x| { let c = d_from_c.inverse().transform(x); c / c.z }).collect()
    /// };
    /// let start = Pose::from_thetau(Vec3::new(0.1, 0.0, -0.1), Vec3::new(0.0, 0.1, 0.0));
    /// let (initial, desired) = (image(&start), image(&Pose::identity()));
    /// let camera = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
    /// let ctx = SetupContext {
    ///     camera: &camera,
    ///     initial: &initial,
    ///     desired: &desired,
    ///     desired_depths: None,
    ///     model_points: Some(&points),
    /// };
    /// // Any law of the registry, by name, with its default parameters.
    /// let mut pbvs = Method::from_name("pbvs").unwrap().build(&ctx, &MethodParams::default()).unwrap();
    /// let m: Vec<Option<Vec3>> = initial.iter().copied().map(Some).collect();
    /// let step = pbvs.step(&Measurement::points(&m), 0.033).unwrap();
    /// assert_eq!(pbvs.name(), "pbvs");
    /// assert!(step.twist.is_finite() && step.error_norm > 0.0);
    /// assert!(Method::from_name("visp").unwrap_err().to_string().contains("known: trifocal"));
    /// ```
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
            Method::TrifocalFov => Box::new(TrifocalFovLaw::new(
                ctx.camera,
                ctx.initial,
                ctx.desired,
                &params.trifocal,
                &params.trifocal_fov,
            )?),
            Method::Homography => Box::new(HomographyLaw::new(ctx, &params.homography)?),
            Method::AllTensor => Box::new(AllTensorLaw::new(ctx, &params.all_tensor)?),
            Method::TensorPbvs => Box::new(TensorPbvs::new(ctx, &params.tensor_pbvs)?),
            Method::TwoHalfD => Box::new(TwoHalfD::new(ctx, &params.two_half_d)?),
            Method::Ibvs => Box::new(Ibvs::new(ctx, &params.ibvs)?),
            Method::Pbvs => Box::new(Pbvs::new(ctx, &params.pbvs)?),
        })
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::from_name(s)
    }
}

/// Every method's parameters, one table per method (`[trifocal]`, `[ibvs]`, …), with defaults.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MethodParams {
    /// `[trifocal]`: the paper's law.
    #[serde(deserialize_with = "crate::table")]
    pub trifocal: TrifocalParams,
    /// `[trifocal-fov]`: trifocal-fov's own options (its law is `[trifocal]`).
    #[serde(rename = "trifocal-fov")]
    #[serde(deserialize_with = "crate::table")]
    pub trifocal_fov: TrifocalFovParams,
    /// `[homography]`: Method 1.
    #[serde(deserialize_with = "crate::table")]
    pub homography: HomographyParams,
    /// `[all-tensor]`: Method 2.
    #[serde(rename = "all-tensor")]
    #[serde(deserialize_with = "crate::table")]
    pub all_tensor: AllTensorParams,
    /// `[tensor-pbvs]`: Method 3.
    #[serde(rename = "tensor-pbvs")]
    #[serde(deserialize_with = "crate::table")]
    pub tensor_pbvs: TensorPbvsParams,
    /// `["2.5d"]`: Method 4.
    #[serde(rename = "2.5d")]
    #[serde(deserialize_with = "crate::table")]
    pub two_half_d: GainParams,
    /// `[ibvs]`.
    #[serde(deserialize_with = "crate::table")]
    pub ibvs: IbvsParams,
    /// `[pbvs]`.
    #[serde(deserialize_with = "crate::table")]
    pub pbvs: GainParams,
}

impl MethodParams {
    /// Checks every table; the error names the table and the field (`[trifocal] k1`).
    pub fn validate(&self) -> Result<(), ParamError> {
        let field = |table: &str, e: SetupError| match e {
            SetupError::Parameter { name, reason } => ParamError {
                field: format!("[{table}] {name}"),
                reason,
            },
            other => ParamError {
                field: format!("[{table}]"),
                reason: other.to_string(),
            },
        };
        self.trifocal.validate().map_err(|e| field("trifocal", e))?;
        (self.trifocal_fov.validate()).map_err(|e| field("trifocal-fov", e))?;
        (self.homography.validate()).map_err(|e| field("homography", e))?;
        (self.all_tensor.validate()).map_err(|e| field("all-tensor", e))?;
        (self.tensor_pbvs.validate()).map_err(|e| field("tensor-pbvs", e))?;
        (self.two_half_d.validate()).map_err(|e| field("2.5d", e))?;
        (self.ibvs.validate()).map_err(|e| field("ibvs", e))?;
        (self.pbvs.validate()).map_err(|e| field("pbvs", e))?;
        Ok(())
    }
}
