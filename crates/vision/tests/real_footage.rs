//! Our blob tracker on ViSP's recorded footage (Debian's `visp-images-data`: real camera,
//! real lighting, clutter, hand-held motion) against vpDot2 on the same frames from the same
//! seeds (vpDot2's first-frame centroids; its tracks are the fixtures `tests/fixtures/*.dot2.csv`,
//! made by `tests/fixtures/make.sh`). Default settings, PGM read directly. These tests FAIL when
//! the data is missing (`apt-get install -y visp-images-data`); they never skip.

mod footage;

use footage::{run_ours, seeds, SEQUENCES};
use vision::{
    compare_tracks, BlobTracker, BlobTrackerParams, GrayImage, Polarity, TrackComparison,
};

fn compare(name: &str, params: BlobTrackerParams) -> TrackComparison {
    let seq = SEQUENCES.iter().find(|s| s.name == name).unwrap();
    let frames = seq.load();
    let reference = seq.reference();
    assert_eq!(frames.len(), reference.len(), "{name}: fixture and frames");
    let (track, _) = run_ours(&frames, &seeds(&reference), params);
    let c = compare_tracks(&track, &reference, 5.0);
    println!("{name}: {c:?}");
    c
}

/// Every dot on target at the last frame, never on a wrong blob, never lost where vpDot2
/// kept it, centres within `median` / `p95` px of vpDot2's.
fn assert_holds(c: &TrackComparison, median: f64, p95: f64) {
    assert_eq!(c.on_target_last, c.points, "{c:?}");
    assert_eq!(c.wrong_frames, 0, "{c:?}");
    assert_eq!(c.missed, 0, "{c:?}");
    assert!(c.median_px.unwrap() <= median, "{c:?}");
    assert!(c.p95_px.unwrap() <= p95, "{c:?}");
}

/// `sequence` with default settings: `(frames, points)` compared, and [`assert_holds`].
fn holds(sequence: &str, frames_points: (usize, usize), median: f64, p95: f64) {
    let c = compare(sequence, BlobTrackerParams::default());
    assert_eq!((c.frames, c.points), frames_points);
    assert_holds(&c, median, p95);
}

#[test]
fn mire2_five_white_dots_hold_where_vpdot2_holds() {
    // the bar: 5/5, no wrong blob, within 0.15 px (median) and 0.5 px (p95) of vpDot2
    holds("mire-2", (501, 5), 0.15, 0.5);
}

#[test]
fn cube_twelve_small_dots_hold_where_vpdot2_holds() {
    holds("cube", (80, 12), 0.15, 0.5);
}

#[test]
fn ellipse1_large_clipped_blob_holds_where_vpdot2_holds() {
    // one ellipse of ~52,000 pixels cut by the image border in every frame: followed as the
    // visible part (status clipped), as vpDot2 does
    holds("ellipse-1", (50, 1), 0.2, 0.5);
}

/// The inverted mire-2 frames (black dots on a white square): the same dots tracked with the
/// polarity taken from the seeds or forced dark, to a few hundredths of a pixel of the bright
/// run; forced bright, the seeds cannot start.
#[test]
fn polarity_is_taken_from_the_seed() {
    let seq = &SEQUENCES[0];
    let frames: Vec<GrayImage> = seq.load().into_iter().take(120).collect();
    let inverted: Vec<GrayImage> = frames
        .iter()
        .map(|f| {
            let mut g = f.clone();
            g.iter_mut().for_each(|v| *v = 255 - *v);
            g
        })
        .collect();
    let reference = seq.reference();
    let seeds = seeds(&reference);
    let (bright, _) = run_ours(&frames, &seeds, BlobTrackerParams::default());
    for polarity in [Polarity::Auto, Polarity::Dark] {
        let params = BlobTrackerParams {
            polarity,
            ..Default::default()
        };
        let (dark, _) = run_ours(&inverted, &seeds, params);
        let c = compare_tracks(&dark, &bright, 5.0);
        assert_eq!(c.wrong_frames, 0, "{polarity:?}: {c:?}");
        assert_eq!(c.missed, 0, "{polarity:?}: {c:?}");
        assert!(c.p95_px.unwrap() < 0.05, "{polarity:?}: {c:?}");
    }
    let bright_only = BlobTrackerParams {
        polarity: Polarity::Bright,
        ..Default::default()
    };
    let err = BlobTracker::new(&inverted[0], &seeds, bright_only).unwrap_err();
    assert!(err.to_string().contains("no bright blob"), "{err}");
}

/// A dot covered in mid-sequence (a patch of the surrounding black pasted over it for 15
/// frames) is reported lost, never moved onto another dot, and reacquired when it shows again.
#[test]
fn a_covered_dot_is_lost_then_reacquired_on_real_footage() {
    let seq = &SEQUENCES[0];
    let reference = seq.reference();
    let mut frames: Vec<GrayImage> = seq.load().into_iter().take(200).collect();
    let hidden = 60..75;
    for k in hidden.clone() {
        let c = reference[k][1].unwrap();
        let f = &mut frames[k];
        let fill = f.get_pixel((c.x + 14.0) as u32, c.y as u32).0[0];
        for y in (c.y - 9.0) as u32..=(c.y + 9.0) as u32 {
            for x in (c.x - 9.0) as u32..=(c.x + 9.0) as u32 {
                f.put_pixel(x, y, image::Luma([fill]));
            }
        }
    }
    let mut tracker =
        BlobTracker::new(&frames[0], &seeds(&reference), BlobTrackerParams::default()).unwrap();
    let mut out = vec![None; 5];
    let mut statuses = Vec::new();
    for (k, f) in frames.iter().enumerate().skip(1) {
        tracker.track(f, &mut out);
        let m: Vec<_> = tracker.measurements().collect();
        for (id, (_, p)) in m.iter().enumerate() {
            if let (Some(p), Some(r)) = (p, reference[k][id]) {
                assert!(
                    (p - r).norm() < 1.0,
                    "frame {k} dot {id}: {p} vs vpDot2 {r}"
                );
            }
        }
        statuses.push((k, m[1].0));
    }
    use vision::PointStatus::*;
    for (k, s) in statuses {
        let expect = match k {
            k if hidden.contains(&k) => Lost,
            k if k == hidden.end => Reacquired,
            _ => Tracked,
        };
        assert_eq!(s, expect, "frame {k}");
    }
}
