//! The parameters of Algorithm 1 (the `[trifocal.reference]` table) and their checks: where F*
//! goes (step 3), the §6.2.3 biases, the planar route's prior, the inputs' counts.

use super::two_view::TwoViewEstimator;
use crate::planar::RouteChoice;
use crate::SetupError;
use geometry::{GeometryError, Pose, Vec3};
use nalgebra::Rotation3;
use serde::{Deserialize, Serialize};

/// How the virtual reference frame F* is placed (Algorithm 1, step 3). The `[trifocal.reference]`
/// table of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceViewParams {
    /// dR* as a θu vector in degrees; absent: dR* = dRi (§6).
    pub dr_star_thetau_deg: Option<[f64; 3]>,
    /// dt* = factor · dti, in the scaled units of dti (‖dti‖ = 1); §6 uses −0.5.
    pub dt_star_factor: f64,
    /// An explicit dt* in the scaled units of dti; overrides `dt_star_factor`.
    pub dt_star: Option<[f64; 3]>,
    /// dt* (metres) for a start in pure rotation (§6.2.2 uses [0.4, −0.3, −0.6]).
    pub pure_rotation_dt_star: [f64; 3],
    /// The assumed distance (metres) of the points from the camera centre in a pure rotation.
    pub pure_rotation_depth: f64,
    /// A homography that explains the initial→desired motion to this RMS error (pixels) and is a
    /// rotation means a pure rotation.
    pub pure_rotation_parallax_px: f64,
    /// A bias added to the θu vector (degrees) of the estimated dRi before it is used (and,
    /// with dR* = dRi, to dR*): the coarse-pose robustness test of §6.2.3 (5° per axis).
    pub dri_bias_deg: [f64; 3],
    /// A bias added to the estimated unit dti (in units of ‖dti‖, per axis), which is then
    /// normalized again: §6.2.3's 5 % per axis. (A uniform relative scaling of dti would change
    /// nothing: eq. 14–16 with dt* = factor · dti are invariant to the scale of dti.)
    pub dti_bias: [f64; 3],
    /// How dRi, dti and m* are obtained: `auto` (from the relief the images show), `planar` (the
    /// homography of a planar target), `general` (the essential matrix and eq. 16).
    pub route: RouteChoice,
    /// With `route = "auto"`: the planar route is taken below this relief (RMS distance of the
    /// points from the plane of the initial→desired homography, relative to their depth; see
    /// [`crate::PlanarAnalysis`]).
    pub planar_relief: f64,
    /// With `route = "auto"`: the planar route also needs the initial→desired homography's
    /// residual across the epipolar lines (see [`crate::Parallax`]) below this (pixels):
    /// tracking noise, not a non-planar scene. Raise it for a tracker noisier than ~1 px.
    pub planar_residual_px: f64,
    /// A prior on the target's normal in Fd (any length, from the camera towards the target),
    /// which chooses between the two solutions of the planar decomposition (see
    /// [`crate::choose_solution`]); absent: the third view chooses while servoing,
    /// starting from the solution whose normal is nearer the optical axis.
    pub plane_normal: Option<[f64; 3]>,
    /// The prior decides when the other solution's normal is at least this much farther from it
    /// (degrees); otherwise the third view decides while servoing.
    pub plane_normal_margin_deg: f64,
    /// Below this ratio of the baseline to the target's distance, ‖dti‖/d (from the homography),
    /// and with no parallax (`pure_rotation_parallax_px`), the start is a pure rotation.
    pub pure_rotation_translation: f64,
    /// General route, step 2: dRi and dti from the linear eq. (65) (`linear`, the paper's) or
    /// refined on the Sampson distance (`refined`).
    pub two_view: TwoViewEstimator,
}

impl Default for ReferenceViewParams {
    fn default() -> Self {
        ReferenceViewParams {
            dr_star_thetau_deg: None,
            dt_star_factor: -0.5,
            dt_star: None,
            pure_rotation_dt_star: [0.4, -0.3, -0.6],
            pure_rotation_depth: 1.0,
            pure_rotation_parallax_px: 0.5,
            dri_bias_deg: [0.0; 3],
            dti_bias: [0.0; 3],
            route: RouteChoice::Auto,
            planar_relief: DEFAULT_PLANAR_RELIEF,
            planar_residual_px: 2.0,
            plane_normal: None,
            plane_normal_margin_deg: 10.0,
            pure_rotation_translation: 0.01,
            two_view: TwoViewEstimator::Linear,
        }
    }
}

impl ReferenceViewParams {
    /// Every number in range, else a parameter error naming the field
    /// (`reference.dt_star_factor`); checked when a scenario is read, before any set-up.
    ///
    /// ```
    /// use servo::ReferenceViewParams;
    ///
    /// assert!(ReferenceViewParams::default().validate().is_ok());
    /// let p = ReferenceViewParams { pure_rotation_depth: 1e308, ..Default::default() };
    /// assert_eq!(
    ///     p.validate().unwrap_err().to_string(),
    ///     "invalid parameter reference.pure_rotation_depth: must be in (0, 10000] (got 1e308)"
    /// );
    /// ```
    pub fn validate(&self) -> Result<(), SetupError> {
        use geometry::{Interval, MAX_DISTANCE_M, MAX_IMAGE_SIDE};
        let angle = Interval::symmetric(360.0);
        let scaled = Interval::symmetric(1e3);
        let pixels = Interval::non_negative(MAX_IMAGE_SIDE as f64);
        let check = |name: &'static str, x: f64, i: Interval| {
            i.check(x).map_err(|reason| parameter(name, reason))
        };
        let check3 = |name: &'static str, v: [f64; 3], i: Interval| {
            v.iter().try_for_each(|x| check(name, *x, i))
        };
        if let Some(tu) = self.dr_star_thetau_deg {
            check3("reference.dr_star_thetau_deg", tu, angle)?;
        }
        check("reference.dt_star_factor", self.dt_star_factor, scaled)?;
        if let Some(t) = self.dt_star {
            check3("reference.dt_star", t, scaled)?;
        }
        let distance = Interval::symmetric(MAX_DISTANCE_M);
        check3(
            "reference.pure_rotation_dt_star",
            self.pure_rotation_dt_star,
            distance,
        )?;
        let depth = Interval::positive(MAX_DISTANCE_M);
        check(
            "reference.pure_rotation_depth",
            self.pure_rotation_depth,
            depth,
        )?;
        let parallax = self.pure_rotation_parallax_px;
        check("reference.pure_rotation_parallax_px", parallax, pixels)?;
        check3("reference.dri_bias_deg", self.dri_bias_deg, angle)?;
        check3("reference.dti_bias", self.dti_bias, scaled)?;
        let ratio = Interval::non_negative(1e3);
        check("reference.planar_relief", self.planar_relief, ratio)?;
        check(
            "reference.planar_residual_px",
            self.planar_residual_px,
            pixels,
        )?;
        if let Some(n) = self.plane_normal {
            check3(
                "reference.plane_normal",
                n,
                Interval::symmetric(geometry::MAX_PARAMETER),
            )?;
        }
        let margin = Interval::closed(0.0, 180.0);
        check(
            "reference.plane_normal_margin_deg",
            self.plane_normal_margin_deg,
            margin,
        )?;
        check(
            "reference.pure_rotation_translation",
            self.pure_rotation_translation,
            ratio,
        )
    }
}

/// The default switch point of the automatic route (see the README's relief table).
pub const DEFAULT_PLANAR_RELIEF: f64 = 0.02;

pub(super) fn parameter(name: &'static str, reason: impl Into<String>) -> SetupError {
    SetupError::Parameter {
        name,
        reason: reason.into(),
    }
}

/// The §6.2.3 biases of the estimated dRi and dti (zero by default).
pub(super) struct Biases {
    rotation: Vec3,
    translation: Vec3,
}

impl Biases {
    pub(super) fn new(params: &ReferenceViewParams) -> Result<Self, SetupError> {
        Ok(Biases {
            rotation: finite3(params.dri_bias_deg, "dri_bias_deg")? * std::f64::consts::PI / 180.0,
            translation: finite3(params.dti_bias, "dti_bias")?,
        })
    }

    /// θu of the rotation plus the rotation bias.
    pub(super) fn rotation(&self, r: Rotation3<f64>) -> Rotation3<f64> {
        if self.rotation == Vec3::zeros() {
            r
        } else {
            Rotation3::new(geometry::thetau_of(&r) + self.rotation)
        }
    }

    /// dRi and the unit dti with both biases (dti normalized again).
    pub(super) fn pose(
        &self,
        rotation: Rotation3<f64>,
        unit_translation: Vec3,
    ) -> Result<Pose, SetupError> {
        let mut t = unit_translation;
        if self.translation != Vec3::zeros() {
            t += self.translation;
            if t.norm() < 1e-9 {
                return Err(parameter("dti_bias", "cancels dti"));
            }
            t = t.normalize();
        }
        Ok(Pose::new(self.rotation(rotation), t))
    }
}

/// Step 3: F* relative to Fd, dR* (dRi by default) and dt* (a factor of dti by default).
pub(super) fn place_reference(
    dri: &Pose,
    params: &ReferenceViewParams,
) -> Result<Pose, SetupError> {
    let dr_star = match params.dr_star_thetau_deg {
        Some(tu) => rotation_from_deg(tu, "dr_star_thetau_deg")?,
        None => dri.rotation,
    };
    let dt_star = match params.dt_star {
        Some(t) => finite3(t, "dt_star")?,
        None => dri.translation * params.dt_star_factor,
    };
    if dt_star.norm() < 1e-9 {
        return Err(parameter(
            "dt_star",
            "dt* must not be zero: F* would coincide with Fd (appendix A)",
        ));
    }
    Ok(Pose::new(dr_star, dt_star))
}

/// The unit prior on the target's normal in Fd, if the user gave one.
pub(super) fn plane_prior(params: &ReferenceViewParams) -> Result<Option<Vec3>, SetupError> {
    match params.plane_normal {
        None => Ok(None),
        Some(n) => {
            let n = finite3(n, "plane_normal")?;
            if n.norm() < 1e-12 {
                return Err(parameter("plane_normal", "must not be zero"));
            }
            Ok(Some(n.normalize()))
        }
    }
}

pub(super) fn prior_text(params: &ReferenceViewParams) -> String {
    match params.plane_normal {
        None => "the optical axis of Fd".into(),
        Some(n) => format!("plane_normal = [{}, {}, {}]", n[0], n[1], n[2]),
    }
}

/// The general route (eq. 65) needs eight correspondences; the planar one four (a homography).
pub const MIN_POINTS_GENERAL: usize = 8;
/// The fewest points of the planar route.
pub const MIN_POINTS_PLANAR: usize = 4;

pub(super) fn validate_inputs(a: &[Vec3], b: &[Vec3], min: usize) -> Result<(), SetupError> {
    if a.len() != b.len() {
        return Err(SetupError::Degenerate {
            reason: format!("{} initial points but {} desired points", a.len(), b.len()),
        });
    }
    if a.len() < min {
        return Err(GeometryError::TooFewPoints {
            needed: min,
            got: a.len(),
        }
        .into());
    }
    if a.iter().chain(b).any(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(GeometryError::NonFinite {
            what: "initial or desired points",
        }
        .into());
    }
    Ok(())
}

pub(super) fn finite3(v: [f64; 3], name: &'static str) -> Result<Vec3, SetupError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vec3::new(v[0], v[1], v[2]))
    } else {
        Err(parameter(name, "must be three finite numbers"))
    }
}

pub(super) fn rotation_from_deg(
    tu: [f64; 3],
    name: &'static str,
) -> Result<Rotation3<f64>, SetupError> {
    Ok(Rotation3::new(
        finite3(tu, name)? * std::f64::consts::PI / 180.0,
    ))
}
