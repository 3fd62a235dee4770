//! The AprilTag detector on ViSP's benchmark images (visp-images-data `AprilTag/benchmark/`,
//! 640×480, one image per family, five tags each) against the corners ViSP's own detector
//! (vpDetectorAprilTag) found on them, which ViSP's tests keep as `corners_<family>.txt`: every
//! tag found with its id and its corners in the same order; at full resolution (decimate 1) the
//! same corners to a thousandth of a pixel (ViSP runs the same AprilTag 3 library), at decimate 2
//! within a fraction of a pixel. Prints the corner differences and the time per frame
//! (`--nocapture`). ViSP keeps the library's pixel convention (a pixel's centre at half-integers),
//! ours puts it at whole numbers: ViSP's corners are ours plus (0.5, 0.5). Fails without the data (Debian's visp-images-data), as the other
//! real-footage tests do.

use std::path::{Path, PathBuf};
use std::time::Instant;
use vision::{read_gray, TagDetector, TagDetectorParams, TagFamily};

const BENCHMARK: &str = "/usr/share/visp-images-data/ViSP-images/AprilTag/benchmark/640x480";

/// The benchmark's file stem of each family, and the family.
const FILES: [(&str, TagFamily); 8] = [
    ("tag36_11", TagFamily::Tag36h11),
    ("tag25_09", TagFamily::Tag25h9),
    ("tag16_05", TagFamily::Tag16h5),
    ("tag21_07", TagFamily::TagCircle21h7),
    ("tag49_12", TagFamily::TagCircle49h12),
    ("tag48_12", TagFamily::TagCustom48h12),
    ("tag41_12", TagFamily::TagStandard41h12),
    ("tag52_13", TagFamily::TagStandard52h13),
];

/// The ground truth: (id, four corners) per tag, from ViSP's `corners_<family>.txt` (an id
/// line, then four `u v` lines).
fn ground_truth(file: &Path) -> Vec<(u32, [[f64; 2]; 4])> {
    let text = std::fs::read_to_string(file)
        .unwrap_or_else(|e| panic!("{}: {e} (apt-get install visp-images-data)", file.display()));
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    lines
        .chunks(5)
        .map(|c| {
            let id = c[0].trim().parse().unwrap();
            let corner = |l: &str| {
                let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
                [v[0], v[1]]
            };
            (id, [corner(c[1]), corner(c[2]), corner(c[3]), corner(c[4])])
        })
        .collect()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn every_benchmark_tag_is_found_within_a_fraction_of_a_pixel() {
    let dir = PathBuf::from(BENCHMARK);
    let mut all = Vec::new();
    for (stem, family) in FILES {
        let image = read_gray(&dir.join(format!("{stem}_640x480.png"))).unwrap();
        let truth = ground_truth(&dir.join(format!("corners_{stem}.txt")));
        // (decimate, refine): the library's corners, as ViSP reports them, at full and half
        // resolution; then this project's sub-pixel refinement, which moves them a little
        for (decimate, refine) in [(1.0, false), (2.0, false), (1.0, true)] {
            let mut detector = TagDetector::new(TagDetectorParams {
                family,
                decimate,
                refine_corners: refine,
                ..Default::default()
            })
            .unwrap();
            let found = detector.detect(&image);
            let reps = 20;
            let start = Instant::now();
            for _ in 0..reps {
                std::hint::black_box(detector.detect(&image));
            }
            let ms = start.elapsed().as_secs_f64() * 1e3 / f64::from(reps);
            let mut errors = Vec::new();
            for (id, corners) in &truth {
                let d = found
                    .iter()
                    .find(|d| d.id == *id)
                    .unwrap_or_else(|| panic!("{stem} (decimate {decimate}): tag {id} not found"));
                for (c, t) in d.corners.iter().zip(corners) {
                    // ViSP reports the library's coordinates: pixel centres at half-integers
                    errors.push((c.x + 0.5 - t[0]).hypot(c.y + 0.5 - t[1]));
                }
            }
            assert_eq!(found.len(), truth.len(), "{stem}: {found:?}");
            let max = errors.iter().cloned().fold(0.0, f64::max);
            let med = median(&mut errors.clone());
            eprintln!(
                "{stem} ({}), decimate {decimate}, refined {refine}: {} tags, from ViSP median {med:.3} px, max {max:.3} px, {ms:.2} ms per 640×480 frame",
                family.name(),
                found.len()
            );
            // the same corner order as ViSP's (a shifted order would be ~tag-size off)
            let (bound_median, bound_max) = match (decimate == 1.0, refine) {
                (true, false) => (0.01, 0.01),
                (false, false) => (0.1, 0.5),
                (_, true) => (0.15, 0.5),
            };
            assert!(
                med < bound_median && max < bound_max,
                "{stem} decimate {decimate} refined {refine}: median {med}, max {max}"
            );
            if decimate == 1.0 && !refine {
                all.extend(errors);
            }
        }
    }
    let max = all.iter().cloned().fold(0.0, f64::max);
    eprintln!(
        "all families, decimate 1: {} corners, median {:.3} px, max {max:.3} px",
        all.len(),
        median(&mut all)
    );
}

/// ViSP's `AprilTag.pgm` (a camera image of twelve tag36h11 tags) against the detections ViSP's
/// tests keep for it (`ground_truth_detection.txt`: `36h11_id:_N`, then four `i j` lines, row
/// first): the same twelve ids and corners (the library's, unrefined).
#[test]
fn visp_photograph_gives_visps_detections() {
    let dir = Path::new(BENCHMARK).parent().unwrap().parent().unwrap();
    let image = read_gray(&dir.join("AprilTag.pgm")).unwrap();
    let text = std::fs::read_to_string(dir.join("ground_truth_detection.txt")).unwrap();
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let mut detector = TagDetector::new(TagDetectorParams {
        refine_corners: false,
        ..Default::default()
    })
    .unwrap();
    let found = detector.detect(&image);
    let mut errors = Vec::new();
    for c in lines.chunks(5) {
        let id: u32 = c[0].rsplit('_').next().unwrap().parse().unwrap();
        let d = found
            .iter()
            .find(|d| d.id == id)
            .unwrap_or_else(|| panic!("tag {id} not found"));
        for (corner, line) in d.corners.iter().zip(&c[1..]) {
            let v: Vec<f64> = line
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            errors.push((corner.x + 0.5 - v[1]).hypot(corner.y + 0.5 - v[0]));
        }
    }
    assert_eq!(found.len(), lines.len() / 5);
    let max = errors.iter().cloned().fold(0.0, f64::max);
    eprintln!(
        "AprilTag.pgm: {} tags, corners from ViSP's median {:.4} px, max {max:.4} px",
        found.len(),
        median(&mut errors)
    );
    assert!(max < 0.1, "max {max}");
}
