//! The closed loop shared by the servo's end-to-end tests: an exact free-floating camera (the
//! simulator's integration, ᵈM_c ← ᵈM_c · exp(dt·[v; ω])), and reproducible random cases (the
//! Table 1 camera and scene are `servo::testing`'s).
#![allow(dead_code)]

pub use geometry::testing::{look_at, Gen};
use geometry::{Camera, Pose, Vec3};
use servo::{AdaptiveTrifocalLaw, Controller, Measurement, Status, TrifocalParams};

pub struct Outcome {
    pub(crate) iterations: usize,
    pub(crate) converged: bool,
    pub(crate) t_err: f64,
    pub(crate) r_err_deg: f64,
    pub(crate) lyapunov: Vec<f64>,
    pub(crate) max_rot_xy: f64,
    pub(crate) path: f64,
    /// A point left the image or went behind the camera.
    pub(crate) left_image: bool,
    /// The smallest distance of a point to the image border along the run (pixels; negative
    /// outside).
    pub(crate) min_margin_px: f64,
    /// The step error that stopped the run, if one did.
    pub(crate) error: Option<String>,
    /// The law's notes at the end of the run.
    pub(crate) notes: Vec<String>,
}

pub fn run(
    d_from_i: Pose,
    pts: &[Vec3],
    cam: &Camera,
    params: &TrifocalParams,
    iters: usize,
) -> Outcome {
    let proj = |p: &Pose, x: &Vec3| {
        let c = p.inverse().transform(x);
        c / c.z
    };
    let mi: Vec<Vec3> = pts.iter().map(|x| proj(&d_from_i, x)).collect();
    let md: Vec<Vec3> = pts.iter().map(|x| x / x.z).collect();
    let mut law = AdaptiveTrifocalLaw::new(cam, &mi, &md, params).expect("setup");
    // True d* (metres): dt* is in units of ‖dti‖.
    let d_star =
        law.reference().desired_from_reference.translation.norm() * d_from_i.translation.norm();
    let mut pose = d_from_i;
    let mut lyap = Vec::new();
    let mut converged = false;
    let mut k = 0;
    let mut max_rot_xy: f64 = 0.0;
    let mut path = 0.0;
    let mut buf = vec![None; pts.len()];
    let mut left_image = false;
    let mut error = None;
    let mut min_margin_px = f64::INFINITY;
    while k < iters {
        for (b, x) in buf.iter_mut().zip(pts) {
            let xc = pose.inverse().transform(x);
            let px = cam.project(&xc);
            if !px.is_some_and(|p| cam.contains(&p)) {
                left_image = true;
            }
            if let Some(p) = px {
                let (w, h) = (cam.width as f64, cam.height as f64);
                min_margin_px = min_margin_px.min(p.x.min(p.y).min(w - p.x).min(h - p.y));
            }
            *b = Some(xc / xc.z);
        }
        let step = match law.step(&Measurement::points(&buf), 0.033) {
            Ok(step) => step,
            Err(e) => {
                error = Some(e.to_string());
                break;
            }
        };
        let e = law.error();
        let et2: f64 = e[..3].iter().map(|x| x * x).sum();
        let eq2: f64 = e[3..].iter().map(|x| x * x).sum();
        let dh = d_star - law.distance_estimate().unwrap();
        // eq. (39) with d̂* *before* this step's update is what the continuous V uses; the
        // discrete update is applied after, so evaluate with the value that produced the step.
        lyap.push(0.5 * d_star * et2 + 0.5 * eq2 + 0.5 / params.k3 * dh * dh);
        max_rot_xy = max_rot_xy.max(step.twist.w.x.abs().max(step.twist.w.y.abs()));
        if step.status == Status::Converged {
            converged = true;
            break;
        }
        let next = pose.compose(&Pose::exp(&step.twist, 0.033));
        path += (next.translation - pose.translation).norm();
        pose = next;
        k += 1;
    }
    Outcome {
        iterations: k,
        converged,
        t_err: pose.translation.norm(),
        r_err_deg: pose.thetau().norm().to_degrees(),
        lyapunov: lyap,
        max_rot_xy,
        path,
        left_image,
        min_margin_px,
        error,
        notes: law.notes().to_vec(),
    }
}

pub fn in_view(cam: &Camera, d_from_c: &Pose, pts: &[Vec3], margin: f64) -> bool {
    pts.iter().all(|x| {
        let xc = d_from_c.inverse().transform(x);
        cam.project(&xc).is_some_and(|p| {
            p.x > margin
                && p.y > margin
                && p.x < cam.width as f64 - margin
                && p.y < cam.height as f64 - margin
        })
    })
}
