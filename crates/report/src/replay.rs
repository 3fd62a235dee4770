//! The figures and page of a dry run on recorded footage (`trifocal-servo replay`, drawn from a
//! [`results::ReplayResult`]): the tracked points' image paths with frames I (○) and D (✱), the
//! twist the law would command, its task errors, and the relative rotation its estimate implies
//! (θu of cRd) beside the reference's when there is one, with the angles between them.

use crate::comparison::significant;
use crate::figure::Figure;
use crate::plots::{colour, decimated, runs_of, ImagePaths, Panel, Panels, Series};
use crate::run::{subscripted, write_figures};
use crate::{html, write_file, ReportError, MAX_PLOTTED_SAMPLES};
use results::{ReplayResult, ReplayRow, Table};
use std::path::{Path, PathBuf};

/// The rows plotted (decimated).
fn plotted(result: &ReplayResult) -> impl Iterator<Item = &ReplayRow> {
    decimated(result.rows.len(), MAX_PLOTTED_SAMPLES).map(move |i| &result.rows[i])
}

/// A series of one value of the rows against the frame number.
fn frame_series(
    result: &ReplayResult,
    label: impl Into<String>,
    colour_index: usize,
    value: impl Fn(&ReplayRow) -> Option<f64>,
) -> Series {
    Series::sampled(
        label,
        colour(colour_index),
        plotted(result).map(|r| (r.frame as f64, value(r))),
    )
}

fn over_frames(title: String, panels: Vec<Panel>) -> Panels {
    Panels {
        title,
        x_label: "frame".into(),
        panels,
    }
}

fn image_paths(result: &ReplayResult, title: String) -> ImagePaths {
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
        title,
        image_size: result.image_size,
        tracks,
        initial: at(s.initial_frame),
        desired: at(s.desired_frame),
    }
}

fn control_inputs(result: &ReplayResult, title: String) -> Panels {
    let axes = ["x", "y", "z"];
    let v = (0..3)
        .map(|k| {
            frame_series(result, format!("v{}", axes[k]), k, |r| {
                r.twist.map(|t| t.v[k])
            })
        })
        .collect();
    let w = (0..3)
        .map(|k| {
            frame_series(result, format!("ω{}", axes[k]), k + 3, |r| {
                r.twist.map(|t| t.w[k])
            })
        })
        .collect();
    over_frames(
        title,
        vec![
            Panel::new("translational velocity v (m/s)", v),
            Panel::new("rotational velocity ω (rad/s)", w),
        ],
    )
}

fn errors(result: &ReplayResult, title: String) -> Panels {
    let dims = result.rows.iter().map(|r| r.error.len()).max().unwrap_or(0);
    let components = (0..dims)
        .map(|k| {
            frame_series(result, subscripted("e", k + 1), k, |r| {
                r.error.get(k).copied()
            })
        })
        .collect();
    let norm = frame_series(result, "‖e‖", 0, |r| r.error_norm);
    over_frames(
        title,
        vec![
            Panel::new("task error components e (controller units)", components),
            Panel::new("‖e‖ (log scale)", vec![norm]).log(),
        ],
    )
}

fn relative_rotation(result: &ReplayResult, title: String) -> Panels {
    let axes = ["x", "y", "z"];
    let mut thetau: Vec<Series> = (0..3)
        .map(|k| {
            frame_series(result, format!("θu{} estimated", axes[k]), k, |r| {
                r.thetau_deg.map(|t| t[k])
            })
        })
        .collect();
    let reference = result.rows.iter().any(|r| r.reference.is_some());
    let mut panels = Vec::new();
    if reference {
        thetau.extend((0..3).map(|k| {
            frame_series(result, format!("θu{} reference", axes[k]), k + 3, |r| {
                r.reference.map(|t| t.thetau_deg[k])
            })
        }));
    }
    panels.push(Panel::new("θu of cRd (deg)", thetau));
    if reference {
        panels.push(Panel::new(
            "estimate vs reference (deg)",
            vec![
                frame_series(result, "rotation difference", 0, |r| {
                    r.reference.and_then(|t| t.rot_diff_deg)
                }),
                frame_series(result, "direction difference of ctd", 1, |r| {
                    r.reference.and_then(|t| t.dir_diff_deg)
                }),
            ],
        ));
    }
    over_frames(title, panels)
}

/// The figures of a replay: `image_trajectories`, `control_inputs`, `errors` and
/// `relative_rotation`; `who` names the footage in the titles.
pub fn replay_figures(result: &ReplayResult, who: &str) -> Result<Vec<Figure>, ReportError> {
    let image_title = format!("Tracked points ({who})");
    let control_title = format!("Control inputs the law would command ({who})");
    let error_title = format!("Task errors ({who})");
    let rotation_title = format!("Relative rotation cRd from the estimated tensor ({who})");
    let image = image_paths(result, image_title.clone());
    let controls = control_inputs(result, control_title.clone());
    let errors = errors(result, error_title.clone());
    let rotation = relative_rotation(result, rotation_title.clone());
    let ((a, b), (c, d)) = rayon::join(
        || {
            rayon::join(
                || Figure::render("image_trajectories", &image_title, &image),
                || Figure::render("control_inputs", &control_title, &controls),
            )
        },
        || {
            rayon::join(
                || Figure::render("errors", &error_title, &errors),
                || Figure::render("relative_rotation", &rotation_title, &rotation),
            )
        },
    );
    Ok(vec![a?, b?, c?, d?])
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
