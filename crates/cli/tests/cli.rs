//! End-to-end tests of the `trifocal-servo` binary: help, bad scenario files and flags (exit
//! code 2, one line on stderr naming the file and the field, never a panic), I/O errors (exit
//! code 1), and the structure of the files written by `simulate --out`.

mod common;
use common::*;

use std::path::Path;
use std::process::Output;

const BASE: &str = include_str!("../../../scenarios/general-motion.toml");

/// Writes `contents` as `dir/name` and runs `simulate` on it.
fn simulate_file(dir: &Path, name: &str, contents: &[u8]) -> Output {
    let path = dir.join(name);
    std::fs::write(&path, contents).expect("write scenario");
    run(&["simulate", path.to_str().expect("utf-8 path")])
}

/// `dir/summary.json`, parsed.
fn read_summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("read summary.json");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

fn edited(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "base scenario has no `{from}`");
    BASE.replacen(from, to, 1)
}

#[test]
fn help_lists_the_command_and_its_flags() {
    let out = run(&["--help"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("simulate"), "{text}");
    let out = run(&["simulate", "--help"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    for flag in ["--noise-px", "--seed", "--out", "--method", "SCENARIO"] {
        assert!(text.contains(flag), "simulate --help lacks {flag}: {text}");
    }
}

#[test]
fn bad_scenario_files_are_one_line_errors_naming_the_field() {
    let dir = temp_dir("bad-files");
    let points_start = BASE.find("[0.15, 0.0, 0.9],").expect("point 5");
    let points_end = BASE.find("]\n\n[servo]").expect("end of points");
    let five_points = format!("{}{}", &BASE[..points_start], &BASE[points_end..]);
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "missing-field.toml",
            edited("fx = 700.0\n", ""),
            "[camera] fx",
        ),
        (
            "missing-table.toml",
            BASE[..BASE.find("[servo]").expect("servo")].to_string(),
            "[servo]",
        ),
        (
            "typo.toml",
            edited("fy = 700.0", "fyy = 700.0"),
            "[camera] fyy",
        ),
        (
            "wrong-type.toml",
            edited("dt = 0.033", "dt = \"fast\""),
            "[servo] dt",
        ),
        ("inf.toml", edited("fx = 700.0", "fx = inf"), "[camera] fx"),
        (
            "nan.toml",
            edited("[0.0, 0.0, 0.75]", "[0.0, nan, 0.75]"),
            "[scene] points[4]",
        ),
        (
            "zero-focal.toml",
            edited("fx = 700.0", "fx = 0.0"),
            "[camera] fx",
        ),
        (
            "negative-focal.toml",
            edited("fy = 700.0", "fy = -1.0"),
            "[camera] fy",
        ),
        (
            "zero-width.toml",
            edited("width = 640", "width = 0"),
            "[camera] width",
        ),
        (
            "negative-height.toml",
            edited("height = 480", "height = -480"),
            "[camera] height",
        ),
        (
            "zero-dt.toml",
            edited("dt = 0.033", "dt = 0.0"),
            "[servo] dt",
        ),
        (
            "negative-dt.toml",
            edited("dt = 0.033", "dt = -0.033"),
            "[servo] dt",
        ),
        (
            "zero-iterations.toml",
            edited("max_iterations = 1500", "max_iterations = 0"),
            "[servo] max_iterations",
        ),
        ("few-points.toml", five_points, "[scene] points"),
        (
            "two-numbers.toml",
            edited("[0.0, 0.0, 0.75]", "[0.0, 0.75]"),
            "[scene] points[4]",
        ),
        (
            "coincident.toml",
            edited("[0.15, 0.0, 0.9]", "[0.0, 0.0, 0.75]"),
            "[scene] points[5]",
        ),
        (
            "behind.toml",
            edited("[0.0, 0.0, 0.75]", "[0.0, 0.0, -0.75]"),
            "[scene] points[4]",
        ),
        (
            "behind-initial.toml",
            edited("t = [0.259995, -0.75126, 0.252607]", "t = [0.0, 0.0, 2.0]"),
            "[initial]",
        ),
        (
            "syntax.toml",
            edited("fy = 700.0", "fy = = 700.0"),
            "line 8",
        ),
        (
            "trifocal-typo.toml",
            format!("{BASE}\n[trifocal]\nkk1 = 1.0\n"),
            "[trifocal] kk1",
        ),
        (
            "noise-negative.toml",
            format!("{BASE}\n[noise]\npixel_sigma = -2.0\n"),
            "[noise] pixel_sigma",
        ),
    ];
    for (name, text, field) in &cases {
        let out = simulate_file(&dir, name, text.as_bytes());
        assert_bad_input(&out, &[name, field]);
    }
}

#[test]
fn binary_garbage_is_a_one_line_error() {
    let dir = temp_dir("garbage");
    let garbage: Vec<u8> = (0..512u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    assert_bad_input(
        &simulate_file(&dir, "garbage.toml", &garbage),
        &["garbage.toml", "UTF-8"],
    );
    assert_bad_input(
        &simulate_file(&dir, "nul.toml", b"\0\0\0\x01\x02"),
        &["nul.toml", "syntax"],
    );
}

#[test]
fn missing_file_and_unknown_names() {
    let dir = temp_dir("missing");
    let missing = dir.join("missing.toml");
    assert_bad_input(
        &run(&["simulate", missing.to_str().expect("utf-8")]),
        &["missing.toml", "not found"],
    );
    assert_bad_input(
        &run(&["simulate", "no-such-case"]),
        &["no-such-case", "general-motion"],
    );
    assert_bad_input(
        &run(&["simulate", dir.to_str().expect("utf-8")]),
        &["directory"],
    );
}

#[test]
fn bad_flags_are_one_line_errors() {
    assert_bad_input(&run(&["simulate", "--noise-px", "-1"]), &["--noise-px"]);
    assert_bad_input(&run(&["simulate", "--noise-px", "nan"]), &["--noise-px"]);
    assert_bad_input(&run(&["simulate", "--noise-px", "lots"]), &["--noise-px"]);
    assert_bad_input(&run(&["simulate", "--seed", "-4"]), &["--seed"]);
    assert_bad_input(
        &run(&["simulate", "--method", "nope"]),
        &["--method", "trifocal"],
    );
    assert_bad_input(&run(&["simulate", "--frobnicate"]), &["--frobnicate"]);
    assert_bad_input(&run(&["launch"]), &["launch"]);
}

#[test]
fn unwritable_output_is_an_io_error() {
    assert_out_under_a_file_fails("simulate pure-translation", &temp_dir("unwritable"));
}

#[test]
fn bare_command_runs_the_default_case() {
    let out = run(&[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("general-motion") && text.contains("converged:"),
        "{text}"
    );
}

#[test]
fn simulate_writes_the_trajectory_and_the_summary() {
    let dir = temp_dir("outputs");
    let out_dir = dir.join("run");
    let out = run_out("simulate pure-translation --method trifocal", &out_dir);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    for line in [
        "scenario:",
        "converged:",
        "iterations:",
        "final error:",
        "path length:",
    ] {
        assert!(text.contains(line), "summary lacks {line}: {text}");
    }

    let summary = read_summary(&out_dir);
    assert_eq!(summary["scenario"], "pure-translation");
    assert_eq!(summary["method"], "trifocal");
    for key in ["converged", "left_image"] {
        assert!(summary[key].is_boolean(), "{key}: {}", summary[key]);
    }
    for key in ["iterations", "seed", "failed_steps"] {
        assert!(summary[key].is_u64(), "{key}: {}", summary[key]);
    }
    for key in [
        "time_s",
        "final_translation_error_m",
        "final_rotation_error_deg",
        "final_feature_error_px",
        "path_length_m",
        "noise_px",
    ] {
        assert!(summary[key].is_number(), "{key}: {}", summary[key]);
    }
    assert!(summary["failure"].is_null() || summary["failure"].is_string());
    assert!(summary["notes"].is_array());

    let csv = std::fs::read_to_string(out_dir.join("trajectory.csv")).expect("trajectory.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let mut expected: Vec<String> =
        "iteration,time_s,tx,ty,tz,tux,tuy,tuz,vx,vy,vz,wx,wy,wz,error_norm,d_hat"
            .split(',')
            .map(String::from)
            .collect();
    for i in 0..9 {
        expected.push(format!("u{i}"));
        expected.push(format!("v{i}"));
    }
    assert_eq!(header, expected);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let iterations = summary["iterations"].as_u64().expect("iterations") as usize;
    assert_eq!(rows.len(), iterations + 1, "one row per iteration from 0");
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), header.len(), "row {k}");
        assert_eq!(row[0], k.to_string());
        for (name, cell) in header.iter().zip(row).skip(1) {
            assert!(
                cell.is_empty() || cell.parse::<f64>().is_ok(),
                "row {k} {name}: {cell}"
            );
        }
    }
    // row 0 is the initial pose of the scenario (pure translation: no rotation)
    let first: Vec<f64> = rows[0][2..8]
        .iter()
        .map(|c| c.parse().expect("number"))
        .collect();
    assert_eq!(first, vec![0.3, -0.11, -0.39, 0.0, 0.0, 0.0]);
}

#[test]
fn noise_flags_reach_the_summary() {
    let dir = temp_dir("noise");
    let out = run_out("simulate general-motion --noise-px 0.25 --seed 9", &dir);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let summary = read_summary(&dir);
    assert_eq!(summary["noise_px"], 0.25);
    assert_eq!(summary["seed"], 9);
}
