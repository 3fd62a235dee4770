//! The files of a study's page: `study.md` (the tables, notes and links to the charts), one SVG
//! per chart, and a self-contained `report.html` (the tables and the charts inline).

use crate::chart::chart_svg;
use crate::{html, write_file, ReportError, REPORT_FILE};
use results::StudyPage;
use std::fmt::Write as _;
use std::path::Path;

/// The markdown file of a study's page.
pub const STUDY_MARKDOWN_FILE: &str = "study.md";

/// `study.md`: the title, the tables, the notes and links to the charts.
pub fn study_markdown(page: &StudyPage) -> String {
    let mut out = format!("# {}\n\n", page.title);
    for t in &page.tables {
        let _ = writeln!(out, "### {}\n", t.title);
        out.push_str(&t.to_markdown());
        out.push('\n');
    }
    if !page.notes.is_empty() {
        out.push_str("Notes:\n\n");
        for n in &page.notes {
            let _ = writeln!(out, "- {n}");
        }
        out.push('\n');
    }
    for c in &page.charts {
        let _ = writeln!(out, "![{}]({}.svg)", c.title, c.name);
    }
    out
}

/// Writes `dir/study.md`, `dir/<chart>.svg` for every chart and `dir/report.html` (`dir`
/// must exist); returns the report's path.
pub fn write_study_report(dir: &Path, page: &StudyPage) -> Result<std::path::PathBuf, ReportError> {
    write_file(
        &dir.join(STUDY_MARKDOWN_FILE),
        study_markdown(page).as_bytes(),
    )?;
    let mut svgs = Vec::with_capacity(page.charts.len());
    for chart in &page.charts {
        let svg = chart_svg(chart)?;
        write_file(&dir.join(format!("{}.svg", chart.name)), svg.as_bytes())?;
        svgs.push(svg);
    }
    let path = dir.join(REPORT_FILE);
    write_file(&path, html::study_page(page, &svgs).as_bytes())?;
    Ok(path)
}
