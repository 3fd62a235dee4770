//! The planar route of Algorithm 1: steps 1, 2 and 6 of Zhang, Chaumette and Chen (2019, §3)
//! for a target that is a plane (a printed pattern, an AprilTag, the face of a box), where the
//! estimates of eq. (12)/(65) (the essential matrix between the initial and desired views) and
//! eq. (3) are degenerate. The views stay the paper's (F*, Fc, Fd) and so does the law (eq. 34–36);
//! only the way dRi, dti and m* are obtained changes:
//!
//! 1. the homography m_d ∝ H m_i between the initial and desired images (normalized DLT),
//!    scaled to the Euclidean homography H = dRi + (dti/d_i) n_iᵀ (n_i, d_i: the plane in Fi);
//! 2. its decomposition ([`geometry::decompose_homography`]: four solutions, cheirality on every
//!    point leaves two) and the choice between the remaining two ([`choose_solution`]), which
//!    gives dRi, the direction of dti and the plane (normal n_d and distance d_d in Fd, in units
//!    of ‖dti‖);
//! 6. m* by the plane's homography from Fd to F* instead of the transfer of eq. (16) (exact for a
//!    plane): X_* = dR*ᵀ(X_d − dt*) and n_dᵀX_d = d_d give
//!
//!    m* ∝ H_*d m_d,  H_*d = dR*ᵀ (I − dt* n_dᵀ / d_d).
//!
//! Steps 3–5 (dR*, dt*, eq. 14–15) are unchanged. The route is chosen from the data by the
//! relief the two images show ([`PlanarAnalysis::parallax`]), by plane + parallax (Irani and
//! Anandan 1996; Shashua and Navab 1996): X_d = Z_i H m_i + (h/d_i) dti for a point at the
//! distance h from the plane (towards the camera), so X_d / Z_i = H m_i + ρ (dti / d_i) with
//! ρ = h / Z_i, the point's distance from the plane relative to its depth in Fi. Crossed with m_d:
//! a_k + ρ_k b_k = 0 with a_k = m_d × H m_i and b_k = m_d × (dti/d_i), so
//! ρ_k = −(a_k · b_k)/‖b_k‖² (see [`Parallax`] for the noise and the check across the epipolar
//! lines).

use crate::SetupError;
use geometry::{
    decompose_homography, estimate_essential, estimate_homography, euclidean_homography,
    homography_rms_error, sampson_rms, visible_solutions, HomographyDecomposition, Mat3,
    PlanarMotion, Pose, Vec3,
};
use serde::{Deserialize, Serialize};

/// How Algorithm 1 obtains dRi, dti and m*: `[trifocal.reference] route`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RouteChoice {
    /// From the data: planar when the relief the images show is below `planar_relief`.
    #[default]
    Auto,
    /// Always the homography (the target is a plane).
    Planar,
    /// Always the essential matrix and the transfer of eq. (12)–(16) (the paper's).
    General,
}

/// The route Algorithm 1 took.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Route {
    /// Eq. (12)–(16): the essential matrix between the initial and desired views, the transfer.
    #[default]
    General,
    /// The homography of the plane, its decomposition, m* by the plane's homography.
    Planar,
    /// No translation between the initial and desired views (§6.2.2).
    PureRotation,
}

impl Route {
    /// The route's name in summaries, notes and the `ready` line.
    pub fn name(self) -> &'static str {
        match self {
            Route::General => "general",
            Route::Planar => "planar",
            Route::PureRotation => "pure-rotation",
        }
    }
}

/// How the two-fold ambiguity of the decomposition was settled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Resolution {
    /// Only one solution puts every point in front of both cameras.
    Cheirality,
    /// The two solutions' normals are more than the margin apart in their angle to the prior the
    /// user gave (`plane_normal`).
    Prior,
    /// Neither: the solution nearer the prior (or the optical axis) was taken to start with, and
    /// the third view (the current images as they come in) decides (see `AdaptiveTrifocalLaw`).
    Unresolved,
    /// The third view decided while servoing.
    ThirdView,
}

/// What the initial and desired images say about a planar target.
#[derive(Debug, Clone)]
pub struct PlanarAnalysis {
    /// The DLT homography m_d ∝ H m_i (det 1).
    pub homography: Mat3,
    /// Its RMS transfer error (pixels).
    pub rms_px: f64,
    /// The Euclidean homography (σ₂ = 1, signed).
    pub euclidean: Mat3,
    /// The solutions that put every point in front of both cameras (or, when none does, the ones
    /// that put the most: noise on a grazing view), at most two; empty for a pure rotation.
    pub solutions: Vec<PlanarMotion>,
    /// Solutions with the most points in front, when fewer than all are.
    pub points_in_front: usize,
    /// Pixels per normalized unit (the mean focal length).
    pub pixel_scale: f64,
    /// The essential matrix of eq. (65) between the initial and desired views and its
    /// conditioning ([`geometry::estimate_essential`]), when it can be estimated (≥ 8 points).
    pub essential: Option<(Mat3, f64)>,
    /// The RMS Sampson distance (pixels) of the points to the essential matrix of eq. (65): what
    /// is left once a two-view geometry is fitted, i.e. tracking noise (infinite when it cannot
    /// be estimated). On a plane the 8-point estimate is degenerate and this is large.
    pub epipolar_px: f64,
}

impl PlanarAnalysis {
    /// Steps 1–2 on the initial and desired images (normalized coordinates, same order).
    pub fn new(pixel_scale: f64, initial: &[Vec3], desired: &[Vec3]) -> Result<Self, SetupError> {
        let homography = estimate_homography(initial, desired)?;
        let rms_px = homography_rms_error(&homography, initial, desired) * pixel_scale;
        let euclidean = euclidean_homography(&homography, initial, desired)?;
        let decomposition = decompose_homography(&euclidean, initial, desired)?;
        let n = initial.len();
        let mut solutions = visible_solutions(&decomposition, n);
        let mut points_in_front = n;
        if solutions.is_empty() {
            if let HomographyDecomposition::Planar(all) = &decomposition {
                points_in_front = all.iter().map(|m| m.points_in_front).max().unwrap_or(0);
                solutions = visible_solutions(&decomposition, points_in_front);
                if points_in_front == 0 {
                    solutions.clear();
                }
            }
        }
        let essential = estimate_essential(initial, desired).ok();
        let epipolar_px = match &essential {
            Some((e, _)) => sampson_rms(e, initial, desired) * pixel_scale,
            None => f64::INFINITY,
        };
        Ok(PlanarAnalysis {
            essential,
            epipolar_px,
            homography,
            rms_px,
            euclidean,
            solutions,
            points_in_front,
            pixel_scale,
        })
    }

    /// ‖dti‖ / d_i of a solution (0 for none): the baseline over the plane's distance.
    pub fn translation_ratio(&self) -> f64 {
        self.solutions
            .iter()
            .map(|s| s.translation.norm())
            .fold(0.0, f64::max)
    }

    /// The parallax the images show relative to the plane of H with `solution` (module doc).
    pub fn parallax(
        &self,
        solution: &PlanarMotion,
        initial: &[Vec3],
        desired: &[Vec3],
    ) -> Parallax {
        let (mut along, mut across, mut leverage) = (0.0, 0.0, 0.0);
        for (mi, md) in initial.iter().zip(desired) {
            let md = md / md.z;
            let a = md.cross(&(self.euclidean * (mi / mi.z)));
            let b = md.cross(&solution.translation);
            let bb = b.norm_squared();
            leverage += bb;
            if bb > 0.0 {
                let rho = -a.dot(&b) / bb;
                along += rho * rho * bb;
                across += (a + b * rho).norm_squared();
            } else {
                across += a.norm_squared();
            }
        }
        let n = initial.len().max(1) as f64;
        Parallax {
            relief: if leverage > 0.0 {
                ((along - across).max(0.0) / leverage).sqrt()
            } else {
                f64::INFINITY
            },
            along_px: (along / n).sqrt() * self.pixel_scale,
            across_px: (across / n).sqrt() * self.pixel_scale,
            epipolar_px: self.epipolar_px,
        }
    }
}

/// The residual of the initial→desired homography split along and across the epipolar
/// directions of a solution (plane + parallax, module doc).
///
/// A point off the plane moves along its epipolar line (a_k + ρ_k b_k = 0); isotropic tracking
/// noise moves it as much along as across. So the parallax energy is the part along, less the
/// part across, and the relief (RMS ρ, noise removed on average) is
/// √(max(Σ along² − Σ across², 0) / Σ‖b_k‖²). What is left across the epipolar lines is noise
/// — or, when it is large, a sign that the scene is not a plane with parallax at all: the
/// homography fitted to a clearly non-planar scene is not induced by any plane, and its
/// decomposition (hence its epipole) is meaningless.
///
/// The route test ([`Parallax::looks_planar`]) therefore asks, besides a small relief, that the
/// residual across be what the two-view geometry itself leaves (the Sampson distance to the
/// essential matrix, [`PlanarAnalysis::epipolar_px`]: noise for any scene, large on a plane
/// where the 8-point estimate is degenerate), and below an absolute cap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Parallax {
    /// The relief: RMS distance of the points from the plane relative to their depth in Fi.
    pub relief: f64,
    /// RMS residual along the epipolar lines (pixels).
    pub along_px: f64,
    /// RMS residual across them (pixels): noise, or a non-planar scene.
    pub across_px: f64,
    /// [`PlanarAnalysis::epipolar_px`].
    pub epipolar_px: f64,
}

/// The residual across the epipolar lines is taken as noise up to this many times the
/// epipolar (Sampson) residual, plus [`NOISE_FLOOR_PX`].
pub const NOISE_RATIO: f64 = 3.0;
/// Residuals below this (pixels) are rounding or negligible noise.
pub const NOISE_FLOOR_PX: f64 = 0.05;

impl Parallax {
    /// The planar route's test: relief below `max_relief`, and the residual across the epipolar
    /// lines below `max_across_px` and no larger than noise ([`NOISE_RATIO`] × the epipolar
    /// residual + [`NOISE_FLOOR_PX`]).
    pub fn looks_planar(&self, max_relief: f64, max_across_px: f64) -> bool {
        self.relief < max_relief
            && self.across_px < max_across_px
            && self.across_px <= NOISE_RATIO * self.epipolar_px + NOISE_FLOOR_PX
    }
}

/// A plane in Fd: n_dᵀ X_d = d_d (unit n_d pointing from the camera to the plane, d_d > 0), d_d
/// in units of ‖dti‖ (Algorithm 1's scale).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlaneInDesired {
    /// n_d, the unit normal in Fd, pointing from the camera to the plane.
    pub normal: [f64; 3],
    /// d_d > 0, the plane's distance from the desired camera centre (units of ‖dti‖).
    pub distance: f64,
}

/// dRi, the unit dti and the plane in Fd (units of ‖dti‖) of a solution (X_d = dRi X_i + dti,
/// n_iᵀ X_i = d_i: with ‖dti‖ = 1, d_i = 1/‖dti/d_i‖ and n_dᵀX_d = d_i + n_dᵀ dti).
pub fn plane_of_solution(solution: &PlanarMotion) -> (Pose, PlaneInDesired) {
    let ratio = solution.translation.norm();
    let dti = solution.translation / ratio;
    let n_d = solution.normal_in_second();
    let d_i = 1.0 / ratio;
    (
        Pose::new(solution.rotation, dti),
        PlaneInDesired {
            normal: n_d.into(),
            distance: d_i + n_d.dot(&dti),
        },
    )
}

/// The choice among the visible solutions (see [`geometry::visible_solutions`]):
/// the index into `solutions`, and how it was made.
///
/// The rule: (1) cheirality on every point: a single visible solution is the scene; (2) with a
/// prior from the user (`prior`, a unit vector in Fd from the camera towards the target), the
/// solution whose normal in Fd is nearer it, when the other one is at least `margin_rad` farther;
/// (3) otherwise unresolved: the solution whose normal is nearer the prior, or without one nearer
/// the desired view's optical axis (a target that faces the camera at the goal, as targets are
/// set up), is taken to start with, and the third view — the current images as they come in —
/// decides (see `AdaptiveTrifocalLaw`).
pub fn choose_solution(
    solutions: &[PlanarMotion],
    prior: Option<&Vec3>,
    margin_rad: f64,
) -> (usize, Resolution) {
    match solutions.len() {
        0 | 1 => (0, Resolution::Cheirality),
        _ => {
            let axis = prior.copied().unwrap_or_else(Vec3::z);
            let angle = |s: &PlanarMotion| s.normal_in_second().angle(&axis);
            let (a, b) = (angle(&solutions[0]), angle(&solutions[1]));
            let best = if a <= b { 0 } else { 1 };
            if prior.is_some() && (a - b).abs() >= margin_rad {
                (best, Resolution::Prior)
            } else {
                (best, Resolution::Unresolved)
            }
        }
    }
}

/// Step 6 on a plane: m* = H_*d m_d (module doc) for the plane `plane` of Fd and the reference
/// frame `desired_from_reference` (dR*, dt*, in the units of the plane's distance).
pub fn planar_reference_points(
    desired: &[Vec3],
    plane: &PlaneInDesired,
    desired_from_reference: &Pose,
) -> Result<Vec<Vec3>, SetupError> {
    let n_d = Vec3::from(plane.normal);
    let dr_star = desired_from_reference.rotation_matrix();
    let dt_star = desired_from_reference.translation;
    // The plane's distance from F*'s centre: d_* = d_d − n_dᵀ dt*.
    let d_star = plane.distance - n_d.dot(&dt_star);
    if d_star.abs() < 1e-6 * plane.distance {
        return Err(SetupError::Degenerate { reason: "the plane of the target passes through the reference view's centre: choose another dt_star_factor or dt_star".into(), });
    }
    let h = dr_star.transpose() * (Mat3::identity() - dt_star * n_d.transpose() / plane.distance);
    desired
        .iter()
        .enumerate()
        .map(|(k, md)| {
            let m = h * md;
            if m.z.abs() > 1e-9 * m.norm() {
                Ok(m / m.z)
            } else {
                Err(SetupError::Degenerate { reason: format!(
                    "point {k} projects to infinity in the reference view; choose another dt_star_factor or dt_star"
                ) })
            }
        })
        .collect()
}
