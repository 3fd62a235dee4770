//! Every method of the registry on the three Table 1 cases (noise-free), and the behaviours
//! the literature reports: the trifocal law's straight path in pure translation and its pure
//! z-rotation in the large-rotation case, IBVS's retreat along the optical axis there (Chaumette
//! 1998, "Potential problems of stability and convergence"), and PBVS-type laws losing points on
//! the general motion (their camera path is straight, their image path is not).

use results::RunResult;
use servo::Method;
use sim::{PixelSigma, RunOptions, Scenario, Session};

fn simulate(case: &str, method: Method, edit: impl FnOnce(&mut Scenario)) -> RunResult {
    let mut s = Scenario::builtin(case).unwrap();
    edit(&mut s);
    let opts = RunOptions::new(PixelSigma::ZERO, 1);
    let session = Session::new(&s, opts);
    let mut ctl = session.build_controller(method).unwrap();
    session.run(ctl.as_mut())
}

fn assert_converged(r: &RunResult) {
    let s = &r.summary;
    assert!(
        s.converged && s.final_translation_error_m < 1e-3 && s.final_rotation_error_deg < 0.05,
        "{} on {}: {:?}",
        s.method,
        s.scenario,
        s
    );
    assert_eq!(s.failed_steps, 0, "{s:?}");
}

/// (case, method): the ones the literature and our runs agree converge from the Table 1 poses
/// with the default gains, within the scenarios' 1500 iterations and without losing a point.
#[test]
fn methods_converge_where_expected() {
    let all = Method::ALL;
    for case in ["pure-translation", "large-rotation", "general-motion"] {
        for &m in all {
            let r = simulate(case, m, |_| {});
            let expected = match (case, m) {
                // ViSP's PBVS leaves the image at the same iteration (21): a straight camera
                // path with a 40° rotation sweeps the points out of the 640×480 image.
                ("general-motion", Method::Pbvs | Method::TensorPbvs) => false,
                // The coupled homography law's slowest mode decays at ≈ 0.16/s
                // (see servo::baselines::homography): it needs more than 1500 iterations.
                ("general-motion", Method::Homography) => false,
                _ => true,
            };
            eprintln!(
                "{case:>16} {:>11}: converged {} after {} iterations, path {:.4} m, left image {}",
                m.name(),
                r.summary.converged,
                r.summary.iterations,
                r.summary.path_length_m,
                r.summary.left_image
            );
            if expected {
                assert_converged(&r);
            } else {
                assert!(!r.summary.converged, "{case} {m} converged unexpectedly");
            }
        }
    }
}

/// The two expected failures of the general motion are not divergence: PBVS-type laws converge
/// when points may leave the image, the homography law when given more time.
#[test]
fn general_motion_failures_are_visibility_and_speed() {
    for m in [Method::Pbvs, Method::TensorPbvs] {
        let r = simulate("general-motion", m, |s| s.servo.stop_on_leave = false);
        assert!(r.summary.left_image);
        assert!(
            r.summary.final_translation_error_m < 1e-3,
            "{m}: {:?}",
            r.summary
        );
    }
    let r = simulate("general-motion", Method::Homography, |s| {
        s.servo.max_iterations = 4000
    });
    assert!(!r.summary.left_image);
    assert_converged(&r);
}

fn straight_line(r: &RunResult) -> f64 {
    (r.rows[0].translation - r.rows.last().unwrap().translation).norm()
}

#[test]
fn trifocal_pure_translation_is_straight_without_rotation() {
    let r = simulate("pure-translation", Method::Trifocal, |_| {});
    assert_converged(&r);
    let ratio = r.summary.path_length_m / straight_line(&r);
    let max_w = r
        .rows
        .iter()
        .map(|row| row.twist.w.norm())
        .fold(0.0, f64::max);
    eprintln!(
        "trifocal pure translation: path / straight line = {ratio:.6}, max |ω| = {max_w:.2e} rad/s"
    );
    assert!(ratio <= 1.01, "{ratio}");
    assert!(max_w < 1e-9, "{max_w}");
    // IBVS, for contrast, rotates the camera on the same case.
    let ibvs = simulate("pure-translation", Method::Ibvs, |_| {});
    let ibvs_w = ibvs
        .rows
        .iter()
        .map(|row| row.twist.w.norm())
        .fold(0.0, f64::max);
    assert!(ibvs_w > 1e-2, "{ibvs_w}");
}

#[test]
fn large_rotation_trifocal_turns_about_z_and_ibvs_retreats() {
    let r = simulate("large-rotation", Method::Trifocal, |_| {});
    assert_converged(&r);
    let max = |f: &dyn Fn(&results::Row) -> f64| r.rows.iter().map(f).fold(0.0, f64::max);
    let wxy = max(&|row| row.twist.w.x.hypot(row.twist.w.y));
    let wz = max(&|row| row.twist.w.z.abs());
    eprintln!("trifocal large rotation: max |ωxy| = {wxy:.2e}, max |ωz| = {wz:.3} rad/s");
    assert!(wxy < 1e-6 * wz, "ωxy {wxy} vs ωz {wz}");

    // IBVS: the camera centre moves back along the optical axis (ᵈt_c z decreases, away from
    // the scene) well beyond its start, then returns to the goal.
    let ibvs = simulate("large-rotation", Method::Ibvs, |_| {});
    assert_converged(&ibvs);
    let tz: Vec<f64> = ibvs.rows.iter().map(|row| row.translation.z).collect();
    let (k_min, z_min) = tz
        .iter()
        .copied()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    eprintln!(
        "ibvs large rotation: tz {:.3} m → {z_min:.3} m (iteration {k_min}) → {:.2e} m, path {:.3} m",
        tz[0],
        tz.last().unwrap(),
        ibvs.summary.path_length_m
    );
    assert!(z_min < tz[0] - 0.3, "no retreat: {} → {z_min}", tz[0]);
    assert!(k_min > 0 && k_min < tz.len() - 1);
    assert!(ibvs.summary.path_length_m > 3.0 * r.summary.path_length_m);
}

/// IBVS with the desired depths and with ViSP's MEAN interaction matrix converge on every
/// case too; MEAN (½(L + L*)) removes the retreat of the large rotation (Malis 2004's
/// second-order argument), the desired depths only reduce it.
#[test]
fn ibvs_depth_modes() {
    use servo::DepthMode;
    let mut paths = Vec::new();
    for depth in [DepthMode::Current, DepthMode::Desired, DepthMode::Mean] {
        for case in ["pure-translation", "large-rotation", "general-motion"] {
            let r = simulate(case, Method::Ibvs, |s| s.methods.ibvs.depth = depth);
            assert_converged(&r);
            if case == "large-rotation" {
                eprintln!(
                    "ibvs {depth:?} large rotation: path {:.3} m",
                    r.summary.path_length_m
                );
                paths.push(r.summary.path_length_m);
            }
        }
    }
    assert!(
        paths[0] > 2.0 && paths[1] < paths[0] && paths[2] < 0.5,
        "{paths:?}"
    );
}

/// §6.1, large rotation: "redundant rotation motion with respect to the other two axes exists
/// in Method 1 and Method 2" (coupled features), while Methods 3 and 4 (explicit rotation) turn
/// about z only.
#[test]
fn large_rotation_xy_rotation_of_methods_1_to_4() {
    for (m, coupled) in [
        (Method::Homography, true),
        (Method::AllTensor, true),
        (Method::TensorPbvs, false),
        (Method::TwoHalfD, false),
    ] {
        let r = simulate("large-rotation", m, |_| {});
        let wxy = r
            .rows
            .iter()
            .map(|row| row.twist.w.x.hypot(row.twist.w.y))
            .fold(0.0, f64::max);
        eprintln!("{m} large rotation: max |ωxy| = {wxy:.2e} rad/s");
        if coupled {
            assert!(wxy > 1e-2, "{m}: {wxy}");
        } else {
            assert!(wxy < 1e-9, "{m}: {wxy}");
        }
    }
}

/// With 1 px of noise every method keeps commanding finite twists (a step that cannot be
/// computed is an error and a zero twist, never a NaN) and stays near the goal.
#[test]
fn noisy_runs_stay_finite() {
    for &m in Method::ALL {
        let mut s = Scenario::builtin("large-rotation").unwrap();
        s.servo.max_iterations = 600;
        let opts = RunOptions::new(PixelSigma::new(1.0).unwrap(), 7);
        let session = Session::new(&s, opts);
        let mut ctl = session.build_controller(m).unwrap();
        let r = session.run(ctl.as_mut());
        assert!(r.rows.iter().all(|row| row.twist.is_finite()), "{m}");
        assert!(!r.summary.left_image, "{m}: {:?}", r.summary);
        eprintln!(
            "{m} with 1 px noise: {} failed steps, final error {:.1} mm",
            r.summary.failed_steps,
            r.summary.final_translation_error_m * 1e3
        );
        assert!(
            r.summary.final_translation_error_m < 0.05,
            "{m}: {:?}",
            r.summary
        );
    }
}
