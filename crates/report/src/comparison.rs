//! What `compare` reports for each method: the run's [`Summary`] plus the figures of merit the
//! paper compares (peak commanded speeds, when the run converged, how straight the camera path
//! was), or why the method could not be set up; and the table of them all.

use results::{Row, RunResult, Summary, Table};
use serde::Serialize;

/// A camera path whose ends are closer than this (metres) has no meaningful straightness ratio.
const MIN_STRAIGHT_LINE_M: f64 = 1e-9;

/// One method's entry in `comparison.json`: the summary's fields, then the figures of merit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonEntry {
    /// The run's summary (its fields come first in the entry).
    #[serde(flatten)]
    pub summary: Summary,
    /// max over iterations of ‖v‖ (m/s).
    pub peak_v_mps: f64,
    /// max over iterations of ‖ω‖ (rad/s).
    pub peak_w_radps: f64,
    /// The iteration at which the run converged, null if it did not.
    pub converged_at_iteration: Option<usize>,
    /// Distance from the initial to the desired camera centre (metres).
    pub straight_line_m: f64,
    /// `path_length_m / straight_line_m`: 1 for a straight path to the goal; null when the
    /// start is at the goal (a pure rotation).
    pub path_over_straight_line: Option<f64>,
    /// Always null here (set in [`MethodOutcome::SetupFailed`] entries).
    pub setup_error: Option<String>,
}

impl ComparisonEntry {
    /// The entry of a finished run.
    pub fn from_result(result: &RunResult) -> ComparisonEntry {
        let peak = |f: fn(&Row) -> f64| result.rows.iter().map(f).fold(0.0, f64::max);
        let summary = result.summary.clone();
        // The desired camera centre is the origin of the desired frame.
        let straight_line_m = result.rows.first().map_or(0.0, |r| r.translation.norm());
        ComparisonEntry {
            peak_v_mps: peak(|r| r.twist.v.norm()),
            peak_w_radps: peak(|r| r.twist.w.norm()),
            converged_at_iteration: summary.converged.then_some(summary.iterations),
            straight_line_m,
            path_over_straight_line: (straight_line_m > MIN_STRAIGHT_LINE_M)
                .then(|| summary.path_length_m / straight_line_m),
            setup_error: None,
            summary,
        }
    }
}

/// The entry of a method that could not be set up.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetupFailure {
    /// The scenario's name.
    pub scenario: String,
    /// The method's name.
    pub method: String,
    /// Why its controller could not be built.
    pub setup_error: String,
}

/// What became of one method in a comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum MethodOutcome {
    /// The method ran: its entry.
    Ran(Box<ComparisonEntry>),
    /// The method could not be set up.
    SetupFailed(SetupFailure),
}

impl MethodOutcome {
    /// The entry of `method`'s run on `scenario`, or of why it could not be set up.
    pub fn of_run<E: std::fmt::Display>(
        scenario: &str,
        method: &str,
        run: &Result<RunResult, E>,
    ) -> MethodOutcome {
        match run {
            Ok(result) => MethodOutcome::Ran(Box::new(ComparisonEntry::from_result(result))),
            Err(e) => MethodOutcome::SetupFailed(SetupFailure {
                scenario: scenario.to_string(),
                method: method.to_string(),
                setup_error: e.to_string(),
            }),
        }
    }

    /// The method's name.
    pub fn method(&self) -> &str {
        match self {
            MethodOutcome::Ran(e) => &e.summary.method,
            MethodOutcome::SetupFailed(f) => &f.method,
        }
    }
}

/// `x` with 4 significant digits, in plain notation from 0.001 to 9999.
///
/// ```
/// use report::significant;
///
/// assert_eq!(significant(0.025531), "0.02553");
/// assert_eq!(significant(1234.5678), "1235");
/// assert_eq!(significant(2.5e-7), "2.500e-7");
/// ```
pub fn significant(x: f64) -> String {
    let a = x.abs();
    if !x.is_finite() {
        // a run with no point in front of the camera has no feature error
        "n/a".into()
    } else if x == 0.0 {
        format!("{x}")
    } else if (1e-3..1e4).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

/// The comparison table: one row per method, the same in `comparison.md` and `report.html`.
pub fn comparison_table(outcomes: &[MethodOutcome]) -> Table {
    let headers = [
        "method",
        "converged",
        "iterations",
        "converged at",
        "time (s)",
        "final ‖t‖ (mm)",
        "final ‖θu‖ (deg)",
        "final feature error (px)",
        "path (m)",
        "path / straight line",
        "peak ‖v‖ (m/s)",
        "peak ‖ω‖ (rad/s)",
        "failed steps",
        "failure",
    ];
    let rows = outcomes
        .iter()
        .map(|outcome| match outcome {
            MethodOutcome::Ran(e) => {
                let s = &e.summary;
                vec![
                    s.method.clone(),
                    if s.converged { "yes" } else { "no" }.to_string(),
                    s.iterations.to_string(),
                    e.converged_at_iteration
                        .map_or_else(|| "–".to_string(), |k| k.to_string()),
                    significant(s.time_s),
                    significant(s.final_translation_error_m * 1e3),
                    significant(s.final_rotation_error_deg),
                    significant(s.final_feature_error_px),
                    significant(s.path_length_m),
                    e.path_over_straight_line
                        .map_or_else(|| "–".to_string(), significant),
                    significant(e.peak_v_mps),
                    significant(e.peak_w_radps),
                    s.failed_steps.to_string(),
                    s.failure.clone().unwrap_or_default(),
                ]
            }
            MethodOutcome::SetupFailed(f) => {
                let mut row = vec![f.method.clone(), "no".to_string()];
                row.extend((2..headers.len() - 1).map(|_| "–".to_string()));
                row.push(format!("cannot set up: {}", f.setup_error));
                row
            }
        })
        .collect();
    Table {
        title: String::new(),
        columns: headers.iter().map(|h| h.to_string()).collect(),
        rows,
    }
}
