//! A study's report: `study.json`'s data and the page (tables, notes, charts) the report crate
//! draws, and the helpers every study's summary uses.

use super::config::{StudyConfig, StudyKind};
use super::episode::EpisodeFile;
use results::StudyPage;
use std::collections::BTreeMap;

/// A study's results: `methods` is `study.json`'s per-arm object; the page's tables, charts
/// and notes feed `study.md`, the SVGs and `report.html`.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyReport {
    /// The study.
    pub kind: StudyKind,
    /// Its settings.
    pub config: StudyConfig,
    /// `study.json`'s per-arm results.
    pub methods: BTreeMap<String, serde_json::Value>,
    /// What the study's page shows (tables, notes, charts).
    pub page: StudyPage,
}

impl StudyReport {
    /// The report of a study run with `config`.
    pub fn new(
        config: &StudyConfig,
        methods: BTreeMap<String, serde_json::Value>,
        page: StudyPage,
    ) -> Self {
        StudyReport {
            kind: config.kind,
            config: config.clone(),
            methods,
            page,
        }
    }

    /// The JSON of `study.json`: `{"kind", "methods", "config", "notes"}` (keys sorted, so
    /// the text is a function of the episodes only).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "kind": self.kind,
            "methods": self.methods,
            "config": self.config,
            "notes": self.page.notes,
        })
    }
}

/// The arm names of a list of outcomes in first-seen order.
pub(crate) fn arm_names(file: &EpisodeFile) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for e in &file.episodes {
        for o in &e.outcomes {
            if !names.contains(&o.arm) {
                names.push(o.arm.clone());
            }
        }
    }
    names
}

/// Formats a number for a table: 4 significant digits, `—` for NaN.
pub(crate) fn fmt_num(x: f64) -> String {
    if x.is_nan() {
        "—".into()
    } else if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e-3 && x.abs() < 1e5 {
        let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.3e}")
    }
}
