//! Issue 16's table, row by row: inputs that once gave NaN, a hang, a panic or a false
//! "converged" now give a clear one-line error (exit code 2), a real convergence, or a run
//! stopped as diverged; and no output file holds NaN or infinity.

mod common;

use common::{assert_bad_input, bin, path, run, stderr, temp_dir};
use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Stdio;

const GENERAL_MOTION: &str = include_str!("../../../scenarios/general-motion.toml");

/// general-motion with `edit` applied, written to `dir/name`.
fn scenario(dir: &Path, name: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let file = dir.join(name);
    std::fs::write(&file, edit(GENERAL_MOTION)).unwrap();
    file
}

/// general-motion with its `[initial]` replaced.
fn start(dir: &Path, name: &str, t: &str, thetau_deg: &str) -> PathBuf {
    scenario(dir, name, |s| {
        let i = s.find("[initial]").unwrap();
        let j = s[i..].find("[scene]").unwrap() + i;
        format!(
            "{}[initial]\nt = {t}\nthetau_deg = {thetau_deg}\n\n{}",
            &s[..i],
            &s[j..]
        )
    })
}

/// general-motion with `lines` appended to its `[trifocal]` table (added at the end).
fn with_trifocal(dir: &Path, name: &str, lines: &str) -> PathBuf {
    scenario(dir, name, |s| format!("{s}\n[trifocal]\n{lines}\n"))
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Every number of every output file is finite: no NaN, inf or null in a number's place.
fn assert_outputs_finite(dir: &Path) {
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    for (k, line) in csv.lines().enumerate().skip(1) {
        for cell in line.split(',').filter(|c| !c.is_empty()) {
            let x: f64 = cell.parse().unwrap_or_else(|_| panic!("row {k}: {cell:?}"));
            assert!(x.is_finite(), "trajectory.csv row {k}: {cell}");
        }
    }
    let json = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(
        !json.contains("NaN") && !json.contains("inf"),
        "summary.json: {json}"
    );
}

fn stdout(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Rows 1–3: exactly 180°, 179.9999999° about z, and a start at the goal all converge; none is
/// a false success at iteration 0 with the rotation left, none gives NaN.
#[test]
fn rows_1_to_3_starts_at_and_near_pi_and_at_the_goal_converge() {
    let dir = temp_dir("pi");
    for (name, thetau, converged_at_once) in [
        ("at-pi.toml", "[0.0, 0.0, 180.0]", false),
        ("near-pi.toml", "[0.0, 0.0, 179.9999999]", false),
        ("goal.toml", "[0.0, 0.0, 0.0]", true),
    ] {
        let file = start(&dir, name, "[0.0, 0.0, 0.0]", thetau);
        let out_dir = dir.join(name.replace(".toml", ""));
        let out = run(&["simulate", path(&file), "--out", path(&out_dir)]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        let text = stdout(&out);
        assert!(!text.contains("NaN"), "{name}: {text}");
        let s = summary(&out_dir);
        assert_eq!(s["converged"], true, "{name}: {s}");
        assert_eq!(s["failed_steps"], 0, "{name}: {s}");
        assert!(
            s["final_rotation_error_deg"].as_f64().unwrap() < 0.01,
            "{name}: {s}"
        );
        let iterations = s["iterations"].as_u64().unwrap();
        if converged_at_once {
            assert_eq!(iterations, 0, "{name}");
        } else {
            assert!(
                iterations > 100,
                "{name}: a 180° turn takes time: {iterations}"
            );
        }
        assert_outputs_finite(&out_dir);
    }
}

/// Row 3 in `serve`: initial == desired is converged at once, with a zero twist and no NaN in
/// the warnings.
#[test]
fn row_3_serve_at_the_goal_is_converged_at_once() {
    let d = "[[203.33,123.33],[320.0,140.0],[460.0,100.0],[220.0,240.0],[320.0,240.0],[436.67,240.0],[180.0,380.0],[320.0,356.67],[420.0,340.0]]";
    let camera = r#"{"fx":700,"fy":700,"cx":320,"cy":240,"width":640,"height":480}"#;
    let input = format!(
        "{{\"type\":\"init\",\"camera\":{camera},\"initial\":{d},\"desired\":{d}}}\n{{\"type\":\"frame\",\"points\":{d},\"dt\":0.04}}\n"
    );
    let replies = serve(&input);
    assert!(!replies.contains("NaN"), "{replies}");
    let lines: Vec<Value> = replies
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines[0]["type"], "ready", "{replies}");
    assert_eq!(lines[1]["status"], "converged", "{replies}");
    assert_eq!(lines[1]["v"], serde_json::json!([0.0, 0.0, 0.0]));
    assert_eq!(lines[1]["w"], serde_json::json!([0.0, 0.0, 0.0]));
}

fn serve(input: &str) -> String {
    let mut child = bin()
        .arg("serve")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    stdout(&out)
}

/// Row 4: huge periods, focal lengths and gains are field-named bound errors. Each case is
/// (a line of general-motion, its replacement; or a line for `[trifocal]`), and the message.
#[test]
fn row_4_huge_numbers_are_bound_errors() {
    let dir = temp_dir("huge");
    let replaced = [
        (
            "dt = 0.033",
            "dt = 1000.0",
            "[servo] dt: must be in (0, 10] (got 1000)",
        ),
        (
            "dt = 0.033",
            "dt = 1e308",
            "[servo] dt: must be in (0, 10] (got 1e308)",
        ),
        (
            "fx = 700.0",
            "fx = 1e308",
            "[camera] fx: must be in (0, 1000000] (got 1e308)",
        ),
    ];
    let trifocal = [
        (
            "k1 = 1e308",
            "[trifocal] k1: must be in (0, 1000000] (got 1e308)",
        ),
        (
            "k2 = 1e308",
            "[trifocal] k2: must be in (0, 1000000] (got 1e308)",
        ),
        (
            "k3 = -1e308",
            "[trifocal] k3: must be in [0, 1000000] (got -1e308)",
        ),
        (
            "d_hat0 = 1e308",
            "[trifocal] d_hat0: must be in [-10000, 10000] (got 1e308)",
        ),
        (
            "reference = { pure_rotation_depth = 1e308 }",
            "[trifocal] reference.pure_rotation_depth: must be in (0, 10000] (got 1e308)",
        ),
    ];
    let files = (replaced.iter().enumerate())
        .map(|(k, (from, to, message))| {
            let file = scenario(&dir, &format!("r{k}.toml"), |s| s.replace(from, to));
            (file, *message)
        })
        .chain(trifocal.iter().enumerate().map(|(k, (line, message))| {
            (with_trifocal(&dir, &format!("t{k}.toml"), line), *message)
        }));
    for (file, message) in files {
        let out = run(&["simulate", path(&file)]);
        assert_bad_input(&out, &[message]);
        assert!(!stderr(&out).contains("e307"), "{}", stderr(&out));
    }
}

/// Rows 4–5: the largest gains allowed make the run diverge; it is stopped with the reason,
/// every output stays finite, and the figures are drawn (no hang on huge axes).
#[test]
fn rows_4_and_5_a_run_that_blows_up_stops_with_finite_outputs() {
    let dir = temp_dir("blow-up");
    for (name, lines) in [
        ("k1.toml", "k1 = 1e6"),
        ("k3.toml", "k3 = 1e6\nd_hat0 = 1e4"),
        ("k2.toml", "k2 = 1e6"),
    ] {
        let file = with_trifocal(&dir, name, lines);
        let out_dir = dir.join(name.replace(".toml", ""));
        let out = run(&["simulate", path(&file), "--out", path(&out_dir)]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        let text = stdout(&out);
        assert!(
            !text.contains("NaN") && !text.contains("inf"),
            "{name}: {text}"
        );
        let s = summary(&out_dir);
        assert_eq!(s["converged"], false, "{name}: {s}");
        assert!(s["failure"].as_str().is_some(), "{name}: {s}");
        assert_outputs_finite(&out_dir);
        for figure in ["camera_path.svg", "control_inputs.svg", "errors.svg"] {
            assert!(out_dir.join(figure).is_file(), "{name}: {figure}");
        }
    }
}

/// Row 6: image sizes are bounded before anything is allocated.
#[test]
fn row_6_image_sizes_are_bounded() {
    let dir = temp_dir("size");
    for side in ["4294967295", "100000", "20000"] {
        let file = scenario(&dir, &format!("{side}.toml"), |s| {
            s.replace("width = 640", &format!("width = {side}"))
                .replace("height = 480", &format!("height = {side}"))
        });
        let out = run(&["simulate", path(&file), "--images", "blobs"]);
        assert_bad_input(
            &out,
            &[&format!(
                "[camera] width: must be in [1, 16384] (got {side})"
            )],
        );
    }
}

/// A `w` × `h` grey PNG.
fn png(file: &Path, w: u32, h: u32) {
    image::GrayImage::from_pixel(w, h, image::Luma([128]))
        .save(file)
        .unwrap();
}

/// A blank `width`×`height` PNG `name` and a points file `p.txt` holding `points` in `dir`.
fn image_and_points(
    dir: &std::path::Path,
    name: &str,
    (width, height): (u32, u32),
    points: &str,
) -> (std::path::PathBuf, std::path::PathBuf) {
    let image = dir.join(name);
    png(&image, width, height);
    let file = dir.join("p.txt");
    std::fs::write(&file, points).unwrap();
    (image, file)
}

/// Rows 7, 10 and 12: a 1×1 image, a points file that is not UTF-8, a truncated JPEG: one-line
/// errors with exit code 2.
#[test]
fn rows_7_10_12_bad_track_inputs_are_one_line_errors() {
    let dir = temp_dir("track");
    let (tiny, points) = image_and_points(&dir, "1x1.png", (1, 1), "0 0\n");
    let out = run(&[
        "track",
        path(&tiny),
        "--tracker",
        "corners",
        "--points",
        path(&points),
    ]);
    assert_bad_input(&out, &["p.txt", "1x1.png", "left the image"]);

    let latin1 = dir.join("latin1.txt");
    std::fs::write(&latin1, b"\xe9t\xe9 1 2\n").unwrap();
    let out = run(&["track", path(&tiny), "--points", path(&latin1)]);
    assert_bad_input(&out, &["latin1.txt: not UTF-8 text (line 1, byte 0)"]);

    let photo = dir.join("photo.jpg");
    image::GrayImage::from_fn(64, 48, |x, y| image::Luma([((x * 5 + y * 3) % 256) as u8]))
        .save(&photo)
        .unwrap();
    let bytes = std::fs::read(&photo).unwrap();
    let cut = dir.join("cut.jpg");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    std::fs::write(&points, "10 10\n").unwrap();
    let out = run(&["track", path(&cut), "--points", path(&points)]);
    assert_bad_input(&out, &["cut.jpg", "truncated JPEG"]);
}

/// Rows 8 and 9: a table given as an array, and ibvs in a live session, are refused.
#[test]
fn rows_8_9_tables_must_be_tables_and_serve_refuses_ibvs() {
    let dir = temp_dir("tables");
    let file = scenario(&dir, "array.toml", |s| {
        format!("trifocal = [1.0, 2.0]\n{s}")
    });
    let out = run(&["simulate", path(&file)]);
    assert_bad_input(
        &out,
        &["array.toml: [trifocal]: invalid type: sequence, expected a table of named fields"],
    );
    let d = "[[203.33,123.33],[320.0,140.0],[460.0,100.0],[220.0,240.0],[320.0,240.0],[436.67,240.0],[180.0,380.0],[320.0,356.67],[420.0,340.0]]";
    let i = "[[320.68,459.94],[478.42,473.11],[636.69,486.16],[311.71,310.08],[465.68,323.18],[620.12,336.28],[302.11,155.99],[451.07,168.34],[604.65,182.43]]";
    let camera = r#"{"fx":700,"fy":700,"cx":320,"cy":240,"width":640,"height":480}"#;
    let replies = serve(&format!(
        "{{\"type\":\"init\",\"camera\":{camera},\"initial\":{i},\"desired\":{d},\"params\":[1,2]}}\n\
         {{\"type\":\"init\",\"camera\":{camera},\"initial\":{i},\"desired\":{d},\"method\":\"ibvs\"}}\n"
    ));
    let lines: Vec<Value> = replies
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2, "{replies}");
    let expected = [
        "params: invalid type: sequence, expected a table of named fields",
        "ibvs needs the depths of the points",
    ];
    for (line, expected) in lines.iter().zip(expected) {
        assert_eq!(line["type"], "error");
        let message = line["message"].as_str().unwrap();
        assert!(message.contains(expected), "{replies}");
    }
}

/// Rows 11 and 13: a calibration file with a byte-order mark is read; an error names its field
/// once.
#[test]
fn rows_11_13_calibration_files_with_a_bom_and_errors_said_once() {
    let dir = temp_dir("calibration");
    let yaml = "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [700, 0, 320, 0, 700, 240, 0, 0, 1]\n";
    let camera_lines = |s: &str| {
        s.lines()
            .filter(|l| {
                !["fx", "fy", "cx", "cy", "width", "height"]
                    .iter()
                    .any(|k| l.starts_with(&format!("{k} =")))
            })
            .collect::<Vec<_>>()
            .join("\n")
            .replace("[camera]", "[camera]\nfile = \"cam.yaml\"")
    };
    std::fs::write(dir.join("cam.yaml"), format!("\u{feff}{yaml}")).unwrap();
    let file = scenario(&dir, "bom.toml", camera_lines);
    let out = run(&["simulate", path(&file)]);
    assert!(out.status.success(), "{}", stderr(&out));

    std::fs::write(dir.join("cam.yaml"), yaml.replace("640", "wide")).unwrap();
    let out = run(&["simulate", path(&file)]);
    assert_bad_input(
        &out,
        &[
            "bom.toml: [camera] file: ",
            "cam.yaml: image_width: invalid type",
        ],
    );
    assert_eq!(
        stderr(&out).matches("image_width").count(),
        1,
        "{}",
        stderr(&out)
    );

    // "is a directory" once, and a directory is bad input (exit code 2)
    let frame = dir.join("frame.png");
    png(&frame, 40, 30);
    let out = run(&["track", path(&frame), "--points", path(&dir)]);
    assert_bad_input(&out, &["is a directory"]);
    assert_eq!(
        stderr(&out)
            .to_lowercase()
            .matches("is a directory")
            .count(),
        1
    );
}

/// Row 13: an error that wraps another says each part once (the geometry error of too few
/// points is not repeated by the set-up error around it).
#[test]
fn row_13_wrapped_errors_say_each_part_once() {
    let dir = temp_dir("repeat");
    let (tiny, points) = image_and_points(&dir, "blank.png", (40, 30), "10 10\n");
    let out = run(&["track", path(&tiny), "--points", path(&points)]);
    assert_bad_input(&out, &["blank.png", "no bright or dark blob"]);
    assert_eq!(stderr(&out).matches("no bright or dark blob").count(), 1);
}

/// Row 14: what the README says a scene needs is what the code does: 7 points load and run
/// under a method that can use them, and `trifocal` refuses 7 points off a plane, saying why.
#[test]
fn row_14_seven_points_as_the_readme_says() {
    let dir = temp_dir("seven");
    let file = scenario(&dir, "seven.toml", |s| {
        let i = s.find("points = [").unwrap();
        let j = s[i..].find("\n]").unwrap() + i;
        let kept: Vec<&str> = s[i..j].lines().skip(1).take(7).collect();
        format!(
            "{}points = [\n{}\n]{}",
            &s[..i],
            kept.join("\n"),
            &s[j + 2..]
        )
    });
    let out = run(&["simulate", path(&file), "--method", "ibvs"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = run(&["simulate", path(&file)]);
    assert_bad_input(
        &out,
        &["7 points: the general route of Algorithm 1 (eq. 65) needs 8, and the planar one needs the points on one plane"],
    );
    let readme = include_str!("../../../README.md");
    assert!(readme
        .contains("`trifocal` and the tensor methods need 8 unless the points lie on one plane"));
}

/// Row 4 for the image settings: the renderer's numbers are bounded too.
#[test]
fn row_4_render_settings_are_bounded() {
    let dir = temp_dir("render");
    for (line, message) in [
        (
            "disk_radius_m = 1e308",
            "[render] disk_radius_m: must be in (0, 10] (got 1e308)",
        ),
        (
            "gain = 1e308",
            "[render] gain: must be in (0, 100] (got 1e308)",
        ),
        (
            "noise_sigma = 1e308",
            "[render] noise_sigma: must be in [0, 255] (got 1e308)",
        ),
    ] {
        let file = scenario(&dir, "render.toml", |s| format!("{s}\n[render]\n{line}\n"));
        let out = run(&["simulate", path(&file), "--images", "blobs"]);
        assert_bad_input(&out, &[message]);
    }
}

/// A 1 × 1 image given to the AprilTag detector (it crashed the C library with a segmentation
/// fault): no tag, a header-only CSV, exit code 0.
#[test]
fn a_tiny_image_has_no_tag_and_no_crash() {
    let dir = temp_dir("tiny-tag");
    let tiny = dir.join("1x1.png");
    png(&tiny, 1, 1);
    let out = run(&["track", path(&tiny), "--tracker", "apriltag"]);
    assert!(out.status.success(), "{:?} {}", out.status, stderr(&out));
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        "frame,file,id,u0,v0,u1,v1,u2,v2,u3,v3\n"
    );
}
