//! The self-contained HTML report: the table and every figure, embedded as PNG data URIs (the
//! page needs no other file, no font and no network), each linked to its SVG beside the page.

use crate::Figure;
use base64::Engine;
use results::{StudyPage, Table};
use std::fmt::Write as _;

/// A group of figures under a heading; `dir` is where their SVG files are, relative to the page.
#[derive(Debug, Clone, Copy)]
pub struct Section<'a> {
    pub heading: &'a str,
    pub dir: &'a str,
    pub figures: &'a [Figure],
}

/// The text with `&`, `<`, `>` and `"` escaped.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

const STYLE: &str = "\
body{font-family:sans-serif;margin:2em auto;max-width:1900px;padding:0 1.5em;color:#222}\
h1{font-size:1.6em}h2{font-size:1.3em;margin-top:2em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;font-size:.9em;margin:1em 0}\
th,td{border:1px solid #bbb;padding:.3em .6em;text-align:right}\
th{background:#eef2f7}td:first-child,th:first-child,td:last-child{text-align:left}\
.figures{display:flex;flex-wrap:wrap;gap:1.2em}\
figure{margin:0;flex:0 1 900px}figure img{width:100%;height:auto;border:1px solid #ddd}\
figcaption{font-size:.9em;color:#555}ul.notes{font-size:.9em;color:#444}";

/// The whole page.
pub fn render(title: &str, intro: &[String], table: &Table, sections: &[Section]) -> String {
    let mut html = String::new();
    html.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    html.push_str(&format!("<title>{}</title>\n", escape(title)));
    html.push_str(&format!("<style>{STYLE}</style>\n</head>\n<body>\n"));
    html.push_str(&format!("<h1>{}</h1>\n", escape(title)));
    if !intro.is_empty() {
        html.push_str("<ul class=\"notes\">\n");
        for line in intro {
            html.push_str(&format!("<li>{}</li>\n", escape(line)));
        }
        html.push_str("</ul>\n");
    }
    html.push_str(&table_html(table));
    for section in sections {
        html.push_str(&format!("<h2>{}</h2>\n", escape(section.heading)));
        html.push_str("<div class=\"figures\">\n");
        for figure in section.figures {
            html.push_str(&figure_html(section.dir, figure));
        }
        html.push_str("</div>\n");
    }
    html.push_str("</body>\n</html>\n");
    html
}

fn table_html(table: &Table) -> String {
    let mut out = String::from("<table id=\"summary\">\n<thead><tr>");
    for h in &table.columns {
        out.push_str(&format!("<th>{}</th>", escape(h)));
    }
    out.push_str("</tr></thead>\n<tbody>\n");
    for row in &table.rows {
        out.push_str("<tr>");
        for cell in row {
            out.push_str(&format!("<td>{}</td>", escape(cell)));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</tbody>\n</table>\n");
    out
}

fn figure_html(dir: &str, figure: &Figure) -> String {
    let data = base64::engine::general_purpose::STANDARD.encode(&figure.png);
    let svg = if dir.is_empty() {
        format!("{}.svg", figure.stem)
    } else {
        format!("{dir}/{}.svg", figure.stem)
    };
    format!(
        "<figure><img src=\"data:image/png;base64,{data}\" width=\"{}\" height=\"{}\" alt=\"{}\">\
         <figcaption>{} (<a href=\"{}\">SVG</a>)</figcaption></figure>\n",
        figure.width,
        figure.height,
        escape(&figure.title),
        escape(&figure.title),
        escape(&svg),
    )
}

/// A study's page: the tables, the notes and the charts (SVG documents, inline), one file.
pub fn study_page(page: &StudyPage, svgs: &[String]) -> String {
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n\
         <style>body{{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em}}\
         table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:.25em .5em;text-align:right}}\
         td:first-child,th:first-child{{text-align:left}}th{{background:#eee}}figure{{margin:1em 0}}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        escape(&page.title),
        escape(&page.title)
    );
    for t in &page.tables {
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
    if !page.notes.is_empty() {
        out.push_str("<ul>\n");
        for n in &page.notes {
            let _ = writeln!(out, "<li>{}</li>", escape(n));
        }
        out.push_str("</ul>\n");
    }
    for (c, svg) in page.charts.iter().zip(svgs) {
        // The SVG text starts with an XML declaration, which inline SVG must not have.
        let body = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
        let _ = writeln!(
            out,
            "<figure>\n{body}\n<figcaption>{}</figcaption>\n</figure>",
            escape(&c.title)
        );
    }
    out.push_str("</body>\n</html>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup() {
        assert_eq!(escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
    }

    #[test]
    fn the_table_has_every_cell() {
        let table = Table {
            title: String::new(),
            columns: vec!["method".into(), "x <m>".into()],
            rows: vec![vec!["a".into(), "1".into()], vec!["b".into(), "2".into()]],
        };
        let html = render("t", &[], &table, &[]);
        assert!(html.contains("<th>x &lt;m&gt;</th>"));
        assert_eq!(html.matches("<tr>").count(), 3);
        assert!(html.contains("<td>b</td><td>2</td>"));
    }
}
