//! Reference view generation, Algorithm 1 of Zhang, Chaumette and Chen (2019, §3): from the
//! initial and desired images, estimate Ti (eq. 12, appendix A eq. 65), decompose dRi and the
//! scaled dti, choose the virtual reference frame F* (dR*, dt*), compute T* (eq. 14–15) and
//! transfer every point into F* (eq. 16). The desired tensors Td and Qd (eq. 29) are then
//! estimated from the desired and reference images.
//!
//! A start in pure rotation (dti ≈ 0: Ti vanishes and the transfer of eq. 16 has no parallax to
//! work with) is recognised by a homography that maps the initial image onto the desired one
//! and is itself a rotation; it is then handled as §6.2.2 describes: dRi from the homography,
//! dR* = dRi, a chosen dt* (metres), and — since depth is unobservable without parallax — the
//! points are assumed to lie on a sphere of a chosen radius around the camera centre.

use crate::{SetupError, SignTest, TensorFeatures};
use geometry::{
    decompose_essential, estimate_essential, estimate_homography, homography_rms_error,
    rotation_from_homography, transfer_point, triangulate_depths, Camera, GeometryError, Mat3,
    Pose, TrifocalTensor, Vec3,
};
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
        }
    }
}

/// What Algorithm 1 found and assumed.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ReferenceViewReport {
    /// The initial and desired images are related by a rotation only (no parallax): §6.2.2.
    pub pure_rotation: bool,
    /// RMS transfer error of the best homography initial → desired (pixels).
    pub homography_rms_px: f64,
    /// Conditioning of eq. (65) on the initial/desired pairs (second smallest / largest eigenvalue).
    pub essential_conditioning: f64,
    /// Points in front of both cameras with the chosen decomposition of Ti.
    pub points_in_front: usize,
    /// What was assumed, in words (for summaries and reports).
    pub notes: Vec<String>,
}

/// Everything built before the loop: F*, the virtual points m*, the desired tensors.
#[derive(Debug, Clone)]
pub struct ReferenceView {
    /// The initial image m_i (normalized coordinates, eq. 2), by point id.
    pub initial: Vec<Vec3>,
    /// The desired image m_d.
    pub desired: Vec<Vec3>,
    /// The image m* of the reference view F* (the virtual points of Algorithm 1).
    pub reference: Vec<Vec3>,
    /// dRi and the scaled dti (‖dti‖ = 1, or 0 in a pure rotation), X_d = dRi X_i + dti.
    pub desired_from_initial: Pose,
    /// dR* and dt* (same scale as dti), X_d = dR* X_* + dt*.
    pub desired_from_reference: Pose,
    /// T* of eq. (15): the tensor among F*, Fi and Fd, i.e. T(t) at the start.
    pub initial_tensor: TrifocalTensor,
    /// Td and Qd normalized by eq. (25) (eq. 29).
    pub desired_features: TensorFeatures,
    /// The cheirality test that fixes the sign of every estimated tensor.
    pub sign_test: SignTest,
    /// What Algorithm 1 found and assumed.
    pub report: ReferenceViewReport,
}

fn parameter(name: &'static str, reason: impl Into<String>) -> SetupError {
    SetupError::Parameter {
        name,
        reason: reason.into(),
    }
}

impl ReferenceView {
    /// Algorithm 1 from the initial and desired images (normalized coordinates, same order).
    pub fn generate(
        camera: &Camera,
        initial: &[Vec3],
        desired: &[Vec3],
        params: &ReferenceViewParams,
    ) -> Result<Self, SetupError> {
        validate_inputs(initial, desired)?;
        if !(params.dt_star_factor.is_finite()) {
            return Err(parameter("dt_star_factor", "must be finite"));
        }
        let pixel_scale = 0.5 * (camera.fx + camera.fy);
        let mut report = ReferenceViewReport::default();

        // Pure rotation or planar scene: does one homography explain the motion?
        let h = estimate_homography(initial, desired)?;
        report.homography_rms_px = homography_rms_error(&h, initial, desired) * pixel_scale;
        let (h_rot, orthogonality) = rotation_from_homography(&h);
        let dri_bias = finite3(params.dri_bias_deg, "dri_bias_deg")? * std::f64::consts::PI / 180.0;
        let dti_bias = finite3(params.dti_bias, "dti_bias")?;
        let biased_rotation = |r: Rotation3<f64>| {
            if dri_bias == Vec3::zeros() {
                r
            } else {
                Rotation3::new(r.scaled_axis() + dri_bias)
            }
        };
        let h_rot = biased_rotation(h_rot);
        let no_parallax = report.homography_rms_px < params.pure_rotation_parallax_px;

        let (desired_from_initial, desired_from_reference, reference) = if no_parallax
            && orthogonality < 0.05
        {
            report.pure_rotation = true;
            let dri = Pose::new(h_rot, Vec3::zeros());
            let dr_star = match params.dr_star_thetau_deg {
                Some(tu) => rotation_from_deg(tu, "dr_star_thetau_deg")?,
                None => h_rot,
            };
            let dt_star = finite3(params.pure_rotation_dt_star, "pure_rotation_dt_star")?;
            if dt_star.norm() < 1e-9 {
                return Err(parameter(
                    "pure_rotation_dt_star",
                    "must not be zero: F* would coincide with Fd",
                ));
            }
            let rho = params.pure_rotation_depth;
            if !(rho.is_finite() && rho > 0.0) {
                return Err(parameter("pure_rotation_depth", "must be positive"));
            }
            let d_from_star = Pose::new(dr_star, dt_star);
            let star_from_d = d_from_star.inverse();
            let mut reference = Vec::with_capacity(desired.len());
            for (k, md) in desired.iter().enumerate() {
                let x_star = star_from_d.transform(&(md.normalize() * rho));
                if x_star.z <= 1e-9 {
                    return Err(SetupError::Degenerate { reason: format!(
                        "pure rotation: point {k}, assumed at {rho} m, is behind the reference view; choose another pure_rotation_dt_star"
                    ) });
                }
                reference.push(x_star / x_star.z);
            }
            report.notes.push(format!(
                "pure rotation between the initial and desired views (a rotation homography explains them to {:.3} px): \
                 dRi taken from the homography (θu = {:.2}° ), dti = 0, dR* = {}, dt* = [{}, {}, {}] m, \
                 and the points assumed at {} m from the camera centre to build the reference view (§6.2.2)",
                report.homography_rms_px,
                geometry::thetau_of(&h_rot).norm().to_degrees(),
                if params.dr_star_thetau_deg.is_some() { "the configured rotation" } else { "dRi" },
                dt_star.x,
                dt_star.y,
                dt_star.z,
                rho
            ));
            (dri, d_from_star, reference)
        } else {
            if no_parallax {
                return Err(SetupError::Degenerate { reason: format!(
                    "the points look coplanar: one homography maps the initial image onto the desired one to {:.3} px \
                     but it is not a rotation; the tensor estimates of eq. 3 and eq. 12 are degenerate for planar scenes",
                    report.homography_rms_px
                ) });
            }
            // Steps 1–2: Ti from eq. (12)/(65), then dRi and the scaled dti.
            let (e, cond) = estimate_essential(initial, desired)?;
            report.essential_conditioning = cond;
            let ti = TrifocalTensor::from_essential(&e);
            let dec = decompose_essential(&ti.essential_of_coincident(), initial, desired)?;
            report.points_in_front = dec.points_in_front;
            if dec.points_in_front < initial.len() {
                report.notes.push(format!(
                    "{} of {} points triangulate behind a camera with the chosen decomposition of Ti (noise or outliers)",
                    initial.len() - dec.points_in_front,
                    initial.len()
                ));
            }
            // §6.2.3: the optional biases on dRi and dti (zero by default).
            let mut dec = dec;
            dec.rotation = biased_rotation(dec.rotation);
            if dti_bias != Vec3::zeros() {
                let t = dec.translation + dti_bias;
                if t.norm() < 1e-9 {
                    return Err(parameter("dti_bias", "cancels dti"));
                }
                dec.translation = t.normalize();
            }
            let dri = Pose::new(dec.rotation, dec.translation);
            // Step 3: F* relative to Fd.
            let dr_star = match params.dr_star_thetau_deg {
                Some(tu) => rotation_from_deg(tu, "dr_star_thetau_deg")?,
                None => dec.rotation,
            };
            let dt_star = match params.dt_star {
                Some(t) => finite3(t, "dt_star")?,
                None => dec.translation * params.dt_star_factor,
            };
            if dt_star.norm() < 1e-9 {
                return Err(parameter(
                    "dt_star",
                    "dt* must not be zero: F* would coincide with Fd (appendix A)",
                ));
            }
            let d_from_star = Pose::new(dr_star, dt_star);
            // Step 4, eq. (14): iR* = dRiᵀ dR*, it* = dRiᵀ (dt* − dti).
            let i_from_star = dri.inverse().compose(&d_from_star);
            // Step 5, eq. (15): T* among F* (canonical), Fi and Fd.
            let t_star = TrifocalTensor::from_poses(&i_from_star, &d_from_star);
            // Step 6, eq. (16): transfer to F*.
            let mut reference = Vec::with_capacity(initial.len());
            for (k, (mi, md)) in initial.iter().zip(desired).enumerate() {
                let m = transfer_point(&t_star, mi, md).ok_or_else(|| SetupError::Degenerate {
                    reason: format!(
                        "point {k} cannot be transferred to the reference view (eq. 16)"
                    ),
                })?;
                reference.push(m);
            }
            (dri, d_from_star, reference)
        };

        // Depth of each point in F* (sign only matters), from the F*–Fd pair.
        let r = desired_from_reference.rotation_matrix();
        let t = desired_from_reference.translation;
        let mut depth_sign = Vec::with_capacity(reference.len());
        let mut behind = 0;
        for (ms, md) in reference.iter().zip(desired) {
            let s = match triangulate_depths(&r, &t, ms, md) {
                Some((z_star, _)) if z_star < 0.0 => {
                    behind += 1;
                    -1.0
                }
                _ => 1.0,
            };
            depth_sign.push(s);
        }
        if behind > 0 {
            report.notes.push(format!(
                "{behind} points lie behind the virtual reference view F* (allowed: it is virtual)"
            ));
        }
        let sign_test = SignTest::new(&reference, desired, &t, depth_sign);
        let initial_tensor = TrifocalTensor::from_poses(
            &desired_from_initial
                .inverse()
                .compose(&desired_from_reference),
            &desired_from_reference,
        );

        // Td and Qd from the desired and reference images: Fc = Fd, appendix A (eq. 61, 65).
        let (x, _) = estimate_essential(&reference, desired)?;
        let td_raw = TrifocalTensor::from_essential(&x);
        let desired_points: Vec<Option<Vec3>> = desired.iter().copied().map(Some).collect();
        let desired_features =
            TensorFeatures::from_estimate(&td_raw, &r, &sign_test, &desired_points, None).map_err(
                |e| SetupError::Degenerate {
                    reason: format!("desired tensor Td: {e}"),
                },
            )?;

        Ok(ReferenceView {
            initial: initial.to_vec(),
            desired: desired.to_vec(),
            reference,
            desired_from_initial,
            desired_from_reference,
            initial_tensor,
            desired_features,
            sign_test,
            report,
        })
    }

    /// The reference view from real points captured by a camera at F* (the "real points" variant
    /// of §6.2.1), with `desired_from_reference` known (dt* in any consistent scale).
    pub fn from_real_points(
        initial: &[Vec3],
        desired: &[Vec3],
        reference: &[Vec3],
        desired_from_initial: Pose,
        desired_from_reference: Pose,
    ) -> Result<Self, SetupError> {
        validate_inputs(initial, desired)?;
        validate_inputs(reference, desired)?;
        let r = desired_from_reference.rotation_matrix();
        let t = desired_from_reference.translation;
        let sign_test = SignTest::new(reference, desired, &t, vec![1.0; reference.len()]);
        let (x, _) = estimate_essential(reference, desired)?;
        let desired_points: Vec<Option<Vec3>> = desired.iter().copied().map(Some).collect();
        let desired_features = TensorFeatures::from_estimate(
            &TrifocalTensor::from_essential(&x),
            &r,
            &sign_test,
            &desired_points,
            None,
        )
        .map_err(|e| SetupError::Degenerate {
            reason: format!("desired tensor Td: {e}"),
        })?;
        Ok(ReferenceView {
            initial: initial.to_vec(),
            desired: desired.to_vec(),
            reference: reference.to_vec(),
            desired_from_initial,
            desired_from_reference,
            initial_tensor: TrifocalTensor::from_poses(
                &desired_from_initial
                    .inverse()
                    .compose(&desired_from_reference),
                &desired_from_reference,
            ),
            desired_features,
            sign_test,
            report: ReferenceViewReport {
                notes: vec!["reference view from real points".into()],
                ..Default::default()
            },
        })
    }

    /// dR* as a matrix.
    pub fn dr_star(&self) -> Mat3 {
        self.desired_from_reference.rotation_matrix()
    }
}

fn validate_inputs(a: &[Vec3], b: &[Vec3]) -> Result<(), SetupError> {
    if a.len() != b.len() {
        return Err(SetupError::Degenerate {
            reason: format!("{} initial points but {} desired points", a.len(), b.len()),
        });
    }
    if a.len() < 8 {
        return Err(GeometryError::TooFewPoints {
            needed: 8,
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

fn finite3(v: [f64; 3], name: &'static str) -> Result<Vec3, SetupError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vec3::new(v[0], v[1], v[2]))
    } else {
        Err(parameter(name, "must be three finite numbers"))
    }
}

fn rotation_from_deg(tu: [f64; 3], name: &'static str) -> Result<Rotation3<f64>, SetupError> {
    Ok(Rotation3::new(
        finite3(tu, name)? * std::f64::consts::PI / 180.0,
    ))
}
