//! End-to-end tests of `trifocal-servo study`: the files each study writes, shard/merge giving
//! the same study.json as one run byte for byte, no progress bar when stderr is not a terminal,
//! and bad flags as one-line errors with exit code 2.

mod common;
use common::*;

use std::path::Path;
use std::process::Output;

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "no bar, no noise on a pipe: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn noise_study_writes_json_markdown_figures_and_html() {
    let dir = temp_dir("noise");
    let out = run_out(
        "study noise --runs 2 --iterations 60 --methods trifocal",
        &dir,
    );
    ok(&out);
    let json: serde_json::Value = serde_json::from_str(&read(&dir.join("study.json"))).unwrap();
    assert_eq!(json["kind"], "noise");
    let m = &json["methods"]["trifocal"];
    for key in ["e_t_m", "e_r_rad", "e_i", "e_i_px"] {
        assert!(
            m[key]["mean"].is_number() && m[key]["median"].is_number(),
            "{key}"
        );
    }
    assert_eq!(m["runs"], 2);
    assert!(m["runs_lost_point"].is_u64());
    assert!(json["methods"]["trifocal-real-points"].is_object());
    let md = read(&dir.join("study.md"));
    assert!(md.contains("| trifocal |") && md.contains("0.0255"), "{md}");
    let html = read(&dir.join("report.html"));
    assert!(
        html.contains("<table>") && html.contains("<svg"),
        "inline figures"
    );
    assert!(!html.contains("<?xml"));
    for fig in ["noise-e-t-m.svg", "noise-e-r-rad.svg", "noise-e-i.svg"] {
        assert!(read(&dir.join(fig)).contains("<svg"), "{fig}");
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("2 episodes in"), "{stdout}");
}

#[test]
fn merged_shards_write_the_same_study_json_as_one_run() {
    let root = temp_dir("shards");
    let whole = root.join("whole");
    let args = [
        "study",
        "basin",
        "--samples",
        "5",
        "--iterations",
        "150",
        "--methods",
        "trifocal",
        "--seed",
        "4",
    ];
    let with = |extra: &[&str]| -> Vec<String> {
        args.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    let run_owned = |v: Vec<String>| run(&v.iter().map(String::as_str).collect::<Vec<_>>());
    ok(&run_owned(with(&["--out", path(&whole), "--threads", "2"])));
    let mut shard_dirs = Vec::new();
    for k in 1..=2 {
        let d = root.join(format!("shard-{k}"));
        let shard = format!("{k}/2");
        ok(&run_owned(with(&[
            "--out",
            path(&d),
            "--shard",
            &shard,
            "--threads",
            "1",
        ])));
        assert!(read(&d.join("study.md")).contains("partial results"));
        shard_dirs.push(d);
    }
    let merged = root.join("merged");
    let out = run(&[
        "study",
        "merge",
        path(&shard_dirs[0]),
        path(&shard_dirs[1]),
        "--out",
        path(&merged),
    ]);
    ok(&out);
    assert_eq!(
        read(&merged.join("study.json")),
        read(&whole.join("study.json")),
        "byte for byte"
    );
    assert_eq!(
        read(&merged.join("study.md")),
        read(&whole.join("study.md"))
    );
    // A missing shard is an input error.
    let out = run(&[
        "study",
        "merge",
        path(&shard_dirs[0]),
        "--out",
        path(&root.join("x")),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing"));
}

#[test]
fn case_studies_run_and_skip_unregistered_methods_with_a_note() {
    for kind in ["equilibrium", "coarse-pose", "coarse-calibration"] {
        let dir = temp_dir(kind);
        ok(&run(&[
            "study",
            kind,
            "--iterations",
            "40",
            "--out",
            path(&dir),
        ]));
        let json: serde_json::Value = serde_json::from_str(&read(&dir.join("study.json"))).unwrap();
        assert_eq!(json["kind"], kind);
        assert!(json["methods"]["trifocal"].is_object(), "{kind}");
        assert!(read(&dir.join("report.html")).contains("<svg"));
    }
}

#[test]
fn bad_flags_are_one_line_errors_with_exit_code_2() {
    let dir = temp_dir("bad");
    let out_dir = path(&dir);
    // `study ARGS… --out DIR` and what its error must name
    let with_out: [(&[&str], &str); 12] = [
        (&["noise", "--noise-px", "-1"], "--noise-px"),
        (&["noise", "--runs", "0"], "--runs"),
        (&["noise", "--methods", "nope"], "nope"),
        (&["basin", "--max-angle", "200"], "--max-angle"),
        (&["basin", "--radius", "0"], "--radius"),
        (&["basin", "--shard", "3/2"], "--shard"),
        (&["basin", "--runs", "3"], "--runs"),
        (&["noise", "--average-frames", "0"], "--average-frames"),
        (&["noise", "--threads", "0"], "--threads"),
        (&["noise", "--scenario", "no-such-case"], "no-such-case"),
        (&["sideways"], "sideways"),
        (&["merge", out_dir], "episodes.json"),
    ];
    let mut cases: Vec<(Vec<&str>, &str)> = (with_out.iter())
        .map(|(args, needle)| ([&["study"], *args, &["--out", out_dir]].concat(), *needle))
        .collect();
    cases.push((vec!["study", "noise"], "--out"));
    for (args, needle) in cases {
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(needle),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"));
    }
}
