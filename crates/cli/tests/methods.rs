//! `trifocal-servo simulate SCENARIO --method NAME` for every method of the registry: exit 0,
//! the summary names the method, and bad per-method tables are one-line field errors (exit 2).

mod common;
use common::*;

use std::path::Path;

const METHODS: [&str; 7] = [
    "trifocal",
    "homography",
    "all-tensor",
    "tensor-pbvs",
    "2.5d",
    "ibvs",
    "pbvs",
];

#[test]
fn every_method_simulates_pure_translation() {
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-methods");
    for m in METHODS {
        let dir = root.join(m);
        let _ = std::fs::remove_dir_all(&dir);
        let out = bin()
            .args(["simulate", "pure-translation", "--method", m, "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{m}: {err}");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["method"], m);
        assert_eq!(summary["converged"], true, "{m}: {summary}");
        let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
        assert!(csv.lines().count() > 100, "{m}");
        assert!(!csv.contains("NaN"), "{m}");
    }
}

#[test]
fn unknown_method_lists_the_names() {
    let out = bin()
        .args(["simulate", "pure-translation", "--method", "visp"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    for m in METHODS {
        assert!(err.contains(m), "{err}");
    }
}

#[test]
fn bad_method_table_is_a_field_error() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-methods-bad");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    let base = include_str!("../../../scenarios/pure-translation.toml");
    std::fs::write(&file, format!("{base}\n[\"2.5d\"]\nlambda = -2.0\n")).unwrap();
    let out = bin()
        .args(["simulate", "--method", "2.5d"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.toml: [2.5d] lambda: must be in (0, 1000000] (got -2)"),
        "{err}"
    );
}
