//! End-to-end convergence of the trifocal law on an exact free-floating camera (the same
//! integration as the simulator: ᵈM_c ← ᵈM_c · exp(dt·[v; ω])), and the Lyapunov function of
//! eq. (39) along the run.

use geometry::testing::{look_at, Gen};
use geometry::{Camera, Pose, Vec3};
use servo::testing::{degrees, table1_camera, table1_scene};
use servo::{
    AdaptiveTrifocalLaw, Controller, Measurement, Status, TensorEstimation, TrifocalParams,
};

pub struct Outcome {
    pub iterations: usize,
    pub converged: bool,
    pub t_err: f64,
    pub r_err_deg: f64,
    pub lyapunov: Vec<f64>,
    pub max_rot_xy: f64,
    pub path: f64,
    /// A point left the image or went behind the camera.
    pub left_image: bool,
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
    while k < iters {
        for (b, x) in buf.iter_mut().zip(pts) {
            let xc = pose.inverse().transform(x);
            let px = cam.project(&xc);
            if !px.is_some_and(|p| cam.contains(&p)) {
                left_image = true;
            }
            *b = Some(xc / xc.z);
        }
        let step = law.step(&Measurement::points(&buf), 0.033).expect("step");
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
    }
}

/// Both estimators of T(t): the paper's eq. (3) and the constrained one.
const ESTIMATORS: [TensorEstimation; 2] = [TensorEstimation::Linear, TensorEstimation::Constrained];

#[test]
fn table1_cases_converge() {
    let cases = [
        ("pure-translation", [0.3, -0.11, -0.39], [0.0, 0.0, 0.0]),
        (
            "large-rotation",
            [-0.005359, 0.089282, -0.37],
            [0.0, 0.0, 120.0],
        ),
        (
            "general-motion",
            [0.259995, -0.75126, 0.252607],
            [-31.0, -24.0, -27.0],
        ),
    ];
    for ((name, t, tu), estimator) in cases
        .into_iter()
        .flat_map(|c| ESTIMATORS.map(move |e| (c, e)))
    {
        let p = Pose::from_thetau(Vec3::from(t), degrees(tu));
        let params = TrifocalParams {
            estimator,
            ..Default::default()
        };
        let o = run(p, &table1_scene(), &table1_camera(), &params, 1500);
        println!(
            "{name} ({estimator:?}): converged {} in {} iterations, t_err {:.2e} m, r_err {:.2e} deg, path {:.4} m vs straight {:.4}, max |wx|,|wy| {:.2e}",
            o.converged, o.iterations, o.t_err, o.r_err_deg, o.path, p.translation.norm(), o.max_rot_xy
        );
        assert!(o.converged, "{name} did not converge");
        assert!(
            o.t_err < 1e-3 && o.r_err_deg < 0.1,
            "{name}: {} m {} deg",
            o.t_err,
            o.r_err_deg
        );
    }
}

fn in_view(cam: &Camera, d_from_c: &Pose, pts: &[Vec3], margin: f64) -> bool {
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

/// Random cases of the same kind as Table 1: initial poses up to ~0.4 m and ~60° that keep the
/// target in view, 8 to 20 non-coplanar points, other intrinsics.
#[test]
fn random_cases_converge_with_lyapunov_decrease() {
    let mut g = Gen(2019);
    let mut done = 0;
    let mut worst_t: f64 = 0.0;
    let mut worst_r: f64 = 0.0;
    let mut worst_v_increase: f64 = 0.0;
    let mut max_angle: f64 = 0.0;
    let mut left = 0;
    while done < 100 {
        let f = g.uniform(500.0, 900.0);
        let cam = Camera::new(
            f,
            f * g.uniform(0.95, 1.05),
            320.0 + g.uniform(-20.0, 20.0),
            240.0 + g.uniform(-20.0, 20.0),
            640,
            480,
        );
        let n = 8 + (g.next_f64() * 13.0) as usize;
        let pts = g.target_points(n);
        if !in_view(&cam, &Pose::identity(), &pts, 20.0) {
            continue;
        }
        let Some(centre) = g.start_centre() else {
            continue;
        };
        let target = g.look_target();
        let tilt = Vec3::new(g.uniform(-0.1, 0.1), g.uniform(-0.1, 0.1), 0.0);
        let d_from_i = look_at(centre, target, g.uniform(-0.9, 0.9), tilt);
        let angle = d_from_i.thetau().norm().to_degrees();
        if angle > 62.0 || !in_view(&cam, &d_from_i, &pts, 40.0) {
            continue;
        }
        // Alternate the estimators of T(t) from case to case.
        let params = TrifocalParams {
            estimator: ESTIMATORS[done % 2],
            ..Default::default()
        };
        let o = run(d_from_i, &pts, &cam, &params, 3000);
        assert!(
            o.converged,
            "case {done} ({:?}): not converged ({} iterations)",
            params.estimator, o.iterations
        );
        if o.left_image {
            // The law does not control the image path; count the cases where a point grazes out.
            eprintln!("case {done}: a point left the image (n {n}, f {f:.0}, |t| {:.2} m, {angle:.1} deg)", centre.norm());
            left += 1;
        }
        assert!(
            o.t_err < 1e-3 && o.r_err_deg < 0.1,
            "case {done}: {} m, {} deg",
            o.t_err,
            o.r_err_deg
        );
        // Eq. (41): V never increases (up to rounding).
        for w in o.lyapunov.windows(2) {
            worst_v_increase = worst_v_increase.max((w[1] - w[0]) / w[0].max(1e-300));
            assert!(
                w[1] <= w[0] * (1.0 + 1e-9) + 1e-15,
                "case {done}: V increased from {} to {}",
                w[0],
                w[1]
            );
        }
        worst_t = worst_t.max(o.t_err);
        worst_r = worst_r.max(o.r_err_deg);
        max_angle = max_angle.max(angle);
        done += 1;
    }
    println!("100 random cases: {left} lost a point; worst final error {worst_t:.2e} m, {worst_r:.2e} deg; largest initial rotation {max_angle:.1} deg; largest relative V increase {worst_v_increase:.2e}");
    assert!(left <= 2, "{left} of 100 random cases lost a point");
}

/// §6.2.2: a start in pure rotation (Ti vanishes): the rotation is servoed from the homography
/// (no translation is commanded), down to the 178° case near the Chaumette conundrum.
#[test]
fn pure_rotation_start_converges_without_translating() {
    for tu in [[0.0, 0.0, 60.0], [3.0, -2.0, 40.0], [0.0, 0.0, 178.0]] {
        let p = Pose::from_thetau(Vec3::zeros(), degrees(tu));
        let o = run(
            p,
            &table1_scene(),
            &table1_camera(),
            &TrifocalParams::default(),
            3000,
        );
        println!(
            "pure rotation {tu:?}: converged {} in {} iterations, t_err {:.2e} m, r_err {:.2e} deg, path {:.4} m",
            o.converged, o.iterations, o.t_err, o.r_err_deg, o.path
        );
        assert!(o.converged && !o.left_image, "pure rotation {tu:?}");
        assert!(o.path < 1e-9, "translated {} m", o.path);
        assert!(o.r_err_deg < 0.01, "{} deg", o.r_err_deg);
    }
}

/// If the camera translates during the pure-rotation phase (a disturbance), the parallax is
/// seen, Algorithm 1 is re-run from the current image and the tensor law converges.
#[test]
fn parallax_during_the_rotation_phase_hands_over_to_the_tensor_law() {
    let pts = table1_scene();
    let cam = table1_camera();
    let proj = |p: &Pose| -> Vec<Vec3> {
        pts.iter()
            .map(|x| {
                let c = p.inverse().transform(x);
                c / c.z
            })
            .collect()
    };
    let mut pose = Pose::from_thetau(Vec3::zeros(), degrees([0.0, 0.0, 50.0]));
    let mut law = AdaptiveTrifocalLaw::new(
        &cam,
        &proj(&pose),
        &proj(&Pose::identity()),
        &TrifocalParams::default(),
    )
    .unwrap();
    let mut handed_over = false;
    let mut converged = false;
    for k in 0..3000 {
        if k == 100 {
            // A 5 cm push in a general direction.
            pose = pose.compose(&Pose::new(
                nalgebra::Rotation3::identity(),
                Vec3::new(0.03, -0.02, 0.035),
            ));
        }
        let m: Vec<Option<Vec3>> = proj(&pose).into_iter().map(Some).collect();
        let step = law.step(&Measurement::points(&m), 0.033).expect("step");
        handed_over |= law.notes().iter().any(|n| n.contains("Algorithm 1 re-run"));
        if step.status == Status::Converged {
            converged = true;
            break;
        }
        pose = pose.compose(&Pose::exp(&step.twist, 0.033));
    }
    assert!(handed_over, "the parallax was not detected");
    assert!(converged, "did not converge after the hand-over");
    assert!(pose.translation.norm() < 1e-3 && pose.thetau().norm().to_degrees() < 0.1);
}
