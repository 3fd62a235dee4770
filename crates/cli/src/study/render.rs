//! The files of a study: `episodes.json`, `study.json`, `study.md`, the SVG figures and a
//! self-contained `report.html` (the table and the figures inline), and the stdout summary.

use super::plot;
use anyhow::Context;
use sim::study::{EpisodeFile, StudyReport, Table};
use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use super::shard_files::write_atomic as write;

/// Writes every file of the study into `dir` (created if needed), each atomically, and
/// `episodes.json` last: its presence means the run finished.
pub fn write_all(dir: &Path, file: &EpisodeFile, report: &StudyReport) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let json = serde_json::to_string_pretty(&report.to_json()).context("cannot serialize")?;
    write(&dir.join("study.json"), &(json + "\n"))?;
    write(&dir.join("study.md"), &markdown(report))?;
    let mut svgs = Vec::new();
    for fig in &report.figures {
        let svg = plot::svg(fig).with_context(|| format!("cannot draw {}", fig.name))?;
        write(&dir.join(format!("{}.svg", fig.name)), &svg)?;
        svgs.push(svg);
    }
    write(&dir.join("report.html"), &html(report, &svgs))?;
    let episodes = serde_json::to_string(file).context("cannot serialize the episodes")?;
    write(&dir.join("episodes.json"), &(episodes + "\n"))
}

fn markdown_table(out: &mut String, t: &Table) {
    let _ = writeln!(out, "### {}\n", t.title);
    let _ = writeln!(out, "| {} |", t.columns.join(" | "));
    let _ = writeln!(out, "|{}", "---|".repeat(t.columns.len()));
    for row in &t.rows {
        let cells: Vec<String> = row.iter().map(|c| c.replace('|', "\\|")).collect();
        let _ = writeln!(out, "| {} |", cells.join(" | "));
    }
    out.push('\n');
}

/// `study.md`: the title, the tables, the notes and links to the figures.
pub fn markdown(report: &StudyReport) -> String {
    let mut out = format!("# {}\n\n", report.title);
    for t in &report.tables {
        markdown_table(&mut out, t);
    }
    if !report.notes.is_empty() {
        out.push_str("Notes:\n\n");
        for n in &report.notes {
            let _ = writeln!(out, "- {n}");
        }
        out.push('\n');
    }
    for f in &report.figures {
        let _ = writeln!(out, "![{}]({}.svg)", f.title, f.name);
    }
    out
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `report.html`: one self-contained page.
pub fn html(report: &StudyReport, svgs: &[String]) -> String {
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n\
         <style>body{{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em}}\
         table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:.25em .5em;text-align:right}}\
         td:first-child,th:first-child{{text-align:left}}th{{background:#eee}}figure{{margin:1em 0}}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        escape(&report.title),
        escape(&report.title)
    );
    for t in &report.tables {
        let _ = writeln!(out, "<h2>{}</h2>\n<table>\n<tr>", escape(&t.title));
        for c in &t.columns {
            let _ = write!(out, "<th>{}</th>", escape(c));
        }
        out.push_str("</tr>\n");
        for row in &t.rows {
            out.push_str("<tr>");
            for c in row {
                let _ = write!(out, "<td>{}</td>", escape(c));
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</table>\n");
    }
    if !report.notes.is_empty() {
        out.push_str("<ul>\n");
        for n in &report.notes {
            let _ = writeln!(out, "<li>{}</li>", escape(n));
        }
        out.push_str("</ul>\n");
    }
    for (f, svg) in report.figures.iter().zip(svgs) {
        // The SVG text starts with an XML declaration, which inline SVG must not have.
        let body = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
        let _ = writeln!(
            out,
            "<figure>\n{body}\n<figcaption>{}</figcaption>\n</figure>",
            escape(&f.title)
        );
    }
    out.push_str("</body>\n</html>\n");
    out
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
    let mut text = markdown(report);
    if let Some(i) = text.find("\n![") {
        text.truncate(i + 1);
    }
    write!(out, "{text}").context("cannot write to stdout")?;
    if elapsed.is_finite() {
        writeln!(
            out,
            "{episodes} episodes in {elapsed:.2} s on {threads} threads; wrote {}/study.json, study.md, report.html and {} figures",
            dir.display(),
            report.figures.len()
        )
    } else {
        writeln!(
            out,
            "merged {episodes} episodes; wrote {}/study.json, study.md, report.html and {} figures",
            dir.display(),
            report.figures.len()
        )
    }
    .context("cannot write to stdout")
}
