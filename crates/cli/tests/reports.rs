//! `compare` and the reports of `simulate --out`: bad input is a one-line error (exit 2),
//! `comparison.json` has every field for every method, the same noise draws reach every method
//! (a compared run is the same as that method's `simulate` run), and the files are all there.

mod common;
use common::*;

use servo::Method;
use std::path::Path;
use std::process::Command;

fn read_json(p: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).expect("valid JSON")
}

const SUMMARY_FIELDS: [&str; 17] = [
    "scenario",
    "method",
    "converged",
    "iterations",
    "time_s",
    "final_translation_error_m",
    "final_rotation_error_deg",
    "final_feature_error_px",
    "path_length_m",
    "left_image",
    "failure",
    "noise_px",
    "seed",
    "failed_steps",
    "last_step_error",
    "notes",
    // compare's own fields follow in COMPARE_FIELDS
    "setup_error",
];

const COMPARE_FIELDS: [&str; 5] = [
    "peak_v_mps",
    "peak_w_radps",
    "converged_at_iteration",
    "straight_line_m",
    "path_over_straight_line",
];

const FIGURES: [&str; 4] = [
    "camera_path",
    "image_trajectories",
    "control_inputs",
    "errors",
];

#[test]
fn compare_rejects_bad_input_in_one_line() {
    let dir = temp_dir("bad");
    let out = path(&dir);
    assert_bad_input(
        &run(&[
            "compare",
            "general-motion",
            "--methods",
            "trifocal,nope",
            "--out",
            out,
        ]),
        &["nope", "--methods"],
    );
    assert_bad_input(
        &run(&["compare", "general-motion", "--methods", "", "--out", out]),
        &["--methods"],
    );
    assert_bad_input(&run(&["compare", "general-motion"]), &["--out"]);
    assert_bad_input(&run(&["compare", "--out", out]), &["SCENARIO"]);
    assert_bad_input(
        &run(&["compare", "no-such-case", "--out", out]),
        &["no-such-case"],
    );
    assert_bad_input(
        &run(&[
            "compare",
            "general-motion",
            "--noise-px",
            "-1",
            "--out",
            out,
        ]),
        &["--noise-px"],
    );
    assert_bad_input(
        &run(&["compare", "general-motion", "--seed", "x", "--out", out]),
        &["--seed"],
    );
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "name = \"x\"\n").expect("write");
    assert_bad_input(&run(&["compare", path(&bad), "--out", out]), &["bad.toml"]);
    assert_eq!(
        std::fs::read_dir(&dir).expect("dir").count(),
        1,
        "bad input wrote nothing but the scenario file"
    );
}

#[test]
fn compare_into_a_file_is_an_io_error() {
    assert_out_under_a_file_fails("compare pure-translation", &temp_dir("io"));
}

#[test]
fn compare_writes_every_field_and_file_with_the_same_noise_as_simulate() {
    let dir = temp_dir("full");
    let out = dir.join("cmp");
    let args = ["--noise-px", "0.3", "--seed", "7"];
    let mut cmd = vec!["compare", "pure-translation", "--out", path(&out)];
    cmd.extend(args);
    let res = run(&cmd);
    assert_eq!(
        res.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let stdout = String::from_utf8_lossy(&res.stdout);
    assert!(stdout.contains("| method |"), "{stdout}");

    let json = read_json(&out.join("comparison.json"));
    let entries = json.as_array().expect("an array of entries");
    assert_eq!(entries.len(), Method::ALL.len());
    let md = std::fs::read_to_string(out.join("comparison.md")).expect("comparison.md");
    assert!(md.contains("| method | converged |"), "{md}");
    for (entry, method) in entries.iter().zip(Method::ALL) {
        let name = method.name();
        assert_eq!(entry["method"], name);
        for field in SUMMARY_FIELDS.iter().chain(&COMPARE_FIELDS) {
            assert!(entry.get(field).is_some(), "{name}: no field {field}");
        }
        assert_eq!(entry["noise_px"], 0.3);
        assert_eq!(entry["seed"], 7);
        assert!(
            md.contains(&format!("| {name} |")),
            "{name} not in the table"
        );
        if entry["converged"] == true {
            assert_eq!(entry["converged_at_iteration"], entry["iterations"]);
        } else {
            assert!(entry["converged_at_iteration"].is_null());
        }
        let peak_v = entry["peak_v_mps"].as_f64().expect("peak v");
        assert!(
            peak_v.is_finite() && peak_v > 0.0,
            "{name}: peak |v| {peak_v}"
        );
        let ratio = entry["path_over_straight_line"].as_f64().expect("ratio");
        assert!(
            ratio >= 1.0 - 1e-9,
            "{name}: a path shorter than the straight line"
        );

        // Per-method files, and the same run as `simulate` with the same noise flags.
        let method_dir = out.join(name);
        let summary = read_json(&method_dir.join("summary.json"));
        let solo = dir.join(format!("solo-{name}"));
        let mut cmd = vec![
            "simulate",
            "pure-translation",
            "--method",
            name,
            "--out",
            path(&solo),
        ];
        cmd.extend(args);
        assert_eq!(run(&cmd).status.code(), Some(0));
        assert_eq!(summary, read_json(&solo.join("summary.json")), "{name}");
        for field in SUMMARY_FIELDS.iter().filter(|f| **f != "setup_error") {
            assert_eq!(entry[field], summary[field], "{name}: {field}");
        }
        let csv = std::fs::read(method_dir.join("trajectory.csv")).expect("csv");
        assert_eq!(
            csv,
            std::fs::read(solo.join("trajectory.csv")).expect("solo csv")
        );
        for stem in FIGURES {
            for ext in ["svg", "png"] {
                assert!(
                    method_dir.join(format!("{stem}.{ext}")).is_file(),
                    "{name}/{stem}.{ext}"
                );
            }
        }
    }
    for stem in ["camera_paths", "pose_errors"] {
        for ext in ["svg", "png"] {
            assert!(out.join(format!("{stem}.{ext}")).is_file(), "{stem}.{ext}");
        }
    }
    let html = std::fs::read_to_string(out.join("report.html")).expect("report.html");
    assert!(html.contains("<table id=\"summary\">"));

    // Determinism: the same command on one thread writes the same comparison.
    let again = dir.join("again");
    let mut cmd = vec!["compare", "pure-translation", "--out", path(&again)];
    cmd.extend(args);
    let one_thread = Command::new(env!("CARGO_BIN_EXE_trifocal-servo"))
        .args(&cmd)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .expect("run trifocal-servo");
    assert_eq!(one_thread.status.code(), Some(0));
    assert_eq!(json, read_json(&again.join("comparison.json")));
}

#[test]
fn simulate_out_writes_the_figures_and_the_report() {
    let dir = temp_dir("simulate");
    let res = run(&["simulate", "large-rotation", "--out", path(&dir)]);
    assert_eq!(res.status.code(), Some(0));
    for stem in FIGURES {
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).expect("svg");
        assert!(svg.contains("time (s)") || svg.contains("(m)") || svg.contains("(px)"));
        let png = std::fs::read(dir.join(format!("{stem}.png"))).expect("png");
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "{stem}.png is a PNG");
    }
    let html = std::fs::read_to_string(dir.join("report.html")).expect("report.html");
    assert_eq!(
        html.matches("data:image/png;base64,").count(),
        FIGURES.len()
    );
    let stdout = String::from_utf8_lossy(&res.stdout);
    assert!(stdout.contains("report.html"), "{stdout}");
}
