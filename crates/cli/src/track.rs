//! `trifocal-servo track IMAGES… (--points FILE | --detect-blobs | --detect-corners)
//! [--tracker blobs|corners]`: a tracker on a user's own image sequence, written as CSV: one row
//! per image, `frame,file,u0,v0,status0,u1,v1,status1,…`, u and v empty while a point is lost.
//!
//! IMAGES are files (PGM/PPM/PNM, PNG, JPEG; 8- or 16-bit, grey or colour), globs
//! (`'frames/*.png'`, natural order) or one printf pattern with a range
//! (`image.%04d.pgm --first 1 --last 501`); see [`vision::ImageSequence`].
//!
//! `--points FILE` gives the starting pixel of each point (one `u,v` or `u v` per line, `#`
//! comments). The blob tracker (the default; vpDot2-like, [`vision::BlobTracker`]) starts on the
//! blob at each (bright or dark: `--polarity`, from the seed by default); with
//! `--detect-blobs` every blob of the first image is tracked, ids in raster order. A seed that
//! cannot be started is an error naming it, its pixel and the window searched; with
//! `--keep-going` it is reported (a warning) and stays lost while the others run. The corner
//! tracker (`--tracker corners`: pyramidal Lucas–Kanade) follows the given pixels, or with
//! `--detect-corners` the Shi–Tomasi corners of the first image; `--goal-image FILE
//! --goal-points FILE` give the desired image of a servo task and each point's pixel in it
//! (see `vision::CornerTracker::set_goal`). With `--detect-corners` new corners replace lost
//! ones (new ids, new columns; their cells are empty before they start). Statuses: `tracked`,
//! `reacquired` (found again after being lost), `new` (a corner started in this frame),
//! `clipped` (a blob cut by the image border: the centre of its visible part), `lost`. `--save-frames K` writes every K-th frame annotated (PNG) and an animated
//! GIF.

use crate::inputs::read_points;
use crate::Failure;
use anyhow::{anyhow, Context};
use clap::Args;
use nalgebra::Vector2;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use vision::{
    detect_blobs, BlobTracker, BlobTrackerParams, CornerParams, CornerTracker, GrayImage,
    ImageReadError, PointStatus, Polarity,
};

/// The tracker `track` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TrackerKind {
    /// Bright or dark blobs (vpDot2-like).
    Blobs,
    /// Corners (pyramidal Lucas–Kanade).
    Corners,
    /// AprilTags: the four corners of every tag of each image (`--tag-family`), one row per
    /// image and tag.
    Apriltag,
}

/// `--polarity`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PolarityArg {
    /// From each seed (dark for --detect-blobs).
    Auto,
    /// Bright blobs on a darker background.
    Bright,
    /// Dark blobs on a brighter background.
    Dark,
}

#[derive(Debug, Args)]
pub struct TrackArgs {
    #[command(flatten)]
    pub(crate) sequence: crate::inputs::SequenceArgs,
    /// Starting pixels, one `u,v` per line.
    #[arg(
        long,
        value_name = "FILE",
        conflicts_with_all = ["detect_blobs", "detect_corners"]
    )]
    points: Option<PathBuf>,
    /// Track every blob of the first image (ids in raster order).
    #[arg(long, conflicts_with = "detect_corners")]
    detect_blobs: bool,
    /// Track the Shi–Tomasi corners of the first image (implies --tracker corners).
    #[arg(long)]
    detect_corners: bool,
    /// The tracker.
    #[arg(long, value_enum, default_value = "blobs")]
    pub(crate) tracker: TrackerKind,
    /// Blobs: bright or dark ones, or from each seed.
    #[arg(long, value_enum, default_value = "auto")]
    polarity: PolarityArg,
    /// A seed that cannot be started is a warning, not an error: the other points still run.
    #[arg(long)]
    keep_going: bool,
    /// Most corners detected by --detect-corners.
    #[arg(long, value_name = "N", default_value_t = CornerParams::default().max_corners)]
    max_corners: usize,
    /// Corners: least distance between two detected corners (pixels).
    #[arg(long, value_name = "PX", default_value_t = CornerParams::default().min_distance)]
    min_distance: f64,
    /// Corners: a detected corner's strength is at least this fraction of the strongest's.
    #[arg(long, value_name = "Q", default_value_t = CornerParams::default().quality)]
    corner_quality: f64,
    /// Corners: the desired image of the task (needs --goal-points).
    #[arg(long, value_name = "FILE", requires = "goal_points")]
    goal_image: Option<PathBuf>,
    /// Corners: each point's pixel in the desired image, one `u,v` per line, in id order.
    #[arg(long, value_name = "FILE", requires = "goal_image")]
    goal_points: Option<PathBuf>,
    /// Blobs: least half size of the search window (pixels; it grows with each blob).
    #[arg(long, value_name = "PX", default_value_t = BlobTrackerParams::default().search_half_px)]
    search_half_px: u32,
    /// Write every K-th frame annotated (annotated_NNNNN.png) and track.gif (needs
    /// --frames-dir, or --out: then into OUT's folder).
    #[arg(long, value_name = "K")]
    save_frames: Option<usize>,
    /// Folder for --save-frames.
    #[arg(long, value_name = "DIR", requires = "save_frames")]
    frames_dir: Option<PathBuf>,
    /// Write the CSV to FILE instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub(crate) out: Option<PathBuf>,
    /// AprilTags: the family (tag36h11, tag25h9, tag16h5, tagcircle21h7, tagcircle49h12,
    /// tagcustom48h12, tagstandard41h12, tagstandard52h13).
    #[arg(long, value_name = "NAME", default_value = "tag36h11")]
    pub(crate) tag_family: String,
    /// AprilTags: quads searched on the image decimated by this factor (1: full resolution,
    /// most accurate; 2: about twice as fast), corners refined at full resolution.
    #[arg(long, value_name = "F", default_value_t = 1.0)]
    pub(crate) tag_decimate: f64,
}

/// A tracker of either kind, behind one interface (`track` and `replay`).
pub(crate) enum Tracker {
    // boxed: one tracker per run, of very different sizes
    Blobs(Box<BlobTracker>),
    Corners(Box<CornerTracker>),
}

impl Tracker {
    /// The number of points (corners added by [`Tracker::replenish`] included).
    pub(crate) fn len(&self) -> usize {
        match self {
            Tracker::Blobs(t) => t.len(),
            Tracker::Corners(t) => t.len(),
        }
    }

    /// Each point's status and position in the latest frame.
    pub(crate) fn measurements(&self) -> Vec<(PointStatus, Option<Vector2<f64>>)> {
        match self {
            Tracker::Blobs(t) => t.measurements().collect(),
            Tracker::Corners(t) => t.statuses().zip(t.positions().iter().copied()).collect(),
        }
    }

    pub(crate) fn track(&mut self, image: &GrayImage, out: &mut Vec<Option<Vector2<f64>>>) {
        out.resize(self.len(), None);
        match self {
            Tracker::Blobs(t) => t.track(image, out),
            Tracker::Corners(t) => t.track(image, out),
        }
    }

    /// Corners: new ones in place of those lost, up to `max` live (see
    /// [`CornerTracker::replenish`]); blobs: nothing.
    pub(crate) fn replenish(&mut self, max: usize) {
        if let Tracker::Corners(t) = self {
            t.replenish(max);
        }
    }

    /// The size of each point drawn on annotated frames (pixels).
    fn radii(&self) -> Vec<f64> {
        match self {
            Tracker::Blobs(t) => t.radii().collect(),
            Tracker::Corners(t) => (0..t.len())
                .map(|id| t.info(id).window_half as f64)
                .collect(),
        }
    }
}

/// How a tracker starts on the first image.
pub(crate) struct Start<'a> {
    pub kind: TrackerKind,
    /// The seeds (None: detect blobs or corners in the first image).
    pub points: Option<&'a Path>,
    pub max_corners: usize,
    pub min_distance: f64,
    pub corner_quality: f64,
    pub keep_going: bool,
    pub polarity: Polarity,
    pub search_half_px: u32,
    /// Corners: the desired image and each point's pixel in it.
    pub goal: Option<(&'a Path, &'a Path)>,
}

impl Start<'_> {
    /// The tracker on `first` (the image at `path`); a seed that cannot be started is an
    /// error, or with `keep_going` a warning on stderr.
    pub(crate) fn tracker(&self, first: &GrayImage, path: &Path) -> Result<Tracker, Failure> {
        match self.kind {
            TrackerKind::Blobs => self
                .blob_tracker(first, path)
                .map(|t| Tracker::Blobs(Box::new(t))),
            TrackerKind::Corners => self
                .corner_tracker(first, path)
                .map(|t| Tracker::Corners(Box::new(t))),
            TrackerKind::Apriltag => Err(Failure::Input(anyhow!(
                "--tracker apriltag: tags are detected in every image, not tracked from seeds"
            ))),
        }
    }
}

pub fn track(args: &TrackArgs) -> Result<(), Failure> {
    if args.points.is_none() && !args.detect_blobs && !args.detect_corners {
        return Err(Failure::Input(anyhow!(
            "--points FILE, --detect-blobs or --detect-corners is needed (or --tracker apriltag)"
        )));
    }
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
    if kind == TrackerKind::Corners && args.polarity != PolarityArg::Auto {
        return Err(Failure::Input(anyhow!(
            "--polarity: only the blob tracker has a polarity"
        )));
    }
    let frames_dir = frames_dir(args)?;
    let seq = args.sequence.open()?;
    let first = load(seq.path(0))?;
    let start = Start {
        kind,
        points: args.points.as_deref(),
        max_corners: args.max_corners,
        min_distance: args.min_distance,
        corner_quality: args.corner_quality,
        keep_going: args.keep_going,
        polarity: match args.polarity {
            PolarityArg::Auto => Polarity::Auto,
            PolarityArg::Bright => Polarity::Bright,
            PolarityArg::Dark => Polarity::Dark,
        },
        search_half_px: args.search_half_px,
        goal: args.goal_image.as_deref().zip(args.goal_points.as_deref()),
    };
    let mut tracker = start.tracker(&first, seq.path(0))?;
    let mut saver = frames_dir.map(|(every, dir)| FrameSaver {
        dir,
        every,
        gif: Vec::new(),
    });
    let mut rows = Vec::with_capacity(seq.len());
    rows.push(tracker.measurements());
    if let Some(s) = saver.as_mut() {
        s.save(0, &first, &rows[0], &tracker.radii())?;
    }
    let bar = progress_bar(seq.len());
    let mut current = Vec::new();
    for k in 1..seq.len() {
        let path = seq.path(k);
        let image = load(path)?;
        same_size(&image, &first, path)?;
        tracker.track(&image, &mut current);
        if args.detect_corners {
            tracker.replenish(args.max_corners);
        }
        rows.push(tracker.measurements());
        if let Some(s) = saver.as_mut() {
            s.save(k, &image, &rows[k], &tracker.radii())?;
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if let Some(s) = saver {
        s.write_gif()?;
    }
    let n = tracker.len();
    write_output(args.out.as_deref(), |w| {
        write_tracks_csv(w, &rows, n, seq.paths())
    })
}

/// Writes the CSV to `out`, or to stdout.
pub(crate) fn write_output(
    out: Option<&Path>,
    write: impl Fn(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Failure> {
    match out {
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

/// A point's status in a frame, and its pixel when it was measured.
pub(crate) type Measured = (PointStatus, Option<Vector2<f64>>);

/// The tracks as CSV: `frame,file,u0,v0,status0,…` for `points` points (a row shorter than
/// that: points not started yet, empty cells).
pub(crate) fn write_tracks_csv<'p>(
    w: &mut dyn Write,
    rows: &[Vec<Measured>],
    points: usize,
    paths: impl Iterator<Item = &'p Path>,
) -> std::io::Result<()> {
    write!(w, "frame,file")?;
    for id in 0..points {
        write!(w, ",u{id},v{id},status{id}")?;
    }
    writeln!(w)?;
    for (k, (row, path)) in rows.iter().zip(paths).enumerate() {
        write!(w, "{k},{}", csv_text(&path.display().to_string()))?;
        for (status, p) in row {
            match p {
                Some(p) => write!(w, ",{},{},{status}", p.x, p.y)?,
                None => write!(w, ",,,{status}")?,
            }
        }
        // corners added later: not started yet
        for _ in row.len()..points {
            write!(w, ",,,")?;
        }
        writeln!(w)?;
    }
    w.flush()
}

/// Where `--save-frames` writes, and every how many frames.
fn frames_dir(args: &TrackArgs) -> Result<Option<(usize, PathBuf)>, Failure> {
    let Some(every) = args.save_frames else {
        return Ok(None);
    };
    if every == 0 {
        return Err(Failure::Input(anyhow!("--save-frames: must be at least 1")));
    }
    let dir = match (&args.frames_dir, &args.out) {
        (Some(dir), _) => dir.clone(),
        (None, Some(out)) => out
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
        (None, None) => {
            return Err(Failure::Input(anyhow!(
                "--save-frames: needs --frames-dir DIR or --out FILE to write the frames into"
            )))
        }
    };
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create {}", dir.display()))
        .map_err(Failure::Io)?;
    Ok(Some((every, dir)))
}

/// GIFs show at most this many frames (every K-th frame, thinned further if needed).
const MAX_GIF_FRAMES: usize = 150;

/// Writes annotated frames as they come; keeps them for the GIF.
struct FrameSaver {
    dir: PathBuf,
    every: usize,
    gif: Vec<image::RgbImage>,
}

impl FrameSaver {
    fn save(
        &mut self,
        k: usize,
        image: &GrayImage,
        points: &[(PointStatus, Option<Vector2<f64>>)],
        radii: &[f64],
    ) -> Result<(), Failure> {
        if !k.is_multiple_of(self.every) {
            return Ok(());
        }
        let annotated = vision::annotate_points(image, points, radii);
        let path = self.dir.join(format!("annotated_{k:05}.png"));
        annotated
            .save(&path)
            .with_context(|| format!("cannot write {}", path.display()))
            .map_err(Failure::Io)?;
        self.gif.push(annotated);
        Ok(())
    }

    fn write_gif(self) -> Result<(), Failure> {
        let path = self.dir.join("track.gif");
        let stride = self.gif.len().div_ceil(MAX_GIF_FRAMES).max(1);
        let delay_ms = (33 * self.every * stride).min(1000) as u32;
        let file = std::fs::File::create(&path)
            .with_context(|| format!("cannot create {}", path.display()))
            .map_err(Failure::Io)?;
        vision::write_gif(
            std::io::BufWriter::new(file),
            self.gif.into_iter().step_by(stride),
            delay_ms,
        )
        .with_context(|| format!("cannot write {}", path.display()))
        .map_err(Failure::Io)
    }
}

/// A bar on a terminal, nothing when stderr is piped.
pub(crate) fn progress_bar(frames: usize) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() || frames < 100 {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(frames as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} frames") {
        bar.set_style(style);
    }
    bar.inc(1);
    bar
}

/// An image of the sequence must have the first image's size.
pub(crate) fn same_size(image: &GrayImage, first: &GrayImage, path: &Path) -> Result<(), Failure> {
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

impl Start<'_> {
    fn blob_tracker(&self, first: &GrayImage, path: &Path) -> Result<BlobTracker, Failure> {
        let params = BlobTrackerParams {
            search_half_px: self.search_half_px,
            polarity: self.polarity,
            ..Default::default()
        };
        params.validate().map_err(|e| {
            Failure::Input(anyhow!("--{}: {}", e.field.replace('_', "-"), e.reason))
        })?;
        let in_first = |e: vision::TrackError| anyhow!("{}: {e}", path.display());
        match self.points {
            Some(file) => {
                let seeds = read_points(file)?;
                let (tracker, errors) = BlobTracker::new_keep_going(first, &seeds, params)
                    .map_err(|e| Failure::Input(in_first(e)))?;
                let errors: Vec<String> = errors
                    .into_iter()
                    .map(|e| in_first(e).to_string())
                    .collect();
                self.seed_errors(errors, seeds.len())?;
                Ok(tracker)
            }
            None => {
                let blobs = detect_blobs(first, &params);
                if blobs.is_empty() {
                    let what = if params.polarity == Polarity::Bright {
                        "bright"
                    } else {
                        "dark"
                    };
                    return Err(Failure::Input(anyhow!(
                        "{}: no {what} blob found",
                        path.display()
                    )));
                }
                BlobTracker::from_blobs(&blobs, params).map_err(|e| Failure::Input(e.into()))
            }
        }
    }

    /// Seeds that could not be started (`errors`, of `seeds`): the first is the error, unless
    /// `keep_going` and some seed started (then each is a warning and stays lost).
    fn seed_errors(&self, errors: Vec<String>, seeds: usize) -> Result<(), Failure> {
        if errors.len() == seeds || (!self.keep_going && !errors.is_empty()) {
            let e = errors.into_iter().next().expect("an error");
            return Err(Failure::Input(anyhow!(e)));
        }
        for e in errors {
            eprintln!("warning: {e} (it stays lost)");
        }
        Ok(())
    }

    fn corner_tracker(&self, first: &GrayImage, path: &Path) -> Result<CornerTracker, Failure> {
        if self.max_corners == 0 {
            return Err(Failure::Input(anyhow!("--max-corners: must be at least 1")));
        }
        let params = CornerParams {
            max_corners: self.max_corners,
            min_distance: self.min_distance,
            quality: self.corner_quality,
            ..Default::default()
        };
        params.validate().map_err(|e| {
            let flag = match e.field {
                "quality" => "corner-quality".to_string(),
                f => f.replace('_', "-"),
            };
            Failure::Input(anyhow!("--{flag}: {}", e.reason))
        })?;
        let mut tracker = match self.points {
            Some(file) => {
                let seeds = read_points(file)?;
                let tracker = CornerTracker::with_points(first, &seeds, params);
                let errors: Vec<String> = (0..tracker.len())
                    .filter_map(|id| {
                        let (_, reason) = tracker.info(id).lost?;
                        let half = tracker.info(id).window_half;
                        let (max, p) = (params.max_window_half, seeds[id]);
                        Some(format!(
                            "{}: seed {id} at ({}, {}) of {}: cannot start a corner track: {reason} (windows of half size {half} to {max} px)",
                            file.display(),
                            p.x,
                            p.y,
                            path.display()
                        ))
                    })
                    .collect();
                self.seed_errors(errors, seeds.len())?;
                tracker
            }
            None => {
                let tracker = CornerTracker::detect(first, params);
                if tracker.is_empty() {
                    return Err(Failure::Input(anyhow!(
                        "{}: no corner found",
                        path.display()
                    )));
                }
                tracker
            }
        };
        if let Some((image, points)) = self.goal {
            let goal_image = load(image)?;
            same_size(&goal_image, first, image)?;
            let goal: Vec<_> = read_points(points)?.into_iter().map(Some).collect();
            tracker
                .set_goal(&goal_image, &goal)
                .map_err(|e| Failure::Input(anyhow!("{}: {e}", points.display())))?;
        }
        Ok(tracker)
    }
}

/// A grey image; a file that cannot be read is an I/O error, a missing one, one of an
/// unsupported format or one that does not decode is bad input.
pub(crate) fn load(path: &Path) -> Result<GrayImage, Failure> {
    vision::read_gray(path).map_err(|e| match e {
        ImageReadError::Io { ref source, .. } if source.kind() != std::io::ErrorKind::NotFound => {
            Failure::Io(e.into())
        }
        e => Failure::Input(e.into()),
    })
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
pub(crate) fn csv_text(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
