//! Our corner tracker on ViSP's recorded footage (Debian's `visp-images-data`: real camera, real
//! lighting, clutter, hand-held motion) against vpKltOpencv on the same frames from the same
//! seeds (its tracks are the fixtures `tests/fixtures/*.klt.csv`, every 5th frame, made by
//! `tests/fixtures/make_klt.sh` with ViSP 3.5), and on mire-2 against vpDot2's centroids of the
//! same dots. Default settings, PGM read directly. These tests FAIL when the data is missing
//! (`apt-get install -y visp-images-data`); they never skip.

mod footage;

use footage::{data_dir, missing_data};
use nalgebra::Vector2;
use std::collections::HashMap;
use std::path::Path;
use vision::{CornerParams, CornerTracker, GrayImage, ImageSequence, PointStatus, PointTrack};

/// A sequence of the package.
struct Clip {
    name: &'static str,
    pattern: &'static str,
    first: u64,
    last: u64,
}

const MIRE2: Clip = Clip {
    name: "mire-2",
    pattern: "mire-2/image.%04d.pgm",
    first: 1,
    last: 501,
};
const MBT_CUBE: Clip = Clip {
    name: "mbt-cube",
    pattern: "mbt/cube/image%04d.pgm",
    first: 0,
    last: 217,
};
const CUBE: Clip = Clip {
    name: "cube",
    pattern: "cube/image.%04d.pgm",
    first: 0,
    last: 79,
};

fn fixture(file: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(file)
}

impl Clip {
    fn frames(&self) -> Vec<GrayImage> {
        let pattern = data_dir().join(self.pattern);
        let seq = ImageSequence::from_pattern(
            pattern.to_str().unwrap(),
            Some(self.first),
            Some(self.last),
        )
        .unwrap_or_else(|e| panic!("{e}: {}", missing_data(&data_dir())));
        (0..seq.len())
            .map(|k| seq.read(k).unwrap_or_else(|e| panic!("{e}")))
            .collect()
    }

    /// vpKltOpencv's track: (frame, id) → pixel, None where it had lost the point (the frames
    /// of the fixture only).
    fn klt(&self) -> HashMap<(usize, usize), Option<Vector2<f64>>> {
        let text = std::fs::read_to_string(fixture(&format!("{}.klt.csv", self.name))).unwrap();
        text.lines()
            .skip(1)
            .map(|line| {
                let f: Vec<&str> = line.split(',').collect();
                let p = (!f[2].is_empty())
                    .then(|| Vector2::new(f[2].parse().unwrap(), f[3].parse().unwrap()));
                ((f[0].parse().unwrap(), f[1].parse().unwrap()), p)
            })
            .collect()
    }
}

fn read_seeds(file: &str) -> Vec<Vector2<f64>> {
    std::fs::read_to_string(fixture(file))
        .unwrap()
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            Vector2::new(v[0], v[1])
        })
        .collect()
}

/// Our track of `frames` from `seeds`, and the tracker at the end.
fn run(frames: &[GrayImage], seeds: &[Vector2<f64>]) -> (PointTrack, CornerTracker) {
    let mut tracker = CornerTracker::with_points(&frames[0], seeds, CornerParams::default());
    let mut track = vec![tracker.positions().to_vec()];
    let mut out = vec![None; seeds.len()];
    for frame in &frames[1..] {
        tracker.track(frame, &mut out);
        track.push(out.clone());
    }
    (track, tracker)
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((q * v.len() as f64) as usize).min(v.len() - 1)]
}

/// Ours against vpKltOpencv: tracks each keeps to the last frame, and the distances where both
/// track (median, 95th percentile, max).
struct Versus {
    ours_kept: usize,
    klt_kept: usize,
    median: f64,
    p95: f64,
    max: f64,
}

fn versus_klt(clip: &Clip, track: &PointTrack) -> Versus {
    let klt = clip.klt();
    let last = track.len() - 1;
    let points = track[0].len();
    let klt_kept = (0..points)
        .filter(|&id| klt.get(&(last, id)).copied().flatten().is_some())
        .count();
    let ours_kept = track[last].iter().flatten().count();
    let mut d: Vec<f64> = klt
        .iter()
        .filter_map(|(&(k, id), p)| Some((track[k][id]? - (*p)?).norm()))
        .collect();
    let v = Versus {
        ours_kept,
        klt_kept,
        median: quantile(&mut d, 0.5),
        p95: quantile(&mut d, 0.95),
        max: quantile(&mut d, 1.0),
    };
    println!(
        "{}: {points} seeds, kept to the last frame: ours {}, vpKltOpencv {}; where both track (every 5th frame, {} measurements): median {:.3} px, p95 {:.3} px, max {:.1} px",
        clip.name, v.ours_kept, v.klt_kept, d.len(), v.median, v.p95, v.max
    );
    v
}

/// The five mire-2 dots seeded at vpDot2's first-frame centroids: vpKltOpencv keeps 3 of them
/// (it loses the large central dot at once, and drifts 78 px on another before dropping it); we
/// keep all five over the 501 frames, on the dots: 0.17 px from vpDot2's centroids (median),
/// 0.4 px (95th percentile), 1.0 px at worst (a tilted dot's centroid is not the image of its
/// centre, which the corner track follows).
#[test]
fn mire2_corner_tracks_hold_on_the_five_dots() {
    let frames = MIRE2.frames();
    let dots = vision::read_point_track(&fixture("mire-2.dot2.csv")).unwrap();
    let seeds: Vec<Vector2<f64>> = dots[0].iter().map(|p| p.unwrap()).collect();
    let (track, tracker) = run(&frames, &seeds);
    assert_eq!(track.len(), 501);
    let v = versus_klt(&MIRE2, &track);
    assert_eq!(v.klt_kept, 3, "the fixture");
    assert_eq!(v.ours_kept, 5);
    assert!(tracker.statuses().all(|s| s == PointStatus::Tracked));
    // the large dot got a window that holds it whole
    assert!(tracker.info(0).window_half >= 26, "{:?}", tracker.info(0));
    let mut d: Vec<f64> = track
        .iter()
        .zip(&dots)
        .flat_map(|(ours, dot2)| {
            ours.iter()
                .zip(dot2)
                .map(|(a, b)| (a.unwrap() - b.unwrap()).norm())
        })
        .collect();
    let (median, p95, max) = (
        quantile(&mut d, 0.5),
        quantile(&mut d, 0.95),
        quantile(&mut d, 1.0),
    );
    println!(
        "mire-2: from vpDot2's centroids: median {median:.3} px, p95 {p95:.3} px, max {max:.3} px"
    );
    assert!(
        median < 0.3 && p95 < 0.6 && max < 1.5,
        "{median} {p95} {max}"
    );
}

/// mbt/cube (640×480, a textured cube moved by hand, a hand coming in): 50 corners of the first
/// frame. vpKltOpencv keeps all 50 to the end, one of them after jumping 122 px onto something
/// else at frame 30 (the dark sleeve at the top left); ours reports that one lost there
/// (forward–backward check) and two more later, and agrees with vpKltOpencv to half a pixel where
/// both track.
#[test]
fn mbt_cube_corner_tracks_agree_with_vpkltopencv() {
    let frames = MBT_CUBE.frames();
    let seeds = read_seeds("mbt-cube.corner-seeds.txt");
    assert_eq!(seeds.len(), 50);
    let (track, tracker) = run(&frames, &seeds);
    let v = versus_klt(&MBT_CUBE, &track);
    assert_eq!(v.klt_kept, 50, "the fixture");
    assert!(v.ours_kept >= 45, "{} kept", v.ours_kept);
    assert!(v.median < 0.8 && v.p95 < 5.0, "{} {}", v.median, v.p95);
    // vpKltOpencv's jump: seed 30 is ours lost by frame 35, never tracked onto the sleeve
    let (frame, _) = tracker.info(30).lost.expect("seed 30 lost");
    assert!(frame <= 35, "{frame}");
    for id in 0..tracker.len() {
        let info = tracker.info(id);
        assert_eq!(info.status == PointStatus::Lost, info.lost.is_some());
    }
}

/// cube (384×288, the comic-strip box turning and leaving the image): most corners leave the
/// image; ours drops a corner when its window reaches the border (about 8 px from it), where
/// vpKltOpencv keeps following it to the edge, so it keeps one or two more.
#[test]
fn cube_corner_tracks_agree_with_vpkltopencv() {
    let frames = CUBE.frames();
    let seeds = read_seeds("cube.corner-seeds.txt");
    let (track, tracker) = run(&frames, &seeds);
    let v = versus_klt(&CUBE, &track);
    assert!(
        v.ours_kept + 2 >= v.klt_kept,
        "{} vs {}",
        v.ours_kept,
        v.klt_kept
    );
    assert!(v.median < 0.3 && v.p95 < 1.0, "{} {}", v.median, v.p95);
    let left = (0..tracker.len())
        .filter(|&id| {
            matches!(
                tracker.info(id).lost,
                Some((_, vision::LossReason::LeftImage))
            )
        })
        .count();
    assert!(left >= 10, "{left} corners left the image");
}
