//! Our blob tracker beside ViSP's vpDot2 on ViSP's recorded dot sequences (visp-images-data),
//! same frames, same seeds (vpDot2's first-frame centroids), default settings, PGM read
//! directly; prints one table row per sequence:
//!
//! ```text
//! cargo run --release -p trifocal-vision --example visp_compare -- [--visp-track PATH] [--runs N (7)] [SEQUENCE…]
//! ```
//!
//! With `--visp-track` (ViSP's `visp_track`, see /work/shared/tools/visp-reference) vpDot2 is
//! run on the same frames in the same process tree, interleaved with ours `--runs` times,
//! and its own per-frame tracking time is read from its stderr; its track is the reference.
//! Both read each frame into their image just before tracking it (ours: a copy of the decoded
//! frame, untimed).
//! Without it the reference is the committed fixture `tests/fixtures/NAME.dot2.csv` (made by
//! `tests/fixtures/make.sh`) and ViSP's time is not shown. Times are the best over the runs
//! (7) of the tracking time per frame (initialisation included, decoding excluded), and our
//! median frame's (a shared machine's preemptions, a few milliseconds each, weigh on the
//! totals of both; visp_track gives only its total).

#[path = "../tests/footage/mod.rs"]
mod footage;

use footage::{run_ours, seeds, SEQUENCES};
use std::path::PathBuf;
use std::process::Command;
use vision::{compare_tracks, parse_point_track, BlobTrackerParams};

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The fastest of the runs: on a shared machine the least disturbed one (taken the same way
/// for both trackers).
fn best(v: Vec<f64>) -> f64 {
    v.into_iter().fold(f64::INFINITY, f64::min)
}

fn main() {
    let mut visp: Option<PathBuf> = None;
    let mut runs = 7usize;
    let mut names = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--visp-track" => visp = args.next().map(PathBuf::from),
            "--runs" => runs = args.next().and_then(|s| s.parse().ok()).unwrap_or(7).max(1),
            _ => names.push(a),
        }
    }
    println!(
        "| sequence | frames | dots | on target, last frame | frames on a wrong blob (> 5 px from vpDot2) | centre − vpDot2 median / p95 (px) | lost (vpDot2 kept) | ours ms/frame | vpDot2 ms/frame | ours, median frame (ms) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for seq in SEQUENCES
        .iter()
        .filter(|s| names.is_empty() || names.iter().any(|n| n == s.name))
    {
        let frames = seq.load();
        let fixture = seq.reference();
        let seeds = seeds(&fixture);
        let mut ours_ms = Vec::new();
        let mut ours_median_ms = Vec::new();
        let mut visp_ms = Vec::new();
        let mut reference = fixture.clone();
        let mut track = Vec::new();
        for _ in 0..runs {
            let (t, times) = run_ours(&frames, &seeds, BlobTrackerParams::default());
            let total: f64 = times.iter().map(|d| d.as_secs_f64()).sum();
            ours_ms.push(total * 1e3 / frames.len() as f64);
            let mut per_frame: Vec<f64> = times.iter().map(|d| d.as_secs_f64() * 1e3).collect();
            ours_median_ms.push(median(&mut per_frame));
            track = t;
            if let Some(tool) = &visp {
                let (r, ms) = run_visp(tool, seq, &seeds);
                reference = r;
                visp_ms.push(ms);
            }
        }
        let c = compare_tracks(&track, &reference, 5.0);
        let px = |x: Option<f64>| x.map_or("-".into(), |x| format!("{x:.3}"));
        println!(
            "| {} | {} | {} | {}/{} | {} | {} / {} | {} | {:.4} | {} | {:.4} |",
            seq.name,
            c.frames,
            c.points,
            c.on_target_last,
            c.points,
            c.wrong_frames,
            px(c.median_px),
            px(c.p95_px),
            c.missed,
            best(ours_ms),
            if visp_ms.is_empty() {
                "-".to_string()
            } else {
                format!("{:.4}", best(visp_ms))
            },
            median(&mut ours_median_ms)
        );
    }
}

/// vpDot2 through `visp_track` on the sequence from `seeds`: its track and its ms per frame.
fn run_visp(
    tool: &PathBuf,
    seq: &footage::DotSequence,
    seeds: &[nalgebra::Vector2<f64>],
) -> (vision::PointTrack, f64) {
    let dir = std::env::temp_dir().join(format!("visp-compare-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let seeds_file = dir.join(format!("{}.seeds.txt", seq.name));
    let text: String = seeds.iter().map(|s| format!("{},{}\n", s.x, s.y)).collect();
    std::fs::write(&seeds_file, text).unwrap();
    let pattern = footage::data_dir().join(seq.pattern);
    let out = Command::new(tool)
        .arg(&seeds_file)
        .arg(&pattern)
        .arg(seq.first.to_string())
        .arg(seq.last.to_string())
        .output()
        .unwrap_or_else(|e| panic!("{}: cannot run ({e})", tool.display()));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let track = parse_point_track(&String::from_utf8_lossy(&out.stdout)).unwrap();
    // "frames N track_ms T (X ms/frame) read_ms …"
    let err = String::from_utf8_lossy(&out.stderr);
    let ms = err
        .split("track_ms")
        .nth(1)
        .and_then(|s| s.split('(').nth(1))
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or(f64::NAN);
    (track, ms)
}
