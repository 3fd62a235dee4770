//! `simulate [--images blobs|corners|apriltag]`: one run (`sim::simulate`), with the loop closed through
//! rendered images and the blob or the corner tracker when asked, and `--save-frames K`: every K-th image raw (`frame_NNNNN.png`) and
//! annotated (`annotated_NNNNN.png`: tracked points, their desired positions) and an animated
//! GIF of the annotated frames (`run.gif`), in the output folder.

use crate::Failure;
use anyhow::{anyhow, Context};
use results::{RunResult, Summary};
use servo::Method;
use sim::{FrameView, Imaging, RunOptions, Scenario};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The trackers the loop can be closed through.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ImageTracker {
    /// Black dots and the blob tracker (§6.1).
    Blobs,
    /// Textured boxes and the corner tracker (§6.3; the scene's points are replaced by the
    /// corners found on the boxes).
    Corners,
    /// AprilTags (`[[render.tags]]`) and the AprilTag detector (the scene's points are replaced
    /// by the tags' corners).
    Apriltag,
}

/// The GIF shows at most this many frames (every K-th frame, thinned further if needed).
const MAX_GIF_FRAMES: usize = 150;

/// Runs `method` on `scenario`, through images when `tracker` is given; saves frames when
/// `save_every` is given. A corner run also returns its scenario (the scene's points replaced by
/// the corners' 3-D points).
pub fn run(
    scenario: &Scenario,
    opts: RunOptions,
    method: Method,
    tracker: Option<ImageTracker>,
    save_every: Option<usize>,
    out: Option<&Path>,
) -> Result<(RunResult, Option<Scenario>), Failure> {
    let frames_dir = match (save_every, out) {
        (Some(0), _) => return Err(Failure::Input(anyhow!("--save-frames: must be at least 1"))),
        (Some(_), None) => {
            return Err(Failure::Input(anyhow!(
                "--save-frames: needs --out DIR to write the frames into"
            )))
        }
        (Some(k), Some(dir)) => Some((k, dir.to_path_buf())),
        (None, _) => None,
    };
    let mut saver = match frames_dir {
        Some((every, dir)) => {
            std::fs::create_dir_all(&dir)
                .with_context(|| format!("cannot create {}", dir.display()))
                .map_err(Failure::Io)?;
            Some(FrameSaver {
                dir,
                every,
                gif_frames: Vec::new(),
                error: None,
            })
        }
        None => None,
    };
    let imaging = match tracker {
        None => Imaging::Projections,
        Some(ImageTracker::Blobs) => Imaging::Blobs,
        Some(ImageTracker::Corners) => Imaging::Corners,
        Some(ImageTracker::Apriltag) => Imaging::Apriltag,
    };
    let mut sink = |f: &FrameView| {
        if let Some(saver) = saver.as_mut() {
            saver.save(f)
        }
    };
    let run = sim::simulate(scenario, opts, method, imaging, &mut sink)
        .map_err(|e| Failure::Input(e.into()))?;
    if let Some(saver) = saver {
        if let Some(e) = saver.error {
            return Err(Failure::Io(e));
        }
        saver.write_gif().map_err(Failure::Io)?;
    }
    Ok((run.result, run.scenario))
}

/// Writes the frames as they come; keeps the annotated ones for the GIF.
struct FrameSaver {
    dir: PathBuf,
    every: usize,
    gif_frames: Vec<image::RgbImage>,
    /// The first write error (the run goes on; it is reported at the end).
    error: Option<anyhow::Error>,
}

impl FrameSaver {
    fn save(&mut self, f: &FrameView) {
        if self.error.is_some() || !f.frame.is_multiple_of(self.every) {
            return;
        }
        let raw = self.dir.join(format!("frame_{:05}.png", f.frame));
        let annotated_path = self.dir.join(format!("annotated_{:05}.png", f.frame));
        let annotated = vision::annotate(f.image, f.tracked, f.desired);
        let written = f
            .image
            .save(&raw)
            .with_context(|| format!("cannot write {}", raw.display()))
            .and_then(|()| {
                annotated
                    .save(&annotated_path)
                    .with_context(|| format!("cannot write {}", annotated_path.display()))
            });
        match written {
            Ok(()) => self.gif_frames.push(annotated),
            Err(e) => self.error = Some(e),
        }
    }

    fn write_gif(self) -> anyhow::Result<()> {
        let path = self.dir.join("run.gif");
        let stride = self.gif_frames.len().div_ceil(MAX_GIF_FRAMES).max(1);
        let delay_ms = (33 * self.every * stride).min(1000) as u32;
        let file = std::fs::File::create(&path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let frames = self.gif_frames.into_iter().step_by(stride);
        vision::write_gif(std::io::BufWriter::new(file), frames, delay_ms)
            .with_context(|| format!("cannot write {}", path.display()))
    }
}

/// The tracker's line of the human summary.
pub fn print_tracker(w: &mut impl Write, s: &Summary) -> std::io::Result<()> {
    let Some(t) = &s.tracker else { return Ok(()) };
    let px = |x: Option<f64>| x.map_or_else(|| "-".to_string(), |x| format!("{x:.4}"));
    writeln!(
        w,
        "tracker:     {} over {} images: {} points lost at times ({} measurements missing, {} inside the image), {} identity swaps, error vs true projections mean {} max {} px",
        t.tracker,
        t.frames,
        t.lost_points,
        t.missing_measurements,
        t.missing_inside,
        t.identity_swaps,
        px(t.mean_error_px),
        px(t.max_error_px)
    )
}
