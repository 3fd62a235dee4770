//! The data of a study's page: tables, charts and notes (the report crate writes them as
//! `study.md`, SVG figures and `report.html`).

use serde::Serialize;

/// A table of text cells, rendered as markdown or HTML.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table {
    /// The heading above the table (empty: none).
    pub title: String,
    /// The header cells.
    pub columns: Vec<String>,
    /// One vector of cells per row, as many as `columns`.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// A table: its heading, header cells and rows.
    pub fn new(title: &str, columns: &[&str], rows: Vec<Vec<String>>) -> Table {
        Table {
            title: title.into(),
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows,
        }
    }

    /// A GitHub-flavoured markdown table (`|` in cells escaped), without the title.
    pub fn to_markdown(&self) -> String {
        let line = |cells: &[String]| {
            let cells: Vec<String> = cells.iter().map(|c| c.replace('|', "\\|")).collect();
            format!("| {} |\n", cells.join(" | "))
        };
        let mut out = line(&self.columns);
        out.push_str(&format!("|{}\n", "---|".repeat(self.columns.len())));
        for row in &self.rows {
            out.push_str(&line(row));
        }
        out
    }
}

/// One curve of a chart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curve {
    /// The legend entry.
    pub name: String,
    /// (x, y) points, in order; non-finite ones are skipped when drawn.
    pub points: Vec<(f64, f64)>,
}

/// The data of one line chart (the report crate draws it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chart {
    /// File stem (`success-by-angle` → `success-by-angle.svg`).
    pub name: String,
    /// The chart's title (also its caption).
    pub title: String,
    /// The label of the x axis.
    pub x_label: String,
    /// The label of the y axis.
    pub y_label: String,
    /// The curves, each in the next colour of the palette.
    pub curves: Vec<Curve>,
    /// Draw markers at the points as well as lines.
    pub markers: bool,
}

impl Chart {
    /// An empty line chart (no markers): its file stem, title and axis labels.
    pub fn lines(name: String, title: &str, x_label: &str, y_label: &str) -> Chart {
        Chart {
            name,
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            curves: Vec::new(),
            markers: false,
        }
    }
}

/// What a study's page shows: its title, tables, notes and charts.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StudyPage {
    /// The page's title.
    pub title: String,
    /// The tables, in order.
    pub tables: Vec<Table>,
    /// Notes under the tables (settings, caveats).
    pub notes: Vec<String>,
    /// The charts, in order.
    pub charts: Vec<Chart>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_escapes_bars_and_has_a_rule_per_column() {
        let t = Table {
            title: "t".into(),
            columns: vec!["a".into(), "b".into()],
            rows: vec![vec!["x|y".into(), "1".into()]],
        };
        assert_eq!(t.to_markdown(), "| a | b |\n|---|---|\n| x\\|y | 1 |\n");
    }
}
