//! Visual features and control laws for eye-in-hand 6-DOF visual servoing.
//!
//! One trait, [`Controller`], carries every method: the trifocal-tensor law of Zhang, Chaumette
//! and Chen (IJRR 2019, §3–5: [`AdaptiveTrifocalLaw`]), the same law following a planned path
//! that keeps every point in the image ([`TrifocalFovLaw`]), and the baselines it is compared
//! with ([`Ibvs`], [`Pbvs`], [`TwoHalfD`], [`HomographyLaw`], [`AllTensorLaw`], [`TensorPbvs`]),
//! all built by name from the registry [`Method`]. A controller is built once from the initial and
//! desired images (normalized coordinates, eq. 2) and then stepped with the measured points of
//! each new image; it returns the camera twist `[v; ω]` in the current camera frame.
//! [`LiveSession`] wraps a controller for a real robot: pixels in, saturated twists out.
//! A planar target (a printed pattern, AprilTags) takes the planar route of Algorithm 1
//! ([`PlanarAnalysis`], [`Route`]).
//!
//! Every item is exported here, at the crate root; the modules are private. With the feature
//! `testing`, `servo::testing` holds the fixtures of the tests and benchmarks (Table 1's scene).

#![deny(missing_docs)]

mod baselines;
mod controller;
mod error;
mod features;
mod fov;
mod live;
mod methods;
mod planar;
mod reference;
mod table;
#[cfg(any(test, feature = "testing"))]
pub mod testing;
mod trifocal;

pub use baselines::{
    log_depth_interaction, pbvs_twist, point_interaction, pose_from_tensor, tensor_interaction,
    thetau_interaction, AllTensorLaw, AllTensorParams, DepthMode, GainParams, HomographyLaw,
    HomographyParams, Ibvs, IbvsParams, Pbvs, TensorPbvs, TensorPbvsParams, TwoHalfD,
    PINV_THRESHOLD,
};
pub use controller::{Controller, Measurement, SetupContext, Status, Step};
pub use error::{ParamError, SetupError, StepError, UnknownMethod};
pub use features::{
    auxiliary_tensor, feature_rates, ErrorSelection, SelectionRule, SignTest, TensorFeatures,
    SELECTION_TOLERANCE,
};
pub use fov::{
    algorithm2_margin, margin, pose_at, reconstruct, reference_centre, DistanceFromMotion,
    FovPlacement, PlanSummary, Shape, TrifocalFovLaw, TrifocalFovParams,
};
pub use live::{
    live_params, FrameError, FrameNotes, LiveOptions, LiveOutput, LiveParamsError, LiveSession,
    LiveSetup, LiveStatus, TwistLimits, MISMATCH_WEIGHT,
};
pub use methods::{Method, MethodParams};
pub use planar::{
    choose_solution, planar_reference_points, plane_of_solution, Parallax, PlanarAnalysis,
    PlaneInDesired, Resolution, Route, RouteChoice, NOISE_FLOOR_PX, NOISE_RATIO,
};
pub use reference::{
    ReferenceView, ReferenceViewParams, ReferenceViewReport, TwoViewEstimator,
    DEFAULT_PLANAR_RELIEF, MIN_POINTS_GENERAL, MIN_POINTS_PLANAR,
};
pub use table::table;
pub use trifocal::{
    AdaptiveTrifocalLaw, PureRotationStrategy, TensorEstimation, TrifocalParams, PLANE_CHECK_FLOOR,
    PLANE_CHECK_FRAMES, PLANE_CHECK_RATIO,
};
