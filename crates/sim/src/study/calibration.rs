//! `study coarse-calibration`: robustness to a coarse intrinsic matrix K (§6.2.4). The
//! controller's camera has its principal point at the image centre and focal lengths 10 %
//! too long; the simulator keeps the true camera. The paper compares its law with 2.5-D visual
//! servoing (Method 4) by how far each method's camera path strays from its well-calibrated
//! path.

use super::cases::{case_figures, paired, CaseSpec};
use super::episode::EpisodeFile;
use super::report::{fmt_num, StudyReport};
use crate::{Belief, Scenario};
use geometry::Camera;
use results::{StudyPage, Table};

/// Relative error on the focal lengths of the coarse camera.
pub const FOCAL_ERROR: f64 = 0.10;

pub const CASES: [&str; 2] = ["calibrated", "coarse"];

/// The coarse camera: principal point at the image centre, focal lengths × 1.1.
pub fn coarse_camera(camera: &Camera) -> Camera {
    Camera::new(
        camera.fx * (1.0 + FOCAL_ERROR),
        camera.fy * (1.0 + FOCAL_ERROR),
        0.5 * camera.width as f64,
        0.5 * camera.height as f64,
        camera.width,
        camera.height,
    )
}

pub fn specs(scenario: &Scenario) -> Vec<CaseSpec> {
    let mut belief = Belief::of(scenario);
    belief.camera = coarse_camera(&scenario.camera);
    CaseSpec::truth_and(CASES, scenario, belief)
}

pub fn summarize(file: &EpisodeFile) -> StudyReport {
    let (methods, pairs) = paired(file, CASES);
    let mut rows = Vec::new();
    for (arm, good, coarse, (mean_dev, max_dev)) in pairs {
        rows.push(vec![
            arm.clone(),
            if good.converged { "yes" } else { "no" }.into(),
            if coarse.converged { "yes" } else { "no" }.into(),
            coarse.failure.clone().unwrap_or_default(),
            fmt_num(coarse.e_t_m),
            fmt_num(coarse.e_r_rad.to_degrees()),
            fmt_num(mean_dev),
            fmt_num(max_dev),
        ]);
    }
    StudyReport::new(
        &file.config,
        methods,
        StudyPage {
            title: format!(
                "Coarse calibration (§6.2.4) on {}",
                file.config.scenario
            ),
            tables: vec![Table::new(
                "Deviation of the coarse-K path from the calibrated path",
                &[
                    "method",
                    "converged (calibrated)",
                    "converged (coarse)",
                    "failure (coarse)",
                    "final eT coarse (m)",
                    "final eR coarse (deg)",
                    "path deviation mean (m)",
                    "path deviation max (m)",
                ],
                rows,
            )],
            notes: vec![
                format!("coarse K: principal point at the image centre, fx and fy × {} (the simulator keeps the true camera); when the true principal point is already the image centre only the focal error remains", 1.0 + FOCAL_ERROR),
                "path deviation: distance of the coarse run's camera centres to the calibrated run's path; the paper finds the trifocal law's much smaller than 2.5-D's (Figure 15)".into(),
            ],
            charts: case_figures(file, "coarse-calibration"),
        },
    )
}
