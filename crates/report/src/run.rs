//! The figures and the HTML report of runs: one run (the paper's Figures 3–10 for one method)
//! and the comparison of several methods on one scenario.

use crate::figure::render_four;
use crate::plots::{
    colour, decimated, runs_of, CameraPaths, ImagePaths, Panel, Panels, PathCurve, Series,
};
use crate::steps::{control_input_panels, step_series, task_error_panels, MAX_PLOTTED_SAMPLES};
use crate::{
    comparison_table, create_dir, html, write_file, ComparisonEntry, Figure, MethodOutcome,
    ReportError, REPORT_FILE,
};
use rayon::prelude::*;
use results::{NoiseLabel, Row, RunResult, Setup};
use std::path::{Path, PathBuf};

/// The rows plotted of a run (decimated).
fn plotted_rows(rows: &[Row]) -> impl Iterator<Item = &Row> {
    decimated(rows.len(), MAX_PLOTTED_SAMPLES).map(move |i| &rows[i])
}

fn camera_path(result: &RunResult, colour_index: usize) -> PathCurve {
    PathCurve {
        label: result.summary.method.clone(),
        colour: colour(colour_index),
        points: plotted_rows(&result.rows)
            .map(|r| [r.translation.x, r.translation.y, r.translation.z])
            .collect(),
    }
}

fn camera_paths_plot(setup: &Setup, curves: Vec<PathCurve>) -> CameraPaths {
    CameraPaths {
        curves,
        goal: [0.0; 3],
        scene: setup.points.iter().map(|p| [p.x, p.y, p.z]).collect(),
    }
}

fn image_paths_plot(setup: &Setup, result: &RunResult) -> ImagePaths {
    let n = result.desired_pixels.len();
    let tracks = (0..n)
        .map(|i| {
            runs_of(plotted_rows(&result.rows).map(|r| {
                r.pixels[i]
                    .filter(|p| p.x.is_finite() && p.y.is_finite())
                    .map(|p| (p.x, p.y))
            }))
        })
        .collect();
    let initial = result
        .rows
        .first()
        .map(|r| r.pixels.iter().flatten().map(|p| (p.x, p.y)).collect())
        .unwrap_or_default();
    ImagePaths {
        image_size: setup.image_size,
        tracks,
        initial,
        desired: result.desired_pixels.iter().map(|p| (p.x, p.y)).collect(),
    }
}

fn over_time(panels: Vec<Panel>) -> Panels {
    Panels {
        x_label: "time (s)".into(),
        panels,
    }
}

/// One series per run of `value` over time, in the run's colour and named after its method.
fn per_run_series(runs: &[(usize, &RunResult)], value: fn(&Row) -> f64) -> Vec<Series> {
    runs.iter()
        .map(|(c, r)| {
            step_series(&r.rows, r.summary.method.clone(), *c, |row| {
                Some(value(row))
            })
        })
        .collect()
}

fn pose_errors_plot(runs: &[(usize, &RunResult)]) -> Panels {
    over_time(vec![
        Panel::new(
            "translation error ‖t‖ (m)",
            per_run_series(runs, |r| r.translation.norm()),
        ),
        Panel::new(
            "rotation error ‖θu‖ (deg)",
            per_run_series(runs, |r| r.thetau_deg.norm()),
        ),
    ])
}

/// The four figures of one run (the paper's Figures 3–10 for one method): `camera_path`,
/// `image_trajectories`, `control_inputs` and `errors`.
pub fn run_figures(setup: &Setup, result: &RunResult) -> Result<Vec<Figure>, ReportError> {
    let who = format!("{}, {}", setup.scenario, result.summary.method);
    let path_title = format!("Camera path ({who})");
    let image_title = format!("Image trajectories of the points ({who})");
    let control_title = format!("Control inputs ({who})");
    let error_title = format!("Task errors ({who})");
    let path = camera_paths_plot(setup, vec![camera_path(result, 0)]);
    let image = image_paths_plot(setup, result);
    let controls = over_time(control_input_panels(&result.rows));
    let errors = over_time(task_error_panels(&result.rows));
    render_four(
        ("camera_path", &path_title, &path),
        ("image_trajectories", &image_title, &image),
        ("control_inputs", &control_title, &controls),
        ("errors", &error_title, &errors),
    )
}

/// The figures comparing several runs on one scenario: `camera_paths` (every method's path in
/// one 3-D plot) and `pose_errors` (‖t‖ and ‖θu‖ over time). Each run comes with its colour
/// index, so that a method keeps its colour across figures.
pub fn comparison_figures(
    setup: &Setup,
    runs: &[(usize, &RunResult)],
) -> Result<Vec<Figure>, ReportError> {
    let path_title = format!("Camera paths ({}, every method)", setup.scenario);
    let pose_title = format!("Pose errors over time ({}, every method)", setup.scenario);
    let curves = runs.iter().map(|(c, r)| camera_path(r, *c)).collect();
    let paths = camera_paths_plot(setup, curves);
    let poses = pose_errors_plot(runs);
    let (a, b) = rayon::join(
        || Figure::render("camera_paths", &path_title, &paths),
        || Figure::render("pose_errors", &pose_title, &poses),
    );
    Ok(vec![a?, b?])
}

pub(crate) fn write_figures(dir: &Path, figures: &[Figure]) -> Result<(), ReportError> {
    create_dir(dir)?;
    figures.iter().try_for_each(|f| f.write(dir).map(|_| ()))
}

fn noise_line(setup: &Setup, noise: NoiseLabel) -> String {
    let noise = if noise.is_noisy() {
        format!("Gaussian pixel noise σ = {}", noise.sigma_and_seed())
    } else {
        "no pixel noise".to_string()
    };
    format!(
        "{} points, {}×{} px image, dt = {} s; {noise}.",
        setup.points.len(),
        setup.image_size.0,
        setup.image_size.1,
        setup.dt
    )
}

/// Writes the figures of one run and `dir/report.html`; returns the report's path.
pub fn write_run_report(
    dir: &Path,
    setup: &Setup,
    result: &RunResult,
) -> Result<PathBuf, ReportError> {
    let figures = run_figures(setup, result)?;
    write_figures(dir, &figures)?;
    let s = &result.summary;
    let mut intro = vec![setup.description.clone(), noise_line(setup, s.noise())];
    intro.extend(s.notes.iter().map(|n| format!("{}: {n}", s.method)));
    let outcome = MethodOutcome::Ran(Box::new(ComparisonEntry::from_result(result)));
    let title = format!("{}: {} servoing run", setup.scenario, s.method);
    let sections = [html::Section {
        heading: "Figures",
        dir: "",
        figures: &figures,
    }];
    let page = html::render(&title, &intro, &comparison_table(&[outcome]), &sections);
    let path = dir.join(REPORT_FILE);
    write_file(&path, page.as_bytes())?;
    Ok(path)
}

/// Writes the comparison figures in `dir`, each run's figures in `dir/<method>/`, and
/// `dir/report.html` with the table of `outcomes`. `results[i]` is the run of `outcomes[i]`
/// (None for a method that could not be set up). Returns the report's path.
pub fn write_comparison_report(
    dir: &Path,
    setup: &Setup,
    outcomes: &[MethodOutcome],
    results: &[Option<&RunResult>],
    noise: NoiseLabel,
) -> Result<PathBuf, ReportError> {
    let runs: Vec<(usize, &RunResult)> = results
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.map(|r| (i, r)))
        .collect();
    let combined = comparison_figures(setup, &runs)?;
    write_figures(dir, &combined)?;
    let per_run: Vec<(String, Vec<Figure>)> = runs
        .par_iter()
        .map(|(_, r)| Ok((r.summary.method.clone(), run_figures(setup, r)?)))
        .collect::<Result<_, ReportError>>()?;
    for (method, figures) in &per_run {
        write_figures(&dir.join(method), figures)?;
    }
    let mut intro = vec![setup.description.clone(), noise_line(setup, noise)];
    for r in &runs {
        let s = &r.1.summary;
        intro.extend(s.notes.iter().map(|n| format!("{}: {n}", s.method)));
    }
    let headings: Vec<String> = per_run.iter().map(|(m, _)| format!("Method {m}")).collect();
    let mut sections = vec![html::Section {
        heading: "All methods",
        dir: "",
        figures: &combined,
    }];
    sections.extend(
        per_run
            .iter()
            .zip(&headings)
            .map(|((method, figures), heading)| html::Section {
                heading,
                dir: method,
                figures,
            }),
    );
    let count = match outcomes.len() {
        1 => "1 method".to_string(),
        n => format!("{n} methods"),
    };
    let title = format!("{}: comparison of {count}", setup.scenario);
    let page = html::render(&title, &intro, &comparison_table(outcomes), &sections);
    let path = dir.join(REPORT_FILE);
    write_file(&path, page.as_bytes())?;
    Ok(path)
}
