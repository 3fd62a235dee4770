//! Geometry for trifocal-servo: rigid poses on SE(3) with θu rotation vectors, the pinhole
//! camera, and the two- and three-view geometry of Zhang, Chaumette and Chen (IJRR 2019),
//! §2.2, §3 and appendix A: the trifocal tensor (eq. 1, 3, 13, 15, 16, 61–65), the essential
//! matrix and its decomposition, homographies and Hartley normalization.
//!
//! Frames are named in variables as `a_from_b`: `X_a = a_from_b * X_b`.

pub mod calibration;
pub mod camera;
pub mod constrained;
pub mod essential;
pub mod homography;
pub mod homography_decomposition;
pub mod linalg;
pub mod normalize;
pub mod planar;
pub mod pnp;
pub mod pose;
pub mod robust;
pub mod tensor;

pub use calibration::{CalibratedCamera, CalibrationError, Distortion};
pub use camera::Camera;
pub use constrained::ConstrainedTensorEstimator;
pub use essential::{decompose_essential, estimate_essential, EssentialDecomposition};
pub use homography::{estimate_homography, rotation_from_homography};
pub use homography_decomposition::{
    decompose_homography, euclidean_homography, visible_solutions, HomographyDecomposition,
    PlanarMotion,
};
pub use normalize::HartleyNormalization;
pub use planar::{planar_pose, PlanarTensorEstimator, PlaneFit};
pub use pose::{skew, Pose, Twist};
pub use robust::{RobustParams, RobustTensorEstimator, WeightedTensorEstimator};
pub use tensor::{transfer_point, TensorEstimator, TrifocalTensor};

use thiserror::Error;

/// Why a geometric estimate could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeometryError {
    #[error("need at least {needed} point correspondences, got {got}")]
    TooFewPoints { needed: usize, got: usize },
    #[error("degenerate configuration: {0}")]
    Degenerate(String),
    #[error("non-finite input or result in {0}")]
    NonFinite(&'static str),
}

pub type Vec3 = nalgebra::Vector3<f64>;
pub type Mat3 = nalgebra::Matrix3<f64>;
