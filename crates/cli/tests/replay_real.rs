//! `replay` on ViSP's recorded mbt/cube sequence (Debian's visp-images-data), all 218 frames,
//! initial frame 0, desired frame 60, the corners on the cube's faces as seeds
//! (mbt-cube.face-seeds.txt, see make_face_seeds.py), against the poses of ViSP's model-based
//! tracker (tools/visp-mbt): the two-view estimators of Algorithm 1, the paper's linear
//! eq. (65) and its Sampson refinement (`--two-view`). FAILS when the data is missing (install
//! it with `apt-get install -y visp-images-data`); never skips.

mod common;
use common::*;

use std::path::{Path, PathBuf};

fn mbt() -> PathBuf {
    visp_images("mbt", "cube/image0000.pgm")
}

fn repo(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(file)
}

/// What one replay found: summary.json, the rotation difference at frame 0 (degrees) and
/// what it printed.
struct Outcome {
    summary: serde_json::Value,
    frame0_rot_diff_deg: f64,
    stdout: String,
}

fn replay(two_view: Option<&str>) -> Outcome {
    replay_to(two_view, "217")
}

/// `replay` of frames 0 to `last`, the reference file covering all 218.
fn replay_to(two_view: Option<&str>, last: &str) -> Outcome {
    let mbt = mbt();
    let out = temp_dir(&format!("{}-{last}", two_view.unwrap_or("default")));
    let (images, camera) = (mbt.join("cube/image%04d.pgm"), mbt.join("cube.xml"));
    let seeds = repo("crates/vision/tests/fixtures/mbt-cube.face-seeds.txt");
    let poses = repo("tools/visp-mbt/mbt-cube.poses.csv");
    let mut args = vec![
        "replay",
        path(&images),
        "--first",
        "0",
        "--last",
        last,
        "--camera",
        path(&camera),
        "--initial-frame",
        "0",
        "--desired-frame",
        "60",
        "--tracker",
        "corners",
        "--points",
        path(&seeds),
        "--reference-poses",
        path(&poses),
        "--out",
        path(&out),
    ];
    if let Some(t) = two_view {
        args.extend(["--two-view", t]);
    }
    let r = run(&args);
    assert!(r.status.success(), "{}", stderr(&r));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let csv = std::fs::read_to_string(out.join("replay.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|c| *c == "rot_diff_deg").unwrap();
    let row0: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(row0[0], "0");
    Outcome {
        summary,
        frame0_rot_diff_deg: row0[col].parse().unwrap(),
        stdout: String::from_utf8_lossy(&r.stdout).into_owned(),
    }
}

fn number(o: &Outcome, key: &str) -> f64 {
    o.summary[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} in {}", o.summary))
}

#[test]
fn the_refined_two_view_pose_is_nearer_the_model_based_tracker_than_the_linear_one() {
    let default = replay(None);
    let linear = replay(Some("linear"));
    let refined = replay(Some("refined"));
    assert_eq!(default.summary["two_view"], "linear");
    assert_eq!(linear.summary["two_view"], "linear");
    assert_eq!(refined.summary["two_view"], "refined");
    // The default is the paper's linear route, figure for figure.
    for key in [
        "median_rot_diff_deg",
        "median_dir_diff_deg",
        "p95_rot_diff_deg",
    ] {
        assert_eq!(default.summary[key], linear.summary[key], "{key}");
    }
    let notes = refined.summary["notes"].to_string();
    assert!(notes.contains("two_view = \\\"refined\\\""), "{notes}");
    assert!(!linear.summary["notes"].to_string().contains("two_view"));
    let (lin_rot, ref_rot) = (
        number(&linear, "median_rot_diff_deg"),
        number(&refined, "median_rot_diff_deg"),
    );
    let (lin_dir, ref_dir) = (
        number(&linear, "median_dir_diff_deg"),
        number(&refined, "median_dir_diff_deg"),
    );
    let figures = format!(
        "median rotation difference linear {lin_rot}°, refined {ref_rot}°; direction linear {lin_dir}°, refined {ref_dir}°; \
         frame 0: linear {}°, refined {}°",
        linear.frame0_rot_diff_deg, refined.frame0_rot_diff_deg
    );
    // Measured (release build): linear 10.44° median rotation difference, 30.33° direction,
    // 16.48° at frame 0; refined 0.82°, 2.27°, 2.70°. The bounds are those plus 1.5°.
    assert!(ref_rot <= 0.82 + 1.5, "{figures}");
    assert!(ref_dir <= 2.27 + 1.5, "{figures}");
    assert!(refined.frame0_rot_diff_deg <= 2.70 + 1.5, "{figures}");
    assert!(lin_rot <= 10.44 + 1.5, "{figures}");
    assert!(lin_dir <= 30.33 + 1.5, "{figures}");
    assert!(linear.frame0_rot_diff_deg <= 16.48 + 1.5, "{figures}");
    // Refined is not worse than linear.
    assert!(ref_rot <= lin_rot && ref_dir <= lin_dir, "{figures}");
    assert!(
        refined.frame0_rot_diff_deg <= linear.frame0_rot_diff_deg,
        "{figures}"
    );
}

/// A reference file made for the whole clip serves a replay of its first part: the rows past
/// the last frame are ignored and counted; the refined route stays within a few degrees.
#[test]
fn a_replay_of_the_first_part_uses_the_whole_clips_reference_file() {
    let part = replay_to(Some("refined"), "80");
    assert_eq!(part.summary["images"], 81);
    assert!(
        part.stdout
            .contains("137 rows past the sequence's last frame ignored"),
        "{}",
        part.stdout
    );
    // measured: 1.99° median over frames 0 to 80
    let rot = number(&part, "median_rot_diff_deg");
    assert!(rot <= 1.99 + 1.5, "{rot}");
}

/// A reference file with no row inside the sequence is a one-line error naming it.
#[test]
fn a_reference_file_past_the_whole_sequence_is_an_error() {
    let mbt = mbt();
    let dir = temp_dir("past");
    let poses = dir.join("late.csv");
    std::fs::write(&poses, "frame,tx,ty,tz,tux,tuy,tuz\n500,0,0,0.5,0,0,0\n").unwrap();
    let (images, camera) = (mbt.join("cube/image%04d.pgm"), mbt.join("cube.xml"));
    let words = format!(
        "replay {} --first 0 --last 20 --camera {} --initial-frame 0 --desired-frame 10 \
         --tracker corners --reference-poses {}",
        path(&images),
        path(&camera),
        path(&poses)
    );
    let out = run_out(&words, &dir.join("out"));
    assert_bad_input(&out, &["late.csv", "no pose for any frame of the sequence"]);
}
