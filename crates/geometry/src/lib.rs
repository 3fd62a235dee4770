//! Geometry for trifocal-servo: rigid poses on SE(3) with θu rotation vectors, the pinhole
//! camera and its lens distortion, and the two- and three-view geometry of Zhang, Chaumette and
//! Chen (IJRR 2019), §2.2, §3 and appendix A: the trifocal tensor (eq. 1, 13, 15, 16, 61–65)
//! and its estimators, the essential matrix, its decomposition and an optional nonlinear
//! (Sampson) refinement of the pose it gives, homographies and the decomposition of a plane's
//! homography, planar targets, the pose from a 3-D model, Hartley normalization.
//!
//! Frames are named in variables as `a_from_b`: `X_a = a_from_b * X_b`.
//!
//! The math core reads no file; reading calibration files (ROS `camera_info` YAML, ViSP XML)
//! is the optional `io` feature (on by default).
//!
//! Every item is exported here, at the crate root; the modules are private. With the feature
//! `testing`, `geometry::testing` holds the random scenes and poses of the tests.

#![deny(missing_docs)]

mod bounds;
mod calibration;
mod camera;
mod constrained;
mod error;
mod essential;
mod estimate;
mod homography;
mod homography_decomposition;
#[cfg(feature = "io")]
mod io;
mod linalg;
mod linear;
mod normalize;
mod planar;
mod pnp;
mod pose;
mod robust;
mod tensor;
#[cfg(any(test, feature = "testing"))]
pub mod testing;
mod two_view_refine;

pub use bounds::{
    short_numbers, Interval, Num, MAX_DISTANCE_M, MAX_DISTORTION_COEFFICIENT, MAX_FOCAL_PX,
    MAX_IMAGE_SIDE, MAX_PARAMETER,
};
pub use calibration::{CalibratedCamera, Distortion};
pub use camera::{Camera, CameraError};
pub use constrained::ConstrainedTensorEstimator;
pub use error::GeometryError;
pub use essential::{
    decompose_essential, estimate_essential, sampson_rms, triangulate_depths,
    EssentialDecomposition,
};
pub use estimate::{CheckedPoints, WeightedTensorEstimator};
pub use homography::{estimate_homography, homography_rms_error, rotation_from_homography};
pub use homography_decomposition::{
    decompose_homography, euclidean_homography, visible_solutions, HomographyDecomposition,
    PlanarMotion, PURE_ROTATION_TOLERANCE,
};
#[cfg(feature = "io")]
pub use io::CalibrationError;
pub use linalg::{inverse_iterations, smallest_eigenvector};
pub use linear::TensorEstimator;
pub use normalize::HartleyNormalization;
pub use planar::{planar_pose, weighted_homography, PlanarTensorEstimator, PlaneFit};
pub use pnp::{dlt_pose, initial_pose, refine_pose, PLANAR_START_FLATNESS};
pub use pose::{nearest_rotation, skew, thetau_of, Pose, Twist};
pub use robust::{transfer_residual, RobustParams, RobustTensorEstimator};
pub use tensor::{transfer_point, TrifocalTensor};
pub use two_view_refine::{
    refine_two_view, TwoViewRefinement, REFINE_MAX_ITERATIONS, REFINE_STARTS, REFINE_TOLERANCE,
};

/// A 3-vector of `f64` (points, translations, normalized image coordinates).
pub type Vec3 = nalgebra::Vector3<f64>;
/// A 3×3 matrix of `f64`.
pub type Mat3 = nalgebra::Matrix3<f64>;
