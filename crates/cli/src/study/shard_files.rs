//! The shard files on disk: written atomically (a rerun of a task replaces its output whole,
//! a killed run never leaves a half-written file), and read back by `merge`, which names a
//! missing, truncated or unfinished shard.

use anyhow::{anyhow, Context};
use sim::{describe_gaps, EpisodeFile};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The name of the temporary file a write goes through: `.NAME.partial-PID`, in the same
/// directory (so the rename is atomic).
fn partial_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(Default::default, |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.partial-{}", std::process::id()))
}

/// The temporary files of `name` left in `dir` by writes that never finished.
fn leftovers(dir: &Path, name: &str) -> Vec<PathBuf> {
    let prefix = format!(".{name}.partial-");
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut found: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .map(|e| e.path())
        .collect();
    found.sort();
    found
}

/// Writes `text` to `path` atomically: into a temporary file beside it, flushed to disk, then
/// renamed over `path`. A reader sees the old file or the new one, never a mix, whenever the
/// writer is killed; the temporary files of earlier killed writes are removed.
pub fn write_atomic(path: &Path, text: &str) -> anyhow::Result<()> {
    let partial = partial_path(path);
    let written = (|| {
        let mut file = std::fs::File::create(&partial)?;
        file.write_all(text.as_bytes())?;
        file.sync_all()?;
        std::fs::rename(&partial, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    written.with_context(|| format!("cannot write {}", path.display()))?;
    if let (Some(dir), Some(name)) = (path.parent(), path.file_name()) {
        for old in leftovers(dir, &name.to_string_lossy()) {
            let _ = std::fs::remove_file(old);
        }
    }
    Ok(())
}

/// Why one shard directory has no usable episode file (one clause of a one-line error).
fn read_shard(dir: &Path) -> Result<EpisodeFile, String> {
    let path = dir.join("episodes.json");
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(if !dir.is_dir() {
                format!("{}: no such directory", dir.display())
            } else if let Some(partial) = leftovers(dir, "episodes.json").first() {
                format!(
                    "{}: missing, and {} shows its run was killed while writing it",
                    path.display(),
                    partial.display()
                )
            } else {
                format!(
                    "{}: missing (its task failed, was cancelled or has not finished)",
                    path.display()
                )
            });
        }
        Err(e) => return Err(format!("{}: cannot read: {e}", path.display())),
    };
    serde_json::from_str(&text).map_err(|e| {
        if e.is_eof() {
            format!(
                "{}: truncated after {} bytes (written by a run that was killed, or copied \
                 in part)",
                path.display(),
                text.len()
            )
        } else {
            format!("{}: not an episode file ({e})", path.display())
        }
    })
}

/// Reads `DIR/episodes.json` of every shard directory. One line names every directory whose
/// file is missing, truncated or not an episode file, and the shards, array tasks and
/// episodes that are then missing.
pub fn read_shards(dirs: &[PathBuf]) -> anyhow::Result<Vec<EpisodeFile>> {
    let mut files = Vec::new();
    let mut problems = Vec::new();
    for dir in dirs {
        match read_shard(dir) {
            Ok(file) => files.push(file),
            Err(why) => problems.push(why),
        }
    }
    if problems.is_empty() {
        return Ok(files);
    }
    let mut line = format!("cannot merge: {}", problems.join("; "));
    let gaps = EpisodeFile::missing_episodes(&files);
    if !gaps.is_empty() {
        line.push_str(&format!(
            "; {} (rerun those tasks, then merge again)",
            describe_gaps(&gaps)
        ));
    }
    Err(anyhow!(line))
}
