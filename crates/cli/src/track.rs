//! `trifocal-servo track IMAGES… (--points FILE | --detect-blobs)`: the blob tracker on a
//! user's own image sequence (PNG or JPEG files, in the order given), written as CSV: one row
//! per image, `frame,file,u0,v0,u1,v1,…`, a cell left empty while a point is lost.
//!
//! `--points FILE` gives the starting pixel of each point (one `u,v` or `u v` per line, `#`
//! comments); the tracker takes the dark blob nearest to each in the first image. With
//! `--detect-blobs` every dark blob of the first image is tracked, ids in raster order.

use crate::Failure;
use anyhow::{anyhow, Context};
use clap::Args;
use nalgebra::Vector2;
use std::io::Write;
use std::path::{Path, PathBuf};
use vision::{detect_blobs, BlobTracker, BlobTrackerParams, GrayImage};

#[derive(Debug, Args)]
pub struct TrackArgs {
    /// The images, in order (PNG or JPEG).
    #[arg(required = true, value_name = "IMAGES")]
    images: Vec<PathBuf>,
    /// Starting pixels, one `u,v` per line.
    #[arg(
        long,
        value_name = "FILE",
        conflicts_with = "detect_blobs",
        required_unless_present = "detect_blobs"
    )]
    points: Option<PathBuf>,
    /// Track every dark blob of the first image (ids in raster order).
    #[arg(long)]
    detect_blobs: bool,
    /// Half size of the search window (pixels).
    #[arg(long, value_name = "PX", default_value_t = BlobTrackerParams::default().search_half_px)]
    search_half_px: u32,
    /// Write the CSV to FILE instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

pub fn track(args: &TrackArgs) -> Result<(), Failure> {
    let params = BlobTrackerParams {
        search_half_px: args.search_half_px,
        ..Default::default()
    };
    params
        .validate()
        .map_err(|(f, r)| Failure::Input(anyhow!("--{}: {r}", f.replace('_', "-"))))?;
    let first = load(&args.images[0])?;
    let mut tracker = match &args.points {
        Some(file) => {
            let seeds = read_points(file)?;
            BlobTracker::new(&first, &seeds, params)
                .with_context(|| format!("{}", args.images[0].display()))
                .map_err(Failure::Input)?
        }
        None => {
            let blobs = detect_blobs(&first, &params);
            if blobs.is_empty() {
                return Err(Failure::Input(anyhow!(
                    "{}: no dark blob found",
                    args.images[0].display()
                )));
            }
            BlobTracker::from_blobs(&blobs, params).map_err(|e| Failure::Input(e.into()))?
        }
    };
    let mut rows: Vec<Vec<Option<Vector2<f64>>>> = Vec::with_capacity(args.images.len());
    rows.push(tracker.positions().collect());
    let mut current = vec![None; tracker.len()];
    for path in &args.images[1..] {
        let image = load(path)?;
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
