//! `trifocal-fov` end to end (noise-free): the three Table 1 cases still converge and the pure
//! translation stays straight; the shipped `keep-in-view` start, from which `trifocal` loses a
//! point, keeps every point in the image; a subsample of the convergence-domain study that
//! `trifocal` fails; and the Lyapunov function of eq. (39) with respect to the current virtual
//! goal, measured along a run.

use results::RunResult;
use servo::{Controller, Measurement, Method, Step, StepError, TrifocalFovLaw};
use sim::{
    run_study, summarize, PixelSigma, RunOptions, Scenario, Session, Shard, StudyConfig, StudyKind,
};

fn keep_in_view() -> Scenario {
    Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/keep-in-view.toml"
    ))
    .unwrap()
}

fn simulate(scenario: &Scenario, method: Method) -> RunResult {
    let session = Session::new(scenario, RunOptions::new(PixelSigma::ZERO, 1));
    let mut ctl = session.build_controller(method).unwrap();
    session.run(ctl.as_mut())
}

/// The smallest distance (pixels) of a point to the image border along a run (−∞ behind).
fn smallest_margin(scenario: &Scenario, r: &RunResult) -> f64 {
    let (w, h) = (
        f64::from(scenario.camera.width),
        f64::from(scenario.camera.height),
    );
    r.rows
        .iter()
        .flat_map(|row| &row.pixels)
        .map(|p| {
            p.map_or(f64::NEG_INFINITY, |p| {
                p.x.min(w - p.x).min(p.y).min(h - p.y)
            })
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn table_1_cases_converge_and_the_translation_stays_straight() {
    for case in ["pure-translation", "large-rotation", "general-motion"] {
        let scenario = Scenario::builtin(case).unwrap();
        let r = simulate(&scenario, Method::TrifocalFov);
        let s = &r.summary;
        assert!(
            s.converged && s.final_translation_error_m < 1e-4 && s.final_rotation_error_deg < 0.01,
            "{case}: {s:?}"
        );
        assert!(!s.left_image && s.failed_steps == 0, "{case}: {s:?}");
        if case == "pure-translation" {
            let straight = scenario.desired_from_initial.translation.norm();
            let ratio = s.path_length_m / straight;
            assert!(ratio <= 1.01, "path / straight line = {ratio}");
        }
    }
}

#[test]
fn keeps_the_points_that_trifocal_loses() {
    let scenario = keep_in_view();
    let trifocal = simulate(&scenario, Method::Trifocal);
    assert!(trifocal.summary.left_image, "{:?}", trifocal.summary);
    assert!(smallest_margin(&scenario, &trifocal) < 0.0);
    let fov = simulate(&scenario, Method::TrifocalFov);
    assert!(
        fov.summary.converged && !fov.summary.left_image,
        "{:?}",
        fov.summary
    );
    let margin = smallest_margin(&scenario, &fov);
    assert!(margin > 40.0, "smallest margin {margin} px");
}

#[test]
fn basin_subsample_that_trifocal_fails() {
    let mut config = StudyConfig::defaults(StudyKind::Basin);
    config.methods = vec![Method::TrifocalFov, Method::Trifocal];
    config.scenario = "general-motion".into();
    config.seed = 3;
    config.episodes = 150;
    let scenario = Scenario::builtin("general-motion").unwrap();
    let file = run_study(&config, &scenario, Shard::WHOLE, &|| {}).unwrap();
    let report = summarize(&file);
    let rate = |arm: &str| report.methods[arm]["success_rate"].as_f64().unwrap();
    let lost = |arm: &str| {
        report.methods[arm]["failures"]["lost_point"]
            .as_u64()
            .unwrap()
    };
    eprintln!(
        "trifocal-fov {} ({} lost), trifocal {} ({} lost)",
        rate("trifocal-fov"),
        lost("trifocal-fov"),
        rate("trifocal"),
        lost("trifocal")
    );
    assert!(rate("trifocal-fov") >= 0.98 && lost("trifocal-fov") == 0);
    assert!(rate("trifocal") < 0.9 && lost("trifocal") >= 15);
}

/// trifocal-fov with a record of (goal index, task error, d̂*) after each step.
struct Recorded {
    law: TrifocalFovLaw,
    steps: Vec<(usize, Vec<f64>, f64)>,
}

impl Controller for Recorded {
    fn name(&self) -> &'static str {
        self.law.name()
    }

    fn step(&mut self, m: &Measurement, dt: f64) -> Result<Step, StepError> {
        let step = self.law.step(m, dt)?;
        let (goal, _) = self.law.goal_progress().expect("planned");
        let d_hat = self.law.distance_estimate().unwrap();
        self.steps.push((goal, self.law.error().to_vec(), d_hat));
        Ok(step)
    }

    fn error(&self) -> &[f64] {
        self.law.error()
    }
}

/// V = ½ d* eTᵀeT + ½ eQᵀeQ (eq. 39 with d̂* = d*, which it is from the first step on exact
/// images) with respect to the goal of the step: it decreases at every step the goal does not
/// move, and monotonically once the goal is the desired image.
#[test]
fn lyapunov_function_decreases_while_the_goal_stays() {
    let scenario = keep_in_view();
    let session = Session::new(&scenario, RunOptions::new(PixelSigma::ZERO, 1));
    let images = session.reference();
    let law = TrifocalFovLaw::new(
        &scenario.camera,
        &images.initial,
        &images.desired,
        &scenario.methods.trifocal,
        &scenario.methods.trifocal_fov,
    )
    .unwrap();
    let mut recorded = Recorded {
        law,
        steps: Vec::new(),
    };
    let r = session.run(&mut recorded);
    assert!(r.summary.converged);
    let v = |e: &[f64], d: f64| {
        0.5 * d * e[..3].iter().map(|x| x * x).sum::<f64>()
            + 0.5 * e[3..].iter().map(|x| x * x).sum::<f64>()
    };
    let (mut held, mut increased, mut advanced) = (0, 0, 0);
    for s in recorded.steps.windows(2) {
        let ((g0, e0, d0), (g1, e1, d1)) = (&s[0], &s[1]);
        if g0 != g1 {
            advanced += 1;
            continue;
        }
        held += 1;
        if v(e1, *d1) > v(e0, *d0) * (1.0 + 1e-9) + 1e-15 {
            increased += 1;
        }
    }
    eprintln!(
        "V decreased at {} of {held} steps with a fixed goal ({advanced} goal moves)",
        held - increased
    );
    assert!(advanced > 10 && held > 300);
    assert_eq!(increased, 0);
}
