//! The relief table of the README (Planar targets): both routes of Algorithm 1 — the planar
//! one (homography) and the general one (essential matrix, eq. 12–16) — and the automatic choice
//! on the planar target (`scenarios/planar-target.toml`) with its dots moved off the sheet by
//! up to 0, 0.5, 1, 2, 3, 5 % of the depth (0.9 m), noise-free and under 1 px of noise (the
//! Table 2 protocol of `study noise`: 50 runs of 1000 iterations, noise on every image).
//!
//! `cargo run --release -p trifocal-sim --example relief_table [-- RELIEF_PERCENT…]`

use geometry::thetau_of;
use servo::{Method, ReferenceView, Route, RouteChoice};
use sim::{
    reference_images, run_study, PixelSigma, RunOptions, Scenario, Session, Shard, StudyConfig,
    StudyKind,
};

/// The dots' offsets along the sheet's normal, in units of the relief: a fixed pattern of
/// −1, 0, +1 (the 5 × 5 extension of Table 1's grid).
fn offset(k: usize) -> f64 {
    let (i, j) = (k % 5, k / 5);
    ((i + 2 * j) % 3) as f64 - 1.0
}

fn with_relief(base: &Scenario, relief: f64, route: RouteChoice) -> Scenario {
    let mut s = base.clone();
    let normal = geometry::Vec3::new(0.0, -0.5, 0.75f64.sqrt());
    for (k, p) in s.points.iter_mut().enumerate() {
        *p += normal * (offset(k) * relief * 0.9);
    }
    s.methods.trifocal.reference.route = route;
    s
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn mean(v: &[f64]) -> f64 {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.iter().sum::<f64>() / v.len() as f64
}

/// "mean (median)", or "—" when no run kept every point.
fn mean_median(v: &[f64], unit: &str) -> String {
    if v.iter().all(|x| !x.is_finite()) {
        return "—".into();
    }
    format!("{:.4} ({:.4}) {unit}", mean(v), median(v.to_vec()))
}

/// Algorithm 1's errors on dRi (degrees) and on the direction of dti (degrees), and the route.
fn algorithm1(s: &Scenario, opts: RunOptions) -> Option<(f64, f64, Route, f64)> {
    let images = reference_images(s, opts);
    let rv = ReferenceView::generate(
        &s.camera,
        &images.initial,
        &images.desired,
        &s.methods.trifocal.reference,
    )
    .ok()?;
    let truth = s.desired_from_initial;
    let dr = thetau_of(&(rv.desired_from_initial.rotation.inverse() * truth.rotation))
        .norm()
        .to_degrees();
    let dt = rv
        .desired_from_initial
        .translation
        .angle(&truth.translation)
        .to_degrees();
    Some((
        dr,
        dt,
        rv.report.route,
        rv.report.relief.unwrap_or(f64::NAN),
    ))
}

fn main() {
    let base = Scenario::builtin("planar-target").expect("the shipped scenario");
    println!("| relief | route | noise-free: iterations, eT, eR | noise-free: Algorithm 1 dRi / dti error (°) | 1 px: setup failures, lost a point | 1 px: eT mean (median) | 1 px: eR mean (median) | 1 px, 50 draws of the initial and desired images: Algorithm 1 dRi / dti error, median (°) | the same: relief estimated (median), planar route taken |");
    println!("|---|---|---|---|---|---|---|---|---|");
    // Reliefs in % (default: the README's rows), e.g. `-- 2 3 10`.
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<f64>().expect("a relief in percent"))
        .collect();
    let reliefs = if args.is_empty() {
        vec![0.0, 0.5, 1.0, 2.0, 3.0, 5.0]
    } else {
        args
    };
    for relief in reliefs.into_iter().map(|r| r / 100.0) {
        for route in [RouteChoice::Planar, RouteChoice::General, RouteChoice::Auto] {
            let s = with_relief(&base, relief, route);
            // noise-free run
            let exact = RunOptions::new(PixelSigma::ZERO, 1);
            let session = Session::new(&s, exact);
            let free = match session.build_controller(Method::Trifocal) {
                Ok(mut c) => {
                    let r = session.run(c.as_mut());
                    format!(
                        "{}{}, {:.1e} m, {:.1e}°",
                        r.summary.iterations,
                        if r.summary.converged {
                            ""
                        } else {
                            " (not converged)"
                        },
                        r.summary.final_translation_error_m,
                        r.summary.final_rotation_error_deg
                    )
                }
                Err(e) => format!("setup failed: {e}"),
            };
            let alg1 = algorithm1(&s, exact)
                .map(|(dr, dt, _, _)| format!("{dr:.2e} / {dt:.2e}"))
                .unwrap_or_else(|| "failed".into());
            // 1 px, Table 2 protocol
            let mut config = StudyConfig::defaults(StudyKind::Noise);
            config.methods = vec![Method::Trifocal];
            config.scenario = s.name.clone();
            let file = run_study(&config, &s, Shard::WHOLE, &|| {}).expect("study");
            let outcomes: Vec<_> = file
                .episodes
                .iter()
                .flat_map(|e| e.outcomes.iter())
                .filter(|o| o.arm == "trifocal")
                .collect();
            let setup = outcomes.iter().filter(|o| o.setup_error.is_some()).count();
            let lost = outcomes.iter().filter(|o| o.lost_point).count();
            let kept: Vec<_> = outcomes
                .iter()
                .filter(|o| o.setup_error.is_none() && !o.lost_point)
                .collect();
            let et: Vec<f64> = kept.iter().map(|o| o.e_t_m).collect();
            let er: Vec<f64> = kept.iter().map(|o| o.e_r_rad).collect();
            // Algorithm 1 on 50 noisy draws of the initial and desired images
            let one_px = PixelSigma::new(1.0).expect("a valid sigma");
            let noisy: Vec<_> = (0..50u64)
                .filter_map(|seed| algorithm1(&s, RunOptions::new(one_px, seed)))
                .collect();
            let planar = noisy.iter().filter(|a| a.2 == Route::Planar).count();
            println!(
                "| {:.1} % | {} | {free} | {alg1} | {setup}, {lost} | {} | {} | {:.2} / {:.2} | {:.2} %, {planar} of {} |",
                100.0 * relief,
                match route {
                    RouteChoice::Planar => "planar",
                    RouteChoice::General => "general",
                    RouteChoice::Auto => "auto",
                },
                mean_median(&et, "m"),
                mean_median(&er, "rad"),
                median(noisy.iter().map(|a| a.0).collect()),
                median(noisy.iter().map(|a| a.1).collect()),
                100.0 * median(noisy.iter().map(|a| a.3).collect()),
                noisy.len()
            );
        }
    }
}
