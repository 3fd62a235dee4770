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

use crate::planar::{
    self, choose_solution, Parallax, PlanarAnalysis, PlaneInDesired, Resolution, Route, RouteChoice,
};
use crate::{SetupError, SignTest, TensorFeatures};
use geometry::{
    decompose_essential, estimate_essential, rotation_from_homography, transfer_point,
    triangulate_depths, Camera, Mat3, PlanarMotion, PlanarTensorEstimator, Pose, TrifocalTensor,
    Vec3, WeightedTensorEstimator,
};
use serde::Serialize;

mod params;
mod two_view;

use params::{
    finite3, parameter, place_reference, plane_prior, prior_text, rotation_from_deg,
    validate_inputs, Biases,
};
pub use params::{
    ReferenceViewParams, DEFAULT_PLANAR_RELIEF, MIN_POINTS_GENERAL, MIN_POINTS_PLANAR,
};
pub use two_view::TwoViewEstimator;

/// What Algorithm 1 found and assumed.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ReferenceViewReport {
    /// The initial and desired images are related by a rotation only (no parallax): §6.2.2.
    pub pure_rotation: bool,
    /// RMS transfer error of the best homography initial → desired (pixels).
    pub homography_rms_px: f64,
    /// Conditioning of eq. (65) on the initial/desired pairs (second smallest / largest eigenvalue).
    pub essential_conditioning: f64,
    /// Points in front of both cameras with the chosen decomposition of Ti (or of the homography).
    pub points_in_front: usize,
    /// The route Algorithm 1 took.
    pub route: Route,
    /// The relief the initial and desired images show (fraction of the depth; see
    /// [`crate::PlanarAnalysis`]); null for a pure rotation.
    pub relief: Option<f64>,
    /// The homography's residual along and across the epipolar lines (see
    /// [`crate::Parallax`]).
    pub parallax: Option<Parallax>,
    /// The target's plane in Fd (planar route).
    pub plane: Option<PlaneInDesired>,
    /// How the two-fold ambiguity of the planar decomposition was settled (planar route).
    pub resolution: Option<Resolution>,
    /// What was assumed, in words (for summaries and reports).
    pub notes: Vec<String>,
}

impl ReferenceViewReport {
    /// Records how many of the `total` points are in front of both cameras, with a note when
    /// some are not (`what` says where they are instead).
    fn points_in_front(&mut self, in_front: usize, total: usize, what: &str) {
        self.points_in_front = in_front;
        if in_front < total {
            let behind = total - in_front;
            self.notes.push(format!(
                "{behind} of {total} points {what} (noise or outliers)"
            ));
        }
    }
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
    /// Planar route, unresolved: the other solution of the decomposition, for the third view.
    pub alternative: Option<PlanarMotion>,
}

impl ReferenceView {
    /// Algorithm 1 from the initial and desired images (normalized coordinates, same order),
    /// by the route the data call for (see [`crate::PlanarAnalysis`]): the general one (eq. 12–16), the
    /// planar one (the homography of the target's plane) or a pure rotation (§6.2.2).
    pub fn generate(
        camera: &Camera,
        initial: &[Vec3],
        desired: &[Vec3],
        params: &ReferenceViewParams,
    ) -> Result<Self, SetupError> {
        validate_inputs(initial, desired, MIN_POINTS_PLANAR)?;
        if !(params.dt_star_factor.is_finite()) {
            return Err(parameter("dt_star_factor", "must be finite"));
        }
        for (name, x) in [
            ("planar_relief", params.planar_relief),
            ("planar_residual_px", params.planar_residual_px),
            ("plane_normal_margin_deg", params.plane_normal_margin_deg),
            (
                "pure_rotation_translation",
                params.pure_rotation_translation,
            ),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(parameter(name, format!("must be finite and ≥ 0 (got {x})")));
            }
        }
        let prior = plane_prior(params)?;
        let pixel_scale = 0.5 * (camera.fx + camera.fy);
        let mut report = ReferenceViewReport::default();

        // Pure rotation or planar scene: does one homography explain the motion?
        let analysis = PlanarAnalysis::new(pixel_scale, initial, desired)?;
        report.homography_rms_px = analysis.rms_px;
        let (h_rot, _) = rotation_from_homography(&analysis.homography);
        let biases = Biases::new(params)?;
        let h_rot = biases.rotation(h_rot);
        let no_parallax = report.homography_rms_px < params.pure_rotation_parallax_px;
        let pure_rotation =
            no_parallax && analysis.translation_ratio() < params.pure_rotation_translation;
        let choice = choose_solution(
            &analysis.solutions,
            prior.as_ref(),
            params.plane_normal_margin_deg.to_radians(),
        );
        let parallax = analysis
            .solutions
            .get(choice.0)
            .map(|s| analysis.parallax(s, initial, desired));
        let relief = parallax.map(|p| p.relief);
        let looks_planar = parallax
            .is_some_and(|p| p.looks_planar(params.planar_relief, params.planar_residual_px));
        // Fewer than eight points: eq. (65) is not defined, only the planar route can run.
        let few = initial.len() < MIN_POINTS_GENERAL;
        let route = if pure_rotation {
            Route::PureRotation
        } else {
            match (params.route, parallax) {
                (_, None) | (RouteChoice::General, _) => Route::General,
                (RouteChoice::Planar, Some(_)) => Route::Planar,
                (RouteChoice::Auto, Some(_)) if looks_planar => Route::Planar,
                // Fewer than eight points off a plane: neither route holds (refused below).
                (RouteChoice::Auto, Some(_)) if few => Route::General,
                (RouteChoice::Auto, Some(_)) => Route::General,
            }
        };
        if few && route == Route::General {
            return Err(SetupError::Degenerate { reason: format!(
                "{} points: the general route of Algorithm 1 (eq. 65) needs {MIN_POINTS_GENERAL}, and the planar one {}",
                initial.len(),
                match (params.route, relief) {
                    (RouteChoice::General, _) => "was not allowed (route = \"general\")".to_string(),
                    (_, Some(r)) => format!(
                        "needs the points on one plane (their relief is {:.2} % of the depth, above the switch point {:.2} %)",
                        100.0 * r,
                        100.0 * params.planar_relief
                    ),
                    (_, None) => "found no solution of the homography with the points in front".to_string(),
                }
            ) });
        }
        report.parallax = parallax;
        if params.route == RouteChoice::Planar && route == Route::General {
            return Err(SetupError::Degenerate { reason: "route = \"planar\": no solution of the initial→desired homography puts the points in front of both cameras".into(), });
        }
        report.route = route;
        report.relief = relief.filter(|_| route != Route::PureRotation);
        let relief_text = |r: Option<f64>| match r {
            Some(r) => format!("{:.2} %", 100.0 * r),
            None => "undefined".into(),
        };

        match route {
            Route::PureRotation => {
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
                Self::finish(initial, desired, dri, d_from_star, reference, report)
            }
            Route::General => {
                report.notes.push(format!(
                    "route: general ({}): dRi and dti from the essential matrix of eq. 12/65, m* by the transfer of eq. 16",
                    match (params.route, parallax) {
                        (RouteChoice::General, _) => "route = \"general\"".to_string(),
                        (_, None) => "the homography of the initial and desired images has no solution with the points in front".into(),
                        (_, Some(p)) if p.relief < params.planar_relief => format!(
                            "not a plane: the initial→desired homography leaves {:.2} px across the epipolar lines, more than noise \
                             (the essential matrix leaves {:.2} px) or than planar_residual_px = {}",
                            p.across_px, p.epipolar_px, params.planar_residual_px
                        ),
                        (_, Some(p)) => format!(
                            "relief {} of the depth ≥ the planar switch point {:.2} %",
                            relief_text(Some(p.relief)), 100.0 * params.planar_relief
                        ),
                    }
                ));
                // Steps 1–2: Ti from eq. (12)/(65), then dRi and the scaled dti.
                let (e, cond) = match analysis.essential {
                    Some(found) => found,
                    None => estimate_essential(initial, desired)?,
                };
                report.essential_conditioning = cond;
                let ti = TrifocalTensor::from_essential(&e);
                let dec = decompose_essential(&ti.essential_of_coincident(), initial, desired)?;
                let notes = &mut report.notes;
                let dec = params
                    .two_view
                    .apply(dec, initial, desired, pixel_scale, notes)?;
                report.points_in_front(
                    dec.points_in_front,
                    initial.len(),
                    "triangulate behind a camera with the chosen decomposition of Ti",
                );
                // §6.2.3: the optional biases on dRi and dti (zero by default).
                let dri = biases.pose(dec.rotation, dec.translation)?;
                let d_from_star = place_reference(&dri, params)?;
                // Step 4, eq. (14): iR* = dRiᵀ dR*, it* = dRiᵀ (dt* − dti).
                let i_from_star = dri.inverse().compose(&d_from_star);
                // Step 5, eq. (15): T* among F* (canonical), Fi and Fd.
                let t_star = TrifocalTensor::from_poses(&i_from_star, &d_from_star);
                // Step 6, eq. (16): transfer to F*.
                let mut reference = Vec::with_capacity(initial.len());
                for (k, (mi, md)) in initial.iter().zip(desired).enumerate() {
                    let m =
                        transfer_point(&t_star, mi, md).ok_or_else(|| SetupError::Degenerate {
                            reason: format!(
                                "point {k} cannot be transferred to the reference view (eq. 16)"
                            ),
                        })?;
                    reference.push(m);
                }
                Self::finish(initial, desired, dri, d_from_star, reference, report)
            }
            Route::Planar => {
                let (index, resolution) = choice;
                let solution = analysis.solutions[index];
                report.points_in_front(
                    analysis.points_in_front,
                    initial.len(),
                    "lie behind a camera with every solution of the homography",
                );
                report.notes.push(format!(
                    "route: planar ({}; the homography explains the initial→desired images to {:.3} px RMS): \
                     dRi, dti and the plane from the homography's decomposition, m* by the plane's homography",
                    match (params.route, parallax) {
                        (RouteChoice::Auto, _) if few => format!(
                            "{} points: fewer than the {MIN_POINTS_GENERAL} of the general route",
                            initial.len()
                        ),
                        (RouteChoice::Auto, Some(p)) => format!(
                            "relief {} of the depth < the planar switch point {:.2} %, {:.2} px across the epipolar lines",
                            relief_text(Some(p.relief)), 100.0 * params.planar_relief, p.across_px
                        ),
                        _ => "route = \"planar\"".into(),
                    },
                    report.homography_rms_px
                ));
                let alternative = analysis
                    .solutions
                    .get(1 - index.min(1))
                    .copied()
                    .filter(|_| analysis.solutions.len() == 2);
                let mut view = Self::planar(initial, desired, &solution, params, report, &biases)?;
                view.report.resolution = Some(resolution);
                let normal = view
                    .report
                    .plane
                    .map_or(Vec3::zeros(), |p| Vec3::from(p.normal));
                let other = alternative.map(|a| a.normal_in_second());
                let axis = prior.unwrap_or_else(Vec3::z);
                let angle_to_prior = |n: &Vec3| n.angle(&axis).to_degrees();
                let text = match (resolution, other) {
                    (Resolution::Cheirality, _) => "the only solution of the decomposition that puts every point in front of both cameras".to_string(),
                    (Resolution::Prior, Some(o)) => format!(
                        "nearer the prior {} ({:.1}° from it, the other solution {:.1}°)",
                        prior_text(params), angle_to_prior(&normal), angle_to_prior(&o)
                    ),
                    (_, Some(o)) => format!(
                        "not resolved by the two views: the other solution's normal is [{:.3}, {:.3}, {:.3}]; this one is {:.1}° from {} \
                         (the other {:.1}°) and is used to start; the current images decide as the camera moves, and until they have, \
                         T(t) comes from the plane's homography, which is exact with either solution \
                         (give [trifocal.reference] plane_normal, the target's normal in Fd, to decide now)",
                        o.x, o.y, o.z, angle_to_prior(&normal), prior_text(params), angle_to_prior(&o)
                    ),
                    _ => String::new(),
                };
                view.report.notes.push(format!(
                    "plane: normal in Fd [{:.3}, {:.3}, {:.3}] ({:.1}° from the optical axis), {text}",
                    normal.x,
                    normal.y,
                    normal.z,
                    normal.angle(&Vec3::z()).to_degrees()
                ));
                if resolution == Resolution::Unresolved {
                    view.alternative = alternative;
                }
                Ok(view)
            }
        }
    }

    /// Steps 3–6 of the planar route for one solution of the decomposition (see
    /// [`crate::PlanarAnalysis`]); `report` carries what the analysis found.
    fn planar(
        initial: &[Vec3],
        desired: &[Vec3],
        solution: &PlanarMotion,
        params: &ReferenceViewParams,
        mut report: ReferenceViewReport,
        biases: &Biases,
    ) -> Result<Self, SetupError> {
        let (unbiased, plane) = planar::plane_of_solution(solution);
        let dri = biases.pose(unbiased.rotation, unbiased.translation)?;
        let d_from_star = place_reference(&dri, params)?;
        let reference = planar::planar_reference_points(desired, &plane, &d_from_star)?;
        report.route = Route::Planar;
        report.plane = Some(plane);
        Self::finish(initial, desired, dri, d_from_star, reference, report)
    }

    /// The planar reference view with the other solution of the decomposition (the third view
    /// found it to be the scene): the same analysis and parameters, the notes kept.
    pub fn with_alternative(&self, params: &ReferenceViewParams) -> Result<Self, SetupError> {
        let alternative = self.alternative.ok_or_else(|| SetupError::Degenerate {
            reason: "no other solution of the planar decomposition".into(),
        })?;
        let mut report = self.report.clone();
        report.resolution = Some(Resolution::ThirdView);
        let mut view = Self::planar(
            &self.initial,
            &self.desired,
            &alternative,
            params,
            report,
            &Biases::new(params)?,
        )?;
        if let Some(plane) = view.report.plane {
            let n = Vec3::from(plane.normal);
            view.report.notes.push(format!(
                "plane: the third view chose the other solution of the decomposition: normal in Fd [{:.3}, {:.3}, {:.3}] ({:.1}° from the optical axis)",
                n.x, n.y, n.z, n.angle(&Vec3::z()).to_degrees()
            ));
        }
        Ok(view)
    }

    /// What every route shares once dRi, dR*, dt* and m* are known: the depth signs in F*, the
    /// sign test, T* (eq. 15) and the desired tensors Td, Qd.
    fn finish(
        initial: &[Vec3],
        desired: &[Vec3],
        desired_from_initial: Pose,
        desired_from_reference: Pose,
        reference: Vec<Vec3>,
        mut report: ReferenceViewReport,
    ) -> Result<Self, SetupError> {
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
        let desired_features = desired_features(
            &reference,
            desired,
            &desired_from_reference,
            &sign_test,
            report.route == Route::Planar,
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
            alternative: None,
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
        validate_inputs(initial, desired, MIN_POINTS_PLANAR)?;
        validate_inputs(reference, desired, MIN_POINTS_PLANAR)?;
        let t = desired_from_reference.translation;
        let sign_test = SignTest::new(reference, desired, &t, vec![1.0; reference.len()]);
        // A planar target seen from F* too: Td through the plane's homography (eq. 65 is
        // degenerate on a plane).
        let planar =
            PlanarTensorEstimator::new(reference, desired, &desired_from_reference).is_ok();
        let desired_features = desired_features(
            reference,
            desired,
            &desired_from_reference,
            &sign_test,
            planar,
        )?;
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
                route: if planar {
                    Route::Planar
                } else {
                    Route::General
                },
                ..Default::default()
            },
            alternative: None,
        })
    }

    /// dR* as a matrix.
    pub fn dr_star(&self) -> Mat3 {
        self.desired_from_reference.rotation_matrix()
    }
}

/// Td and Qd (eq. 29) from the desired and reference images (Fc = Fd, appendix A): by eq. (65)
/// (the essential matrix of F* and Fd, eq. 61), or on a plane, where eq. (65) is degenerate, by
/// the plane's homography ([`PlanarTensorEstimator`]).
fn desired_features(
    reference: &[Vec3],
    desired: &[Vec3],
    desired_from_reference: &Pose,
    sign_test: &SignTest,
    planar: bool,
) -> Result<TensorFeatures, SetupError> {
    let desired_points: Vec<Option<Vec3>> = desired.iter().copied().map(Some).collect();
    let td_raw = if planar {
        PlanarTensorEstimator::new(reference, desired, desired_from_reference)?
            .estimate(&desired_points)?
    } else {
        let (x, _) = estimate_essential(reference, desired)?;
        TrifocalTensor::from_essential(&x)
    };
    TensorFeatures::from_estimate(
        &td_raw,
        &desired_from_reference.rotation_matrix(),
        sign_test,
        &desired_points,
        None,
    )
    .map_err(|e| SetupError::Degenerate {
        reason: format!("desired tensor Td: {e}"),
    })
}
