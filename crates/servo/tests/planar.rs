//! Planar targets end to end: the planar route of Algorithm 1 and the estimators of T(t) on a
//! plane, in closed loop on an exact free-floating camera.

mod common;

use common::run;
use geometry::{Pose, Vec3};
use nalgebra::Rotation3;
use servo::testing::{degrees, table1_camera, table1_planar_scene, TABLE1_STARTS};
use servo::{TensorEstimation, TrifocalParams};

/// The three Table 1 cases with the grid moved onto one plane at 0.9 m, fronto-parallel and
/// tilted 30° (about the x axis, and about the y axis), both estimators of T(t): all converge
/// noise-free to < 1 mm and < 0.1°. (The law's Cartesian path does not depend on the scene;
/// on general-motion it takes the fronto-parallel and the y-tilted grids 9 and 35 px out of the
/// image at mid-course, as it passes 2 px from the border with Table 1's non-planar grid.)
#[test]
fn planar_table1_cases_converge() {
    for (plane, tilt) in [
        ("fronto-parallel", [0.0, 0.0, 0.0]),
        ("tilted 30° about x", [30.0, 0.0, 0.0]),
        ("tilted 30° about y", [0.0, 30.0, 0.0]),
    ] {
        for (name, t, tu) in TABLE1_STARTS {
            for estimator in [TensorEstimation::Constrained, TensorEstimation::Linear] {
                let p = Pose::from_thetau(Vec3::from(t), degrees(tu));
                let params = TrifocalParams {
                    estimator,
                    ..Default::default()
                };
                let o = run(
                    p,
                    &table1_planar_scene(degrees(tilt)),
                    &table1_camera(),
                    &params,
                    1500,
                );
                println!(
                    "{name}, {plane} ({estimator:?}): converged {} in {} iterations, {:.2e} m, {:.2e}°, image margin {:.1} px",
                    o.converged, o.iterations, o.t_err, o.r_err_deg, o.min_margin_px
                );
                assert!(
                    o.notes.iter().any(|n| n.starts_with("route: planar")),
                    "{name} {plane}: {:?}",
                    o.notes
                );
                assert!(
                    o.converged && o.t_err < 1e-3 && o.r_err_deg < 0.1,
                    "{name}, {plane} ({estimator:?}): {} m, {}° after {} iterations ({:?})",
                    o.t_err,
                    o.r_err_deg,
                    o.iterations,
                    o.error
                );
                let grazes = name == "general-motion" && plane != "tilted 30° about x";
                if !grazes {
                    assert!(!o.left_image, "{name}, {plane}: a point left the image");
                }
            }
        }
    }
}

/// Random planar scenes: a plane through a point ~0.9 m ahead tilted up to 45° about a random
/// axis, 8 to 20 points on it spread over the desired image, other intrinsics, starts rotated up
/// to 45° that see every point.
#[test]
fn random_planar_scenes() {
    use common::{in_view, look_at, Gen};
    let mut g = Gen(12);
    let (mut trials, mut kept_in_view, mut converged_in_view, mut converged_all) = (0, 0, 0, 0);
    let mut worst: (f64, f64) = (0.0, 0.0);
    let mut iterations = Vec::new();
    while trials < 200 {
        let f = g.uniform(500.0, 900.0);
        let cam = geometry::Camera::new(
            f,
            f * g.uniform(0.95, 1.05),
            320.0 + g.uniform(-20.0, 20.0),
            240.0 + g.uniform(-20.0, 20.0),
            640,
            480,
        );
        let axis = Vec3::new(g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), 0.0).normalize();
        let normal = Rotation3::new(axis * g.uniform(0.0, 45f64.to_radians())) * Vec3::z();
        let centre = Vec3::new(
            g.uniform(-0.05, 0.05),
            g.uniform(-0.05, 0.05),
            g.uniform(0.8, 1.0),
        );
        let n = 8 + (g.next_f64() * 13.0) as usize;
        let pts: Vec<Vec3> = (0..n)
            .map(|_| {
                let ray = Vec3::new(
                    g.uniform(-0.3, 0.3) * 640.0 / f,
                    g.uniform(-0.3, 0.3) * 480.0 / f,
                    1.0,
                );
                ray * (normal.dot(&centre) / normal.dot(&ray))
            })
            .collect();
        let start = Vec3::new(
            g.uniform(-0.4, 0.4),
            g.uniform(-0.4, 0.4),
            g.uniform(-0.3, 0.3),
        );
        if start.norm() > 0.4 || start.norm() < 0.05 {
            continue;
        }
        let look = centre + Vec3::new(g.uniform(-0.05, 0.05), g.uniform(-0.05, 0.05), 0.0);
        let d_from_i = look_at(
            start,
            look,
            g.uniform(-0.6, 0.6),
            Vec3::new(g.uniform(-0.1, 0.1), g.uniform(-0.1, 0.1), 0.0),
        );
        let angle = d_from_i.thetau().norm().to_degrees();
        // a camera on the printed side of the plane, seeing every point
        let side = normal.dot(&(centre - d_from_i.translation)) > 0.05;
        if angle > 45.0 || !side || !in_view(&cam, &d_from_i, &pts, 20.0) {
            continue;
        }
        let estimator = [TensorEstimation::Constrained, TensorEstimation::Linear][trials % 2];
        let params = TrifocalParams {
            estimator,
            ..Default::default()
        };
        let o = run(d_from_i, &pts, &cam, &params, 4000);
        trials += 1;
        let ok = o.converged && o.t_err < 1e-3 && o.r_err_deg < 0.1;
        converged_all += ok as usize;
        if !o.left_image {
            kept_in_view += 1;
            converged_in_view += ok as usize;
            if ok {
                worst = (worst.0.max(o.t_err), worst.1.max(o.r_err_deg));
                iterations.push(o.iterations);
            } else {
                println!("trial {trials} ({estimator:?}, n {n}, |t| {:.2} m, {angle:.1}°, tilt {:.1}°): {} m, {} deg, {} iterations, error {:?}\n  {:?}",
                    start.norm(), normal.angle(&Vec3::z()).to_degrees(), o.t_err, o.r_err_deg, o.iterations, o.error, o.notes);
            }
        }
    }
    iterations.sort();
    println!(
        "{trials} random planar scenes: {kept_in_view} kept every point in view, {converged_in_view} of them converged (< 1 mm, < 0.1°; worst {:.2e} m, {:.2e}°; median {} iterations); {converged_all} of all {trials} converged",
        worst.0, worst.1, iterations[iterations.len() / 2]
    );
    assert!(
        kept_in_view >= 150,
        "only {kept_in_view} trials kept the points in view"
    );
    assert!(
        100 * converged_in_view >= 99 * kept_in_view,
        "{converged_in_view} of {kept_in_view} converged"
    );
}

/// One printed square (the four corners of a tag, 16 cm at 0.7 m, tilted 20°) is enough for
/// the planar route: random starts up to 30° and 25 cm converge with both estimators.
#[test]
fn four_corners_of_one_tag_are_enough() {
    use common::{in_view, look_at, Gen};
    let r = Rotation3::new(Vec3::new(20f64.to_radians(), 0.0, 0.0));
    let c = Vec3::new(0.0, 0.0, 0.7);
    let corners: Vec<Vec3> = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
        .iter()
        .map(|[x, y]| c + r * Vec3::new(0.08 * x, 0.08 * y, 0.0))
        .collect();
    let mut g = Gen(4);
    let (mut done, mut converged) = (0, 0);
    while done < 40 {
        let start = Vec3::new(
            g.uniform(-0.25, 0.25),
            g.uniform(-0.25, 0.25),
            g.uniform(-0.2, 0.1),
        );
        if start.norm() < 0.05 {
            continue;
        }
        let d_from_i = look_at(start, c, g.uniform(-0.4, 0.4), Vec3::zeros());
        if d_from_i.thetau().norm().to_degrees() > 30.0
            || !in_view(&table1_camera(), &d_from_i, &corners, 20.0)
        {
            continue;
        }
        let estimator = [TensorEstimation::Constrained, TensorEstimation::Linear][done % 2];
        let params = TrifocalParams {
            estimator,
            ..Default::default()
        };
        let o = run(d_from_i, &corners, &table1_camera(), &params, 3000);
        done += 1;
        let ok = o.converged && o.t_err < 1e-3 && o.r_err_deg < 0.1;
        converged += ok as usize;
        if !ok {
            println!(
                "start {start:?} ({estimator:?}): {} m, {}°, {} iterations, {:?}, {:?}",
                o.t_err, o.r_err_deg, o.iterations, o.error, o.notes
            );
        }
    }
    println!("one tag: {converged} of {done} random starts converged");
    assert_eq!(converged, done);
}
