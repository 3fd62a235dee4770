//! `trifocal-servo track IMAGES… (--points FILE | --detect-blobs | --detect-corners)
//! [--tracker blobs|corners]`: a tracker on a user's own image sequence (PNG or JPEG files, in
//! the order given), written as CSV: one row per image, `frame,file,u0,v0,u1,v1,…`, a cell left
//! empty while a point is lost.
//!
//! `--points FILE` gives the starting pixel of each point (one `u,v` or `u v` per line, `#`
//! comments). The blob tracker (the default) takes the dark blob nearest to each in the first
//! image; with `--detect-blobs` every dark blob of the first image is tracked, ids in raster
//! order. The corner tracker (`--tracker corners`: pyramidal Lucas–Kanade with forward–backward
//! check and affine refinement) follows the given pixels, or with `--detect-corners` the
//! Shi–Tomasi corners of the first image, strongest first; `--goal-image FILE --goal-points
//! FILE` give the desired image of a servo task and each point's pixel in it, against whose
//! windows the tracks are then measured (see `vision::CornerTracker::set_goal`).

use crate::Failure;
use anyhow::{anyhow, Context};
use clap::Args;
use nalgebra::Vector2;
use std::io::Write;
use std::path::{Path, PathBuf};
use vision::{
    detect_blobs, BlobTracker, BlobTrackerParams, CornerParams, CornerTracker, GrayImage,
};

/// The tracker `track` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TrackerKind {
    /// Dark blobs (vpDot2-like).
    Blobs,
    /// Corners (pyramidal Lucas–Kanade).
    Corners,
}

#[derive(Debug, Args)]
pub struct TrackArgs {
    /// The images, in order (PNG or JPEG).
    #[arg(required = true, value_name = "IMAGES")]
    images: Vec<PathBuf>,
    /// Starting pixels, one `u,v` per line.
    #[arg(
        long,
        value_name = "FILE",
        conflicts_with_all = ["detect_blobs", "detect_corners"],
        required_unless_present_any = ["detect_blobs", "detect_corners"]
    )]
    points: Option<PathBuf>,
    /// Track every dark blob of the first image (ids in raster order).
    #[arg(long, conflicts_with = "detect_corners")]
    detect_blobs: bool,
    /// Track the Shi–Tomasi corners of the first image (implies --tracker corners).
    #[arg(long)]
    detect_corners: bool,
    /// The tracker.
    #[arg(long, value_enum, default_value = "blobs")]
    tracker: TrackerKind,
    /// Most corners detected by --detect-corners.
    #[arg(long, value_name = "N", default_value_t = CornerParams::default().max_corners)]
    max_corners: usize,
    /// Corners: the desired image of the task (needs --goal-points).
    #[arg(long, value_name = "FILE", requires = "goal_points")]
    goal_image: Option<PathBuf>,
    /// Corners: each point's pixel in the desired image, one `u,v` per line, in id order.
    #[arg(long, value_name = "FILE", requires = "goal_image")]
    goal_points: Option<PathBuf>,
    /// Blobs: half size of the search window (pixels).
    #[arg(long, value_name = "PX", default_value_t = BlobTrackerParams::default().search_half_px)]
    search_half_px: u32,
    /// Write the CSV to FILE instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

/// A tracker of either kind, behind one interface.
enum Tracker {
    Blobs(BlobTracker),
    Corners(CornerTracker),
}

impl Tracker {
    fn len(&self) -> usize {
        match self {
            Tracker::Blobs(t) => t.len(),
            Tracker::Corners(t) => t.len(),
        }
    }

    fn positions(&self) -> Vec<Option<Vector2<f64>>> {
        match self {
            Tracker::Blobs(t) => t.positions().collect(),
            Tracker::Corners(t) => t.positions().to_vec(),
        }
    }

    fn track(&mut self, image: &GrayImage, out: &mut [Option<Vector2<f64>>]) {
        match self {
            Tracker::Blobs(t) => t.track(image, out),
            Tracker::Corners(t) => t.track(image, out),
        }
    }
}

pub fn track(args: &TrackArgs) -> Result<(), Failure> {
    let kind = if args.detect_corners {
        TrackerKind::Corners
    } else if args.detect_blobs {
        TrackerKind::Blobs
    } else {
        args.tracker
    };
    if kind != args.tracker && args.tracker == TrackerKind::Corners {
        return Err(Failure::Input(anyhow!(
            "--detect-blobs: the corner tracker detects corners (--detect-corners)"
        )));
    }
    if kind == TrackerKind::Blobs && args.goal_image.is_some() {
        return Err(Failure::Input(anyhow!(
            "--goal-image: only the corner tracker measures against a desired image"
        )));
    }
    let first = load(&args.images[0])?;
    let mut tracker = match kind {
        TrackerKind::Blobs => Tracker::Blobs(blob_tracker(args, &first)?),
        TrackerKind::Corners => Tracker::Corners(corner_tracker(args, &first)?),
    };
    let mut rows: Vec<Vec<Option<Vector2<f64>>>> = Vec::with_capacity(args.images.len());
    rows.push(tracker.positions());
    let mut current = vec![None; tracker.len()];
    for path in &args.images[1..] {
        let image = load(path)?;
        same_size(&image, &first, path)?;
        tracker.track(&image, &mut current);
        rows.push(current.clone());
    }
    let write = |w: &mut dyn Write| -> std::io::Result<()> {
        write!(w, "frame,file")?;
        for id in 0..tracker.len() {
            write!(w, ",u{id},v{id}")?;
        }
        writeln!(w)?;
        for (k, (row, path)) in rows.iter().zip(&args.images).enumerate() {
            write!(w, "{k},{}", csv_text(&path.display().to_string()))?;
            for p in row {
                match p {
                    Some(p) => write!(w, ",{},{}", p.x, p.y)?,
                    None => write!(w, ",,")?,
                }
            }
            writeln!(w)?;
        }
        w.flush()
    };
    match &args.out {
        Some(file) => {
            let f = std::fs::File::create(file)
                .with_context(|| format!("cannot create {}", file.display()))
                .map_err(Failure::Io)?;
            write(&mut std::io::BufWriter::new(f))
                .with_context(|| format!("cannot write {}", file.display()))
                .map_err(Failure::Io)
        }
        None => write(&mut std::io::stdout().lock())
            .context("cannot write to stdout")
            .map_err(Failure::Io),
    }
}

/// An image of the sequence must have the first image's size.
fn same_size(image: &GrayImage, first: &GrayImage, path: &Path) -> Result<(), Failure> {
    if image.dimensions() != first.dimensions() {
        return Err(Failure::Input(anyhow!(
            "{}: {}x{} pixels, the first image has {}x{}",
            path.display(),
            image.width(),
            image.height(),
            first.width(),
            first.height()
        )));
    }
    Ok(())
}

fn blob_tracker(args: &TrackArgs, first: &GrayImage) -> Result<BlobTracker, Failure> {
    let params = BlobTrackerParams {
        search_half_px: args.search_half_px,
        ..Default::default()
    };
    params.validate().map_err(|e| {
        let flag = e.field.replace('_', "-");
        Failure::Input(anyhow!("--{flag}: {}", e.reason))
    })?;
    match &args.points {
        Some(file) => {
            let seeds = read_points(file)?;
            BlobTracker::new(first, &seeds, params)
                .with_context(|| format!("{}", args.images[0].display()))
                .map_err(Failure::Input)
        }
        None => {
            let blobs = detect_blobs(first, &params);
            if blobs.is_empty() {
                return Err(Failure::Input(anyhow!(
                    "{}: no dark blob found",
                    args.images[0].display()
                )));
            }
            BlobTracker::from_blobs(&blobs, params).map_err(|e| Failure::Input(e.into()))
        }
    }
}

fn corner_tracker(args: &TrackArgs, first: &GrayImage) -> Result<CornerTracker, Failure> {
    if args.max_corners == 0 {
        return Err(Failure::Input(anyhow!("--max-corners: must be at least 1")));
    }
    let params = CornerParams {
        max_corners: args.max_corners,
        ..Default::default()
    };
    let mut tracker = match &args.points {
        Some(file) => CornerTracker::with_points(first, &read_points(file)?, params),
        None => {
            let tracker = CornerTracker::detect(first, params);
            if tracker.is_empty() {
                return Err(Failure::Input(anyhow!(
                    "{}: no corner found",
                    args.images[0].display()
                )));
            }
            tracker
        }
    };
    if let (Some(image), Some(points)) = (&args.goal_image, &args.goal_points) {
        let goal_image = load(image)?;
        same_size(&goal_image, first, image)?;
        let goal: Vec<_> = read_points(points)?.into_iter().map(Some).collect();
        tracker
            .set_goal(&goal_image, &goal)
            .map_err(|e| Failure::Input(anyhow!("{}: {e}", points.display())))?;
    }
    Ok(tracker)
}

/// A grey image; a missing or unreadable file is an I/O error, an undecodable one bad input.
fn load(path: &Path) -> Result<GrayImage, Failure> {
    let reader = image::ImageReader::open(path)
        .with_context(|| format!("cannot read {}", path.display()))
        .map_err(Failure::Io)?
        .with_guessed_format()
        .with_context(|| format!("cannot read {}", path.display()))
        .map_err(Failure::Io)?;
    reader
        .decode()
        .map(|im| im.into_luma8())
        .map_err(|e| Failure::Input(anyhow!("{}: not a PNG or JPEG image ({e})", path.display())))
}

/// `u,v` (or `u v`) per line; `#` starts a comment; a first line that is not numbers is a header.
fn read_points(file: &Path) -> Result<Vec<Vector2<f64>>, Failure> {
    let text = std::fs::read_to_string(file)
        .with_context(|| format!("cannot read {}", file.display()))
        .map_err(Failure::Io)?;
    let mut points = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .collect();
        let numbers: Option<Vec<f64>> = fields
            .iter()
            .map(|f| f.parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect();
        match numbers.as_deref() {
            Some([u, v]) => points.push(Vector2::new(*u, *v)),
            None if points.is_empty() && i == 0 => {} // a header
            _ => {
                return Err(Failure::Input(anyhow!(
                    "{}: line {}: expected two numbers `u,v` (got `{line}`)",
                    file.display(),
                    i + 1
                )))
            }
        }
    }
    if points.is_empty() {
        return Err(Failure::Input(anyhow!("{}: no points", file.display())));
    }
    Ok(points)
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
fn csv_text(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
