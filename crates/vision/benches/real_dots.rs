//! The blob tracker's per-frame cost on ViSP's recorded footage (visp-images-data), decoding
//! excluded: the 5 dots of mire-2 (384×288) and the 12 of cube, frames played forward and
//! back so the tracker runs as long as criterion wants. With `VISP_TRACK=path/to/visp_track`
//! vpDot2 is run on the same frames and seeds right after, and its own per-frame time printed
//! beside (`cargo run --example visp_compare` gives the whole side-by-side table).

#[path = "../tests/footage/mod.rs"]
mod footage;

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Instant;
use vision::{BlobTracker, BlobTrackerParams};

fn bench_sequence(c: &mut Criterion, name: &str) {
    let seq = footage::SEQUENCES.iter().find(|s| s.name == name).unwrap();
    let frames = seq.load();
    let seeds = footage::seeds(&seq.reference());
    let mut tracker = BlobTracker::new(&frames[0], &seeds, BlobTrackerParams::default()).unwrap();
    let mut out = vec![None; seeds.len()];
    let n = frames.len();
    let mut k = 0usize;
    let mut current = frames[0].clone();
    let label = format!("track {} dots {name} (per frame)", seeds.len());
    c.bench_function(&label, |b| {
        footage::play_frames(b, n, &mut k, |i, _, total| {
            // the frame as just delivered (untimed), as visp_track reads it before tracking
            current.copy_from_slice(&frames[i]);
            let t = Instant::now();
            tracker.track(black_box(&current), &mut out);
            *total += t.elapsed();
            black_box(&out);
        })
    });
    assert!(out.iter().all(Option::is_some), "{name}: a dot was lost");
    let clip = (seq.pattern, seq.first, seq.last);
    footage::print_visp_time("vpDot2", &[], name, &seeds, clip);
}

fn real_dots(c: &mut Criterion) {
    bench_sequence(c, "mire-2");
    bench_sequence(c, "cube");
}

criterion_group!(benches, real_dots);
criterion_main!(benches);
