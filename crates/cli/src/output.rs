//! The outputs of a run: `trajectory.csv` (one row per iteration), `summary.json`, and the short
//! human summary printed on stdout.

use anyhow::Context;
use report::significant;
use results::{trajectory_columns, Row, RunResult, Summary};
use std::fmt::Display;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes `dir/trajectory.csv` and `dir/summary.json`, creating `dir` if needed.
pub fn write_outputs(dir: &Path, result: &RunResult) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let csv = dir.join("trajectory.csv");
    write_file(&csv, |w| write_csv(w, &result.rows))?;
    let json = dir.join("summary.json");
    write_file(&json, |w| {
        serde_json::to_writer_pretty(&mut *w, &result.summary)?;
        writeln!(w)?;
        Ok(())
    })
}

fn write_file(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let mut w = BufWriter::new(
        File::create(path).with_context(|| format!("cannot create {}", path.display()))?,
    );
    write(&mut w)
        .and_then(|()| Ok(w.flush()?))
        .with_context(|| format!("cannot write {}", path.display()))
}

/// The trajectory as CSV: the header, then one row per iteration; an empty cell is a value the
/// run does not have (no distance estimate, a failed step, a point behind the camera).
pub fn write_csv(w: &mut impl Write, rows: &[Row]) -> anyhow::Result<()> {
    let points = rows.first().map_or(0, |r| r.pixels.len());
    writeln!(w, "{}", trajectory_columns(points).join(","))?;
    let mut cells = Vec::new();
    for r in rows {
        cells.clear();
        r.cells(&mut cells);
        for (i, x) in cells.iter().enumerate() {
            let separator = if i == 0 { "" } else { "," };
            write!(w, "{separator}{}", cell(*x))?;
        }
        writeln!(w)?;
    }
    Ok(())
}

/// A CSV cell: the value, or empty.
fn cell<T: Display>(x: Option<T>) -> String {
    x.map_or_else(String::new, |x| x.to_string())
}

/// The short human summary of a run.
pub fn print_summary(w: &mut impl Write, s: &Summary, out: Option<&Path>) -> std::io::Result<()> {
    writeln!(w, "scenario:    {} (method {})", s.scenario, s.method)?;
    writeln!(w, "noise:       {}", s.noise())?;
    writeln!(w, "converged:   {}", if s.converged { "yes" } else { "no" })?;
    writeln!(w, "iterations:  {} ({:.3} s)", s.iterations, s.time_s)?;
    writeln!(
        w,
        "final error: {} mm, {} deg, {} px (translation, rotation, features)",
        significant(s.final_translation_error_m * 1e3),
        significant(s.final_rotation_error_deg),
        significant(s.final_feature_error_px)
    )?;
    writeln!(w, "path length: {} m", significant(s.path_length_m))?;
    if let Some(failure) = &s.failure {
        writeln!(w, "failure:     {failure}")?;
    }
    if s.failed_steps > 0 {
        let last = s.last_step_error.as_deref().unwrap_or("");
        writeln!(w, "failed steps: {} (last: {last})", s.failed_steps)?;
    }
    for note in &s.notes {
        writeln!(w, "note:        {note}")?;
    }
    if let Some(dir) = out {
        writeln!(
            w,
            "wrote:       {}, {}, the figures and {}",
            dir.join("trajectory.csv").display(),
            dir.join("summary.json").display(),
            dir.join(report::REPORT_FILE).display()
        )?;
    }
    Ok(())
}
