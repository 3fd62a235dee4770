//! The figures and page of a dry run on recorded footage (`trifocal-servo replay`, drawn from a
//! [`results::ReplayResult`]): the tracked points' image paths with frames I (○) and D (✱), the
//! twist the law would command, its task errors, and the relative rotation its estimate implies
//! (θu of cRd) beside the reference's when there is one, with the angles between them.

use crate::comparison::significant;
use crate::figure::{render_four, Figure};
use crate::plots::{decimated, runs_of, ImagePaths, Panel, Panels, Series};
use crate::run::write_figures;
use crate::steps::{control_input_panels, step_series, task_error_panels};
use crate::{html, write_file, ReportError, MAX_PLOTTED_SAMPLES};
use results::{ReplayResult, Table};
use std::path::{Path, PathBuf};

fn over_frames(panels: Vec<Panel>) -> Panels {
    Panels {
        x_label: "frame".into(),
        panels,
    }
}

fn image_paths(result: &ReplayResult) -> ImagePaths {
    let s = &result.summary;
    let points = s.ids.len();
    let frames: Vec<usize> = decimated(result.pixels.len(), MAX_PLOTTED_SAMPLES).collect();
    let tracks = (0..points)
        .map(|i| {
            runs_of(
                frames
                    .iter()
                    .map(|&k| result.pixels[k][i].map(|p| (p.x, p.y))),
            )
        })
        .collect();
    let at = |k: usize| -> Vec<(f64, f64)> {
        result.pixels[k]
            .iter()
            .flatten()
            .map(|p| (p.x, p.y))
            .collect()
    };
    ImagePaths {
        image_size: result.image_size,
        tracks,
        initial: at(s.initial_frame),
        desired: at(s.desired_frame),
    }
}

fn relative_rotation(result: &ReplayResult) -> Panels {
    let axes = ["x", "y", "z"];
    let mut thetau: Vec<Series> = (0..3)
        .map(|k| {
            step_series(&result.rows, format!("θu{} estimated", axes[k]), k, |r| {
                r.thetau_deg.map(|t| t[k])
            })
        })
        .collect();
    let reference = result.rows.iter().any(|r| r.reference.is_some());
    let mut panels = Vec::new();
    if reference {
        thetau.extend((0..3).map(|k| {
            step_series(
                &result.rows,
                format!("θu{} reference", axes[k]),
                k + 3,
                |r| r.reference.map(|t| t.thetau_deg[k]),
            )
        }));
    }
    panels.push(Panel::new("θu of cRd (deg)", thetau));
    if reference {
        panels.push(Panel::new(
            "estimate vs reference (deg)",
            vec![
                step_series(&result.rows, "rotation difference", 0, |r| {
                    r.reference.and_then(|t| t.rot_diff_deg)
                }),
                step_series(&result.rows, "direction difference of ctd", 1, |r| {
                    r.reference.and_then(|t| t.dir_diff_deg)
                }),
            ],
        ));
    }
    over_frames(panels)
}

/// The figures of a replay: `image_trajectories`, `control_inputs`, `errors` and
/// `relative_rotation`; `who` names the footage in the titles.
pub fn replay_figures(result: &ReplayResult, who: &str) -> Result<Vec<Figure>, ReportError> {
    let image_title = format!("Tracked points ({who})");
    let control_title = format!("Control inputs the law would command ({who})");
    let error_title = format!("Task errors ({who})");
    let rotation_title = format!("Relative rotation cRd from the estimated tensor ({who})");
    let image = image_paths(result);
    let controls = over_frames(control_input_panels(&result.rows));
    let errors = over_frames(task_error_panels(&result.rows));
    let rotation = relative_rotation(result);
    render_four(
        ("image_trajectories", &image_title, &image),
        ("control_inputs", &control_title, &controls),
        ("errors", &error_title, &errors),
        ("relative_rotation", &rotation_title, &rotation),
    )
}

/// The figures of the replay in `dir` and `dir/report.html` (the summary as a table, `intro` as
/// notes above it); returns the page's path.
pub fn write_replay_report(
    dir: &Path,
    result: &ReplayResult,
    who: &str,
    intro: &[String],
) -> Result<PathBuf, ReportError> {
    let figures = replay_figures(result, who)?;
    write_figures(dir, &figures)?;
    let s = &result.summary;
    let opt = |x: Option<f64>| x.map_or_else(|| "—".to_string(), significant);
    let mut rows = vec![
        ("frames".to_string(), s.frames.to_string()),
        (
            "initial frame I, desired frame D".into(),
            format!("{}, {}", s.initial_frame, s.desired_frame),
        ),
        (
            "points (tracked in I and D)".into(),
            s.ids.len().to_string(),
        ),
        ("failed frames".into(), s.failed_frames.to_string()),
        ("converged frames".into(), s.converged_frames.to_string()),
    ];
    if s.reference_rotation_deg.is_some() {
        rows.extend([
            (
                "reference rotation between I and D (deg)".to_string(),
                opt(s.reference_rotation_deg),
            ),
            (
                "rotation difference, median / 95th percentile (deg)".into(),
                format!(
                    "{} / {}",
                    opt(s.median_rot_diff_deg),
                    opt(s.p95_rot_diff_deg)
                ),
            ),
            (
                "direction difference of ctd, median / 95th percentile (deg)".into(),
                format!(
                    "{} / {}",
                    opt(s.median_dir_diff_deg),
                    opt(s.p95_dir_diff_deg)
                ),
            ),
        ]);
    }
    let table = Table {
        title: String::new(),
        columns: vec!["".into(), "".into()],
        rows: rows.into_iter().map(|(a, b)| vec![a, b]).collect(),
    };
    let mut notes = intro.to_vec();
    notes.extend(s.warnings.iter().map(|w| format!("warning: {w}")));
    notes.extend(s.notes.iter().map(|n| format!("trifocal: {n}")));
    let sections = [html::Section {
        heading: "Figures",
        dir: "",
        figures: &figures,
    }];
    let page = html::render(&format!("{who}: replay"), &notes, &table, &sections);
    let path = dir.join(crate::REPORT_FILE);
    write_file(&path, page.as_bytes())?;
    Ok(path)
}
