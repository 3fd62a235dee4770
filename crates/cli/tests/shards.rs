//! Studies on a cluster, without one: `--shard slurm` reads the array task from Slurm's
//! variables, `study merge` names a missing, unfinished or truncated shard (its task, its
//! episodes), and a rerun of a task replaces its files atomically. (`tests/slurm/run.sh` runs
//! the same recipe on a real one-node Slurm cluster.)

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A small basin study: 12 samples, short runs, one method.
const STUDY: [&str; 9] = [
    "study",
    "basin",
    "--samples",
    "12",
    "--iterations",
    "120",
    "--methods",
    "trifocal",
    "--seed",
];

/// The study's command without any Slurm variable of the environment the tests run in.
fn study(extra: &[&str]) -> Command {
    let mut cmd = bin();
    cmd.args(STUDY).arg("5").args(extra);
    for (name, _) in std::env::vars() {
        if name.starts_with("SLURM_") {
            cmd.env_remove(name);
        }
    }
    cmd
}

/// Runs `cmd` as array task `id` of job 77, an array `--array=10-16:2` (4 tasks).
fn as_task(mut cmd: Command, id: u64) -> Output {
    cmd.env("SLURM_ARRAY_JOB_ID", "77")
        .env("SLURM_ARRAY_TASK_ID", id.to_string())
        .env("SLURM_ARRAY_TASK_MIN", "10")
        .env("SLURM_ARRAY_TASK_MAX", "16")
        .env("SLURM_ARRAY_TASK_STEP", "2")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .output()
        .expect("run trifocal-servo")
}

fn ok(out: &Output) {
    assert!(out.status.success(), "{}", stderr(out));
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn merge(dirs: &[PathBuf], out: &Path) -> Output {
    let mut args = vec!["study", "merge"];
    args.extend(dirs.iter().map(|d| path(d)));
    args.extend(["--out", path(out)]);
    run(&args)
}

/// The four task directories `shards/10` … `shards/16`, each run as its array task.
fn run_tasks(root: &Path, ids: &[u64]) -> Vec<PathBuf> {
    ids.iter()
        .map(|&id| {
            let dir = root.join("shards").join(id.to_string());
            ok(&as_task(
                study(&["--shard", "slurm", "--out", path(&dir)]),
                id,
            ));
            dir
        })
        .collect()
}

#[test]
fn slurm_array_tasks_run_their_shards_and_merge_into_the_single_run() {
    let root = temp_dir("slurm-array");
    let whole = root.join("whole");
    ok(&study(&["--out", path(&whole)]).output().unwrap());
    let dirs = run_tasks(&root, &[10, 12, 14, 16]);
    // Task 14 is the third task of --array=10-16:2: shard 3/4, episodes 2, 6 and 10.
    let file: serde_json::Value =
        serde_json::from_slice(&read(&dirs[2].join("episodes.json"))).unwrap();
    assert_eq!(file["shard"], serde_json::json!({"index": 3, "count": 4}));
    assert_eq!(file["array_task"]["id"], 14);
    assert_eq!(file["array_task"]["job"], "77");
    let indices: Vec<u64> = file["episodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["index"].as_u64().unwrap())
        .collect();
    assert_eq!(indices, [2, 6, 10]);
    let merged = root.join("merged");
    ok(&merge(&dirs, &merged));
    assert_eq!(
        read(&merged.join("study.json")),
        read(&whole.join("study.json")),
        "byte for byte"
    );
}

#[test]
fn shard_slurm_outside_an_array_task_is_a_one_line_error() {
    let dir = temp_dir("slurm-bad");
    // (the task's environment, what the error says); --array=1,4,5 has COUNT=3, MIN=1, MAX=5
    type Env<'a> = &'a [(&'a str, &'a str)];
    let cases: [(Env, [&str; 2]); 3] = [
        (&[], ["--shard slurm", "SLURM_ARRAY_TASK_ID is not set"]),
        (
            &[
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "5"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ],
            ["--shard slurm", "not an evenly spaced range"],
        ),
        (
            &[
                ("SLURM_ARRAY_TASK_ID", "five"),
                ("SLURM_ARRAY_TASK_COUNT", "8"),
            ],
            ["SLURM_ARRAY_TASK_ID", "five"],
        ),
    ];
    for (env, expected) in cases {
        let out = study(&["--shard", "slurm", "--out", path(&dir)])
            .envs(env.iter().copied())
            .output()
            .unwrap();
        assert_bad_input(&out, &expected);
    }
    let out = study(&["--shard", "sideways", "--out", path(&dir)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("K/N (e.g. 3/10) or slurm"));
    assert!(!dir.join("episodes.json").exists());
}

#[test]
fn merge_names_the_missing_or_broken_shard_its_task_and_its_episodes() {
    let root = temp_dir("slurm-missing");
    let whole = root.join("whole");
    ok(&study(&["--out", path(&whole)]).output().unwrap());
    let mut dirs = run_tasks(&root, &[10, 12, 16]);
    let merged = root.join("merged");
    let gap = "shard 3/4 (array task 14 of job 77): episodes 2, 6, 10 (3 episodes)";
    // Not given (the task never ran).
    assert_bad_input(&merge(&dirs, &merged), &["missing", gap]);
    // Given, but its task failed before it wrote anything.
    let failed = root.join("shards").join("14");
    std::fs::create_dir_all(&failed).unwrap();
    dirs.push(failed.clone());
    let episodes = failed.join("episodes.json");
    assert_bad_input(
        &merge(&dirs, &merged),
        &[path(&episodes), "its task failed", gap],
    );
    // Killed while writing: the temporary file is left, episodes.json never appeared.
    let partial = failed.join(".episodes.json.partial-4242");
    std::fs::write(&partial, "{\"format\":1,\"conf").unwrap();
    assert_bad_input(
        &merge(&dirs, &merged),
        &[path(&partial), "killed while writing", gap],
    );
    // Half a file (written by an older version, or copied in part).
    let good = read(&dirs[0].join("episodes.json"));
    std::fs::write(&episodes, &good[..good.len() / 2]).unwrap();
    assert_bad_input(
        &merge(&dirs, &merged),
        &[path(&episodes), "truncated after"],
    );
    assert!(!merged.join("study.json").exists());
    // Rerunning the task fixes it: the study is the single run's, the leftover is gone.
    ok(&as_task(
        study(&["--shard", "slurm", "--out", path(&failed)]),
        14,
    ));
    assert!(!partial.exists());
    ok(&merge(&dirs, &merged));
    assert_eq!(
        read(&merged.join("study.json")),
        read(&whole.join("study.json"))
    );
}

/// Every file in `dir` whose name marks an unfinished write.
fn partial_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".partial-"))
        .collect()
}

#[test]
fn a_rerun_replaces_the_shard_atomically_and_a_killed_one_leaves_it_whole() {
    // Large enough (about 3 MB) that a plain overwrite is seen half-written by a reader.
    let dir = temp_dir("slurm-rerun");
    let task = || {
        let mut cmd = bin();
        cmd.args([
            "study",
            "basin",
            "--samples",
            "6000",
            "--iterations",
            "2",
            "--methods",
            "trifocal,ibvs",
            "--shard",
            "2/2",
            "--out",
            path(&dir),
        ]);
        cmd.stdout(std::process::Stdio::null());
        cmd
    };
    ok(&task().output().unwrap());
    let episodes = dir.join("episodes.json");
    let first = read(&episodes);
    // Rerun the task while reading its output: every read is the whole file (the rerun writes
    // the same bytes: the study is deterministic).
    let mut reads = 0;
    for _ in 0..3 {
        let mut child = task().spawn().unwrap();
        while child.try_wait().unwrap().is_none() {
            let now = read(&episodes);
            assert!(
                now == first,
                "read {} of {} bytes while the rerun wrote",
                now.len(),
                first.len()
            );
            reads += 1;
        }
        assert!(child.wait().unwrap().success());
    }
    assert!(reads > 3, "the reader kept up with the reruns");
    assert_eq!(read(&episodes), first);
    assert_eq!(partial_files(&dir), Vec::<String>::new());
    // A rerun killed at any point leaves the previous file whole.
    for delay_ms in [50, 300, 600, 900] {
        let mut child = task().spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let _ = child.kill();
        let _ = child.wait();
        assert!(read(&episodes) == first, "killed after {delay_ms} ms");
    }
}

#[test]
fn the_readme_shows_the_batch_scripts_the_slurm_test_submits() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    for script in ["basin-array.sh", "basin-merge.sh"] {
        let text = std::fs::read_to_string(root.join("examples/slurm").join(script)).unwrap();
        assert!(
            readme.contains(&format!("```sh\n{text}```")),
            "README.md does not show examples/slurm/{script} as it is"
        );
    }
    let test = std::fs::read_to_string(root.join("tests/slurm/run.sh")).unwrap();
    for script in ["basin-array.sh", "basin-merge.sh"] {
        assert!(test.contains(&format!("\"$repo/examples/slurm/{script}\"")));
    }
}
