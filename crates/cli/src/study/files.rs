//! The files of a study: `episodes.json` and `study.json` here, `study.md`, the SVG charts and a
//! self-contained `report.html` by the report crate; and the stdout summary.

use anyhow::Context;
use sim::{EpisodeFile, StudyReport};
use std::io::Write;
use std::path::Path;

use super::shard_files::write_atomic;

/// Writes every file of the study into `dir` (created if needed); `study.json` and
/// `episodes.json` atomically, `episodes.json` last: its presence means the run finished.
pub fn write_all(dir: &Path, file: &EpisodeFile, report: &StudyReport) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let json = serde_json::to_string_pretty(&report.to_json()).context("cannot serialize")?;
    write_atomic(&dir.join("study.json"), &(json + "\n"))?;
    report::write_study_report(dir, &report.page)?;
    let episodes = serde_json::to_string(file).context("cannot serialize the episodes")?;
    write_atomic(&dir.join("episodes.json"), &(episodes + "\n"))
}

/// Prints the tables and where the files are; `elapsed` (s) and `threads` when known.
pub fn print_summary(
    report: &StudyReport,
    dir: &Path,
    episodes: usize,
    elapsed: f64,
    threads: usize,
) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    let mut text = report::study_markdown(&report.page);
    if let Some(i) = text.find("\n![") {
        text.truncate(i + 1);
    }
    write!(out, "{text}").context("cannot write to stdout")?;
    if elapsed.is_finite() {
        writeln!(
            out,
            "{episodes} episodes in {elapsed:.2} s on {threads} threads; wrote {}/study.json, study.md, report.html and {} figures",
            dir.display(),
            report.page.charts.len()
        )
    } else {
        writeln!(
            out,
            "merged {episodes} episodes; wrote {}/study.json, study.md, report.html and {} figures",
            dir.display(),
            report.page.charts.len()
        )
    }
    .context("cannot write to stdout")
}
