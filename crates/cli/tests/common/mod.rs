//! Helpers shared by the binary's integration tests (each test file is its own crate and uses
//! only some of them).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `trifocal-servo` binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_trifocal-servo"))
}

/// Runs the binary with `args` and collects its output.
pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run trifocal-servo")
}

/// Runs the binary with the whitespace-separated `words`, then `--out out`.
pub fn run_out(words: &str, out: &Path) -> Output {
    let mut args: Vec<&str> = words.split_whitespace().collect();
    args.extend(["--out", path(out)]);
    run(&args)
}

/// Runs `words` with `--out` under a plain file (`dir/a-file/sub`): an I/O error, exit code 1
/// and one line naming the file.
pub fn assert_out_under_a_file_fails(words: &str, dir: &Path) {
    let file = dir.join("a-file");
    std::fs::write(&file, "a file, not a directory").expect("write");
    let out = run_out(words, &file.join("sub"));
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error: cannot create") && err.contains("a-file"),
        "{err}"
    );
}

/// A fresh directory for one test, under a folder of this test file's own.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(concat!(env!("CARGO_CRATE_NAME"), "-tests"))
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

pub fn path(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Checks a bad-input failure: exit code 2 and one line `error: …` containing every `needle`.
pub fn assert_bad_input(out: &Output, needles: &[&str]) {
    let err = stderr(out);
    assert_eq!(
        out.status.code(),
        Some(2),
        "exit code of a bad input; stderr: {err}"
    );
    assert!(!err.contains("panicked"), "panicked: {err}");
    assert_eq!(err.lines().count(), 1, "not one line: {err}");
    assert!(err.starts_with("error: ") && err.ends_with('\n'), "{err}");
    for needle in needles {
        assert!(
            err.contains(needle),
            "stderr does not mention `{needle}`: {err}"
        );
    }
    assert!(
        out.stdout.is_empty(),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
}

/// `ViSP-images/DIR` of Debian's visp-images-data (or of `$VISP_INPUT_IMAGE_PATH`); panics (the
/// real-footage tests FAIL, never skip) when its file `probe` is missing.
pub fn visp_images(dir: &str, probe: &str) -> PathBuf {
    let dir = std::env::var_os("VISP_INPUT_IMAGE_PATH")
        .map_or_else(
            || PathBuf::from("/usr/share/visp-images-data"),
            PathBuf::from,
        )
        .join("ViSP-images")
        .join(dir);
    assert!(
        dir.join(probe).is_file(),
        "{}: ViSP's recorded footage is missing; install it with `apt-get install -y visp-images-data`",
        dir.display()
    );
    dir
}
