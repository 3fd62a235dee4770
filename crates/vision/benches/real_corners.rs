//! The corner tracker's per-frame cost on ViSP's recorded footage (visp-images-data), decoding
//! excluded: the 50 corner seeds of mbt/cube (640×480, the fixture `mbt-cube.corner-seeds.txt`)
//! and the 5 dot centres of mire-2 (384×288), frames played forward and back so the tracker
//! runs as long as criterion wants. With `VISP_TRACK=path/to/visp_track` vpKltOpencv is run on
//! the same frames and seeds right after, and its own per-frame time printed beside.

#[path = "../tests/footage/mod.rs"]
mod footage;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector2;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;
use vision::{CornerParams, CornerTracker, GrayImage, ImageSequence};

/// The frames of `pattern` (under the package's data folder) from `first` to `last`.
fn frames(pattern: &str, first: u64, last: u64) -> Vec<GrayImage> {
    let path = footage::data_dir().join(pattern);
    let seq = ImageSequence::from_pattern(path.to_str().unwrap(), Some(first), Some(last))
        .unwrap_or_else(|e| panic!("{e}: {}", footage::missing_data(&footage::data_dir())));
    (0..seq.len()).map(|k| seq.read(k).unwrap()).collect()
}

fn bench_clip(c: &mut Criterion, name: &str, clip: (&str, u64, u64), seeds: &[Vector2<f64>]) {
    let (pattern, first, last) = clip;
    let frames = frames(pattern, first, last);
    let start = || CornerTracker::with_points(&frames[0], seeds, CornerParams::default());
    let mut tracker = start();
    let mut out = vec![None; seeds.len()];
    let n = frames.len();
    let mut k = 0usize;
    let label = format!("track {} corners {name} (per frame)", seeds.len());
    c.bench_function(&label, |b| {
        // a new start each lap, so that lost tracks do not make the later laps cheaper
        footage::play_frames(b, n, &mut k, |i, lap_start, total| {
            if lap_start {
                tracker = start();
            }
            let t = Instant::now();
            tracker.track(black_box(&frames[i]), &mut out);
            *total += t.elapsed();
            black_box(&out);
        })
    });
    footage::print_visp_time("vpKltOpencv", &["--tracker", "klt"], name, seeds, clip);
}

fn read_seeds(file: &str) -> Vec<Vector2<f64>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(file);
    std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .filter_map(|l| {
            let (u, v) = l.split_once(',')?;
            Some(Vector2::new(u.trim().parse().ok()?, v.trim().parse().ok()?))
        })
        .collect()
}

fn real_corners(c: &mut Criterion) {
    let cube = read_seeds("mbt-cube.corner-seeds.txt");
    bench_clip(c, "mbt-cube", ("mbt/cube/image%04d.pgm", 0, 217), &cube);
    let mire = footage::SEQUENCES
        .iter()
        .find(|s| s.name == "mire-2")
        .unwrap();
    let dots = footage::seeds(&mire.reference());
    bench_clip(c, "mire-2", ("mire-2/image.%04d.pgm", 1, 501), &dots);
}

criterion_group!(benches, real_corners);
criterion_main!(benches);
