//! `simulate --images blobs --save-frames K` and `track`: the loop closed through images, the
//! frames written, and the tracker run on those frames recovering the same points.

mod common;
use common::*;

use std::path::{Path, PathBuf};

/// The numeric cells of a CSV (header dropped); empty cells are None.
fn csv(path: &Path) -> Vec<Vec<Option<f64>>> {
    std::fs::read_to_string(path)
        .expect("read csv")
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().ok()).collect())
        .collect()
}

/// `trifocal-servo track FRAMES… EXTRA…`.
fn run_track(frames: &[PathBuf], extra: &[&str]) -> std::process::Output {
    let mut args = vec!["track".to_string()];
    args.extend(frames.iter().map(|p| p.display().to_string()));
    args.extend(extra.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    run(&args)
}

#[test]
fn simulate_through_images_saves_frames_that_track_recovers() {
    let dir = temp_dir("roundtrip");
    let out = dir.join("run");
    let every = 5;
    let r = run(&[
        "simulate",
        "pure-translation",
        "--images",
        "blobs",
        "--save-frames",
        &every.to_string(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(stdout.contains("converged:   yes"), "{stdout}");
    assert!(stdout.contains("0 identity swaps"), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["tracker"]["identity_swaps"], 0);
    assert_eq!(summary["tracker"]["tracker"], "blobs");
    assert!(summary["tracker"]["max_error_px"].as_f64().unwrap() < 0.05);
    assert!(out.join("run.gif").metadata().unwrap().len() > 1000);

    let mut frames: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_str()
                .unwrap()
                .starts_with("frame_")
        })
        .collect();
    frames.sort();
    let iterations = summary["iterations"].as_u64().unwrap() as usize;
    assert_eq!(frames.len(), iterations / every + 1);
    assert!(out.join("annotated_00000.png").exists());

    // the true pixels of each iteration (trajectory.csv: u_i at column 16 + 2i)
    let trajectory = csv(&out.join("trajectory.csv"));
    let truth = |k: usize, id: usize| {
        let row = &trajectory[k];
        (row[16 + 2 * id].unwrap(), row[17 + 2 * id].unwrap())
    };
    let points = dir.join("points.csv");
    let seeds: String = (0..9)
        .map(|id| {
            let (u, v) = truth(0, id);
            format!("{:.0},{:.0}\n", u + 1.0, v - 1.0)
        })
        .collect();
    std::fs::write(&points, format!("u,v\n{seeds}")).unwrap();
    let tracked_csv = dir.join("tracked.csv");
    let track = |extra: &[&str]| run_track(&frames, extra);
    let r = track(&[
        "--points",
        points.to_str().unwrap(),
        "--out",
        tracked_csv.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let tracked = csv(&tracked_csv);
    assert_eq!(tracked.len(), frames.len());
    let mut worst: f64 = 0.0;
    for (f, row) in tracked.iter().enumerate() {
        for id in 0..9 {
            let (u, v) = truth(f * every, id);
            let (tu, tv) = (row[2 + 3 * id].unwrap(), row[3 + 3 * id].unwrap());
            worst = worst.max(((tu - u).powi(2) + (tv - v).powi(2)).sqrt());
        }
    }
    assert!(worst < 0.05, "worst distance to the true pixels {worst} px");

    // --detect-blobs finds the nine dots in every frame
    let r = track(&["--detect-blobs"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(text.starts_with("frame,file,u0,v0,status0"), "{text}");
    for line in text.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), 2 + 27, "{line}");
        assert!(cells.iter().all(|c| !c.is_empty()), "a lost point: {line}");
        assert!((0..9).all(|id| cells[4 + 3 * id] == "tracked"), "{line}");
    }
}

#[test]
fn bad_image_inputs_are_one_line_errors() {
    let dir = temp_dir("bad");
    let r = run(&["simulate", "--images", "blobs", "--save-frames", "10"]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    assert!(stderr(&r).contains("--save-frames") && stderr(&r).contains("--out"));
    let r = run(&["simulate", "--save-frames", "10"]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));

    let missing = dir.join("none.png");
    let r = run(&["track", missing.to_str().unwrap(), "--detect-blobs"]);
    assert_bad_input(&r, &["none.png", "no such image file"]);

    let not_image = dir.join("x.png");
    std::fs::write(&not_image, "hello").unwrap();
    let r = run(&["track", not_image.to_str().unwrap(), "--detect-blobs"]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    assert!(stderr(&r).contains("x.png"));

    let white = dir.join("white.png");
    image::GrayImage::from_pixel(64, 48, image::Luma([230]))
        .save(&white)
        .unwrap();
    let points = dir.join("p.csv");
    // `track` on the white image with the points `csv`: an input error saying `expected`.
    let track_points = |csv: &str, expected: &str| {
        std::fs::write(&points, csv).unwrap();
        let (white, points) = (white.to_str().unwrap(), points.to_str().unwrap());
        let r = run(&["track", white, "--points", points]);
        assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
        assert!(stderr(&r).contains(expected), "{}", stderr(&r));
        r
    };
    track_points("10,10\n12 x\n", "p.csv: line 2");
    let r = track_points("10,10\n", "no bright or dark blob");
    assert!(
        stderr(&r).contains("seed 0 at pixel (10.0, 10.0)"),
        "{}",
        stderr(&r)
    );
    assert_eq!(stderr(&r).lines().count(), 1);
    assert!(!stderr(&r).contains("panicked"));
}

/// `track --tracker corners` on a rendered sequence of a textured wall under a known motion:
/// the given pixels and the detected corners are followed within a tenth of a pixel, and with
/// the desired image (`--goal-image`) the tracks end on the desired pixels.
#[test]
fn track_follows_corners_and_locks_onto_the_goal() {
    use geometry::{Camera, Pose, Vec3};
    use vision::{render_faces, GrayImage, Texture, TexturedFace};
    let dir = temp_dir("corners");
    let cam = Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480);
    let wall = TexturedFace {
        origin: Vec3::new(-0.8, -0.6, 1.0),
        edge_s: Vec3::new(1.6, 0.0, 0.0),
        edge_t: Vec3::new(0.0, 1.2, 0.0),
        texture: Texture::random(1200, 900, 2.0, 5),
        outward: None,
    };
    let faces = [wall];
    // from a start pose straight back to the desired pose (identity) in 40 frames
    let start = Pose::from_thetau(Vec3::new(0.05, -0.03, -0.04), Vec3::new(0.04, -0.06, 0.08));
    let frames = 40;
    let pose_at = |k: usize| {
        let a = 1.0 - k as f64 / frames as f64;
        Pose::from_thetau(start.translation * a, start.thetau() * a)
    };
    let mut image = GrayImage::new(cam.width, cam.height);
    let mut depth = Vec::new();
    let mut paths = Vec::new();
    for k in 0..=frames {
        render_faces(&cam, &pose_at(k), &faces, 128, &mut image, &mut depth);
        let p = dir.join(format!("f{k:03}.png"));
        image.save(&p).unwrap();
        paths.push(p);
    }
    let desired = paths.last().unwrap().clone();
    // ten points of the wall well inside every frame: their pixels in the first and last frame
    let wall_points: Vec<(f64, f64)> = (0..10)
        .map(|i| (0.4 + 0.02 * i as f64, 0.35 + 0.03 * (i % 5) as f64))
        .collect();
    let pixel = |k: usize, (s, t): (f64, f64)| faces[0].pixel_of(&cam, &pose_at(k), s, t).unwrap();
    let write_points = |name: &str, k: usize| {
        let path = dir.join(name);
        let text: String = wall_points
            .iter()
            .map(|w| {
                let p = pixel(k, *w);
                format!("{},{}\n", p.x, p.y)
            })
            .collect();
        std::fs::write(&path, text).unwrap();
        path
    };
    let first = write_points("first.csv", 0);
    let goal = write_points("goal.csv", frames);
    let track = |extra: &[&str]| run_track(&paths, extra);
    let errors = |r: &std::process::Output| -> Vec<Vec<f64>> {
        assert!(r.status.success(), "{}", stderr(r));
        String::from_utf8_lossy(&r.stdout)
            .lines()
            .skip(1)
            .enumerate()
            .map(|(k, line)| {
                let cells: Vec<&str> = line.split(',').skip(2).collect();
                let cell = |i: usize| -> f64 { cells[i].parse().unwrap() };
                wall_points
                    .iter()
                    .enumerate()
                    .map(|(id, w)| {
                        let p = pixel(k, *w);
                        // a corner track is `new` in the frame it starts in
                        let expected = if k == 0 { "new" } else { "tracked" };
                        assert_eq!(cells[3 * id + 2], expected, "{line}");
                        ((cell(3 * id) - p.x).powi(2) + (cell(3 * id + 1) - p.y).powi(2)).sqrt()
                    })
                    .collect()
            })
            .collect()
    };
    let free = errors(&track(&[
        "--tracker",
        "corners",
        "--points",
        first.to_str().unwrap(),
    ]));
    let mut all: Vec<f64> = free.iter().flatten().copied().collect();
    all.sort_by(f64::total_cmp);
    let median = all[all.len() / 2];
    assert!(median < 0.1, "median {median} px");
    let locked = errors(&track(&[
        "--tracker",
        "corners",
        "--points",
        first.to_str().unwrap(),
        "--goal-image",
        desired.to_str().unwrap(),
        "--goal-points",
        goal.to_str().unwrap(),
    ]));
    let last = locked.last().unwrap();
    assert!(last.iter().all(|e| *e < 1e-3), "at the goal: {last:?}");
    // detected corners: most tracks survive (a few start near the border and leave)
    let r = track(&["--detect-corners", "--max-corners", "20"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(text.starts_with("frame,file,u0,v0,status0"), "{text}");
    let last = text.lines().last().unwrap();
    let cells: Vec<&str> = last.split(',').skip(2).collect();
    // 20 corners, and a new one (a new id) in place of each lost one
    assert!(cells.len().is_multiple_of(3) && cells.len() >= 60, "{last}");
    let live = cells[..60].iter().filter(|c| **c == "tracked").count();
    assert!(
        live >= 15,
        "{live} of 20 corners tracked to the end: {last}"
    );
    let lost = cells[..60].iter().filter(|c| **c == "lost").count();
    assert!(
        lost == 0 || cells.len() > 60,
        "lost corners replaced: {last}"
    );
    // bad combinations are one-line errors
    assert_bad_input(
        &track(&["--tracker", "corners", "--detect-blobs"]),
        &["--detect-blobs"],
    );
    assert_bad_input(
        &track(&[
            "--detect-blobs",
            "--goal-image",
            desired.to_str().unwrap(),
            "--goal-points",
            goal.to_str().unwrap(),
        ]),
        &["--goal-image"],
    );
}

/// `--images corners --save-frames K` writes the raw and annotated frames and the GIF.
#[test]
fn corner_runs_save_frames_too() {
    let dir = temp_dir("corner-frames");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/general-motion.toml"),
    )
    .unwrap()
    .replace("max_iterations = 1500", "max_iterations = 20");
    let scenario = dir.join("short.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("run");
    let r = run(&[
        "simulate",
        path(&scenario),
        "--images",
        "corners",
        "--save-frames",
        "5",
        "--out",
        path(&out),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    for k in [0, 5, 10, 15, 20] {
        assert!(out.join(format!("frame_{k:05}.png")).exists(), "frame {k}");
        assert!(
            out.join(format!("annotated_{k:05}.png")).exists(),
            "annotated {k}"
        );
    }
    assert!(out.join("run.gif").metadata().unwrap().len() > 1000);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["tracker"]["tracker"], "corners");
    assert_eq!(summary["tracker"]["frames"], 21);
}
