//! `trifocal-servo replay IMAGES… --camera FILE --initial-frame I --desired-frame D --tracker
//! blobs|corners [--points FILE] --out DIR`: a dry run of the controller on recorded footage
//! ([`sim::replay`]). The tracker runs through the sequence from its first image (the seeds of
//! `--points`, or the blobs or corners it detects there); frames I and D (0-based positions in
//! the sequence) are the initial and desired images of Algorithm 1, and every frame is a
//! "current" image of one control step. Writes:
//!
//! - `DIR/replay.csv`, one row per frame: `frame,status,error_norm,d_hat,vx,vy,vz,wx,wy,wz,
//!   tux,tuy,tuz,dirx,diry,dirz` — the twist the law would command (current camera frame, m/s
//!   and rad/s, saturated as `serve` sends it), θu of the estimated cRd (degrees) and the unit
//!   direction of ctd; with `--reference-poses` then `ref_tux,ref_tuy,ref_tuz,rot_diff_deg,
//!   dir_diff_deg`; then `tracked,mismatched,reason` (points measured, points the robust
//!   estimate ignored, why a step failed). A failed frame has status `failed` and empty cells.
//! - `DIR/tracks.csv`: the tracker's output, as `track` writes it.
//! - `DIR/summary.json`, the figures (SVG, PNG) and `DIR/report.html`.
//!
//! `--reference-poses FILE`: one pose ᶜM_o per frame, CSV with a header naming at least
//! `frame,tx,ty,tz,tux,tuy,tuz` (metres, θu in radians, as ViSP's vpPoseVector; other columns
//! ignored; frames may be missing, except D; rows past the last frame, as in a file made for the
//! whole clip and a replay of its first part, are ignored and counted in the output).

use crate::track::{Start, TrackerKind};
use crate::Failure;
use anyhow::{anyhow, Context};
use clap::Args;
use geometry::{CalibratedCamera, Pose, Vec3};
use nalgebra::Vector2;
use results::{FrameStatus, ReplayResult};
use serde_json::json;
use std::fmt::Display;
use std::io::Write;
use std::path::{Path, PathBuf};
use vision::{ImageSequence, Polarity};

#[derive(Debug, Args)]
pub struct ReplayArgs {
    #[command(flatten)]
    sequence: crate::inputs::SequenceArgs,
    /// The camera: ROS camera_info YAML, ViSP XML camera file, or a ViSP tracker configuration
    /// (<conf><camera>, sized by the images).
    #[arg(long, value_name = "FILE")]
    camera: PathBuf,
    /// The initial image of Algorithm 1 (0-based position in the sequence).
    #[arg(long, value_name = "I")]
    initial_frame: usize,
    /// The desired image (0-based position in the sequence).
    #[arg(long, value_name = "D")]
    desired_frame: usize,
    /// The tracker.
    #[arg(long, value_enum)]
    tracker: TrackerKind,
    /// Starting pixels in the first image, one `u,v` per line (default: detect blobs or
    /// corners there).
    #[arg(long, value_name = "FILE")]
    points: Option<PathBuf>,
    /// Corners: most detected when there is no --points file.
    #[arg(long, value_name = "N", default_value_t = 100)]
    max_corners: usize,
    /// Corners: least distance between two detected corners (pixels).
    #[arg(long, value_name = "PX", default_value_t = vision::CornerParams::default().min_distance)]
    min_distance: f64,
    /// Corners: a detected corner's strength is at least this fraction of the strongest's.
    #[arg(long, value_name = "Q", default_value_t = vision::CornerParams::default().quality)]
    corner_quality: f64,
    /// A seed that cannot be started is a warning, not an error.
    #[arg(long)]
    keep_going: bool,
    /// The camera's pose ᶜM_o in each frame, CSV frame,tx,ty,tz,tux,tuy,tuz (m, rad).
    #[arg(long, value_name = "FILE")]
    reference_poses: Option<PathBuf>,
    /// Time between frames (s): the law's d̂* adapts over it.
    #[arg(long, value_name = "S", default_value_t = 1.0 / 30.0)]
    dt: f64,
    /// The trifocal law's parameters as JSON (the keys of a scenario's [trifocal] table, as
    /// serve's init), e.g. '{"k1":0.2,"robust":false}'; the robust estimate is on by default.
    #[arg(long, value_name = "JSON")]
    params: Option<String>,
    /// How Algorithm 1 gets dRi and dti from frames I and D: `linear`, the paper's essential
    /// matrix (eq. 65), or `refined` by Levenberg–Marquardt on the Sampson distance (default:
    /// --params' reference.two_view, else linear). Recorded in summary.json.
    #[arg(long, value_enum, value_name = "ESTIMATOR")]
    two_view: Option<TwoView>,
    /// Write replay.csv, tracks.csv, summary.json, the figures and report.html here.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// `--two-view`: [`servo::TwoViewEstimator`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum TwoView {
    /// The paper's linear essential matrix (eq. 65) and its decomposition.
    Linear,
    /// That decomposition refined on the Sampson distance.
    Refined,
}

/// The header of `replay.csv` (before the reference columns).
pub const CSV_HEADER: &str =
    "frame,status,error_norm,d_hat,vx,vy,vz,wx,wy,wz,tux,tuy,tuz,dirx,diry,dirz";

/// The columns added by `--reference-poses`.
pub const REFERENCE_COLUMNS: [&str; 5] = [
    "ref_tux",
    "ref_tuy",
    "ref_tuz",
    "rot_diff_deg",
    "dir_diff_deg",
];

pub fn replay(args: &ReplayArgs) -> Result<(), Failure> {
    if args.tracker == TrackerKind::Apriltag {
        return Err(Failure::Input(anyhow!(
            "--tracker apriltag: replay follows points from seeds (blobs or corners); detect the tags with `track --tracker apriltag`"
        )));
    }
    let mut params = servo::live_params(
        servo::Method::Trifocal,
        args.params
            .as_deref()
            .map(|p| serde_json::from_str(p).map_err(|e| Failure::Input(anyhow!("--params: {e}"))))
            .transpose()?,
    )
    .map_err(|e| Failure::Input(anyhow!("--{e}")))?;
    if let Some(choice) = args.two_view {
        params.trifocal.reference.two_view = match choice {
            TwoView::Linear => servo::TwoViewEstimator::Linear,
            TwoView::Refined => servo::TwoViewEstimator::Refined,
        };
    }
    let seq = args.sequence.open()?;
    for (flag, frame) in [
        ("--initial-frame", args.initial_frame),
        ("--desired-frame", args.desired_frame),
    ] {
        if frame >= seq.len() {
            return Err(Failure::Input(anyhow!(
                "{flag} {frame}: the sequence has {} images (frames 0 to {})",
                seq.len(),
                seq.len() - 1
            )));
        }
    }
    let first = crate::track::load(seq.path(0))?;
    let camera = CalibratedCamera::load_for_images(&args.camera, first.width(), first.height())
        .map_err(|e| Failure::Input(e.into()))?;
    // (the poses, the rows past the sequence's last frame: a file made for the whole clip)
    let (reference, past_the_end) = match &args.reference_poses {
        Some(file) => {
            let (poses, past) = read_reference_poses(file, seq.len())?;
            (Some(poses), past)
        }
        None => (None, 0),
    };

    // the tracker through the whole sequence
    let start = Start {
        kind: args.tracker,
        points: args.points.as_deref(),
        max_corners: args.max_corners,
        min_distance: args.min_distance,
        corner_quality: args.corner_quality,
        keep_going: args.keep_going,
        polarity: Polarity::Auto,
        search_half_px: vision::BlobTrackerParams::default().search_half_px,
        goal: None,
    };
    let mut tracker = start.tracker(&first, seq.path(0))?;
    let mut measured = vec![tracker.measurements()];
    let mut out = Vec::new();
    for k in 1..seq.len() {
        let image = crate::track::load(seq.path(k))?;
        if image.dimensions() != first.dimensions() {
            return Err(Failure::Input(anyhow!(
                "{}: {}x{} pixels, the first image has {}x{}",
                seq.path(k).display(),
                image.width(),
                image.height(),
                first.width(),
                first.height()
            )));
        }
        tracker.track(&image, &mut out);
        measured.push(tracker.measurements());
    }
    let tracks: Vec<Vec<Option<Vector2<f64>>>> = measured
        .iter()
        .map(|row| {
            row.iter()
                .map(|(s, p)| p.filter(|_| s.is_exact()))
                .collect()
        })
        .collect();

    let result = sim::replay(&sim::ReplayInput {
        camera: &camera,
        tracks: &tracks,
        initial_frame: args.initial_frame,
        desired_frame: args.desired_frame,
        dt: args.dt,
        params: &params,
        reference_poses: reference.as_deref(),
    })
    .map_err(|e| Failure::Input(e.into()))?;

    let dir = &args.out;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create {}", dir.display()))
        .map_err(Failure::Io)?;
    write_file(&dir.join("replay.csv"), |w| write_replay_csv(w, &result))?;
    write_file(&dir.join("tracks.csv"), |w| {
        crate::track::write_tracks_csv(w, &measured, tracker.len(), seq.paths())
    })?;
    let two_view = params.trifocal.reference.two_view;
    let summary = summary_json(args, &seq, &result, two_view);
    write_file(&dir.join("summary.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &summary)?;
        writeln!(w)
    })?;
    let who = args
        .sequence
        .images
        .first()
        .map(|i| {
            Path::new(i)
                .parent()
                .and_then(Path::file_name)
                .map_or_else(|| i.clone(), |n| n.to_string_lossy().into_owned())
        })
        .unwrap_or_default();
    // what the intro and stdout say of the reference rows past the end, if any
    let past = (past_the_end > 0)
        .then(|| format!("{past_the_end} rows past the sequence's last frame ignored"));
    let intro = vec![format!(
        "{} images, {} tracker, frames {} (initial) and {} (desired), dt = {} s{}",
        seq.len(),
        match args.tracker {
            TrackerKind::Blobs => "blob",
            TrackerKind::Corners | TrackerKind::Apriltag => "corner",
        },
        args.initial_frame,
        args.desired_frame,
        args.dt,
        args.reference_poses
            .as_ref()
            .map(|f| format!(
                ", reference poses {}{}",
                f.display(),
                past.as_deref()
                    .map(|p| format!(", {p}"))
                    .unwrap_or_default()
            ))
            .unwrap_or_default()
    )];
    report::write_replay_report(dir, &result, &who, &intro).map_err(|e| Failure::Io(e.into()))?;
    let mut stdout = std::io::stdout().lock();
    if let Some(p) = &past {
        writeln!(stdout, "reference:   {p}")
            .context("cannot write to stdout")
            .map_err(Failure::Io)?;
    }
    print_summary(&mut stdout, &result, dir)
        .context("cannot write to stdout")
        .map_err(Failure::Io)
}

fn write_file(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), Failure> {
    let file = std::fs::File::create(path)
        .with_context(|| format!("cannot create {}", path.display()))
        .map_err(Failure::Io)?;
    let mut w = std::io::BufWriter::new(file);
    write(&mut w)
        .and_then(|()| w.flush())
        .with_context(|| format!("cannot write {}", path.display()))
        .map_err(Failure::Io)
}

/// A CSV cell: the value, or empty.
fn cell<T: Display>(x: Option<T>) -> String {
    x.map_or_else(String::new, |x| x.to_string())
}

fn write_replay_csv(w: &mut impl Write, result: &ReplayResult) -> std::io::Result<()> {
    let reference = result.rows.iter().any(|r| r.reference.is_some());
    let mut header = CSV_HEADER.to_string();
    if reference {
        header.push(',');
        header.push_str(&REFERENCE_COLUMNS.join(","));
    }
    writeln!(w, "{header},tracked,mismatched,reason")?;
    let three = |v: Option<Vec3>| -> String {
        (0..3)
            .map(|k| cell(v.map(|v| v[k])))
            .collect::<Vec<_>>()
            .join(",")
    };
    for r in &result.rows {
        write!(
            w,
            "{},{},{},{}",
            r.frame,
            r.status.name(),
            cell(r.error_norm),
            cell(r.d_hat)
        )?;
        write!(
            w,
            ",{},{},{},{}",
            three(r.twist.map(|t| t.v)),
            three(r.twist.map(|t| t.w)),
            three(r.thetau_deg),
            three(r.direction)
        )?;
        if reference {
            let t = r.reference;
            write!(
                w,
                ",{},{},{}",
                three(t.map(|t| t.thetau_deg)),
                cell(t.and_then(|t| t.rot_diff_deg)),
                cell(t.and_then(|t| t.dir_diff_deg))
            )?;
        }
        let reason = match &r.status {
            FrameStatus::Failed(why) => crate::track::csv_text(why),
            _ => String::new(),
        };
        writeln!(w, ",{},{},{reason}", r.tracked, r.mismatched)?;
    }
    Ok(())
}

fn summary_json(
    args: &ReplayArgs,
    seq: &ImageSequence,
    result: &ReplayResult,
    two_view: servo::TwoViewEstimator,
) -> serde_json::Value {
    let s = &result.summary;
    json!({
        "images": seq.len(),
        "first_image": seq.path(0).display().to_string(),
        "camera": args.camera.display().to_string(),
        "tracker": match args.tracker { TrackerKind::Blobs => "blobs", TrackerKind::Corners | TrackerKind::Apriltag => "corners" },
        "initial_frame": s.initial_frame,
        "desired_frame": s.desired_frame,
        "dt": result.dt,
        "two_view": two_view.name(),
        "points": s.ids.len(),
        "ids": s.ids,
        "failed_frames": s.failed_frames,
        "converged_frames": s.converged_frames,
        "reference_poses": args.reference_poses.as_ref().map(|f| f.display().to_string()),
        "reference_rotation_deg": s.reference_rotation_deg,
        "median_rot_diff_deg": s.median_rot_diff_deg,
        "p95_rot_diff_deg": s.p95_rot_diff_deg,
        "median_dir_diff_deg": s.median_dir_diff_deg,
        "p95_dir_diff_deg": s.p95_dir_diff_deg,
        "min_translation_fraction": sim::MIN_TRANSLATION_FRACTION,
        "warnings": s.warnings,
        "notes": s.notes,
    })
}

fn print_summary(w: &mut impl Write, result: &ReplayResult, dir: &Path) -> std::io::Result<()> {
    let s = &result.summary;
    writeln!(
        w,
        "replay:      {} frames, initial frame {}, desired frame {}, {} points",
        s.frames,
        s.initial_frame,
        s.desired_frame,
        s.ids.len()
    )?;
    writeln!(
        w,
        "steps:       {} failed, {} converged",
        s.failed_frames, s.converged_frames
    )?;
    if let (Some(rot), Some(total)) = (s.median_rot_diff_deg, s.reference_rotation_deg) {
        writeln!(
            w,
            "vs reference: rotation off by {} deg (median; 95th percentile {}; I to D turns {} deg), direction of ctd off by {} deg (median)",
            report::significant(rot),
            cell(s.p95_rot_diff_deg.map(report::significant)),
            report::significant(total),
            cell(s.median_dir_diff_deg.map(report::significant)),
        )?;
    }
    for warning in &s.warnings {
        writeln!(w, "warning:     {warning}")?;
    }
    writeln!(
        w,
        "wrote:       {}, {}, {}, the figures and {}",
        dir.join("replay.csv").display(),
        dir.join("tracks.csv").display(),
        dir.join("summary.json").display(),
        dir.join(report::REPORT_FILE).display()
    )
}

/// The poses ᶜM_o by frame (see the module doc); frames without a row are None. Rows past the
/// last of the `frames` (a file made for the whole clip, replayed in part) are counted and left
/// out; a file with no row inside the sequence is an error.
fn read_reference_poses(file: &Path, frames: usize) -> Result<(Vec<Option<Pose>>, usize), Failure> {
    let text = crate::inputs::read_text(file)?;
    let bad = |line: usize, why: String| {
        Failure::Input(anyhow!("{}: line {line}: {why}", file.display()))
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| Failure::Input(anyhow!("{}: empty", file.display())))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let wanted = ["frame", "tx", "ty", "tz", "tux", "tuy", "tuz"];
    let columns: Vec<usize> = wanted
        .iter()
        .map(|w| {
            names.iter().position(|n| n == w).ok_or_else(|| {
                bad(
                    1,
                    format!("the header has no `{w}` column (need {})", wanted.join(",")),
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let mut poses = vec![None; frames];
    let mut past = 0;
    for (i, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let value = |c: usize| -> Result<f64, Failure> {
            let f = fields.get(columns[c]).copied().unwrap_or("");
            f.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(i + 1, format!("{}: not a finite number: {f:?}", wanted[c])))
        };
        let frame = value(0)?;
        if frame.fract() != 0.0 || frame < 0.0 {
            return Err(bad(i + 1, format!("frame: not a frame number: {frame}")));
        }
        let k = frame as usize;
        if k >= frames {
            past += 1;
            continue;
        }
        if poses[k].is_some() {
            return Err(bad(i + 1, format!("frame {k} given twice")));
        }
        let t = Vec3::new(value(1)?, value(2)?, value(3)?);
        let tu = Vec3::new(value(4)?, value(5)?, value(6)?);
        poses[k] = Some(Pose::from_thetau(t, tu));
    }
    if poses.iter().all(Option::is_none) {
        return Err(Failure::Input(anyhow!(
            "{}: no pose for any frame of the sequence (frames 0 to {})",
            file.display(),
            frames - 1
        )));
    }
    Ok((poses, past))
}
