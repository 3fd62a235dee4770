//! ViSP's recorded dot sequences (Debian's `visp-images-data`), shared by the real-footage
//! tests and the `visp_compare` example: where they are, loading them, running our blob
//! tracker on them from the reference's first-frame centroids.
#![allow(dead_code)]

use nalgebra::Vector2;
use std::path::{Path, PathBuf};
use std::time::Instant;
use vision::{BlobTracker, BlobTrackerParams, GrayImage, ImageSequence, PointTrack};

/// A dot sequence of the package and its reference track.
pub struct DotSequence {
    /// Short name (the fixture is `tests/fixtures/NAME.dot2.csv`).
    pub name: &'static str,
    /// printf pattern under the data folder.
    pub pattern: &'static str,
    pub first: u64,
    pub last: u64,
    /// What it shows.
    pub about: &'static str,
}

/// The dot sequences of visp-images-data: every one with dots to track.
pub const SEQUENCES: [DotSequence; 3] = [
    DotSequence {
        name: "mire-2",
        pattern: "mire-2/image.%04d.pgm",
        first: 1,
        last: 501,
        about: "5 white dots (one large) on a black square, hand-held, 384x288",
    },
    DotSequence {
        name: "cube",
        pattern: "cube/image.%04d.pgm",
        first: 0,
        last: 79,
        about: "12 small white dots on a black face of a turning cube, cluttered, 384x288",
    },
    DotSequence {
        name: "ellipse-1",
        pattern: "ellipse-1/image.%04d.pgm",
        first: 1,
        last: 50,
        about: "one large white ellipse cut by the image border, 365x256",
    },
];

/// The folder of visp-images-data's sequences: `$VISP_INPUT_IMAGE_PATH/ViSP-images` (ViSP's
/// own variable) or Debian's install path.
pub fn data_dir() -> PathBuf {
    match std::env::var_os("VISP_INPUT_IMAGE_PATH") {
        Some(p) => PathBuf::from(p).join("ViSP-images"),
        None => PathBuf::from("/usr/share/visp-images-data/ViSP-images"),
    }
}

/// The message when the data is missing (the tests fail with it, never skip).
pub fn missing_data(path: &Path) -> String {
    format!(
        "{}: ViSP's recorded footage is missing; install it with `apt-get install -y visp-images-data` \
         (or set VISP_INPUT_IMAGE_PATH to a folder holding ViSP-images/)",
        path.display()
    )
}

impl DotSequence {
    /// Every frame, decoded (panics with the install hint when the data is missing).
    pub fn load(&self) -> Vec<GrayImage> {
        let pattern = data_dir().join(self.pattern);
        let pattern = pattern.to_str().unwrap();
        let seq = ImageSequence::from_pattern(pattern, Some(self.first), Some(self.last))
            .unwrap_or_else(|e| panic!("{e}: {}", missing_data(&data_dir())));
        (0..seq.len())
            .map(|k| seq.read(k).unwrap_or_else(|e| panic!("{e}")))
            .collect()
    }

    /// The committed vpDot2 track (`tests/fixtures/NAME.dot2.csv`).
    pub fn fixture(&self) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures")
            .join(format!("{}.dot2.csv", self.name))
    }

    pub fn reference(&self) -> PointTrack {
        vision::read_point_track(&self.fixture()).unwrap()
    }
}

/// The first-frame centres of a reference track (the seeds).
pub fn seeds(reference: &PointTrack) -> Vec<Vector2<f64>> {
    reference[0]
        .iter()
        .map(|p| p.expect("every dot measured in frame 0"))
        .collect()
}

/// Our tracker on `frames` from `seeds` with `params`: its track (clipped blobs included, as
/// vpDot2 reports them) and the tracking time of each frame (the first one's includes the
/// initialisation; decoding excluded). Each frame is first copied into the working image,
/// untimed, as `visp_track` reads each frame into its image just before tracking it: both
/// trackers then see a frame that was just written (as a camera driver's or a decoder's), not
/// one cold in memory.
pub fn run_ours(
    frames: &[GrayImage],
    seeds: &[Vector2<f64>],
    params: BlobTrackerParams,
) -> (PointTrack, Vec<std::time::Duration>) {
    let t0 = Instant::now();
    let mut tracker = BlobTracker::new(&frames[0], seeds, params).expect("seeds start");
    let mut track = Vec::with_capacity(frames.len());
    track.push(tracker.measurements().map(|m| m.1).collect::<Vec<_>>());
    let mut out = vec![None; seeds.len()];
    let mut times = vec![t0.elapsed()];
    let mut current = frames[0].clone();
    for frame in &frames[1..] {
        current.copy_from_slice(frame);
        let t = Instant::now();
        tracker.track(&current, &mut out);
        times.push(t.elapsed());
        track.push(tracker.measurements().map(|m| m.1).collect());
    }
    (track, times)
}

/// The timed loop of the real-footage benches: frame `i` of `n` played forward and back
/// (0, 1, …, n−1, n−2, …, 1, 0, 1, …) as long as the timer wants, `step(i, lap_start)` timed on
/// each, `lap_start` true when the playback is back at frame 0 (a tracker may restart there).
pub fn play_frames(
    b: &mut criterion::Bencher<'_>,
    n: usize,
    k: &mut usize,
    mut step: impl FnMut(usize, bool, &mut std::time::Duration),
) {
    b.iter_custom(|iters| {
        let mut total = std::time::Duration::ZERO;
        for _ in 0..iters {
            *k += 1;
            let i = *k % (2 * n - 2);
            let lap_start = i == 0;
            let i = if i < n { i } else { 2 * n - 2 - i };
            step(i, lap_start, &mut total);
        }
        total
    })
}

/// With `VISP_TRACK=path/to/visp_track` set, runs ViSP's tracker (`flags`: none for vpDot2,
/// `--tracker klt` for vpKltOpencv) on the frames `first..=last` of `pattern` from `seeds`, and
/// prints its own per-frame time as `{what} on {name}, same frames and seeds: …`.
#[allow(dead_code)]
pub fn print_visp_time(
    what: &str,
    flags: &[&str],
    name: &str,
    seeds: &[Vector2<f64>],
    (pattern, first, last): (&str, u64, u64),
) {
    let Some(tool) = std::env::var_os("VISP_TRACK").map(PathBuf::from) else {
        return;
    };
    // benches run in the package's folder: a relative path is taken from the workspace's root
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let tool = if tool.is_relative() {
        root.join(tool)
    } else {
        tool
    };
    let seeds_file = std::env::temp_dir().join(format!("visp-{what}-{name}.txt"));
    let text: String = seeds.iter().map(|s| format!("{},{}\n", s.x, s.y)).collect();
    std::fs::write(&seeds_file, text).unwrap();
    let out = std::process::Command::new(tool)
        .args(flags)
        .arg(&seeds_file)
        .arg(data_dir().join(pattern))
        .arg(first.to_string())
        .arg(last.to_string())
        .output()
        .expect("run visp_track");
    let err = String::from_utf8_lossy(&out.stderr);
    println!(
        "{what} on {name}, same frames and seeds: {}",
        err.lines().last().unwrap_or("")
    );
}
