//! Golden outputs: the binary's files for a fixed set of runs (the three Table 1 cases, a noisy
//! run, a comparison of every method, the five studies and a sharded basin, runs through blob
//! and corner images, `track` on their frames, a `serve` session) must stay identical to the
//! digit. Each file is compared by length and a 128-bit hash (`tests/golden/manifest.txt`); the
//! run summaries, the comparison and the study results are also kept verbatim
//! (`tests/golden/files/`), so a change shows its first differing line.
//!
//! A refactor must leave this test green. A change that is meant to change the outputs
//! regenerates the golden files with `GOLDEN_UPDATE=1 cargo test -p trifocal-servo --test
//! golden` and says in its commit which outputs changed and why.

mod common;
use common::*;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Stdio;

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden");

/// The runs, as arguments of the binary run in the work directory; `@blob-frames` and
/// `@corner-frames` stand for the frames saved by the image runs.
const RUNS: &[(&str, &[&str])] = &[
    (
        "general-motion",
        &["simulate", "general-motion", "--out", "sim-general-motion"],
    ),
    (
        "pure-translation",
        &[
            "simulate",
            "pure-translation",
            "--out",
            "sim-pure-translation",
        ],
    ),
    (
        "large-rotation",
        &["simulate", "large-rotation", "--out", "sim-large-rotation"],
    ),
    (
        "noisy",
        &[
            "simulate",
            "general-motion",
            "--noise-px",
            "0.5",
            "--seed",
            "3",
            "--out",
            "noisy",
        ],
    ),
    (
        "compare",
        &["compare", "general-motion", "--out", "compare"],
    ),
    (
        "noise",
        &[
            "study",
            "noise",
            "--runs",
            "4",
            "--iterations",
            "300",
            "--out",
            "noise",
        ],
    ),
    (
        "noise-options",
        &[
            "study",
            "noise",
            "--runs",
            "3",
            "--iterations",
            "200",
            "--methods",
            "trifocal,ibvs",
            "--average-frames",
            "4",
            "--twist-filter",
            "0.1",
            "--noise-current-only",
            "--out",
            "noise-options",
        ],
    ),
    (
        "basin",
        &["study", "basin", "--samples", "24", "--out", "basin"],
    ),
    (
        "shard1",
        &[
            "study",
            "basin",
            "--samples",
            "24",
            "--shard",
            "1/2",
            "--out",
            "shard1",
        ],
    ),
    (
        "shard2",
        &[
            "study",
            "basin",
            "--samples",
            "24",
            "--shard",
            "2/2",
            "--out",
            "shard2",
        ],
    ),
    (
        "merged",
        &["study", "merge", "shard1", "shard2", "--out", "merged"],
    ),
    (
        "equilibrium",
        &["study", "equilibrium", "--out", "equilibrium"],
    ),
    (
        "coarse-pose",
        &["study", "coarse-pose", "--out", "coarse-pose"],
    ),
    (
        "coarse-calibration",
        &["study", "coarse-calibration", "--out", "coarse-calibration"],
    ),
    (
        "blobs",
        &[
            "simulate",
            "general-motion",
            "--images",
            "blobs",
            "--save-frames",
            "200",
            "--out",
            "blobs",
        ],
    ),
    (
        "corners",
        &[
            "simulate",
            "corners.toml",
            "--images",
            "corners",
            "--save-frames",
            "20",
            "--out",
            "corners",
        ],
    ),
    (
        "track-blobs",
        &[
            "track",
            "@blob-frames",
            "--detect-blobs",
            "--out",
            "track-blobs.csv",
        ],
    ),
    (
        "track-corners",
        &[
            "track",
            "@corner-frames",
            "--detect-corners",
            "--out",
            "track-corners.csv",
        ],
    ),
];

/// Files kept verbatim beside their hash.
fn verbatim(name: &str) -> bool {
    name.ends_with("summary.json")
        || name.ends_with("study.json")
        || name.ends_with("comparison.json")
        || name.ends_with(".stdout")
        || name == "serve.jsonl"
}

/// FNV-1a over 128 bits: enough to tell two outputs apart, no dependency.
fn fnv128(bytes: &[u8]) -> u128 {
    const PRIME: u128 = 0x0000000001000000000000000000013B;
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    for &b in bytes {
        h ^= b as u128;
        h = h.wrapping_mul(PRIME);
    }
    h
}

fn frames(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with("frame_") && n.ends_with(".png"))
        .collect();
    names.sort();
    let base = dir.file_name().unwrap().to_str().unwrap();
    names.into_iter().map(|n| format!("{base}/{n}")).collect()
}

/// Every file below `dir`, by path relative to it ('/'-separated), in order.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let rel = path.strip_prefix(root).unwrap();
                let rel: Vec<_> = rel.iter().map(|c| c.to_str().unwrap()).collect();
                out.insert(rel.join("/"), std::fs::read(&path).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn generate(work: &Path) {
    std::fs::copy(
        Path::new(GOLDEN).join("corners.toml"),
        work.join("corners.toml"),
    )
    .unwrap();
    for (name, args) in RUNS {
        let mut expanded: Vec<String> = Vec::new();
        for arg in args.iter() {
            match *arg {
                "@blob-frames" => expanded.extend(frames(&work.join("blobs"))),
                "@corner-frames" => expanded.extend(frames(&work.join("corners"))),
                a => expanded.push(a.to_string()),
            }
        }
        let out = bin().args(&expanded).current_dir(work).output().unwrap();
        assert!(
            out.status.success(),
            "{name}: exit {:?}: {}",
            out.status.code(),
            stderr(&out)
        );
        let stdout = without_timings(&String::from_utf8_lossy(&out.stdout));
        std::fs::write(work.join(format!("{name}.stdout")), stdout).unwrap();
        std::fs::write(work.join(format!("{name}.stderr")), &out.stderr).unwrap();
    }
    let input = std::fs::File::open(Path::new(GOLDEN).join("serve_input.jsonl")).unwrap();
    let out = bin()
        .arg("serve")
        .stdin(Stdio::from(input))
        .current_dir(work)
        .output()
        .unwrap();
    assert!(out.status.success(), "serve: {}", stderr(&out));
    std::fs::write(work.join("serve.jsonl"), &out.stdout).unwrap();
    std::fs::remove_file(work.join("corners.toml")).unwrap();
}

/// The studies' "N episodes in 0.31 s on 2 threads" line with the wall time and the thread
/// count (which depend on the machine) taken out.
fn without_timings(stdout: &str) -> String {
    let mut out = String::new();
    for line in stdout.lines() {
        match (line.find(" episodes in "), line.find(" threads;")) {
            (Some(a), Some(b)) if a < b => {
                out.push_str(&line[..a]);
                out.push_str(" episodes in <wall> s on <n> threads;");
                out.push_str(&line[b + " threads;".len()..]);
            }
            _ => out.push_str(line),
        }
        out.push('\n');
    }
    out
}

fn manifest(outputs: &BTreeMap<String, Vec<u8>>) -> String {
    let mut m = String::new();
    for (name, bytes) in outputs {
        writeln!(m, "{:032x} {:>8} {name}", fnv128(bytes), bytes.len()).unwrap();
    }
    m
}

fn first_difference(expected: &str, got: &str) -> String {
    for (i, (e, g)) in expected.lines().zip(got.lines()).enumerate() {
        if e != g {
            return format!("line {}:\n  golden: {e}\n  now:    {g}", i + 1);
        }
    }
    format!(
        "lengths differ: {} vs {} lines",
        expected.lines().count(),
        got.lines().count()
    )
}

#[test]
fn outputs_are_identical_to_the_golden_files() {
    let work = temp_dir("golden");
    generate(&work);
    let outputs = files(&work);
    let manifest_now = manifest(&outputs);
    let golden = PathBuf::from(GOLDEN);
    let verbatim_dir = golden.join("files");
    if std::env::var_os("GOLDEN_UPDATE").is_some() {
        std::fs::write(golden.join("manifest.txt"), &manifest_now).unwrap();
        let _ = std::fs::remove_dir_all(&verbatim_dir);
        for (name, bytes) in outputs.iter().filter(|(n, _)| verbatim(n)) {
            let path = verbatim_dir.join(name);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, bytes).unwrap();
        }
        return;
    }
    let mut problems = Vec::new();
    for (name, bytes) in outputs.iter().filter(|(n, _)| verbatim(n)) {
        let path = verbatim_dir.join(name);
        match std::fs::read(&path) {
            Ok(golden) if golden == *bytes => {}
            Ok(golden) => problems.push(format!(
                "{name} differs, {}",
                first_difference(
                    &String::from_utf8_lossy(&golden),
                    &String::from_utf8_lossy(bytes)
                )
            )),
            Err(e) => problems.push(format!("{name}: no golden copy ({e})")),
        }
    }
    let golden_manifest = std::fs::read_to_string(golden.join("manifest.txt")).unwrap();
    let (want, got): (BTreeMap<_, _>, BTreeMap<_, _>) = (
        golden_manifest.lines().map(|l| (&l[42..], l)).collect(),
        manifest_now.lines().map(|l| (&l[42..], l)).collect(),
    );
    for (name, line) in &want {
        match got.get(name) {
            None => problems.push(format!("{name}: no longer written")),
            Some(now) if now != line => {
                problems.push(format!("{name} differs: golden {line}, now {now}"))
            }
            _ => {}
        }
    }
    for name in got.keys().filter(|n| !want.contains_key(*n)) {
        problems.push(format!("{name}: new output"));
    }
    assert!(
        problems.is_empty(),
        "{} of {} outputs differ from the golden files (regenerate with GOLDEN_UPDATE=1 only \
         if the change is meant):\n{}",
        problems.len(),
        want.len(),
        problems.join("\n")
    );
    assert!(
        want.len() > 200,
        "golden manifest lists {} files",
        want.len()
    );
}
